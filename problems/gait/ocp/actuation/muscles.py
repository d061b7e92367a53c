"""Muscle actuation after De Groote et al. 2016 (Ann Biomed Eng 44:2922): every muscle of the model.

Activation states ``act_<muscle>`` follow excitation controls ``exc_<muscle>`` through the
muscle's smooth activation dynamics. :class:`RigidTendonMuscles` give the tendon force from
activation, length and lengthening speed directly; :class:`CompliantTendonMuscles` make the
normalized tendon force ``ft_<muscle>`` a state with its derivative ``dft_<muscle>`` as a control
and the Hill equilibrium (fibre force along the tendon = tendon force) a path constraint
(implicit tendon compliance). The muscles' generalized forces are R(q) F with moment arms
R = -d lmt / d q. Effort: Σ a^exponent over the muscles (Ackermann & van den Bogert 2010, J
Biomech 43:1055, use exponent 3).
"""
from __future__ import annotations

import abc

import casadi as ca
import numpy as np

from problems.gait.analysis.static_optimization import solve_static_optimization
from problems.gait.ocp.actuation.base import Actuation, MotionGuess
from problems.gait.ocp.naming import name

INITIAL_ACTIVATION = 0.1        # default guess of activations and excitations
TENDON_FORCE_BOUND = 5.0        # normalized tendon force (5 x max isometric force)
TENDON_FORCE_RATE_BOUND = 100.0  # 1/s (normalized force per second)
TENDON_FORCE_RATE_SCALE = 10.0   # 1/s: De Groote 2016 scale the tendon-force derivative by 10
GUESS_RESERVE_STRENGTH = 10.0    # N·m: static optimization's reserves while guessing activations


class Muscles(Actuation):
    """Activation dynamics of every muscle; the tendon model is the subclass's."""

    def declare(self, gp) -> None:
        model = gp.model
        self.names = list(model.muscle_names)
        self.lengths = model.muscle_tendon_lengths(gp.q)
        self.moment_arms = model.moment_arms(gp.q)
        self.velocities = -ca.mtimes(self.moment_arms.T, gp.qd)     # = d lmt/dt, shares the arms
        activation, excitation, forces = [], [], []
        for i, muscle in enumerate(model.muscles):
            lower = muscle.min_activation
            a = gp.add_state(name("act", muscle.name), lower, 1.0, INITIAL_ACTIVATION, 1.0)
            e = gp.add_control(name("exc", muscle.name), lower, 1.0, INITIAL_ACTIVATION, 1.0)
            gp.ocp.set_der(a, muscle.activation_rate(e, a))
            activation.append(a)
            excitation.append(e)
            forces.append(self._declare_tendon(gp, i, muscle, a))
        self.activation, self.excitation = ca.vertcat(*activation), ca.vertcat(*excitation)
        self.force = ca.vertcat(*forces)

    @abc.abstractmethod
    def _declare_tendon(self, gp, i: int, muscle, activation) -> ca.SX:
        """Declare muscle i's tendon variables; return its tendon force (N)."""

    @abc.abstractmethod
    def fiber(self, i: int, muscle) -> tuple:
        """(fibre length m, fibre lengthening velocity m/s, cos pennation) of muscle i."""

    def generalized_forces(self, gp) -> ca.SX:
        return ca.mtimes(self.moment_arms, self.force)

    def effort(self, exponent: float):
        return ca.sum1(self.activation ** exponent), len(self.names)

    def controls(self) -> list:
        return [self.excitation]

    def guess(self, gp, motion: MotionGuess) -> dict:
        """Static optimization (min Σ a², force-length-velocity muscles with rigid tendons) of the
        joint moments the motion needs; the muscles' moments leave ``motion.remaining``."""
        rows = [gp.coordinates.index(c) for c in gp.joints]
        lower = np.array([m.min_activation for m in gp.model.muscles])
        optimum = solve_static_optimization(gp.model, motion.q, motion.qd, motion.remaining,
                                            coordinates=gp.joints, force_model="flv",
                                            reserve_optimal_force=GUESS_RESERVE_STRENGTH,
                                            min_activation=min(lower), include_passive=False)
        activation = np.clip(optimum.activations[self.names].to_numpy(dtype=float), lower, 1.0)
        motion.remaining[:, rows] -= optimum.muscle_moments[gp.joints].to_numpy(dtype=float)
        columns = {}
        for k, m in enumerate(self.names):
            columns[name("act", m)] = columns[name("exc", m)] = activation[:, k]
        forces = optimum.forces[self.names].to_numpy(dtype=float)
        columns.update(self._tendon_guess(gp, motion.times, forces))
        return columns

    def _tendon_guess(self, gp, times, forces) -> dict:
        """Tendon variables seeded from rigid-tendon forces (N) over `times`."""
        return {}

    def standing_guess(self, gp, samples: int, activation: float) -> dict:
        values = np.full(samples, activation)
        columns = {}
        for m in self.names:
            columns[name("act", m)] = columns[name("exc", m)] = values
        return columns

    def tables(self, gp, solution) -> dict:
        activation, force = solution.evaluate(self.activation), solution.evaluate(self.force)
        return {"activations": {m: activation[:, k] for k, m in enumerate(self.names)},
                "muscle_forces": {m: force[:, k] for k, m in enumerate(self.names)}}

    def sto_files(self, gp, solution) -> dict:
        activation = solution.evaluate(self.activation)
        return {"activations.sto": {f"/forceset/{m}/activation": activation[:, k]
                                    for k, m in enumerate(self.names)}}


class RigidTendonMuscles(Muscles):
    """Muscles with inextensible tendons: force from activation, length and lengthening speed."""

    def _declare_tendon(self, gp, i, muscle, activation):
        return muscle.rigid_tendon_force(activation, self.lengths[i], self.velocities[i])

    def fiber(self, i, muscle):
        return muscle.rigid_tendon_fiber(self.lengths[i], self.velocities[i])


class CompliantTendonMuscles(Muscles):
    """Muscles with elastic tendons, De Groote 2016's implicit formulation (module docstring)."""

    def declare(self, gp) -> None:
        self._tendon_force, self._tendon_force_rate = [], []
        super().declare(gp)
        self.tendon_force = ca.vertcat(*self._tendon_force)
        self.tendon_force_rate = ca.vertcat(*self._tendon_force_rate)

    def _declare_tendon(self, gp, i, muscle, activation):
        f = gp.add_state(name("ft", muscle.name), 0.0, TENDON_FORCE_BOUND, INITIAL_ACTIVATION, 1.0)
        df = gp.add_control(name("dft", muscle.name), -TENDON_FORCE_RATE_BOUND, TENDON_FORCE_RATE_BOUND,
                            0.0, TENDON_FORCE_RATE_SCALE)
        gp.ocp.set_der(f, df)
        gp.ocp.path(muscle.compliant_equilibrium(activation, f, df, self.lengths[i], self.velocities[i]),
                    0.0, 0.0)
        self._tendon_force.append(f)
        self._tendon_force_rate.append(df)
        return f * muscle.max_isometric_force

    def fiber(self, i, muscle):
        return muscle.compliant_fiber(self.tendon_force[i], self.tendon_force_rate[i],
                                      self.lengths[i], self.velocities[i])

    def regularization(self) -> list:
        return [self.tendon_force_rate[i] / TENDON_FORCE_RATE_SCALE for i in range(len(self.names))]

    def _tendon_guess(self, gp, times, forces):
        columns = {}
        for k, muscle in enumerate(gp.model.muscles):
            normalized = forces[:, k] / muscle.max_isometric_force
            columns[name("ft", muscle.name)] = normalized
            columns[name("dft", muscle.name)] = np.gradient(normalized, times)
        return columns

    def standing_guess(self, gp, samples, activation):
        columns = super().standing_guess(gp, samples, activation)
        columns.update({name("ft", m): np.full(samples, activation) for m in self.names})
        return columns
