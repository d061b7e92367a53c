"""Moco's 3-D walking example as problems.benchmarks.moco_walking_3d sets it up: the model
operators, actuators and bounds of example3DWalking.cpp, Moco's goals term by term, the periodic
pairs of the muscle-driven problem; and a short window of the torque-driven tracking solved (the
full problems are the benchmark `python scripts/compare_moco_3d.py --out DIR`)."""
import importlib.util
import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from opensim_data import MOCO_3D
from problems.benchmarks import moco_walking_3d as mw
from problems.gait.ocp import costs
from problems.gait.ocp.motion_tracking import (build_motion_tracking, reference_symbolic,
                                               tracked_states_guess)
from problems.gait.ocp.reference import reference_from_opensim
from problems.gait.ocp.warm_start import inverse_dynamics_guess
from collocation import solve
from problems.gait.results.metrics import tracking_errors
from problems.gait.results.tables import derived_tables

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(not MOCO_3D.is_dir(), reason=f"shared OpenSim data absent ({MOCO_3D})")
PELVIS = ("pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz")


@pytest.fixture(scope="module")
def base():
    return mw.base_model_3d(MOCO_3D)


@pytest.fixture(scope="module")
def torque(base):
    model = mw.torque_model_3d(base)
    reference = mw.load_reference_3d(model, MOCO_3D)
    return model, reference, mw.tracking_3d(model, reference, muscle_driven=False)


def test_the_torque_driven_model_has_the_examples_actuators(base, torque):
    model = torque[0]
    assert not model.muscles and len(base.muscles) == 80
    assert all(m.min_activation == 0.0 for m in base.muscles)
    by_coordinate = {a.coordinate: a for a in model.actuators}
    assert len(model.actuators) == len(by_coordinate) == 25        # 13 of the model, 2 toes, 10 reserves
    assert not set(PELVIS) & set(by_coordinate)                    # ModOpAddReserves skips the pelvis
    for toe in mw.TOE_COORDINATES:
        assert (by_coordinate[toe].optimal_force, by_coordinate[toe].min_control,
                by_coordinate[toe].max_control) == (10.0, -1.0, 1.0)
    reserves = [a for a in model.actuators if a.name.startswith("reserve_")]
    assert len(reserves) == 10 and all((a.optimal_force, a.min_control, a.max_control) == (500.0, -1.0, 1.0)
                                       for a in reserves)
    assert set(by_coordinate) == set(model.coordinate_names) - set(PELVIS)


def test_bounds_and_initial_state_follow_the_example(torque):
    model, reference, gp = torque
    assert mw.INTERVALS == 57 and gp.ocp.t0 == pytest.approx(0.48) and gp.ocp.tf == pytest.approx(1.61)
    ocp = gp.ocp
    bounds = {v.name: (v.lb, v.ub) for v in ocp.states}
    assert bounds["q_mtp_angle_r"] == (-1.0, 1.0) and bounds["qd_mtp_angle_l"] == (-20.0, 20.0)
    # the initial state within 0.05 (values) and 0.1 (speeds) of the data at 0.48 s
    knee = float(reference.value("q_knee_angle_r", 0.0))
    speed = float(reference.derivative("q_knee_angle_r", 0.0))
    bounds = [(float(np.ravel(lb)[0]), float(np.ravel(ub)[0]))
              for expr, lb, ub, *_ in ocp.boundary_constraints if expr.numel() == 1]
    assert (pytest.approx(knee - 0.05), pytest.approx(knee + 0.05)) in bounds
    assert (pytest.approx(speed - 0.1), pytest.approx(speed + 0.1)) in bounds
    assert len(bounds) == 2 * 29          # every coordinate with data (all but the two mtp)


def _term_values(gp, reference, times, lift=0.0):
    """The goal integrands on the data's motion (controls 0.1), integrated by the trapezoid rule."""
    guess = tracked_states_guess(gp, reference, 0.05, points=len(times))
    x = np.array([guess[v.name].to_numpy() if v.name in guess else np.full(len(times), v.guess)
                  for v in gp.ocp.states])
    x[gp.ocp.state_names.index("q_pelvis_ty")] += lift
    u = np.array([np.full(len(times), 0.1) if n.startswith("ctrl_") else
                  (guess[n].to_numpy() if n in guess else np.zeros(len(times))) for n in gp.ocp.control_names])
    values = {}
    for term in gp.cost:
        f = ca.Function("f", [gp.ocp.x, gp.ocp.u, gp.ocp.t], [term.integrand]).map(len(times))
        values[term.name] = float(np.trapezoid(np.array(f(x, u, gp.ocp.t0 + times[None, :])).ravel(), times))
    return values


def test_goals_are_mocos_term_by_term(torque):
    """On the data's own motion the state-tracking goal is 0 but for the untracked pelvis_ty speed
    weighting, the control goal Σu² over the 25 controls, and with the model lifted off the floor
    the contact goal is the reference GRF's own integral / (m g)."""
    model, reference, gp = torque
    times = np.linspace(0.0, reference.duration, 1131)
    values = _term_values(gp, reference, times)
    assert values["state_tracking"] == pytest.approx(0.0, abs=1e-6)
    assert values["control_effort"] == pytest.approx(25 * 0.1 ** 2 * reference.duration, rel=1e-9)
    airborne = _term_values(gp, reference, times, lift=0.5)
    grf = np.array([reference.value(f"grf_{a}_{s}", times) for s in "rl" for a in "xyz"]) * reference.body_weight
    expected = np.trapezoid(np.sum(grf ** 2, axis=0), times) / reference.body_weight
    assert airborne["contact_tracking"] == pytest.approx(expected, rel=1e-3)
    weights = {term.name: term.weight for term in gp.cost}
    assert weights == mw.WEIGHTS


def test_coupled_coordinates_follow_their_coupler_not_the_file(torque):
    """coordinates.sto stores the patella's knee_angle_beta in degrees; MocoTrack appends the
    coupled values computed from the knee angle, so do we."""
    model, reference, gp = torque
    q_ref, _, _ = reference_symbolic(reference, gp)
    names = model.full_coordinate_names
    f = ca.Function("f", [gp.ocp.t], [q_ref])
    for t in (0.5, 1.0, 1.5):
        values = np.array(f(t)).ravel()
        knee = values[names.index("knee_angle_r")]
        assert knee == pytest.approx(float(reference.value("q_knee_angle_r", t - 0.48)), abs=1e-4)
        assert values[names.index("knee_angle_r_beta")] == pytest.approx(knee, abs=1e-4)   # LinearFunction 1, 0


def test_the_muscle_driven_problem_is_periodic_but_the_forward_translation(base):
    model = mw.muscle_model_3d(base)
    assert all(m.ignore_passive_fiber_force and m.active_force_width_scale == 1.5 for m in model.muscles)
    reference = mw.load_reference_3d(model, MOCO_3D)
    gp = mw.tracking_3d(model, reference, muscle_driven=True)
    pairs = max(expr.numel() for expr, *_ in gp.ocp.boundary_constraints)
    # values but pelvis_tx, speeds, activations, excitations, the 13 coordinate-actuator controls
    assert pairs == (model.nq - 1) + model.nq + 2 * len(model.muscles) + len(model.actuators) == 234
    assert not any(v.name.startswith("ctrl_reserve") for v in gp.ocp.controls)


def test_a_short_window_of_the_torque_driven_tracking_converges(base):
    """0.2 s of the walk, 10 intervals: Ipopt converges and the motion stays within a few degrees."""
    model = mw.torque_model_3d(base)
    reference = reference_from_opensim(MOCO_3D / mw.COORDINATES, MOCO_3D / mw.EXTERNAL_LOADS,
                                       model=model, window=(0.6, 0.8))
    gp = build_motion_tracking(model, reference, mw.setup_3d(False))
    solution = solve(gp.ocp, scheme="radau3", intervals=10, guess=tracked_states_guess(gp, reference),
                     tol=mw.TOLERANCE, ipopt_options=mw.IPOPT_OPTIONS)
    assert solution.success, solution.status
    q = solution.evaluate(gp.q)
    hip = model.coordinate_names.index("hip_flexion_r")
    data = reference.value("q_hip_flexion_r", solution.time - solution.t0)
    assert math.degrees(np.sqrt(np.mean((q[:, hip] - data) ** 2))) < 3.0
    # the reported errors compare on the window's clock (the reference starts at 0.6 s)
    errors = tracking_errors(gp, reference, derived_tables(gp, solution))
    assert errors["rms_angle_deg"]["hip_flexion_r"] == pytest.approx(
        math.degrees(np.sqrt(np.mean((q[:, hip] - data) ** 2))), rel=1e-9)
    assert errors["mean_rms_angle_deg"] < 3.0 and errors["rms_grf_bw"] < 0.1
    assert sum(costs.values(gp, solution).values()) == pytest.approx(solution.objective, rel=1e-6)


def test_the_inverse_dynamics_warm_start_runs_on_the_windows_clock(torque):
    """A tracked window starts at its start time (0.48 s): the guess is indexed by the OCP's time
    and follows the data there."""
    model, reference, gp = torque
    guess = inverse_dynamics_guess(gp, reference, samples=21)
    assert guess.index[0] == pytest.approx(gp.ocp.t0) and guess.index[-1] == pytest.approx(gp.ocp.tf)
    knee = reference.value("q_knee_angle_r", guess.index.to_numpy() - gp.ocp.t0)
    assert np.abs(guess["q_knee_angle_r"].to_numpy() - knee).max() < 0.05


def _script():
    spec = importlib.util.spec_from_file_location("compare_moco_3d", REPO / "scripts" / "compare_moco_3d.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_script_reports_an_unconverged_solve_with_exit_1_and_bad_data_with_exit_2(tmp_path):
    """Two Ipopt iterations: not converged, exit 1, summary.json says so next to Moco's numbers;
    a --data folder without the example's files: exit 2 before anything is built."""
    script = _script()
    out = tmp_path / "out"
    assert script.main(["--out", str(out), "--data", str(MOCO_3D), "--torque-only", "--max-iter", "2",
                        "--no-plots", "--quiet"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["torque"]["ours"]["success"] is False and summary["torque"]["ours"]["iterations"] == 2
    assert summary["torque"]["moco"] == mw.MOCO["torque"] and "muscle" not in summary
    assert (out / "torque" / "grf.mot").is_file() and (out / "torque" / "model.osim").is_file()
    with pytest.raises(SystemExit) as exit_info:
        script.main(["--out", str(tmp_path / "bad"), "--data", str(tmp_path)])
    assert exit_info.value.code == 2 and not (tmp_path / "bad").exists()
