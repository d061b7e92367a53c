"""Tracking of measured gait: convergence, dynamics, symmetry, self-recovery, outputs, bad input."""
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from collocation.errors import ProblemDefinitionError
from problems.errors import DataError
from problems.gait.data import io
from problems.gait.data.dataset import load_gait_table
from problems.gait.data.gait_table import GaitTable
from problems.gait.ocp import tracking
from problems.gait.ocp.actuation import Residuals
from problems.gait.ocp.naming import mirrored
from problems.gait.ocp.reference import TrackingReference
from problems.gait.ocp.tracking import TrackingWeights, track_gait
from problems.gait.results.files import write_tracking
from problems.gait.results.metrics import tracking_errors
from problems.gait.results.resimulation import resimulate
from problems.gait.results.tables import derived_tables

COARSE = 10      # intervals of the CI cases


def _script_main():
    path = Path(__file__).resolve().parents[1] / "scripts" / "track_gait.py"
    spec = importlib.util.spec_from_file_location("track_gait", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main


@pytest.fixture(scope="module")
def torque_result():
    return track_gait(None, actuation="torque", intervals=COARSE)


@pytest.fixture(scope="module")
def rigid_result():
    return track_gait(None, actuation="rigid", intervals=COARSE)


def test_torque_driven_tracking_converges_and_satisfies_the_dynamics(torque_result):
    solution = torque_result.solution
    assert solution.success and solution.status == "Solve_Succeeded"
    assert solution.max_defect < 1e-4 and solution.max_path_violation < 1e-4   # tol = 1e-4
    coarse = resimulate(torque_result.problem.gait, solution)
    fine = track_gait(None, actuation="torque", intervals=2 * COARSE)
    refined = resimulate(fine.problem.gait, fine.solution)
    # restarting at each mesh node, forward dynamics under the solution's generalized forces
    # reproduces the motion up to the transcription's discretization error, which falls fast
    # with the interval (Hermite-Simpson is 4th order; contact makes it stiff)
    assert refined["interval_max_angle_drift_deg"] < coarse["interval_max_angle_drift_deg"] / 4
    assert refined["interval_max_angle_drift_deg"] < 2.0
    assert refined["interval_max_translation_drift_m"] < 1e-3
    assert math.isfinite(refined["window_max_angle_drift_deg"])


def test_tracking_errors_on_the_embedded_trial(torque_result):
    gp, solution = torque_result.problem.gait, torque_result.solution
    errors = tracking_errors(gp, torque_result.problem.reference, derived_tables(gp, solution))
    assert set(errors["rms_angle_deg"]) >= {"hip_flexion_r", "knee_angle_r", "ankle_angle_l"}
    assert errors["mean_rms_angle_deg"] < 5.0
    assert errors["rms_grf_bw"] < 0.10


def test_symmetric_half_cycle_is_mirrored(torque_result):
    states = torque_result.solution.states
    first, last = states.iloc[0], states.iloc[-1]
    for name in states.columns:
        if name == "q_pelvis_tx":
            continue
        assert last[name] == pytest.approx(first[mirrored(name)], abs=1e-7), name
    assert last["q_hip_flexion_r"] != pytest.approx(first["q_hip_flexion_r"], abs=1e-2)
    assert last["q_pelvis_tx"] - first["q_pelvis_tx"] > 0.3          # half a stride forward


def test_vertical_impulse_balances_gravity(torque_result):
    """Over a symmetric half cycle the CoM vertical velocity returns to its start value, so the
    vertical GRF plus the pelvis residual average exactly one body weight."""
    gp, solution = torque_result.problem.gait, torque_result.solution
    time = solution.time
    vertical = solution.evaluate(sum(reaction.force[1] for reaction in gp.grf.values())).ravel()
    residuals = gp.block(Residuals)
    residual = solution.evaluate(residuals.values[residuals.coordinates.index("pelvis_ty")]).ravel()
    mean_force = np.trapezoid(vertical + residual, time) / (time[-1] - time[0])
    assert mean_force / gp.body_weight == pytest.approx(1.0, abs=0.01)


def test_tracking_a_motion_of_the_model_recovers_it(torque_result):
    """A dynamically consistent motion (the first solution), tracked from the naive standing
    guess with negligible effort, is recovered within 1 degree."""
    gp, solution = torque_result.problem.gait, torque_result.solution
    tables = derived_tables(gp, solution)
    signals = {f"q_{c}": solution.states[f"q_{c}"].to_numpy() for c in gp.coordinates
               if c != "pelvis_ty"}
    signals.update({c: tables["grf"][c].to_numpy() for c in ("grf_x_r", "grf_y_r", "grf_x_l", "grf_y_l")})
    produced = TrackingReference(time=solution.time, duration=solution.tf, signals=signals,
                                 body_mass=gp.model.body_mass, symmetric=True, source="model motion")
    weights = TrackingWeights(effort=1e-3, regularization=1e-4, actuators=1e-2)
    again = track_gait(produced, gp.model, actuation="torque", intervals=COARSE, weights=weights,
                       guess="standing")
    assert again.solution.success
    recovered = again.solution.interpolate(solution.time)[0]
    for c in gp.joints + ["pelvis_tilt"]:
        error = np.degrees(np.abs(recovered[f"q_{c}"].to_numpy() - signals[f"q_{c}"]).max())
        assert error < 1.0, c


def test_muscle_driven_tracking_converges(rigid_result):
    gp, solution = rigid_result.problem.gait, rigid_result.solution
    assert solution.success and solution.max_defect < 1e-4 and solution.max_path_violation < 1e-4
    tables = derived_tables(gp, solution)
    activations = tables["activations"][gp.muscles.names].to_numpy()
    assert activations.min() >= 0.01 - 1e-9 and activations.max() <= 1 + 1e-9
    # the soleus, a plantarflexor, is more active in stance (right leg) than in swing (left leg
    # in this half cycle; the model is symmetric)
    grf, act = tables["grf"], tables["activations"]
    stance = act["soleus_r"][grf["grf_y_r"] > 0.5].mean()
    swing = act["soleus_l"][grf["grf_y_l"] < 0.02].mean()
    assert stance > swing + 0.02
    errors = tracking_errors(gp, rigid_result.problem.reference, tables)
    assert errors["mean_rms_angle_deg"] < 5.0 and errors["rms_grf_bw"] < 0.10


def test_outputs_are_written_and_sto_opens(rigid_result, tmp_path):
    summary = write_tracking(rigid_result, tmp_path)
    for name in ("angles.csv", "velocities.csv", "moments.csv", "activations.csv", "muscle_forces.csv",
                 "grf.csv", "coordinates.sto", "grf.mot", "external_loads.xml", "model.osim",
                 "activations.sto", "kinematics.png", "kinetics.png", "grf.png", "activations.png",
                 "summary.json"):
        assert (tmp_path / name).stat().st_size > 0, name
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    for key in ("status", "success", "objective", "iterations", "wall_s", "intervals", "scheme",
                "rms_angle_deg", "rms_grf_bw", "max_defect"):
        assert key in on_disk, key
    assert on_disk["success"] is True and on_disk["intervals"] == COARSE
    assert on_disk["rms_angle_deg"] == pytest.approx(summary["rms_angle_deg"])
    coordinates, header = io.read_sto(tmp_path / "coordinates.sto")     # a full stride: the half
    angles = np.loadtxt(tmp_path / "angles.csv", delimiter=",", skiprows=1)   # cycle comes first
    knee = list(coordinates.columns).index("knee_angle_r")
    assert np.degrees(coordinates["knee_angle_r"].to_numpy()[:len(angles)]) == pytest.approx(angles[:, knee], abs=1e-6)


def test_unconverged_solve_writes_files_with_success_false(tmp_path, capsys):
    main = _script_main()
    code = main(["--torque-driven", "--intervals", "6", "--max-iter", "2", "--out", str(tmp_path)])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert code == 1 and summary["success"] is False
    assert summary["status"] == "Maximum_Iterations_Exceeded" and summary["iterations"] == 2
    assert (tmp_path / "angles.csv").exists() and (tmp_path / "grf.png").exists()
    assert "NOT CONVERGED" in capsys.readouterr().err


# ------------------------------------------------------------------ bad input, before any solve
@pytest.fixture
def no_solve(monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("solve() was called for bad input")
    monkeypatch.setattr(tracking, "solve", forbidden)


def _table(edit):
    table = load_gait_table()
    data = table.data.copy()
    edit(data)
    return GaitTable(data=data, meta=dict(table.meta))


def _set(column, row, value):
    def edit(data):
        data.loc[row, column] = value
    return edit


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.pop("knee_flexion_r"), "knee_flexion_r"),
    (_set("time", 5, 0.01), "time"),
    (_set("hip_flexion_r_sd", 3, 0.0), "hip_flexion_r_sd"),
    (_set("grf_y_r_sd", 7, -0.2), "grf_y_r_sd"),
])
def test_bad_tables_raise_before_solving(no_solve, edit, message):
    with pytest.raises(DataError, match=message):
        track_gait(_table(edit), actuation="torque", intervals=COARSE)


def test_cycle_too_short_for_the_mesh(no_solve):
    def squeeze(data):
        data["time"] = data["time"] * 0.05         # a 60 ms "gait cycle"
    with pytest.raises(DataError, match="too short for 50 mesh intervals"):
        track_gait(_table(squeeze), actuation="torque", intervals=50)


@pytest.mark.parametrize("kwargs, message", [
    ({"weights": TrackingWeights(grf=-1.0)}, "weights.grf"),
    ({"weights": TrackingWeights(effort=float("nan"))}, "weights.effort"),
    ({"sd": {"rotation": 0.0}}, "sd\\['rotation'\\]"),
])
def test_bad_weights_raise_before_solving(no_solve, kwargs, message):
    with pytest.raises(ProblemDefinitionError, match=message):
        track_gait(None, actuation="torque", intervals=COARSE, **kwargs)


def test_script_reports_bad_input(tmp_path, capsys):
    main = _script_main()
    bad = tmp_path / "bad.csv"
    table = load_gait_table()
    table.data.drop(columns=["ankle_dorsiflexion_r"]).to_csv(bad, index=False)
    bad.write_text("# body_mass_kg: 67.2\n# speed_m_per_s: 1.0\n" + bad.read_text())
    assert main(["--data", str(bad), "--out", str(tmp_path / "out")]) == 2
    assert "ankle_dorsiflexion_r" in capsys.readouterr().err
    assert not (tmp_path / "out" / "summary.json").exists()


def test_angle_errors_are_weighted_by_the_data_sd():
    """The angle term is mean_j ((q_j - q_data)/sigma_j)^2 with sigma = sqrt(sd^2 + floor^2): an
    error of k sigma in every tracked coordinate costs exactly k^2."""
    import casadi as ca

    reference = tracking.as_reference(None)
    problem = tracking.build_tracking_problem(reference, tracking.default_model(reference),
                                              actuation="torque")
    gp = problem.gait
    integrand = next(term.integrand for term in gp.cost if term.name == "angles")
    t = 0.137
    q = np.array([c.default for c in gp.model.coordinates], dtype=float)
    for i, c in enumerate(gp.coordinates):
        name = f"q_{c}"
        if name not in reference.signals:
            continue
        kind = "translation" if c in ("pelvis_tx", "pelvis_ty") else "rotation"
        sigma = tracking.DEFAULT_SD[kind]
        if name in reference.sd:
            sd = np.interp(t, reference.time, reference.sd[name])
            sigma = math.hypot(sd, tracking.SD_FLOOR[kind])
        q[i] = reference.value(name, t) + 1.5 * sigma
    value = float(ca.Function("angles", [gp.q, gp.ocp.t], [integrand])(q, t))
    assert value == pytest.approx(1.5 ** 2, rel=2e-3)        # the SD is a spline of the samples


def test_moco_reference_files_are_read_in_model_units():
    from problems.gait.ocp.reference import reference_from_opensim
    from problems.musculoskeletal import gait_model

    from opensim_data import SHARED
    folder = SHARED / "moco_2d_walking"
    if not (folder / "referenceCoordinates.sto").exists():
        pytest.skip(f"Moco example data not found in {folder}")
    reference = reference_from_opensim(folder / "referenceCoordinates.sto", folder / "referenceGRF.xml",
                                       model=gait_model(body_mass=62.0), lowpass_hz=6.0)
    assert reference.duration == pytest.approx(0.47008941, abs=1e-6)
    assert {"knee_angle_r", "pelvis_ty", "lumbar"} <= set(reference.coordinates)
    assert -1.2 < reference.signals["q_knee_angle_l"].min() < -0.6      # swing knee flexion, rad
    peak = reference.signals["grf_y_r"].max()
    assert 1.0 < peak < 2.0                                              # body weights
