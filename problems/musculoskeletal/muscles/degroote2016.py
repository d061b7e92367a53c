"""Hill-type muscle after De Groote et al. 2016 (Ann Biomed Eng 44:2922-2936).

Curves and constants: De Groote et al. 2016 (appendix), with the refinements of OpenSim's
DeGrooteFregly2016Muscle (OpenSim 4.x source) so that an imported OpenSim muscle behaves the same:
force-velocity d1, d4 chosen so f_V(0) = 1 and f_V(-1) = 0; tendon c1 = 0.2, c2 = 1, c3 = 0.2 with
kT = ln((1 + c3)/c1) / tendon_strain (strain 0.049 at one normalized force); passive fibre strain
0.6 at one normalized force with zero force at the minimum normalized fibre length 0.2; max
contraction velocity 10 optimal lengths/s. Pennation: constant fibre-layer thickness.
Activation dynamics: De Groote et al. 2016 eq. (1)-(2) with tanh smoothing factor b = 10
(Falisse et al. 2019, J R Soc Interface 16:20190402; De Groote 2016 used b = 0.1).
"""
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from problems.musculoskeletal.muscles.base import MuscleModel
from problems.musculoskeletal.parameters import CheckedParameters, non_negative, positive

# active force-length: three Gaussians (b1, b2, b3, b4) (De Groote 2016; OpenSim digits)
_ACTIVE_FL = ((0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465),
              (0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188),
              (0.1, 1.0, 0.353553390593274, 0.0))
# force-velocity (De Groote 2016 d2, d3; d1, d4 from OpenSim DeGrooteFregly2016Muscle)
_FV_D1, _FV_D2, _FV_D3, _FV_D4 = -0.3211346127989808, -8.149, -0.374, 0.8825327733249912
# passive force-length (De Groote 2016 kPE = 4; OpenSim e0 = 0.6, min normalized length 0.2)
PASSIVE_SHAPE = 4.0
PASSIVE_STRAIN = 0.6
MIN_NORM_FIBER_LENGTH = 0.2
# tendon force-length (OpenSim DeGrooteFregly2016Muscle form of De Groote 2016)
TENDON_C1, TENDON_C2, TENDON_C3 = 0.2, 1.0, 0.2
TENDON_STRAIN = 0.049
ACTIVATION_SMOOTHING = 10.0
MIN_ACTIVATION = 0.01           # De Groote 2016 bound activations away from 0
# largest force-velocity multiplier the explicit tendon rate inverts: just below
# force_velocity(1) = 1.794, so the fibre lengthens at most at 0.864 max contraction velocities
MAX_FORCE_VELOCITY_MULTIPLIER = 1.75


def tendon_stiffness_from_strain(strain=TENDON_STRAIN):
    """kT such that the tendon force is 1 at normalized tendon length 1 + strain."""
    return math.log((1 + TENDON_C3) / TENDON_C1) / strain


def active_force_length(l):
    """Active force-length multiplier at normalized fibre length l (1 at l ~ 1)."""
    return sum(b1 * ca.exp(-0.5 * (l - b2) ** 2 / (b3 + b4 * l) ** 2) for b1, b2, b3, b4 in _ACTIVE_FL)


def passive_force_length(l, strain=PASSIVE_STRAIN):
    """Passive fibre force multiplier: 0 at l = 0.2, 1 at l = 1 + strain."""
    offset = math.exp(PASSIVE_SHAPE * (MIN_NORM_FIBER_LENGTH - 1) / strain)
    return (ca.exp(PASSIVE_SHAPE * (l - 1) / strain) - offset) / (math.exp(PASSIVE_SHAPE) - offset)


def force_velocity(v):
    """Force-velocity multiplier at fibre velocity v normalized by the max contraction velocity
    (negative = shortening): 0 at v = -1, 1 at v = 0, ~1.8 for fast lengthening."""
    x = _FV_D2 * v + _FV_D3
    return _FV_D1 * ca.log(x + ca.sqrt(x * x + 1)) + _FV_D4


def force_velocity_inverse(f):
    """Normalized fibre velocity at which force_velocity equals f."""
    return (ca.sinh((f - _FV_D4) / _FV_D1) - _FV_D3) / _FV_D2


def tendon_force_length(lt, kT):
    """Normalized tendon force at normalized tendon length lt (0 at lt = 1)."""
    return TENDON_C1 * ca.exp(kT * (lt - TENDON_C2)) - TENDON_C3


def tendon_length_from_force(ft, kT):
    """Inverse of tendon_force_length (ft > -c3)."""
    return TENDON_C2 + ca.log((ft + TENDON_C3) / TENDON_C1) / kT


def activation_rate(excitation, activation, tau_act, tau_deact, smoothing=ACTIVATION_SMOOTHING):
    """da/dt of De Groote et al. 2016 eq. (1)-(2), smooth in (e - a)."""
    f = 0.5 * ca.tanh(smoothing * (excitation - activation))
    scale = 0.5 + 1.5 * activation
    return ((0.5 + f) / (tau_act * scale) + (0.5 - f) * scale / tau_deact) * (excitation - activation)


@dataclass
class Muscle(CheckedParameters, MuscleModel):
    """One muscle-tendon unit. Lengths in m, force in N, velocity in optimal lengths per s."""
    name: str
    max_isometric_force: float
    optimal_fiber_length: float
    tendon_slack_length: float
    pennation_angle: float = 0.0
    max_contraction_velocity: float = 10.0
    activation_time_constant: float = 0.015     # De Groote 2016; OpenSim default
    deactivation_time_constant: float = 0.060   # De Groote 2016; OpenSim default
    tendon_stiffness: float = field(default_factory=tendon_stiffness_from_strain)
    fiber_damping: float = 0.0
    passive_fiber_strain: float = PASSIVE_STRAIN
    activation_smoothing: float = ACTIVATION_SMOOTHING
    path: object = None
    min_activation: float = MIN_ACTIVATION      # lower bound of excitation and activation
    active_force_width_scale: float = 1.0       # OpenSim DeGrooteFregly2016Muscle property
    ignore_passive_fiber_force: bool = False    # OpenSim DeGrooteFregly2016Muscle property

    PARAMETERS = {
        "max_isometric_force": (positive, "a positive force (N)"),
        "optimal_fiber_length": (positive, "a positive length (m)"),
        "tendon_slack_length": (positive, "a positive length (m)"),
        "pennation_angle": (lambda v: np.isfinite(v) and 0 <= v < math.pi / 2, "in [0, pi/2) rad"),
        "max_contraction_velocity": (positive, "positive (optimal lengths / s)"),
        "activation_time_constant": (positive, "a positive time (s)"),
        "deactivation_time_constant": (positive, "a positive time (s)"),
        "tendon_stiffness": (positive, "positive (kT)"),
        "fiber_damping": (non_negative, ">= 0"),
        "passive_fiber_strain": (positive, "a positive strain"),
        "activation_smoothing": (positive, "positive (tanh factor b)"),
        "min_activation": (lambda v: 0 <= v < 1, "in [0, 1)"),
        "active_force_width_scale": (positive, "positive (1: De Groote 2016's curve)"),
    }

    def parameter_label(self, parameter):
        return f"muscle.{self.name}.{parameter}"

    @property
    def fiber_thickness(self):
        """Constant pennation thickness l_opt sin(alpha_opt) (m)."""
        return self.optimal_fiber_length * math.sin(self.pennation_angle)

    def _fiber_force(self, a, lm, vm, cos_alpha):
        """Normalized force along the tendon from fibre length (m), velocity (m/s), cos(alpha)."""
        l = lm / self.optimal_fiber_length
        v = vm / (self.optimal_fiber_length * self.max_contraction_velocity)
        fibre = (a * self.active_multiplier(l) * force_velocity(v) + self._passive_force_length(l)
                 + self.fiber_damping * v)
        return fibre * cos_alpha

    def active_multiplier(self, l):
        """The active force-length curve widened by active_force_width_scale about its peak at 1:
        OpenSim's DeGrooteFregly2016Muscle evaluates it at (l - 1) / scale + 1."""
        if self.active_force_width_scale == 1.0:
            return active_force_length(l)
        return active_force_length((l - 1.0) / self.active_force_width_scale + 1.0)

    def _passive_force_length(self, l):
        return 0.0 if self.ignore_passive_fiber_force else passive_force_length(l, self.passive_fiber_strain)

    def _fiber_state(self, lmt, vmt, lt, vt):
        along = lmt - lt                         # fibre length projected on the tendon line
        lm = ca.sqrt(self.fiber_thickness ** 2 + along ** 2)
        cos_alpha = along / lm
        return lm, (vmt - vt) * cos_alpha, cos_alpha

    def rigid_tendon_fiber(self, lmt, vmt):
        """(fibre length m, fibre velocity m/s, cos pennation) with an inextensible tendon."""
        return self._fiber_state(lmt, vmt, self.tendon_slack_length, 0.0)

    def rigid_tendon_force(self, a, lmt, vmt):
        """Tendon force (N) with a rigid tendon."""
        lm, vm, cos_alpha = self.rigid_tendon_fiber(lmt, vmt)
        return self.max_isometric_force * self._fiber_force(a, lm, vm, cos_alpha)

    def rigid_tendon_force_components(self, lmt, vmt):
        """(force per unit activation N, passive force N): force = a * first + second."""
        lm, vm, cos_alpha = self.rigid_tendon_fiber(lmt, vmt)
        active = self.max_isometric_force * self._fiber_force(1.0, lm, vm, cos_alpha)
        passive = self.max_isometric_force * self._fiber_force(0.0, lm, vm, cos_alpha)
        return active - passive, passive

    def compliant_fiber(self, ft_norm, dft_norm, lmt, vmt):
        """(fibre length m, fibre velocity m/s, cos pennation) from normalized tendon force and
        its time derivative (De Groote 2016 implicit tendon formulation)."""
        kT, lts = self.tendon_stiffness, self.tendon_slack_length
        lt = lts * tendon_length_from_force(ft_norm, kT)
        vt = lts * dft_norm / (kT * (ft_norm + TENDON_C3))
        return self._fiber_state(lmt, vmt, lt, vt)

    def compliant_equilibrium(self, a, ft_norm, dft_norm, lmt, vmt):
        """Normalized residual fibre force * cos(alpha) - tendon force (0 at equilibrium);
        tendon force (N) = ft_norm * max_isometric_force."""
        lm, vm, cos_alpha = self.compliant_fiber(ft_norm, dft_norm, lmt, vmt)
        return self._fiber_force(a, lm, vm, cos_alpha) - ft_norm

    def compliant_tendon_force_rate(self, a, ft_norm, lmt, vmt):
        """Explicit d(ft_norm)/dt for forward simulation: the fibre velocity that satisfies the
        equilibrium, from the inverse force-velocity curve (undamped fibre, a * f_L > 0)."""
        kT, lts = self.tendon_stiffness, self.tendon_slack_length
        lt = lts * tendon_length_from_force(ft_norm, kT)
        lm, _, cos_alpha = self._fiber_state(lmt, vmt, lt, 0.0)
        l = lm / self.optimal_fiber_length
        fv = (ft_norm / cos_alpha - self._passive_force_length(l)) / (a * self.active_multiplier(l))
        fv = ca.fmin(ca.fmax(fv, 0.0), MAX_FORCE_VELOCITY_MULTIPLIER)
        vm = force_velocity_inverse(fv) * self.optimal_fiber_length * self.max_contraction_velocity
        vt = vmt - vm / cos_alpha
        return vt * kT * (ft_norm + TENDON_C3) / lts

    def activation_rate(self, excitation, activation):
        return activation_rate(excitation, activation, self.activation_time_constant,
                               self.deactivation_time_constant, self.activation_smoothing)
