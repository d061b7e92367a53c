"""Inverse dynamics of Moco's 3-D walking trial (coordinates.sto: inverse kinematics + RRA at
1 kHz; grf_walk.xml on calcn_r / calcn_l) with subject_walk_scaled.osim through
scripts/inverse_dynamics.py: OpenSim's columns, the pelvis residual force against the whole-body
momentum balance computed independently from the centre of mass, the residuals against Hicks et
al. 2015's guidelines, and the peak hip, knee and ankle moments of both legs against published
walking ranges, with left-right symmetry over the gait cycle."""
import contextlib
import io
import json
import warnings

import casadi as ca
import numpy as np
import pandas as pd
import pytest

from opensim_data import MOCO_3D, needs_moco_3d
from test_dataset import load_script
from problems.gait.analysis.model_inverse_dynamics import motion_inverse_dynamics
from problems.gait.data.external_loads import read_external_loads
from problems.gait.data.io import read_sto
from problems.gait.data.reduction import derivative
from problems.musculoskeletal.osim import load_osim

pytestmark = needs_moco_3d
MODEL, PATHS = MOCO_3D / "subject_walk_scaled.osim", MOCO_3D / "subject_walk_scaled_FunctionBasedPathSet.xml"
COORDINATES, GRF = MOCO_3D / "coordinates.sto", MOCO_3D / "grf_walk.xml"

# Peak internal moments of adult walking at natural speed (N m/kg, magnitudes). The bands are the
# project's, set around the published means and wide for their spread between laboratories:
# Winter 2009 (Biomechanics and Motor Control of Human Movement, 4th ed., ch. 5, sagittal moments
# of walking at natural cadence), Kadaba et al. 1989 (J Orthop Res 7:849-860, 40 adults, all three
# planes; the hip abductor moment of stance and the small hip rotation moments), and Winter 1980
# (J Biomech 13:923-927) for the variability: coefficients of variation 16 % at the ankle, 37 % at
# the knee and 33 % at the hip; reported push-off hip flexor peaks range 0.4 (Winter) to about 1.4
# (Kadaba) N m/kg (BIOMCH-L, Kirtley 1996).
PEAK_BANDS = {("ankle_angle", "min"): ("ankle plantarflexor", 1.2, 2.0),
              ("knee_angle", "min"): ("knee extensor (loading response)", 0.3, 1.2),
              ("knee_angle", "max"): ("knee flexor (late stance / swing)", 0.15, 0.7),
              ("hip_flexion", "min"): ("hip extensor (early stance)", 0.4, 1.4),
              ("hip_flexion", "max"): ("hip flexor (push-off)", 0.4, 1.5),
              ("hip_adduction", "min"): ("hip abductor (stance)", 0.5, 1.3),
              ("hip_rotation", "max"): ("hip internal rotator", 0.05, 0.35)}
# Hicks et al. 2015 (J Biomech Eng 137:020905), dynamic consistency: peak residual forces below
# 5 % of the largest net external force, RMS residual moments below 1 % of the centre-of-mass
# height times that force.
PEAK_FORCE_SHARE, RMS_MOMENT_SHARE = 0.05, 0.01


@pytest.fixture(scope="module")
def script_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("id3d")
    argv = ["--model", str(MODEL), "--path-set", str(PATHS), "--coordinates", str(COORDINATES),
            "--external-loads", str(GRF), "--out", str(out)]
    text = io.StringIO()
    with contextlib.redirect_stdout(text), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = load_script("inverse_dynamics").main(argv)
    return status, json.loads(text.getvalue()), out


@pytest.fixture(scope="module")
def model():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_osim(MODEL, dimension=3, path_set=PATHS)


def _max_external_force():
    """Largest magnitude of the summed ground reactions over the motion's times."""
    loads, time = read_external_loads(GRF), read_sto(COORDINATES)[0]["time"].to_numpy()
    total = sum(f.force for f in loads.forces)
    inside = (loads.time >= time[0]) & (loads.time <= time[-1])
    return float(np.linalg.norm(total[inside], axis=1).max())


def test_opensim_columns_and_files(script_run, model):
    status, summary, out = script_run
    assert status == 0
    table, _ = read_sto(out / "inverse_dynamics.sto")
    translations = {"pelvis_tx", "pelvis_ty", "pelvis_tz"}
    assert list(table.columns) == ["time"] + [f"{n}_{'force' if n in translations else 'moment'}"
                                              for n in model.coordinate_names]
    assert len(model.coordinate_names) == 31 and "knee_angle_r_beta_moment" not in table
    assert summary["defaulted_coordinates"] == ["mtp_angle_r", "mtp_angle_l"]   # not in the file
    assert table["time"].iloc[0] == 0.45 and len(table) == 1350
    csv = pd.read_csv(out / "inverse_dynamics.csv", comment="#")
    np.testing.assert_allclose(csv["leg_ankle_angle_r"], table["ankle_angle_r_moment"] / model.body_mass,
                               rtol=1e-5)
    assert (out / "inverse_dynamics.png").stat().st_size > 20_000


def test_pelvis_residual_force_is_the_whole_body_momentum_balance(model):
    """The ground-pelvis translations run along the ground axes, so their generalized forces are
    the force the model lacks: m a_com - (ground reactions) - m g, with a_com differentiated from
    the model's centre of mass (no inverse dynamics involved)."""
    result = motion_inverse_dynamics(model, COORDINATES, GRF)
    qs = ca.SX.sym("q", model.nq)
    com = np.array(ca.Function("c", [qs], [model.center_of_mass(qs)]).map(len(result.time))(result.q.T)).T
    acceleration = derivative(com, result.time, 2)
    external = sum(load.force for load in result.loads)
    needed = model.body_mass * (acceleration - [0.0, -model.gravity, 0.0]) - external
    residual = result.forces[["pelvis_tx_force", "pelvis_ty_force", "pelvis_tz_force"]].to_numpy()
    weight = model.body_mass * model.gravity
    inner = slice(2, -2)
    assert np.abs(residual[inner]).max() > 0.01 * weight                  # not trivially zero
    np.testing.assert_allclose(residual[inner], needed[inner], atol=1e-4 * weight)   # measured 5e-6


def test_residuals_within_the_guidelines(script_run):
    """Reported: peak residual forces 2.5 / 2.4 / 1.6 % BW (x / y / z); RMS residual moments 1.0 /
    1.0 / 0.6 % of BW x COM height (tilt / list / rotation)."""
    residuals = script_run[1]["residuals"]
    weight, height = residuals["body_weight_N"], residuals["com_height_m"]
    largest = _max_external_force()
    assert 1.0 < largest / weight < 1.4                     # loading peaks of walking
    for name in ("pelvis_tx", "pelvis_ty", "pelvis_tz"):
        peak = residuals[name]["peak"] / 100 * weight
        assert peak < PEAK_FORCE_SHARE * largest, (name, peak)
    for name in ("pelvis_tilt", "pelvis_list", "pelvis_rotation"):
        rms = residuals[name]["rms"] / 100 * weight * height
        assert rms < RMS_MOMENT_SHARE * height * largest, (name, rms)


@pytest.mark.parametrize("side", ["r", "l"])
def test_peak_leg_moments_within_published_ranges(script_run, side):
    peaks = script_run[1]["peak_leg_moments_N_m_per_kg"]
    for (prefix, extreme), (what, low, high) in PEAK_BANDS.items():
        value = abs(peaks[f"{prefix}_{side}"][extreme])
        assert low <= value <= high, (side, what, value)


def test_both_legs_alike_over_the_gait_cycle(script_run):
    """Each leg's moments against its own % gait cycle (from its heel strikes) nearly coincide:
    a wrong left-side axis or sign would mirror a curve. The ankle peaks in late stance."""
    csv = pd.read_csv(script_run[2] / "inverse_dynamics.csv", comment="#")
    grid = np.linspace(2, 98, 49)

    def curve(prefix, side):
        phase, values = csv[f"cycle_percent_{side}"].to_numpy(), csv[f"leg_{prefix}_{side}"].to_numpy()
        order = np.argsort(phase)
        return np.interp(grid, phase[order], values[order])
    for prefix in ("hip_flexion", "hip_adduction", "knee_angle", "ankle_angle"):
        correlation = np.corrcoef(curve(prefix, "r"), curve(prefix, "l"))[0, 1]
        assert correlation > 0.95, (prefix, correlation)       # measured 0.98-0.999
    peak_phase = grid[np.argmin(curve("ankle_angle", "r"))]
    assert 40 <= peak_phase <= 60
