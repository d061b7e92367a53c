"""Alterations: parsing, validation before any solve, and each alteration's effect on the model
or on the optimal-control problem."""
import math

import casadi as ca
import numpy as np
import pytest

from problems.errors import AlterationError
from problems.gait.ocp import alterations as alt
from problems.gait.ocp.problem import build_gait_ocp
from problems.musculoskeletal import gait_model


@pytest.fixture(scope="module")
def model():
    return gait_model(body_mass=70.0, height=1.75)


def altered(model, *specs):
    return alt.apply_alterations(model, alt.parse_alterations(specs))


def test_issue_examples_parse_to_the_documented_objects():
    weak = alt.parse_alteration("weaken:soleus,gastrocnemius=0.3")
    assert weak == alt.Weakness(("soleus", "gastrocnemius"), 0.3)
    assert alt.parse_alteration("lock:knee=10deg") == alt.JointLock(("knee",), 10.0)
    assert alt.parse_alteration("lock:ankle_r=0.1rad").angle_deg == pytest.approx(math.degrees(0.1))
    assert alt.parse_alteration("rom:ankle=-10..15deg") == alt.RangeLimit(("ankle",), -10.0, 15.0)
    assert alt.parse_alteration("orthosis:knee=50,2@5deg") == alt.Orthosis(("knee",), 50.0, 2.0, 5.0)
    assert alt.parse_alteration("assist:ankle=-0.3@52%~20%") == alt.ExternalTorque(("ankle",), -0.3, 0.52, 0.2)
    assert alt.parse_alteration("mass:shank=1.5kg") == alt.AddedMass(("shank",), 1.5)
    assert alt.parse_alteration("contracture:soleus=0.8,0.95") == alt.Contracture(("soleus",), 0.8, 0.95)
    assert alt.parse_alteration("paralyze:tib_ant") == alt.Paralysis(("tib_ant",))
    assert alt.parse_alteration("slow:vasti=2") == alt.SlowActivation(("vasti",), 2.0)


@pytest.mark.parametrize("spec", ["weaken:soleus,gastrocnemius=0.3", "lock:knee=10deg",
                                  "rom:ankle=-10deg..15deg", "orthosis:knee=50,2@5deg",
                                  "assist:ankle_r=-0.3@52%~20%", "mass:shank=1.5kg",
                                  "contracture:soleus=0.8,0.95", "paralyze:tib_ant", "slow:vasti=2"])
def test_spec_round_trips(spec):
    parsed = alt.parse_alteration(spec)
    assert alt.parse_alteration(parsed.spec()) == parsed


@pytest.mark.parametrize("spec, message", [
    ("bend:knee=3", "unknown kind 'bend'"),
    ("weaken=0.3", "KIND:TARGETS"),
    ("weaken:=0.3", "no muscle"),
    ("weaken:soleus", "expected 1 value"),
    ("weaken:soleus=strong", "expected a number"),
    ("lock:knee=10furlongs", "expected a number"),
    ("paralyze:soleus=0.2", "expected 0 value"),
    ("rom:ankle=10", "LO..HI"),
])
def test_malformed_specs_raise_alteration_error(spec, message):
    with pytest.raises(AlterationError, match=message):
        alt.parse_alteration(spec)


@pytest.mark.parametrize("spec, message", [
    ("weaken:soleus=-0.3", "expected a number > 0"),
    ("weaken:quadricep=0.5", "unknown muscle 'quadricep'"),
    ("lock:elbow=10", "unknown joint 'elbow'"),
    ("lock:knee=150deg", "outside the range of knee_angle_r"),
    ("lock:knee=-20deg", "outside the range"),
    ("contracture:soleus=1.2", "at most 1"),
    ("slow:soleus=0", "expected a number > 0"),
    ("rom:knee=20..10", "must be below"),
    ("orthosis:knee=-5", ">= 0"),
    ("assist:ankle=-9", "within"),
    ("mass:wing=2", "unknown segment"),
    ("mass:shank=-1", "> 0"),
])
def test_out_of_range_or_unknown_names_raise_when_applied(model, spec, message):
    with pytest.raises(AlterationError, match=message):
        altered(model, spec)


def test_weakness_scales_max_isometric_force_on_both_sides_only(model):
    new, effects = altered(model, "weaken:soleus,gastrocnemius=0.3")
    for name in model.muscle_names:
        factor = 0.3 if name.split("_")[0] in ("soleus", "gastroc") else 1.0
        assert new.muscle(name).max_isometric_force == pytest.approx(factor * model.muscle(name).max_isometric_force)
    assert effects.symmetric and not effects.bounds and not effects.torques
    # composition multiplies; the input model is untouched
    twice, _ = altered(model, "weaken:soleus=0.5", "weaken:plantarflexors=0.5")
    assert twice.muscle("soleus_l").max_isometric_force == pytest.approx(0.25 * model.muscle("soleus_l").max_isometric_force)
    assert twice.muscle("gastroc_r").max_isometric_force == pytest.approx(0.5 * model.muscle("gastroc_r").max_isometric_force)


def test_one_sided_alteration_breaks_symmetry(model):
    new, effects = altered(model, "weaken:soleus_r=0.5")
    assert not effects.symmetric
    assert new.muscle("soleus_l").max_isometric_force == model.muscle("soleus_l").max_isometric_force


def _soleus_passive_force(model, ankle_deg):
    q = np.array([c.default for c in model.coordinates])
    q[model.coordinate_index("ankle_angle_r")] = math.radians(ankle_deg)
    lmt = float(model.muscle_tendon_lengths(q)[model.muscle_names.index("soleus_r")])
    _, passive = model.muscle("soleus_r").rigid_tendon_force_components(lmt, 0.0)
    return float(passive)


def test_contracture_shortens_fibres_and_raises_passive_force_in_dorsiflexion(model):
    new, _ = altered(model, "contracture:soleus=0.8,0.95")
    before, after = model.muscle("soleus_r"), new.muscle("soleus_r")
    assert after.optimal_fiber_length == pytest.approx(0.8 * before.optimal_fiber_length)
    assert after.tendon_slack_length == pytest.approx(0.95 * before.tendon_slack_length)
    assert _soleus_passive_force(new, 10.0) > 2 * _soleus_passive_force(model, 10.0) + 1.0


def test_paralysis_fixes_the_excitation_at_its_minimum_in_the_ocp(model):
    new, effects = altered(model, "paralyze:tib_ant")
    lowest = model.muscle("tib_ant_r").min_activation
    assert lowest == 0.01                                   # De Groote 2016's bound, the default
    assert effects.bounds == {"exc_tib_ant_r": (lowest,) * 2, "exc_tib_ant_l": (lowest,) * 2}
    gp = build_gait_ocp(new, 0.5, actuation="rigid", bounds=effects.bounds)
    exc = {v.name: v for v in gp.ocp.controls}["exc_tib_ant_r"]
    assert exc.lb[0] == exc.ub[0] == lowest


def test_slow_activation_doubles_time_constants_and_halves_the_initial_rise(model):
    new, _ = altered(model, "slow:soleus=2")
    fast, slow = model.muscle("soleus_r"), new.muscle("soleus_r")
    assert slow.activation_time_constant == pytest.approx(2 * fast.activation_time_constant)
    assert slow.deactivation_time_constant == pytest.approx(2 * fast.deactivation_time_constant)
    rate = lambda m: float(m.activation_rate(1.0, 0.05))  # noqa: E731
    assert rate(slow) == pytest.approx(0.5 * rate(fast))


def test_knee_lock_fixes_the_coordinate_at_the_clinical_angle_in_the_ocp(model):
    new, _ = altered(model, "lock:knee=10deg")
    for side in "rl":
        coord = new.coordinates[new.coordinate_index(f"knee_angle_{side}")]
        assert coord.locked and coord.default == pytest.approx(-math.radians(10))   # flexion negative
    assert not model.coordinates[model.coordinate_index("knee_angle_r")].locked
    gp = build_gait_ocp(new, 0.5, actuation="rigid")
    states = {v.name: v for v in gp.ocp.states}
    assert states["q_knee_angle_r"].lb[0] == states["q_knee_angle_r"].ub[0] == pytest.approx(-math.radians(10))
    assert states["qd_knee_angle_l"].lb[0] == states["qd_knee_angle_l"].ub[0] == 0.0


def test_range_limit_narrows_the_coordinate_range(model):
    new, _ = altered(model, "rom:ankle_l=-10..15deg")
    coord = new.coordinates[new.coordinate_index("ankle_angle_l")]
    assert (coord.lower, coord.upper) == pytest.approx((math.radians(-10), math.radians(15)))
    right = new.coordinates[new.coordinate_index("ankle_angle_r")]
    assert right.lower == model.coordinates[model.coordinate_index("ankle_angle_r")].lower
    knee, _ = altered(model, "rom:knee=0..60deg")             # clinical flexion 0..60 = model -60..0
    k = knee.coordinates[knee.coordinate_index("knee_angle_r")]
    assert (k.lower, k.upper) == pytest.approx((-math.radians(60), 0.0))


def test_orthosis_adds_a_spring_damper_moment(model):
    new, _ = altered(model, "orthosis:knee=50,2@5deg")
    q = np.array([c.default for c in model.coordinates])
    i = model.coordinate_index("knee_angle_r")
    q[i] = -math.radians(20)
    qd = np.zeros(model.nq)
    qd[i] = 1.5
    added = np.array(new.passive_moments(q, qd) - model.passive_moments(q, qd)).ravel()
    expected = -50 * (q[i] - (-math.radians(5))) - 2 * 1.5
    assert added[i] == pytest.approx(expected, rel=1e-9)
    others = np.delete(added, [i, model.coordinate_index("knee_angle_l")])
    assert np.allclose(others, 0.0)


def test_exoskeleton_torque_peaks_where_asked_and_is_periodic(model):
    new, effects = altered(model, "assist:ankle=-0.3@52%~20%")
    force = effects.generalized_force(new, cycles_per_horizon=1.0)
    t, tf = ca.SX.sym("t"), 1.2
    q, qd = ca.SX.sym("q", new.nq), ca.SX.sym("qd", new.nq)
    f = ca.Function("f", [t, q, qd], [force(t, q, qd, tf)])
    r, l = new.coordinate_index("ankle_angle_r"), new.coordinate_index("ankle_angle_l")
    at = lambda phase: np.array(f(phase * tf, np.zeros(new.nq), np.zeros(new.nq))).ravel()  # noqa: E731
    assert at(0.52)[r] == pytest.approx(-0.3 * new.body_mass)                  # plantarflexion
    assert at(0.52 + 0.10)[r] == pytest.approx(-0.15 * new.body_mass)          # half max at ±width/2
    assert at(0.02)[l] == pytest.approx(-0.3 * new.body_mass)                  # left half a cycle later
    assert at(0.2)[r] == pytest.approx(at(1.2)[r])
    assert np.allclose(np.delete(at(0.52), [r, l]), 0.0)


def test_added_mass_updates_segment_mass_com_and_inertia_exactly(model):
    new, _ = altered(model, "mass:shank_r=2kg")
    seg, old = new.segment("tibia_r"), model.segment("tibia_r")
    assert seg.mass == pytest.approx(old.mass + 2.0)
    assert seg.com == pytest.approx(old.com) and seg.inertia == pytest.approx(old.inertia)
    assert new.body_mass == pytest.approx(model.body_mass + 2.0)
    q = np.array([c.default for c in model.coordinates])
    # whole-body centre of mass = mass-weighted mean with the load at the shank's centre of mass
    shank = np.array(model.point_position("tibia_r", old.com, q)).ravel()
    expected = (model.body_mass * np.array(model.center_of_mass(q)).ravel() + 2.0 * shank) / new.body_mass
    assert np.array(new.center_of_mass(q)).ravel() == pytest.approx(expected, abs=1e-12)
    # off-centre load: parallel-axis theorem
    offset = alt.AddedMass(("tibia_l",), 2.0, location=(0.0, 0.0))
    moved, _ = alt.apply_alterations(model, [offset])
    s, o = moved.segment("tibia_l"), model.segment("tibia_l")
    d = np.linalg.norm(o.com)
    assert s.com == pytest.approx(o.com * o.mass / (o.mass + 2.0))
    assert s.inertia == pytest.approx(o.inertia + o.mass * 2.0 / (o.mass + 2.0) * d ** 2)
