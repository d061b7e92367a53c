"""Inverse dynamics of any model from OpenSim files (coordinates .sto + ExternalLoads .xml/.mot):
a free-floating 3-D body whose measured loads are its own Newton-Euler equations written in
numpy (zero residual on all six coordinates, loads given in ground or in the body), OpenSim's
column names, coupled and missing coordinates, and every bad input."""
import numpy as np
import pandas as pd
import pytest

from problems.errors import DataError
from problems.gait.analysis import gait_kinetics
from problems.gait.analysis.model_inverse_dynamics import motion_inverse_dynamics, read_coordinates
from problems.gait.data.io import coordinate_name, read_sto, write_sto
from problems.musculoskeletal import (Coordinate, CoordinateCoupler, FreeJoint, Model, PinJoint,
                                      Segment, SliderJoint)
from problems.musculoskeletal.splines import LinearFunction

MASS, COM = 60.0, np.array([0.03, 0.12, -0.02])
INERTIA = np.array([[2.0, 0.1, -0.05], [0.1, 1.2, 0.08], [-0.05, 0.08, 2.4]])   # about the COM
FLOATING = ["pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz"]
G = np.array([0.0, -9.81, 0.0])
TIME = np.round(np.arange(0.0, 0.6 + 1e-9, 1e-3), 6)


def free_body():
    c = [Coordinate(n, -4, 4, rotational=k < 3) for k, n in enumerate(FLOATING)]
    return Model([Segment("pelvis", MASS, COM, INERTIA)], [FreeJoint("free", "ground", "pelvis", *c)])


def motion(t):
    """(n, 6) smooth coordinates: three large rotations, a walking-like translation."""
    t = np.asarray(t, float)[:, None]
    amplitude, rate, phase = np.array([0.6, 0.4, 0.8]), np.array([5.0, 7.0, 3.0]), np.array([0.3, 1.0, 2.0])
    angles = amplitude * np.sin(rate * t + phase)
    shift = np.hstack([1.3 * t, 0.9 + 0.03 * np.sin(11 * t), 0.02 * np.cos(6 * t)])
    return np.hstack([angles, shift])


def rot(axis, angle):
    K = np.zeros((3, 3))
    K[[2, 0, 1], [1, 2, 0]] = axis
    K -= K.T
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def pose(t):
    """Body rotation (n, 3, 3) body-fixed X-Y-Z (OpenSim's FreeJoint) and origin (n, 3)."""
    q = motion(t)
    R = np.array([rot((1, 0, 0), a) @ rot((0, 1, 0), b) @ rot((0, 0, 1), c) for a, b, c in q[:, :3]])
    return R, q[:, 3:]


def newton_euler(t, h=1e-4):
    """The ground load (force at the COM, torque; world frame) that makes the free body move as
    `motion`: F = m (a_com - g), T = dH/dt with H = R I R^T w, w from dR/dt R^T. Time
    derivatives by central differences with step h of the exact pose."""
    def com(s):
        R, p = pose(s)
        return p + R @ COM

    def momentum(s):
        R, _ = pose(s)
        W = np.einsum("nij,nkj->nik", (pose(s + h)[0] - pose(s - h)[0]) / (2 * h), R)
        w = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
        return np.einsum("nij,jk,nlk,nl->ni", R, INERTIA, R, w)

    acceleration = (com(t + h) - 2 * com(t) + com(t - h)) / h ** 2
    torque = (momentum(t + h) - momentum(t - h)) / (2 * h)
    return MASS * (acceleration - G), com(t), torque


def write_trial(folder, expressed_in="ground", coordinates=FLOATING, extra=None):
    """coordinates.sto (degrees) and loads.xml + loads.mot of the free body's motion."""
    q = motion(TIME)
    table = pd.DataFrame({"time": TIME, **{f"/jointset/free/{n}/value": q[:, k]
                                           for k, n in enumerate(FLOATING) if n in coordinates},
                          **(extra or {})})
    write_sto(folder / "coordinates.sto", table, in_degrees=True)
    force, point, torque = newton_euler(TIME)
    if expressed_in != "ground":
        R, origin = pose(TIME)
        force, torque = (np.einsum("nji,nj->ni", R, v) for v in (force, torque))
        point = np.einsum("nji,nj->ni", R, point - origin)
    data = {"time": TIME, **{f"f_v{a}": force[:, k] for k, a in enumerate("xyz")},
            **{f"f_p{a}": point[:, k] for k, a in enumerate("xyz")},
            **{f"t_{a}": torque[:, k] for k, a in enumerate("xyz")}}
    write_sto(folder / "loads.mot", pd.DataFrame(data))
    (folder / "loads.xml").write_text(
        '<OpenSimDocument Version="40000"><ExternalLoads name="L"><objects>'
        f'<ExternalForce name="F"><applied_to_body>pelvis</applied_to_body>'
        f"<force_expressed_in_body>{expressed_in}</force_expressed_in_body>"
        f"<point_expressed_in_body>{expressed_in}</point_expressed_in_body>"
        "<force_identifier>f_v</force_identifier><point_identifier>f_p</point_identifier>"
        "<torque_identifier>t_</torque_identifier></ExternalForce></objects>"
        "<datafile>loads.mot</datafile></ExternalLoads></OpenSimDocument>")
    return folder / "coordinates.sto", folder / "loads.xml"


@pytest.mark.parametrize("expressed_in", ["ground", "pelvis"])
def test_free_body_moved_by_its_measured_loads_has_no_residual(tmp_path, expressed_in):
    model = free_body()
    result = motion_inverse_dynamics(model, *write_trial(tmp_path, expressed_in))
    assert list(result.forces.columns) == ["time"] + [f"{n}_moment" for n in FLOATING[:3]] + \
        [f"{n}_force" for n in FLOATING[3:]]
    np.testing.assert_allclose(result.q, motion(TIME), atol=1e-9)       # degrees -> radians
    weight = MASS * 9.81
    forces = result.forces[[f"{n}_force" for n in FLOATING[3:]]].to_numpy()[2:-2]
    moments = result.forces[[f"{n}_moment" for n in FLOATING[:3]]].to_numpy()[2:-2]
    torque_scale = np.abs(newton_euler(TIME)[2]).max()
    assert torque_scale > 1.0 and np.abs(newton_euler(TIME)[0] / weight).max() > 0.1
    # finite differences of 1 kHz samples: second-order accurate
    assert np.abs(forces).max() < 1e-3 * weight
    assert np.abs(moments).max() < 1e-3 * torque_scale
    # without the loads the residual is the whole load: the body accelerates and falls
    alone = motion_inverse_dynamics(model, tmp_path / "coordinates.sto")
    assert np.abs(alone.forces["pelvis_ty_force"]).min() > 0.5 * weight
    summary = gait_kinetics.floating_base_residuals(model, result)
    assert summary["pelvis_ty"]["unit"] == "% BW" and summary["pelvis_ty"]["peak"] < 0.1
    assert summary["com_height_m"] == pytest.approx(0.9 + COM[1], abs=0.1)


def test_lowpass_and_state_path_labels(tmp_path):
    model = free_body()
    coordinates, loads = write_trial(tmp_path)
    result = motion_inverse_dynamics(model, coordinates, loads, lowpass_hz=30.0)
    weight = MASS * 9.81
    # 30 Hz keeps a motion of at most 11 rad/s: residuals stay small away from the ends
    assert np.abs(result.forces["pelvis_ty_force"].to_numpy()[50:-50]).max() < 0.01 * weight
    assert coordinate_name("/jointset/hip_r/hip_flexion_r/value") == "hip_flexion_r"
    assert coordinate_name("/jointset/hip_r/hip_flexion_r/speed") is None
    assert coordinate_name("/forceset/soleus_r/activation") is None
    assert coordinate_name("knee_angle_r") == "knee_angle_r"


def coupled_model():
    """Free pelvis, a pinned thigh, and a slider whose coordinate is coupled to the pin."""
    c = [Coordinate(n, -4, 4, rotational=k < 3) for k, n in enumerate(FLOATING)]
    segments = [Segment("pelvis", MASS, COM, INERTIA), Segment("thigh", 8.0, (0, -0.2, 0), np.eye(3) * 0.1),
                Segment("cap", 0.1, (0, 0, 0), np.eye(3) * 1e-4)]
    joints = [FreeJoint("free", "ground", "pelvis", *c),
              PinJoint("hip", "pelvis", "thigh", Coordinate("hip_flexion_r", -2, 2)),
              SliderJoint("cap", "thigh", "cap", Coordinate("hip_flexion_r_beta", -1, 1, rotational=False))]
    return Model(segments, joints, couplers=[CoordinateCoupler("c", "hip_flexion_r_beta", "hip_flexion_r",
                                                               LinearFunction(0.05, 0.0))])


def test_coupled_coordinates_are_not_read_and_missing_ones_keep_their_default(tmp_path):
    model = coupled_model()
    wrong = {"/jointset/cap/hip_flexion_r_beta/value": np.full(TIME.size, 0.7)}
    coordinates, loads = write_trial(tmp_path, coordinates=FLOATING[:5], extra=wrong)
    time, q, defaulted = read_coordinates(model, coordinates)
    assert defaulted == ["pelvis_tz", "hip_flexion_r"]
    assert np.all(q[:, model.coordinate_index("pelvis_tz")] == 0.0)
    result = motion_inverse_dynamics(model, coordinates, loads)
    assert "hip_flexion_r_beta_force" not in result.forces and "hip_flexion_r_moment" in result.forces
    assert result.defaulted == defaulted


def test_stale_column_count_of_an_opensim_4_file(tmp_path):
    text = ("c\nversion=3\nOpenSimVersion=4.5\nnColumns=9\nnRows=4\ninDegrees=no\nendheader\n"
            "time\tpelvis_tx\n" + "".join(f"{0.01 * k}\t{k}\n" for k in range(4)))
    (tmp_path / "new.sto").write_text(text)
    assert read_sto(tmp_path / "new.sto")[0]["pelvis_tx"].tolist() == [0, 1, 2, 3]
    (tmp_path / "old.sto").write_text(text.replace("OpenSimVersion=4.5\n", ""))
    with pytest.raises(DataError, match="declares 9 columns but the label line has 2"):
        read_sto(tmp_path / "old.sto")


def test_bad_input_names_file_and_element(tmp_path):
    model = free_body()
    coordinates, loads = write_trial(tmp_path)
    text = loads.read_text()
    for change, says in [(("<applied_to_body>pelvis", "<applied_to_body>femur"),
                          r"loads\.xml: ExternalForce 'F': applied_to_body 'femur' is not a body"),
                         (("<point_expressed_in_body>ground", "<point_expressed_in_body>tibia"),
                          r"loads\.xml: ExternalForce 'F': point_expressed_in_body 'tibia'"),
                         (("f_p", "f_q"), r"loads\.xml: ExternalForce 'F' point_identifier 'f_q' "
                                          "matches 0 data columns")]:
        loads.write_text(text.replace(*change))
        with pytest.raises(DataError, match=says):
            motion_inverse_dynamics(model, coordinates, loads)
    loads.write_text(text)
    late = pd.DataFrame({"time": TIME + 0.5, "pelvis_tx": 0.0 * TIME})
    write_sto(tmp_path / "late.sto", late)
    with pytest.raises(DataError, match=r"loads\.xml: the motion's times \[0\.5, 1\.1\] s leave"):
        motion_inverse_dynamics(model, tmp_path / "late.sto", loads)
    write_sto(tmp_path / "other.sto", pd.DataFrame({"time": TIME, "knee": 0.0 * TIME}))
    with pytest.raises(DataError, match=r"other\.sto: no column holds a coordinate of model"):
        motion_inverse_dynamics(model, tmp_path / "other.sto", loads)
    with pytest.raises(DataError, match=r"coordinates\.sto: lowpass: cutoff 900(\.0)? Hz"):
        motion_inverse_dynamics(model, coordinates, loads, lowpass_hz=900.0)


def test_a_welded_body_has_no_frame_of_its_own(tmp_path):
    model = free_body()
    model.bodies["pelvis_marker_plate"] = "pelvis"
    coordinates, loads = write_trial(tmp_path)
    loads.write_text(loads.read_text().replace("<force_expressed_in_body>ground",
                                               "<force_expressed_in_body>pelvis_marker_plate"))
    with pytest.raises(DataError, match=r"force_expressed_in_body 'pelvis_marker_plate' is welded into "
                                        r"segment 'pelvis'"):
        motion_inverse_dynamics(model, coordinates, loads)


def test_script_options_need_each_other(tmp_path, capsys):
    from test_dataset import load_script
    main = load_script("inverse_dynamics").main
    for argv, says in [(["--coordinates", "c.sto"], "--coordinates need --model"),
                       (["--lowpass", "6", "--path-set", "p.xml"], "--path-set, --lowpass need --model"),
                       (["--model", "m.osim"], "--model needs --coordinates"),
                       (["--model", "m.osim", "--coordinates", "c.sto", "--lowpass", "0"],
                        "--lowpass: expected a positive")]:
        with pytest.raises(SystemExit) as info:
            main(argv + ["--out", str(tmp_path / "out")])
        assert info.value.code == 2 and says in capsys.readouterr().err
    assert main(["--model", str(tmp_path / "none.osim"), "--coordinates", "c.sto",
                 "--out", str(tmp_path / "out")]) == 2
    assert "none.osim" in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_cycle_percent_between_and_beyond_the_heel_strikes():
    from problems.gait.data.events import GaitEvents
    events = {"r": GaitEvents(np.array([1.0, 2.0]), np.array([1.6])),
              "l": GaitEvents(np.array([1.5]), np.array([1.1]))}
    time = np.array([0.5, 1.0, 1.25, 1.5, 2.0, 2.6])
    percent = gait_kinetics.cycle_percent(time, events)
    np.testing.assert_allclose(percent["r"], [50, 0, 25, 50, 0, 60])
    np.testing.assert_allclose(percent["l"], [0, 50, 75, 0, 50, 10])
    assert gait_kinetics.cycle_percent(time, {"l": events["l"]}) == {"r": None, "l": None}


def test_model_benchmark_derivatives_and_their_compiled_code(tmp_path, monkeypatch):
    """The benchmark's Lagrangian Hessian is the derivative of J(z)' lam (central differences),
    and the gcc-compiled functions evaluate as casadi's virtual machine does."""
    from problems.benchmarks import model_evaluation
    node = model_evaluation.node_function(free_body())
    jacobian, hessian, _, _ = model_evaluation.derivative_functions(node)
    rng = np.random.default_rng(3)
    nx, nu = node.nnz_in(0), node.nnz_in(1)
    x, u, lam = rng.uniform(-1, 1, nx), rng.uniform(-1, 1, nu), rng.normal(size=node.nnz_out(0))
    gradient = lambda z: np.array(jacobian(z[:nx], z[nx:])).T @ lam       # noqa: E731
    z, h = np.concatenate([x, u]), 1e-6
    numeric = np.column_stack([(gradient(z + h * e) - gradient(z - h * e)) / (2 * h) for e in np.eye(z.size)])
    analytic = np.array(hessian(x, u, lam))
    np.testing.assert_allclose(analytic, numeric, atol=1e-6 * np.abs(analytic).max())
    monkeypatch.setenv("COLLOCATION_CACHE", str(tmp_path))
    compiled = model_evaluation.compile_functions([node, jacobian, hessian])
    for plain, fast, args in zip((node, jacobian, hessian), compiled, ((x, u), (x, u), (x, u, lam))):
        np.testing.assert_allclose(np.array(fast(*args)), np.array(plain(*args)), rtol=1e-12, atol=1e-12)
