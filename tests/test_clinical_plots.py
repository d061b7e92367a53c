"""Full strides, clinical cycles, the figures (read back from the figure objects) and the
OpenSim result files of a gait solution."""
import numpy as np
import pandas as pd
import pytest

from problems.gait.data import io
from problems.gait.data.external_loads import read_external_loads
from problems.gait.ocp.prediction import embedded_reference
from problems.gait.ocp.tracking import track_gait
from problems.gait.results import clinical, normative, plots, stride
from problems.gait.results.opensim_files import write_opensim_files


def _reference_frame(reference):
    """The embedded trial as a time-domain frame in model names (deg / m, GRF in BW)."""
    columns = {"time": reference.time}
    for signal, values in reference.signals.items():
        column = signal[2:] if signal.startswith("q_") else signal
        columns[column] = np.degrees(values) if signal.startswith("q_") and column != "pelvis_tx" else values
    return pd.DataFrame(columns)


def test_a_mirrored_half_cycle_is_the_measured_stride():
    # the embedded table's left side is its right side half a cycle later, so the first half
    # mirrored must reproduce the second half (right knee, vertical GRF, forward travel)
    reference = embedded_reference()
    full = _reference_frame(reference)
    half = full[full["time"] <= full["time"].iloc[-1] / 2 + 1e-9]
    built = stride.full_stride(half, "symmetric", shifted=("pelvis_tx",))
    for column in ("knee_angle_r", "hip_flexion_l", "grf_y_r"):
        expected = np.interp(built["time"], full["time"], full[column])
        assert np.abs(built[column] - expected).max() < 0.02 * np.ptp(full[column])
    travel = built["pelvis_tx"].to_numpy()
    assert travel[-1] - travel[0] == pytest.approx(2 * (half["pelvis_tx"].iloc[-1] - half["pelvis_tx"].iloc[0]))


def test_contact_events_interpolate_the_threshold_crossings():
    time = np.linspace(0.0, 1.0, 101)
    vgrf = np.where((time > 0.2) & (time < 0.8), 1.0, 0.0) * np.sin(np.pi * (time - 0.2) / 0.6).clip(0)
    strike, off = stride.contact_events(time, vgrf, threshold=0.5)
    assert strike == pytest.approx(0.3, abs=0.005) and off == pytest.approx(0.7, abs=0.005)


def test_each_side_cycle_starts_at_its_own_heel_strike():
    reference = embedded_reference()
    cycles, toe_off = clinical.side_cycles(_reference_frame(reference), "periodic")
    stance = 0.6503                      # data/gait_trial/gait_cycle.csv header: stance_fraction
    for side in "rl":
        assert cycles[side][f"grf_y_{side}"].iloc[0] == pytest.approx(stride.STANCE_THRESHOLD_BW, abs=1e-6)
        assert toe_off[side] == pytest.approx(100 * stance, abs=1.5)


@pytest.fixture(scope="module")
def tracking():
    return track_gait(None, actuation="torque", intervals=10)


@pytest.fixture(scope="module")
def figures(tracking, tmp_path_factory):
    gp, solution = tracking.problem.gait, tracking.solution
    cycles, toe_off = clinical.side_cycles(clinical.solution_signals(gp, solution), gp.boundary)
    band = clinical.reference_band(tracking.problem.reference, tracked=True)
    directory = tmp_path_factory.mktemp("figures")
    return plots.plot_solution(cycles, toe_off, band, normative.read_normative(), directory,
                               note="test note"), directory


def _axes(figure):
    return [ax for ax in figure.axes if ax.get_title()]


def test_every_page_uses_the_gait_cycle_axis_and_a_page_legend(figures):
    pages, directory = figures
    assert sorted(pages) == ["grf.png", "kinematics.png", "kinetics.png"]     # torque-driven: no muscles
    for name, figure in pages.items():
        assert (directory / name).stat().st_size > 0
        for ax in _axes(figure):
            assert ax.get_xlim() == (0.0, 100.0) and ax.get_xlabel() == "% gait cycle"
            assert ax.get_ylabel() in ("deg", "N·m/kg", "W/kg", "BW")
        labels = [t.get_text() for legend in figure.legends for t in legend.get_texts()]
        assert {"right", "left", "right toe-off", "left toe-off", "comparison ± 1 SD"} <= set(labels)
        assert "test note" in figure._suptitle.get_text()


def test_bands_name_their_source_and_whether_they_were_tracked(figures):
    pages, _ = figures
    assert "gait_cycle.csv at 0.99 m/s, mean ± 1 SD (tracked)" in pages["kinematics.png"]._suptitle.get_text()
    kinetics = pages["kinetics.png"]._suptitle.get_text()
    assert "embedded trial (GaitAnalysisToolKit rawdata.txt" in kinetics and "(not tracked)" in kinetics


def _curve(figure, title, label):
    ax = next(ax for ax in figure.axes if ax.get_title() == title)
    line = next(line for line in ax.get_lines() if line.get_label() == label)
    return np.asarray(line.get_xdata()), np.asarray(line.get_ydata())


def test_clinical_signs(figures):
    pages, _ = figures
    x, knee = _curve(pages["kinematics.png"], "knee flexion", "right")
    assert knee.max() > 50 and 60 < x[np.argmax(knee)] < 85          # flexion peaks positive in swing
    x, ankle = _curve(pages["kinetics.png"], "ankle plantarflexor moment", "right")
    assert ankle.max() > 0.8 and 30 < x[np.argmax(ankle)] < 62        # plantarflexor moment in late stance
    x, vgrf = _curve(pages["grf.png"], "vertical GRF", "right")
    assert vgrf[0] == pytest.approx(stride.STANCE_THRESHOLD_BW, abs=1e-6) and vgrf.max() > 0.9
    _, power = _curve(pages["kinetics.png"], "ankle power (generation +)", "right")
    assert power.max() > 1.0                                           # push-off generation


def test_activations_are_curves_on_their_own_scale_with_emg_bars(tmp_path):
    x = np.linspace(0, 100, 101)
    cycles = {side: pd.DataFrame({"cycle_percent": x, f"soleus_{side}": 0.3 * np.sin(np.pi * x / 100) ** 2,
                                  f"tib_ant_{side}": 0.1 + 0 * x}) for side in "rl"}
    figure = plots.plot_activations(cycles, {"r": 62.0, "l": 62.0}, tmp_path / "a.png",
                                    emg={"soleus": [(10.0, 55.0)]})
    soleus = next(ax for ax in figure.axes if ax.get_title() == "soleus")
    assert soleus.get_ylim() == pytest.approx((0.0, 0.33))
    bars = [line for line in soleus.get_lines() if line.get_label() == "EMG on"]
    assert len(bars) == 1 and list(bars[0].get_xdata()) == [10.0, 55.0]
    assert "no EMG" not in figure._suptitle.get_text()


def test_opensim_files_cover_one_periodic_stride(tracking, tmp_path):
    gp, solution = tracking.problem.gait, tracking.solution
    write_opensim_files(gp, solution, tmp_path)
    coordinates, header = io.read_sto(tmp_path / "coordinates.sto")
    assert header["in_degrees"] is True
    duration = solution.tf - solution.t0
    assert coordinates["time"].iloc[-1] == pytest.approx(2 * duration)          # half cycle -> stride
    first, last = coordinates.iloc[0], coordinates.iloc[-1]
    for c in gp.coordinates:
        if c != "pelvis_tx":
            assert last[c] == pytest.approx(first[c], abs=1e-6), c             # periodic
    half = np.flatnonzero(np.isclose(coordinates["time"], duration))[0]
    assert last["pelvis_tx"] - first["pelvis_tx"] == pytest.approx(
        2 * (coordinates["pelvis_tx"].iloc[half] - first["pelvis_tx"]))
    loads = {f.name: f for f in read_external_loads(tmp_path / "external_loads.xml").forces}
    right, left = loads["grf_r"].force, loads["grf_l"].force
    assert right[half:] == pytest.approx(left[:len(right) - half], abs=1e-9)   # mirrored feet
    assert loads["grf_r"].applied_to_body == "calcn_r"
    assert (tmp_path / "model.osim").read_text().count("<CustomJoint") == len(gp.model.joints)
    states, header = io.read_sto(tmp_path / "states.sto")          # degrees on disk, radians read
    assert header["in_degrees"] is True
    knee_r, knee_l = states["/jointset/knee_r/knee_angle_r/value"], states["/jointset/knee_l/knee_angle_l/value"]
    assert knee_r.to_numpy() == pytest.approx(coordinates["knee_angle_r"].to_numpy(), abs=1e-9)
    assert knee_r.to_numpy()[half:] == pytest.approx(knee_l.to_numpy()[:len(knee_r) - half], abs=1e-9)
    speed = states["/jointset/knee_r/knee_angle_r/speed"].to_numpy()
    solved = solution.evaluate(gp.qd)[:, gp.coordinates.index("knee_angle_r")]    # rad/s, read back
    assert speed[:len(solved)] == pytest.approx(solved, abs=1e-9)


def test_what_if_comparison_follows_the_convention():
    from problems.gait.studies.report import COMPARED, _comparison_figure
    band = normative.read_normative()
    base = band.frame.rename(columns={key: column for column, key, _ in COMPARED})
    case = base.assign(knee_flexion_r_deg=0.5 * base["knee_flexion_r_deg"])
    figure = _comparison_figure(plots.pyplot(), base, case, "weak_quadriceps", band)
    ax = next(ax for ax in figure.axes if ax.get_title() == "knee flexion")
    assert ax.get_xlim() == (0.0, 100.0) and ax.get_xlabel() == "% gait cycle"
    toe_offs = [line.get_xdata()[0] for line in ax.get_lines() if line.get_label().endswith("toe-off")]
    assert toe_offs[0] == pytest.approx(band.toe_off, abs=1.0)
    assert "embedded trial" in figure._suptitle.get_text() and "not tracked" in figure._suptitle.get_text()
    plots.pyplot().close(figure)


def test_the_normative_file_is_the_embedded_trial_rebuilt():
    table, header = normative.embedded_trial_table()
    band = normative.read_normative()
    assert band.source == header["source"] and band.toe_off == pytest.approx(float(header["toe_off_percent"]))
    assert list(band.frame.columns) == list(table.columns)
    assert np.allclose(band.frame.to_numpy(), table.to_numpy(), rtol=1e-5, atol=1e-5)
    # clinical signs: plantarflexor moment and push-off power positive in late stance
    late = band.frame[(band.frame.cycle_percent > 40) & (band.frame.cycle_percent < 65)]
    assert late["ankle_moment"].max() > 1.0 and late["ankle_power"].max() > 2.0


def test_a_normative_file_without_its_source_is_refused(tmp_path):
    from problems.errors import DataError
    path = tmp_path / "norm.csv"
    path.write_text("cycle_percent,knee_flexion\n0,5\n100,5\n")
    with pytest.raises(DataError, match="needs a '# source: ...' line"):
        normative.read_normative(path)


def test_inverse_dynamics_figure_shows_the_measured_trial_in_clinical_signs(tmp_path):
    from tests.test_dataset import load_script
    script = load_script("inverse_dynamics")
    mean = normative.read_normative().frame
    table = mean.rename(columns={k: f"{k}_r" for k in ("hip_flexion", "knee_flexion", "ankle_dorsiflexion")})
    # the script's link-segment columns: flexor / dorsiflexor moments positive
    for joint in ("hip", "knee", "ankle"):
        table[f"{joint}_moment_r"] = -mean[f"{joint}_moment"]
        table[f"{joint}_power_r"] = mean[f"{joint}_power"]
    figure = script.plot(table, 0.1 * table.abs(), tmp_path / "id.png", 65.0, "rawdata.txt")
    x, moment = _curve(figure, "ankle plantarflexor moment", "right")
    assert moment.max() == pytest.approx(mean["ankle_moment"].max()) and moment.max() > 1.0
    x, knee = _curve(figure, "knee flexion", "right")
    assert knee.max() > 50 and x[np.argmax(knee)] > 65
    assert "rawdata.txt" in figure._suptitle.get_text() and (tmp_path / "id.png").stat().st_size > 0


def test_mediolateral_grf_is_medial_positive_under_both_feet():
    """OpenSim's z points right: a push towards the midline is -z under the right foot and +z
    under the left; both read as medial (+) on the clinical page."""
    import pandas as pd
    from problems.gait.results import convention
    frame = pd.DataFrame({"cycle_percent": [0.0, 50.0], "grf_z_r": [-0.05, -0.02], "grf_z_l": [0.05, 0.02]})
    right, left = convention.clinical(frame, "r"), convention.clinical(frame, "l")
    assert list(right["grf_z"]) == list(left["grf_z"]) == [0.05, 0.02]


def test_knee_flexion_is_positive_whatever_the_models_knee_sign():
    """gait10dof18musc's knee_angle is negative in flexion, the Rajagopal 2016 walker knee's
    positive: the knee sign from the coordinate's range puts flexion positive for both; moments
    flip with the angle, powers (moment x speed) do not."""
    import pandas as pd
    from problems.gait.results import convention
    from problems.musculoskeletal.gait_model import gait_model
    assert convention.knee_sign(gait_model()) == 1.0
    frame = pd.DataFrame({"cycle_percent": [0.0, 70.0], "knee_angle_r": [5.0, 60.0],
                          "knee_angle_r_moment_per_kg": [0.3, -0.1], "knee_angle_r_power_per_kg": [0.5, -0.2]})
    rajagopal = convention.clinical(frame, "r", knee=-1.0)
    assert list(rajagopal["knee_flexion"]) == [5.0, 60.0]
    assert list(rajagopal["knee_moment"]) == [-0.3, 0.1]
    assert list(rajagopal["knee_power"]) == [0.5, -0.2]
    gait2392 = convention.clinical(frame.assign(knee_angle_r=-frame["knee_angle_r"]), "r")
    assert list(gait2392["knee_flexion"]) == [5.0, 60.0]
