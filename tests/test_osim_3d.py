"""The 3-D import of Moco's example3DWalking model (subject_walk_scaled.osim with its path, force
and contact geometry set files) against the file's own numbers, independent numpy evaluations and
the measured walk; the Moco-style model operators; bad input."""
import time
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from opensim_data import MOCO_3D, needs_moco_3d
from problems.errors import ModelError
from problems.musculoskeletal import operators
from problems.musculoskeletal.osim import OsimImportWarning, load_osim
from problems.musculoskeletal.osim import parse_osim
from problems.musculoskeletal.osim.component_sets import MOCO_3D_SPHERE_LIFT

pytestmark = needs_moco_3d
MODEL = MOCO_3D / "subject_walk_scaled.osim"
PATHS = MOCO_3D / "subject_walk_scaled_FunctionBasedPathSet.xml"
GEOMETRY = MOCO_3D / "subject_walk_scaled_ContactGeometrySet.xml"
FORCES = [MOCO_3D / "subject_walk_scaled_ContactForceSet.xml",
          MOCO_3D / "subject_walk_scaled_ExpressionBasedCoordinateForceSet.xml"]


def load_moco_3d(**changes):
    options = dict(dimension=3, path_set=PATHS, force_sets=FORCES,
                   contact_geometry_sets=[GEOMETRY], sphere_lift=MOCO_3D_SPHERE_LIFT)
    options.update(changes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        return load_osim(MODEL, **options)


@pytest.fixture(scope="module")
def model():
    return load_moco_3d()


@pytest.fixture(scope="module")
def document():
    return ET.parse(MODEL).getroot().find("Model")


@pytest.fixture(scope="module")
def walk(model):
    """coordinates.sto (IK + RRA, 1 kHz) as (time (n,), q (n, nq)) in the model's order; the file
    has no mtp columns (0, as OpenSim's default)."""
    lines = (MOCO_3D / "coordinates.sto").read_text().splitlines()
    table = pd.read_csv(MOCO_3D / "coordinates.sto", sep="\t", skiprows=lines.index("endheader") + 1)
    values = {c.split("/")[-2]: table[c].to_numpy() for c in table.columns if c.endswith("/value")}
    assert sorted(set(model.coordinate_names) - set(values)) == ["mtp_angle_l", "mtp_angle_r"]
    q = np.column_stack([values.get(c, np.zeros(len(table))) for c in model.coordinate_names])
    return table["time"].to_numpy(), q


def _poses(q, model):
    """World (R, p) of every body, with numpy, straight from the parsed joint descriptions:
    parent offset frame, translations along its axes, rotations body-fixed in file order
    (Simbody's FunctionBasedMobilizer), inverse child offset frame (OpenSim's composition)."""
    osim = parse_osim(MODEL)
    values = dict(zip(model.coordinate_names, q))
    values.update({c.dependent: float(c.function(values[c.independent])) for c in osim.couplers})
    poses = {"ground": (np.eye(3), np.zeros(3))}
    pending = list(osim.joints)
    while pending:
        joint = next(j for j in pending if j.parent in poses)
        pending.remove(joint)
        R, p = poses[joint.parent]
        frame_R = R @ _euler(joint.parent_frame.orientation)
        origin = p + R @ joint.parent_frame.location
        for axis in joint.axes:
            amount = float(axis.function(values[axis.coordinate] if axis.coordinate else 0.0))
            if axis.kind == "translation":
                origin = origin + frame_R @ (axis.axis * amount)
        for axis in joint.axes:
            if axis.kind == "rotation":
                amount = float(axis.function(values[axis.coordinate] if axis.coordinate else 0.0))
                frame_R = frame_R @ _rodrigues(axis.axis, amount)
        child_R = frame_R @ _euler(joint.child_frame.orientation).T
        poses[joint.child] = (child_R, origin - child_R @ joint.child_frame.location)
    return osim, poses


def _rodrigues(axis, angle):
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _euler(angles):
    return (_rodrigues(np.eye(3)[0], angles[0]) @ _rodrigues(np.eye(3)[1], angles[1])
            @ _rodrigues(np.eye(3)[2], angles[2]))


@pytest.mark.parametrize("frame", [0, 400, 1100])
def test_bodies_markers_and_centre_of_mass_match_a_numpy_forward_kinematics(model, walk, frame):
    q = walk[1][frame]
    osim, poses = _poses(q, model)
    for body, (R, p) in poses.items():
        if body != "ground":
            position, orientation = model.segment_pose(body, q)
            assert np.allclose(np.array(position).ravel(), p, atol=1e-12)
            assert np.allclose(np.array(orientation), R, atol=1e-12)
    total = sum(b.mass for b in osim.bodies.values())
    com = sum(b.mass * (poses[n][0] @ b.com + poses[n][1]) for n, b in osim.bodies.items()) / total
    assert np.allclose(np.array(model.center_of_mass(q)).ravel(), com, atol=1e-12)
    markers = np.array(model.marker_positions(q))
    for k, marker in enumerate(model.markers):
        R, p = poses[marker.segment]
        assert np.allclose(markers[:, k], R @ marker.location + p, atol=1e-12)


def test_model_markers_placed_by_the_walk_lie_within_ik_distance_of_the_measured_ones(model, walk):
    """RMS and maximum distance per marker over the walk (a wrong axis, order or sign of any joint
    shows up as decimetres); the measured markers are 2.1 cm above the model's on average, the
    offset for which Moco's example raises its contact spheres by 2 cm."""
    from problems.gait.data.io import read_trc
    trc = read_trc(MOCO_3D / "markers_walk.trc")[0]
    time, q = walk
    trc = trc[(trc.time >= time[0] - 1e-9) & (trc.time <= time[-1] + 1e-9)]
    rows = np.searchsorted(time, trc.time.to_numpy() - 1e-9)
    assert np.allclose(time[rows], trc.time, atol=1e-6)
    names = [m for m in model.marker_names if f"{m}_x" in trc.columns]
    assert len(names) == 41
    index = [model.marker_names.index(n) for n in names]
    placed = np.stack([np.array(model.marker_positions(q[r]))[:, index].T for r in rows])
    measured = np.stack([trc[[f"{n}_{a}" for a in "xyz"]].to_numpy() for n in names], axis=1)
    error = placed - measured
    distance = np.linalg.norm(error, axis=2)
    rms, worst = np.sqrt(np.mean(distance ** 2, axis=0)), distance.max(axis=0)
    report = {n: (round(100 * r, 1), round(100 * w, 1)) for n, r, w in zip(names, rms, worst)}
    assert rms.max() < 0.06 and worst.max() < 0.10, report          # cm: (RMS, max) per marker
    assert np.sqrt(np.mean(distance ** 2)) < 0.035, report
    assert np.mean(error[..., 1]) == pytest.approx(-0.021, abs=0.005)
    pelvis = [names.index(n) for n in ("R.ASIS", "L.ASIS", "S2")]
    assert rms[pelvis].max() < 0.02, report


def _polynomial(element):
    return [float(v) for v in element.find("coefficients").text.split()]


def test_walker_knee_follows_its_polynomials(model, document):
    """Tibia frame in the femur's joint frame against the file's functions evaluated with numpy:
    rotations x, z, y of knee_angle_r (Linear, Polynomial, Polynomial) body-fixed, translations
    scale * polynomial(knee_angle_r) along x, y, z."""
    joint = next(j for j in document.find("JointSet/objects") if j.get("name") == "walker_knee_r")
    axes = joint.find("SpatialTransform").findall("TransformAxis")
    kinds = [next(c for c in a if c.get("name") == "function").tag for a in axes]
    assert kinds == ["LinearFunction"] + ["PolynomialFunction"] * 2 + ["MultiplierFunction"] * 3
    frames = {f.get("name"): f for f in joint.find("frames")}
    parent, child = (frames[joint.find(s).text.strip()] for s in ("socket_parent_frame",
                                                                  "socket_child_frame"))
    vector = lambda frame, tag: np.array([float(v) for v in frame.find(tag).text.split()])  # noqa: E731
    q = np.zeros(model.nq)
    knee = model.coordinate_index("knee_angle_r")
    for angle in (0.0, 0.4, 1.1, 2.0):
        q[knee] = angle
        angles = [angle] + [np.polyval(_polynomial(axes[k].find("PolynomialFunction")), angle)
                            for k in (1, 2)]
        rotation = np.eye(3)
        for axis, value in zip(axes[:3], angles):
            rotation = rotation @ _rodrigues(vector(axis, "axis"), value)
        shift = sum(float(a.find("MultiplierFunction/scale").text) * vector(a, "axis")
                    * np.polyval(_polynomial(a.find("MultiplierFunction/function/PolynomialFunction")), angle)
                    for a in axes[3:])
        (p_f, R_f), (p_t, R_t) = ((np.array(x[0]).ravel(), np.array(x[1])) for x in
                                  (model.segment_pose("femur_r", q), model.segment_pose("tibia_r", q)))
        frame_R = R_f @ _euler(vector(parent, "orientation"))
        frame_p = p_f + R_f @ vector(parent, "translation")
        child_R = R_t @ _euler(vector(child, "orientation"))
        child_p = p_t + R_t @ vector(child, "translation")
        assert np.allclose(frame_R.T @ (child_p - frame_p), shift, atol=1e-12)
        assert np.allclose(frame_R.T @ child_R, rotation, atol=1e-12)
    assert np.abs(shift).max() > 0.003              # the knee's centre moves by millimetres


def test_every_body_joint_force_and_marker_of_the_file_is_in_the_model(model, document):
    bodies = {b.get("name"): float(b.find("mass").text) for b in document.find("BodySet/objects")}
    assert model.dimension == 3 and sorted(model.segment_names) == sorted(bodies)
    assert model.body_mass == pytest.approx(sum(bodies.values()), rel=1e-14)
    for name, mass in bodies.items():
        assert model.segment(name).mass == mass
    assert len(model.full_coordinate_names) == 33 and model.nq == 31     # two patellar betas coupled
    assert sorted(model.couplers) == ["knee_angle_l_beta", "knee_angle_r_beta"]
    assert model.nm == 80 and len(model.contacts) == 12 and len(model.actuators) == 13
    assert len(model.passive) == 20 and len(model.markers) == 65
    assert model.feet == ["l", "r"]


def test_inertia_keeps_moments_and_products_as_in_the_file(model, document):
    for body in document.find("BodySet/objects"):
        xx, yy, zz, xy, xz, yz = (float(v) for v in body.find("inertia").text.split())
        expected = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        segment = model.segment(body.get("name"))
        assert np.array_equal(segment.inertia, expected)
        assert np.array_equal(segment.com, [float(v) for v in body.find("mass_center").text.split()])


def test_sphere_lift_raises_every_sphere_along_its_body_y(model):
    low = load_moco_3d(sphere_lift=0.0)
    for lifted, plain in zip(model.contacts, low.contacts):
        assert np.allclose(lifted.location - plain.location, [0.0, MOCO_3D_SPHERE_LIFT, 0.0])
        assert lifted.plane.normal == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)


# ----------------------------------------------------------------------------- operators
def test_add_reserves_skips_pelvis_and_actuated_coordinates_as_moco(model):
    torque = operators.add_reserves(operators.remove_muscles(model), 500.0, 1.0)
    assert model.nm == 80 and torque.nm == 0 and len(model.actuators) == 13
    reserves = torque.actuators[13:]
    actuated = {a.coordinate for a in model.actuators}
    expected = [c for j in model.joints if j.parent != "ground" for c in j.coordinate_names
                if c not in actuated and c not in model.couplers]
    assert [r.coordinate for r in reserves] == expected and len(expected) == 12
    assert all(r.optimal_force == 500.0 and (r.min_control, r.max_control) == (-1.0, 1.0)
               for r in reserves)
    assert reserves[0].name == "reserve_jointset_hip_r_hip_flexion_r"
    every = operators.add_reserves(model, 10.0, skip_existing=False, skip_ground_children=False)
    assert len(every.actuators) == 13 + 31
    with pytest.raises(ModelError, match="coupled"):
        operators.add_coordinate_actuator(model, "knee_angle_r_beta", 1.0)


def test_muscle_operators_change_a_copy_and_the_forces(model):
    new = operators.set_min_activation(operators.ignore_passive_fiber_force(
        operators.scale_active_fiber_force_width(model, 1.5)), 0.0)
    before, after = model.muscle("soleus_r"), new.muscle("soleus_r")
    assert (before.min_activation, before.active_force_width_scale) == (0.01, 1.0)
    assert (after.min_activation, after.active_force_width_scale) == (0.0, 1.5)
    assert after.ignore_passive_fiber_force and not before.ignore_passive_fiber_force
    lmt = 1.4 * before.optimal_fiber_length + before.tendon_slack_length   # stretched fibre
    _, passive_before = before.rigid_tendon_force_components(lmt, 0.0)
    _, passive_after = after.rigid_tendon_force_components(lmt, 0.0)
    assert float(passive_before) > 100.0 and float(passive_after) == 0.0
    # the widened curve at 1 + 1.5 (l - 1) equals the original at l (OpenSim's definition)
    for l in (0.6, 0.9, 1.3):
        assert float(after.active_multiplier(1 + 1.5 * (l - 1))) == pytest.approx(
            float(before.active_multiplier(l)), rel=1e-12)
    with pytest.raises(ModelError, match="min_activation must be in"):
        operators.set_min_activation(model, 1.0)


def test_ocp_bounds_excitations_and_activations_by_each_muscles_min_activation():
    from problems.gait.ocp.problem import build_gait_ocp
    from problems.musculoskeletal import gait_model
    planar = gait_model()
    lowered = operators.set_min_activation(planar, 0.0)
    for m, lower in ((planar, 0.01), (lowered, 0.0)):
        gp = build_gait_ocp(m, 0.5, actuation="rigid")
        bounds = {v.name: v.lb[0] for v in list(gp.ocp.controls) + list(gp.ocp.states)}
        assert bounds["exc_soleus_r"] == bounds["act_soleus_r"] == lower


# ----------------------------------------------------------------------------- muscle paths
def _numpy_polynomial(coefficients, order, x):
    """MultivariatePolynomialFunction by its definition: exponent tuples with sum <= order in
    lexicographic order (the first argument's exponent varying slowest), sum c_k prod x_i^e_i."""
    import itertools
    exponents = [e for e in itertools.product(range(order + 1), repeat=len(x)) if sum(e) <= order]
    assert len(exponents) == len(coefficients)
    return sum(c * np.prod(np.power(x, e)) for c, e in zip(coefficients, exponents))


@pytest.mark.parametrize("frame", [100, 600, 1200])
def test_function_based_path_lengths_equal_the_polynomials_evaluated_with_numpy(model, walk, frame):
    q = walk[1][frame]
    values = dict(zip(model.coordinate_names, q))
    lengths = dict(zip(model.muscle_names, np.array(model.muscle_tendon_lengths(q)).ravel()))
    paths = ET.parse(PATHS).getroot().find("Set_FunctionBasedPath_/objects")
    assert len(paths) == 80 == len(lengths)
    for path in paths:
        function = path.find("length_function/MultivariatePolynomialFunction")
        x = [values[c.split("/")[-1]] for c in path.find("coordinate_paths").text.split()]
        expected = _numpy_polynomial([float(v) for v in function.find("coefficients").text.split()],
                                     int(function.find("order").text), np.array(x))
        assert lengths[path.get("name").split("/")[-1]] == pytest.approx(expected, rel=1e-12)


def test_point_paths_in_3d_match_the_function_based_lengths_fitted_by_opensim(model, walk, tmp_path):
    """With the path set reduced to the 42 wrapped muscles, the other 38 keep their PathPoints; over
    the walk their 3-D polylines equal the polynomials (fitted to OpenSim's lengths) within 0.5 mm,
    except the four long toe muscles (edl, ehl, fhl, fdl), whose polynomials sit a constant 2 to
    23 mm away from the file's point paths over the whole walk (no mtp angle closes the gap: the
    fit's geometry, not the kinematics, differs)."""
    from problems.musculoskeletal.osim import parse_osim
    wrapped = {m.name for m in parse_osim(MODEL).muscles if m.wraps}
    tree = ET.parse(PATHS)
    paths = tree.getroot().find("Set_FunctionBasedPath_/objects")
    for path in list(paths):
        if path.get("name").split("/")[-1] not in wrapped:
            paths.remove(path)
    tree.write(tmp_path / "wrapped.xml")
    points = load_moco_3d(path_set=tmp_path / "wrapped.xml")
    q = walk[1][::50]
    difference = np.stack([np.array(points.muscle_tendon_lengths(qk)).ravel()
                           - np.array(model.muscle_tendon_lengths(qk)).ravel() for qk in q])
    toes = {f"{m}_{s}" for m in ("edl", "ehl", "fhl", "fdl") for s in "rl"}
    for k, muscle in enumerate(model.muscle_names):
        if muscle in wrapped:
            assert np.abs(difference[:, k]).max() == 0.0
        elif muscle in toes:
            assert 0.001 < np.abs(difference[:, k]).min() and np.std(difference[:, k]) < 1e-4, muscle
        else:
            assert np.abs(difference[:, k]).max() < 5e-4, muscle
    assert len(wrapped) == 42


@pytest.mark.parametrize("path", [MOCO_3D.parent / "moco_2d_walking" / "2D_gait.osim",
                                  MOCO_3D.parent / "subject01_walk" / "gait10dof18musc_subject01.osim"])
def test_a_planar_model_imported_in_3d_has_the_planar_import_dynamics(path):
    """Welded bodies kept (3-D) or merged (planar), point paths with conditional and moving points,
    contact: inverse dynamics, lengths, moment arms and contact forces agree (by coordinate name)."""
    if not path.is_file():
        pytest.skip(f"{path} absent")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        planar, spatial = load_osim(path), load_osim(path, dimension=3)
    assert (planar.dimension, spatial.dimension) == (2, 3) and len(spatial.segments) > len(planar.segments)
    order = [planar.coordinate_index(n) for n in spatial.coordinate_names]
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, qd, qdd = rng.uniform(-0.5, 0.5, planar.nq), rng.normal(size=planar.nq), rng.normal(size=planar.nq)
        q[planar.coordinate_index("pelvis_ty")] = 0.9
        pairs = [(planar.inverse_dynamics(q, qd, qdd), spatial.inverse_dynamics(q[order], qd[order], qdd[order]), 1e-9),
                 (planar.muscle_tendon_lengths(q), spatial.muscle_tendon_lengths(q[order]), 1e-12),
                 (np.array(planar.moment_arms(q))[order], spatial.moment_arms(q[order]), 1e-12),
                 (planar.contact_generalized_forces(q, qd), spatial.contact_generalized_forces(q[order], qd[order]), 1e-8)]
        for k, (a, b, tolerance) in enumerate(pairs):
            a = np.array(a)[order] if k in (0, 3) else np.array(a)
            assert np.allclose(a, np.array(b), atol=tolerance, rtol=0), k


@pytest.fixture(scope="module")
def arms_over_the_walk(model, walk):
    """{(muscle, coordinate): moment arms (m) every 25 ms of the walk}."""
    q = walk[1][::25]
    arms = np.stack([np.array(model.moment_arms(qk)) for qk in q])
    return lambda muscle, coordinate: arms[:, model.coordinate_index(coordinate),
                                           model.muscle_names.index(muscle)]


@pytest.mark.parametrize("muscles, coordinate, sign", [
    (("glmed1_r", "glmed2_r", "glmed3_r", "glmin1_r", "tfl_r"), "hip_adduction_r", -1),   # abduct
    (("addlong_r", "addbrev_r", "grac_r"), "hip_adduction_r", +1),                          # adduct
    (("glmax1_r", "glmax2_r", "glmax3_r", "bflh_r", "semimem_r"), "hip_flexion_r", -1),   # extend
    (("iliacus_r", "psoas_r", "recfem_r"), "hip_flexion_r", +1),                           # flex
    (("bflh_r", "bfsh_r", "semimem_r", "semiten_r", "gasmed_r"), "knee_angle_r", +1),     # flex knee
    (("vaslat_r", "vasmed_r", "vasint_r", "recfem_r"), "knee_angle_r", -1),               # extend
    (("soleus_r", "gasmed_r", "gaslat_r"), "ankle_angle_r", -1),                           # plantarflex
    (("tibant_r", "edl_r"), "ankle_angle_r", +1),                                          # dorsiflex
    (("glmed1_l", "addlong_l", "soleus_l", "tibant_l", "semimem_l"),
     ("hip_adduction_l", "hip_adduction_l", "ankle_angle_l", "ankle_angle_l", "knee_angle_l"),
     (-1, +1, -1, +1, +1)),                                                                # left side
])
def test_main_muscles_act_with_their_anatomical_sign_over_the_whole_walk(arms_over_the_walk,
                                                                          muscles, coordinate, sign):
    coordinates = coordinate if isinstance(coordinate, tuple) else (coordinate,) * len(muscles)
    signs = sign if isinstance(sign, tuple) else (sign,) * len(muscles)
    for muscle, c, s in zip(muscles, coordinates, signs):
        arms = s * arms_over_the_walk(muscle, c)
        assert arms.min() > 0.002, (muscle, c, arms.min())       # at least 2 mm all the way


def test_passive_moments_are_the_expression_forces_evaluated_with_numpy(model, walk):
    """Each coordinate's passive generalized force is its ExpressionBasedCoordinateForce, the
    expression evaluated here by numpy (the file uses only numbers, q, qdot, + - * and exp)."""
    forces = ET.parse(FORCES[1]).getroot().find("ForceSet/objects")
    time, q = walk
    qd = np.gradient(q, time, axis=0)
    for k in (200, 900):
        moments = np.array(model.passive_moments(q[k], qd[k])).ravel()
        expected = np.zeros(model.nq)
        for force in forces:
            i = model.coordinate_index(force.find("coordinate").text.strip())
            text = force.find("expression").text.strip()
            assert set(text) <= set("0123456789.+-*()qdotexp")
            expected[i] += eval(text, {"exp": np.exp, "q": q[k, i], "qdot": qd[k, i]})  # noqa: S307
        assert np.allclose(moments, expected, rtol=1e-12, atol=1e-12)
        assert np.count_nonzero(expected) == 18           # the mtp angles stay 0 in the walk


# ----------------------------------------------------------------------------- contact
def _equilibrium(model, slope=0.0):
    """Feet flat, legs straight and the body leaning forward by x0 (pelvis tilt -x0, ankles
    dorsiflexed by x0; the joints' moments would hold the posture), the lean, pelvis list x1 and
    height x2 solved (Newton) so that the model stands still on its 12 spheres: the pelvis tilt,
    list and ty residuals vanish. On a slope rising along +x the smooth friction has no stiction,
    so the model creeps down the slope at the speed x3 (solved with the pelvis tx residual) at
    which friction balances it."""
    import casadi as ca
    index = model.coordinate_index
    unknowns = ["pelvis_tilt", "pelvis_list", "pelvis_ty"] + (["pelvis_tx"] if slope else [])
    x = ca.SX.sym("x", len(unknowns))
    q, qd = [0.0] * model.nq, [0.0] * model.nq
    q[index("pelvis_tilt")], q[index("pelvis_list")], q[index("pelvis_ty")] = -x[0], x[1], x[2]
    q[index("ankle_angle_r")] = q[index("ankle_angle_l")] = x[0]
    if slope:
        qd[index("pelvis_tx")], qd[index("pelvis_ty")] = -x[3] * np.cos(slope), -x[3] * np.sin(slope)
    q, qd = ca.vertcat(*q), ca.vertcat(*qd)
    residual = model.dynamics_residual(q, qd, ca.DM.zeros(model.nq), ca.DM.zeros(model.nq))
    equations = ca.Function("pelvis", [x], [ca.vertcat(*[residual[index(n)] for n in unknowns])])
    start = [0.1, 0.0, 0.985] + ([0.0] if slope else [])
    solution = ca.rootfinder("stand", "newton", equations, {"abstol": 1e-9})(start)
    assert np.abs(np.array(equations(solution))).max() < 1e-6
    pose = ca.Function("pose", [x], [q, qd])(solution)
    return np.array(solution).ravel(), np.array(pose[0]).ravel(), np.array(pose[1]).ravel()


def test_model_standing_on_its_twelve_spheres_carries_its_weight_under_its_centre_of_mass(model):
    _, q, qd = _equilibrium(model)
    weight = model.body_mass * model.gravity
    reactions = model.contact_forces(q, qd)
    total = sum(np.array(r.force).ravel() for r in reactions.values())
    assert total[1] == pytest.approx(weight, rel=0.01) and np.abs(total[[0, 2]]).max() < 1e-6 * weight
    for foot, reaction in reactions.items():                     # both feet share the load
        assert 0.4 < float(reaction.force[1]) / weight < 0.6, foot
    cop = sum(np.array(r.center_of_pressure).ravel() * float(r.force[1])
              for r in reactions.values()) / total[1]
    com = np.array(model.center_of_mass(q)).ravel()
    assert np.allclose(cop[[0, 2]], com[[0, 2]], atol=1e-4)     # moment balance: COP under COM
    for sphere in model.contacts:                                # flat feet, all spheres
        centre = np.array(model.point_position(sphere.segment, sphere.location, q)).ravel()
        depth = sphere.radius - centre[1]
        assert 0.005 < depth < 0.012, sphere.name                # sink by millimetres
        # Hertz force at rest (smooth_sphere's docstring, Hunt-Crossley factor 1), by hand
        k = sphere.stiffness ** (2 / 3) / 2
        hertz = (4 / 3 * k * np.sqrt(sphere.radius * k) * (depth ** 2 + sphere.derivative_smoothing)
                 ** 0.75 * (0.5 + 0.5 * np.tanh(sphere.hertz_smoothing * depth)))
        switch = 0.5 + 0.5 * np.tanh(sphere.hunt_crossley_smoothing * 2 / (3 * sphere.dissipation))
        force = np.array(reactions[sphere.foot].elements[sphere.name]).ravel()
        assert force[1] == pytest.approx(hertz * switch, rel=1e-9)


def test_friction_holds_the_model_on_a_gentle_slope(model):
    from problems.musculoskeletal.contact.base import HalfSpace
    slope = np.arctan(0.05)                                       # 5 % grade
    tilted = model.copy()
    normal = (-np.sin(slope), np.cos(slope), 0.0)
    for sphere in tilted.contacts:
        sphere.plane = HalfSpace((0.0, 0.0, 0.0), normal, "slope")
    tilted.invalidate()
    solution, q, qd = _equilibrium(tilted, slope)
    weight = model.body_mass * model.gravity
    total = sum(np.array(r.force).ravel() for r in tilted.contact_forces(q, qd).values())
    along = np.array([np.cos(slope), np.sin(slope), 0.0])
    assert total @ np.array(normal) == pytest.approx(weight * np.cos(slope), rel=0.01)
    assert total @ along == pytest.approx(weight * np.sin(slope), rel=0.01)
    # the creep speed v at which the friction law (smooth_sphere's docstring, mu_s = mu_d = 0.8,
    # mu_v = 0.5 s/m, v_t = 0.2 m/s, slip smoothing 1e-5 (m/s)^2) gives mu v / v_s = tan(slope)
    sphere = model.contacts[0]
    speeds = np.linspace(1e-4, 0.05, 200001)
    slip = np.sqrt(speeds ** 2 + sphere.derivative_smoothing)
    ratio = slip / sphere.transition_velocity
    mu = (ratio / (1 + ratio ** 8) ** 0.125 * (sphere.dynamic_friction + 2 * (
        sphere.static_friction - sphere.dynamic_friction) / (1 + ratio ** 2))
        + sphere.viscous_friction * slip)
    creep = speeds[np.argmin(np.abs(mu * speeds / slip - np.tan(slope)))]
    assert solution[3] == pytest.approx(creep, rel=1e-3)
    assert solution[3] < 0.1 * sphere.transition_velocity          # held: a creep of ~1 cm/s


# ----------------------------------------------------------------------------- bad input
def _changed(tmp_path, source, old, new, count=1):
    text = source.read_text()
    assert old in text
    path = tmp_path / source.name
    path.write_text(text.replace(old, new, count))
    return path


@pytest.mark.parametrize("old, new, message", [
    ("PinJoint", "EllipsoidJoint", r"subject_walk_scaled.osim: <EllipsoidJoint name=\"ankle_r\">: "
                                   r"unsupported joint type <EllipsoidJoint>"),
    ("SimmSpline", "StepFunction", r"subject_walk_scaled.osim: joint 'patellofemoral_r' rotation1 "
                                   r"uses the unsupported function <StepFunction>"),
    ("<independent_coordinate_names>knee_angle_r<",
     "<independent_coordinate_names>knee_angle_r hip_flexion_r<",
     r"subject_walk_scaled.osim: <CoordinateCouplerConstraint name=\"patellofemoral_knee_angle_r_con\">"
     r": 2 independent coordinates \['knee_angle_r', 'hip_flexion_r'\]"),
    ("<socket_parent_frame>femur_r_offset<", "<socket_parent_frame>femur_r_frame<",
     r"subject_walk_scaled.osim: joint 'walker_knee_r' parent refers to unknown body or frame "
     r"'femur_r_frame'"),
    ("<socket_parent>/bodyset/femur_r<", "<socket_parent>/bodyset/thigh_r<",
     r"subject_walk_scaled.osim: joint 'hip_r' child refers to unknown body or frame 'thigh_r'"),
])
def test_bad_model_files_raise_model_errors_naming_file_and_element(tmp_path, old, new, message):
    changed = _changed(tmp_path, MODEL, old, new, -1 if old in ("PinJoint", "SimmSpline") else 1)
    with pytest.raises(ModelError, match=message):
        load_osim(changed, dimension=3, path_set=PATHS)


def test_bad_set_files_and_options_raise_model_errors_naming_them(tmp_path):
    paths = _changed(tmp_path, PATHS, '"/forceset/soleus_r"', '"/forceset/soleus_x"')
    with pytest.raises(ModelError, match=r"subject_walk_scaled_FunctionBasedPathSet.xml: the path "
                                         r"set names muscles the model lacks: \['soleus_x'\]"):
        load_moco_3d(path_set=paths)
    forces = _changed(tmp_path, FORCES[1], "-1.0*qdot", "-1.0*qdotx")
    with pytest.raises(ModelError, match=r"subject_walk_scaled_ExpressionBasedCoordinateForceSet.xml"
                                         r": ExpressionBasedCoordinateForce .* unknown .*qdotx"):
        load_moco_3d(force_sets=[FORCES[0], forces])
    with pytest.raises(ModelError, match=r"subject_walk_scaled.osim: muscle 'addbrev_r' wraps over "
                                         r"'AB_at_femshaft_r': wrap objects are not supported"):
        load_moco_3d(path_set=None)
    with pytest.raises(ModelError, match="need dimension=3"):
        load_osim(MODEL, path_set=PATHS)
    with pytest.raises(ModelError, match=r"wrap objects on \['pelvis', 'femur_r'"):
        load_osim(MODEL)                                     # the planar import refuses 3-D content


# ----------------------------------------------------------------------------- build time
def test_import_and_per_point_functions_with_derivatives_build_within_ten_cpu_seconds():
    """Import, then the implicit dynamics residual of one collocation point (rigid-tendon muscle
    forces through the moment arms, contact, passive forces), its Jacobian and its Lagrangian
    Hessian: the issue's budget is 10 s (CPU time, so that other processes on the machine do not
    count)."""
    import casadi as ca
    start = time.process_time()
    model = load_moco_3d()
    n = model.nq
    q, qd, qdd, tau = (ca.SX.sym(s, n) for s in ("q", "qd", "qdd", "tau"))
    a = ca.SX.sym("a", model.nm)
    lengths, arms = model.muscle_tendon_lengths(q), model.moment_arms(q)
    speeds = -ca.mtimes(arms.T, qd)
    forces = ca.vertcat(*[m.rigid_tendon_force(a[i], lengths[i], speeds[i])
                          for i, m in enumerate(model.muscles)])
    residual = model.dynamics_residual(q, qd, qdd, tau + ca.mtimes(arms, forces))
    x, multipliers = ca.vertcat(q, qd, qdd, tau, a), ca.SX.sym("lambda", n)
    jacobian = ca.Function("J", [x], [ca.jacobian(residual, x)])
    hessian = ca.Function("H", [x, multipliers], [ca.hessian(ca.dot(multipliers, residual), x)[0]])
    elapsed = time.process_time() - start
    assert jacobian.n_instructions() > 0 and hessian.n_instructions() > 0
    assert elapsed < 10.0, f"{elapsed:.1f} s"


# ----------------------------------------------------------------------------- joint types
def _chain_osim(tmp_path):
    """ground -FreeJoint- a -GimbalJoint- b -UniversalJoint- c -SliderJoint- d, joint frames offset
    and rotated in the parents."""
    def body(name):
        return (f'<Body name="{name}"><mass>1.5</mass><mass_center>0.1 -0.2 0.05</mass_center>'
                "<inertia>0.1 0.2 0.15 0.01 -0.02 0.005</inertia></Body>")

    def joint(kind, name, parent, child, coordinates):
        coords = "".join(f'<Coordinate name="{c}"/>' for c in coordinates)
        parent_path = "/ground" if parent == "ground" else f"/bodyset/{parent}"
        return (f'<{kind} name="{name}"><socket_parent_frame>{parent}_offset</socket_parent_frame>'
                f"<socket_child_frame>/bodyset/{child}</socket_child_frame>"
                f"<coordinates>{coords}</coordinates><frames>"
                f'<PhysicalOffsetFrame name="{parent}_offset"><socket_parent>{parent_path}'
                "</socket_parent><translation>0.1 -0.3 0.2</translation>"
                f"<orientation>0.3 -0.2 0.5</orientation></PhysicalOffsetFrame></frames></{kind}>")
    text = ('<?xml version="1.0" encoding="UTF-8" ?><OpenSimDocument Version="40000"><Model name="chain">'
            f'<BodySet><objects>{"".join(body(n) for n in "abcd")}</objects></BodySet><JointSet><objects>'
            + joint("FreeJoint", "free", "ground", "a", ["rx", "ry", "rz", "tx", "ty", "tz"])
            + joint("GimbalJoint", "gimbal", "a", "b", ["g1", "g2", "g3"])
            + joint("UniversalJoint", "universal", "b", "c", ["u1", "u2"])
            + joint("SliderJoint", "slider", "c", "d", ["s"])
            + "</objects></JointSet></Model></OpenSimDocument>")
    path = tmp_path / "chain.osim"
    path.write_text(text)
    return path


def test_free_gimbal_universal_and_slider_joints_compose_as_opensim_defines_them(tmp_path):
    """Free: translations along the parent frame's axes, then body-fixed X-Y-Z rotations; Gimbal:
    body-fixed X-Y-Z; Universal: X, then the new Y; Slider: along x (OpenSim's joint docs)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        chain = load_osim(_chain_osim(tmp_path), dimension=3)
    q = np.array([0.3, -0.5, 0.7, 0.2, 1.1, -0.4, -0.6, 0.4, 0.9, 0.25, -0.8, 0.15])
    assert chain.coordinate_names == ["rx", "ry", "rz", "tx", "ty", "tz", "g1", "g2", "g3", "u1",
                                      "u2", "s"]
    assert [c.rotational for c in chain.coordinates] == [True] * 3 + [False] * 3 + [True] * 5 + [False]
    offset_R, offset_p = _euler((0.3, -0.2, 0.5)), np.array([0.1, -0.3, 0.2])
    motions = {"a": (_euler(q[0:3]), q[3:6]), "b": (_euler(q[6:9]), np.zeros(3)),
               "c": (_rodrigues(np.eye(3)[0], q[9]) @ _rodrigues(np.eye(3)[1], q[10]), np.zeros(3)),
               "d": (np.eye(3), np.array([q[11], 0.0, 0.0]))}
    R, p = np.eye(3), np.zeros(3)
    for body in "abcd":
        joint_R, joint_p = motions[body]
        p = p + R @ (offset_p + offset_R @ joint_p)
        R = R @ offset_R @ joint_R
        position, orientation = chain.segment_pose(body, q)
        assert np.allclose(np.array(position).ravel(), p, atol=1e-12), body
        assert np.allclose(np.array(orientation), R, atol=1e-12), body
