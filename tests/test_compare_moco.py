"""Moco's 2D walking tracking problem as set up by scripts/compare_moco.py: the cost terms follow
Moco's goal definitions, the reference and bounds are Moco's, and the full tracking solve reaches
Moco's objective (the timings are a benchmark: `python scripts/compare_moco.py --out DIR`)."""
import importlib.util
import json
import math
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from opensim_data import SHARED
from problems.benchmarks import moco_walking as mw
from problems.gait.data.io import read_sto
from problems.gait.ocp import costs
from problems.gait.ocp.motion_tracking import reference_symbolic, tracked_states_guess

REPO = Path(__file__).resolve().parents[1]
DATA = SHARED / "moco_2d_walking"
pytestmark = pytest.mark.skipif(not DATA.is_dir(), reason=f"shared OpenSim data absent ({DATA})")


def _load_script():
    spec = importlib.util.spec_from_file_location("compare_moco", REPO / "scripts" / "compare_moco.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


cm = _load_script()


@pytest.fixture(scope="module")
def setup():
    model = mw.load_model_2d(DATA)
    reference = mw.load_reference_2d(DATA, model)
    gp = mw.tracking_2d(model, reference)
    return model, reference, gp, {term.name: term.integrand for term in gp.cost}


def _integrate(gp, integrand, states, controls, times):
    """Simpson integral of an integrand over Hermite-Simpson points (nodes and midpoints)."""
    fun = ca.Function("f", [gp.ocp.x, gp.ocp.u, gp.ocp.t], [integrand]).map(len(times))
    f = np.array(fun(states, controls, times[None, :])).ravel()
    h = times[2::2] - times[:-1:2]
    return float(np.sum(h / 6 * (f[:-1:2] + 4 * f[1::2] + f[2::2])))


def _trajectory(gp, reference, times, excitation=0.1, pelvis_lift=0.0):
    """States and controls (columns = points) on the reference motion."""
    names = {"states": gp.ocp.state_names, "controls": gp.ocp.control_names}
    guess = tracked_states_guess(gp, reference, excitation, points=len(times))
    guess = guess.reindex(times, method="nearest")
    out = {}
    for kind, columns in names.items():
        rows = []
        for name in columns:
            if name in guess:
                rows.append(guess[name].to_numpy() + (pelvis_lift if name == "q_pelvis_ty" else 0.0))
            else:
                rows.append(np.zeros(len(times)))
        out[kind] = np.array(rows)
    return out["states"], out["controls"]


def test_model_has_the_lumbar_coordinate_actuator_of_the_file(setup):
    model, _, gp, _ = setup
    (actuator,) = model.actuators
    assert (actuator.name, actuator.coordinate, actuator.optimal_force, actuator.max_control) == \
        ("lumbarAct", "lumbar", 1.0, 150.0)
    assert model.nq == 10 and model.nm == 18
    # OpenSim's DeGrooteFregly2016Muscle default activation smoothing (the file sets none)
    assert all(m.activation_smoothing == 0.1 for m in model.muscles)
    # Moco's problem has no reserves and no pelvis residuals: lumbarAct is the only torque
    controls = gp.ocp.control_names
    assert [c for c in controls if not c.startswith(("qdd_", "exc_"))] == ["ctrl_lumbarAct"]


def test_bounds_are_mocos_in_radians():
    bounds = mw.bounds_2d()
    assert bounds["q_knee_angle_r"] == pytest.approx((-50 * math.pi / 180, 0.0))
    assert bounds["q_pelvis_tilt"] == pytest.approx((-20 * math.pi / 180, -10 * math.pi / 180))


def test_reference_is_the_low_passed_data_and_its_derivative(setup):
    model, reference, gp, _ = setup
    table, _ = read_sto(DATA / "referenceCoordinates.sto")
    data = table["/jointset/knee_r/knee_angle_r/value"].to_numpy()
    knee = "q_knee_angle_r"
    # a 6 Hz low-pass of a smooth predicted gait changes the knee angle by < 3 degrees
    assert np.max(np.abs(reference.value(knee, table["time"].to_numpy()) - data)) < math.radians(3)
    # speeds: derivative of the spline, consistent with central differences of the spline
    t = np.linspace(0.05, 0.42, 9)
    h = 1e-5
    fd = (reference.value(knee, t + h) - reference.value(knee, t - h)) / (2 * h)
    assert np.allclose(reference.derivative(knee, t), fd, atol=1e-5)
    # the symbolic reference used in the NLP equals the splines, the GRF in N as in the file
    q_ref, qd_ref, grf_ref = reference_symbolic(reference, gp)
    fun = ca.Function("ref", [gp.ocp.t], [q_ref, qd_ref, ca.vertcat(grf_ref["r"], grf_ref["l"])])
    q_value, qd_value, _ = (np.array(v).ravel() for v in fun(0.2345))
    assert np.allclose(q_value, [reference.value(f"q_{c}", 0.2345) for c in gp.coordinates], atol=1e-5)
    assert np.allclose(qd_value, [reference.derivative(f"q_{c}", 0.2345) for c in gp.coordinates],
                       atol=1e-3)
    grf, _ = read_sto(DATA / "referenceGRF.sto")
    columns = [f"ground_force_{s}_v{a}" for s in "rl" for a in "xy"]
    row = 23                                                             # mid-stance sample
    grf_value = np.array(fun(grf["time"].iloc[row])[2]).ravel()
    assert np.allclose(grf_value, grf[columns].iloc[row].to_numpy(), atol=0.01)     # N, of ~550 N


def test_cost_terms_follow_mocos_goal_definitions(setup):
    model, reference, gp, integrands = setup
    times = np.linspace(0.0, mw.FINAL_TIME, 2 * mw.INTERVALS + 1)
    # on the reference motion the state tracking term vanishes
    x, u = _trajectory(gp, reference, times)
    assert _integrate(gp, integrands["state_tracking"], x, u, times) < 1e-8
    # MocoControlGoal: integral of the squared controls (18 excitations, lumbarAct's control 0)
    assert _integrate(gp, integrands["control_effort"], x, u, times) == pytest.approx(
        18 * 0.1 ** 2 * mw.FINAL_TIME, rel=1e-12)
    # MocoContactTrackingGoal: integral of |F - F_ref|^2 over both feet, divided by m g; with the
    # model lifted off the floor F = 0, so it is the reference GRF's own integral
    x_air, u_air = _trajectory(gp, reference, times, pelvis_lift=0.5)
    grf, _ = read_sto(DATA / "referenceGRF.sto")
    columns = [f"ground_force_{s}_v{a}" for s in "rl" for a in "xy"]
    squared = np.sum(grf[columns].to_numpy() ** 2, axis=1)
    expected = np.trapezoid(squared, grf["time"].to_numpy()) / (model.body_mass * model.gravity)
    value = _integrate(gp, integrands["contact_tracking"], x_air, u_air, times)
    assert value == pytest.approx(expected, rel=0.02)


def test_summary_compares_with_moco_and_is_json():
    solution = SimpleNamespace(success=True, status="Solve_Succeeded", iterations=100,
                               wall_s=mw.MOCO["wall_s"] / 10, build_s=1.0,
                               objective=mw.MOCO["objective"] * 1.01, max_defect=1e-6,
                               max_path_violation=1e-7)
    result = cm.summary(solution, {"state_tracking": 0.3, "control_effort": 0.8,
                                   "contact_tracking": 0.4}, cpu_s=40.0, moco=mw.MOCO)
    assert result["objective_relative_difference"] == pytest.approx(0.01)
    assert result["speedup_wall"] == pytest.approx(10.0)
    assert result["ours"]["cpu_s"] == 40.0
    assert json.loads(json.dumps(result))["moco"] == mw.MOCO


def test_summary_takes_medians_over_cached_runs_and_reports_the_compile_time():
    def run(wall, cpu, build):
        return SimpleNamespace(success=True, status="Solve_Succeeded", iterations=45, wall_s=wall,
                               build_s=build, objective=1.53, max_defect=1e-6,
                               max_path_violation=1e-7), cpu
    solves = [run(30.0, 6.0, 20.5), run(9.0, 6.1, 0.5), run(7.0, 5.9, 0.4), run(8.0, 6.5, 0.6)]
    runs = [cm.run_record(sol, cpu, compiled=(k == 0)) for k, (sol, cpu) in enumerate(solves)]
    solution, cpu = solves[-1]
    ours = cm.summary(solution, {}, cpu, mw.MOCO, runs, jit=True)["ours"]
    assert (ours["wall_s"], ours["cpu_s"], ours["build_s"]) == (8.0, 6.1, 0.5)
    assert ours["cold_wall_s"] == 30.0 and ours["compile_s"] == pytest.approx(20.0)
    assert ours["jit"] is True and len(ours["runs"]) == 4
    # without a compiling run there is no cold run to report
    plain = cm.summary(solution, {}, cpu, mw.MOCO, runs[1:])["ours"]
    assert "compile_s" not in plain and plain["wall_s"] == 8.0 and plain["jit"] is False


def test_tracking_reaches_mocos_optimum():
    """The full problem (about 12 s of CPU): Ipopt converges to Moco's objective within 0.5 %, each
    term within 2 % (measured: -0.15 %, terms -0.45 % to +0.61 %), with the dynamics satisfied."""
    _, gp, solution, _ = mw.solve_tracking_2d(DATA)
    assert solution.success, solution.status
    assert solution.max_defect < 1e-4 and solution.max_path_violation < 1e-4
    assert solution.objective == pytest.approx(mw.MOCO["objective"], rel=0.005)
    terms = costs.values(gp, solution)
    assert sum(terms.values()) == pytest.approx(solution.objective, rel=1e-6)
    for name, value in terms.items():
        assert value == pytest.approx(mw.MOCO["terms"][name], rel=0.02), name
