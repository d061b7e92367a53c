"""The 3-D import of Moco's example3DWalking model (subject_walk_scaled.osim with its path, force
and contact geometry set files) against the file's own numbers, independent numpy evaluations and
the measured walk; the Moco-style model operators; bad input."""
import time
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from opensim_data import MOCO_3D, needs_moco_3d
from problems.errors import ModelError
from problems.musculoskeletal import operators
from problems.musculoskeletal.osim import OsimImportWarning, load_osim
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
