"""Readers of OpenSim files beside the .osim: FunctionBasedPathSet, force sets and contact geometry
sets (added to a model as Moco's example3DWalking does) and the MarkerSet, on Moco's 3-D walking
files and on small files that break one rule each."""
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from opensim_data import MOCO_3D, needs_moco_3d
from problems.errors import ModelError
from problems.musculoskeletal.osim.component_sets import (
    MOCO_3D_SPHERE_LIFT, add_component_sets, read_contact_geometry_set, read_force_set)
from problems.musculoskeletal.osim.document import OsimModel
from problems.musculoskeletal.osim.markers import check_marker_bodies, read_markers
from problems.musculoskeletal.osim.path_sets import check_path_set, read_path_set

MODEL = MOCO_3D / "subject_walk_scaled.osim"
GEOMETRY = MOCO_3D / "subject_walk_scaled_ContactGeometrySet.xml"
CONTACTS = MOCO_3D / "subject_walk_scaled_ContactForceSet.xml"
EXPRESSIONS = MOCO_3D / "subject_walk_scaled_ExpressionBasedCoordinateForceSet.xml"


def _write(tmp_path, name, body):
    path = tmp_path / name
    path.write_text(f'<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40600">'
                    f"{body}</OpenSimDocument>\n")
    return path


# ----------------------------------------------------------------------------- path sets
def _path(name="/forceset/soleus_r", coordinates="/jointset/ankle_r/ankle_angle_r",
          function=None, extra=""):
    function = function or ("<MultivariatePolynomialFunction><coefficients>0.3 0.04 0.001"
                            "</coefficients><dimension>1</dimension><order>2</order>"
                            "</MultivariatePolynomialFunction>")
    return (f'<FunctionBasedPath name="{name}"><coordinate_paths>{coordinates}</coordinate_paths>'
            f"<length_function>{function}</length_function>{extra}</FunctionBasedPath>")


def _path_set(tmp_path, *paths):
    return _write(tmp_path, "paths.xml", f"<Set_FunctionBasedPath_><objects>{''.join(paths)}"
                                         "</objects></Set_FunctionBasedPath_>")


def test_path_set_reads_names_coordinates_and_polynomial(tmp_path):
    paths = read_path_set(_path_set(tmp_path, _path(), _path(
        "/forceset/vaslat_r", "/jointset/walker_knee_r/knee_angle_r /jointset/hip_r/hip_flexion_r",
        "<MultivariatePolynomialFunction><coefficients>0.25 0 0 0.03 0 0</coefficients>"
        "<dimension>2</dimension><order>2</order></MultivariatePolynomialFunction>")))
    assert set(paths) == {"soleus_r", "vaslat_r"}
    assert paths["soleus_r"].length({"ankle_angle_r": 0.5}) == pytest.approx(0.3 + 0.02 + 0.00025)
    # c3 multiplies the first coordinate (knee): 0.25 + 0.03 * 1.0
    assert paths["vaslat_r"].coordinates == ("knee_angle_r", "hip_flexion_r")
    assert paths["vaslat_r"].length({"knee_angle_r": 1.0, "hip_flexion_r": 7.0}) == pytest.approx(0.28)


PATH_ERRORS = [
    (_path(function="<SimmSpline><x>0 1</x><y>0 1</y></SimmSpline>"),
     "unsupported function <SimmSpline>"),
    (_path(function="<MultivariatePolynomialFunction><coefficients>0.3 0.04</coefficients>"
                    "<dimension>1</dimension><order>2</order></MultivariatePolynomialFunction>"),
     r"C\(1\+2, 2\) = 3 coefficients, got 2"),
    (_path(coordinates="/jointset/ankle_r/ankle_angle_r /jointset/hip_r/hip_flexion_r"),
     "2 coordinates"),
    (_path(function="<MultivariatePolynomialFunction><coefficients>0.3 x 1</coefficients>"
                    "<dimension>1</dimension><order>2</order></MultivariatePolynomialFunction>"),
     "holds 'x', not a number"),
    (_path(coordinates="ankle_r/ankle_angle_r"), "'ankle_r/ankle_angle_r' is not of the form"),
    (_path(coordinates="/bodyset/talus_r/ankle_angle_r"), "is not of the form"),
    (_path(coordinates="/jointset/ankle_r"), "is not of the form"),
    (_path(coordinates="/jointset/ankle_r/ankle_angle_r/value"), "is not of the form"),
    (_path(name="soleus_r"), "must be the muscle's path '/forceset/<muscle>'"),
    (_path(name="/forceset/"), "must be the muscle's path"),
    (_path(extra="<moment_arm_functions><Constant><value>0.05</value></Constant>"
                 "</moment_arm_functions>"), "<moment_arm_functions> is not supported"),
    (_path(extra="<wrap>1</wrap>"), "unexpected element <wrap>"),
    (_path(function=" "), "must hold one function, found 0"),
    (_path().replace("FunctionBasedPath", "PointBasedPath"), "expected <FunctionBasedPath>"),
]


@pytest.mark.parametrize("path, says", PATH_ERRORS, ids=[says for _, says in PATH_ERRORS])
def test_path_set_errors_name_the_file_and_element(tmp_path, path, says):
    with pytest.raises(ModelError, match=says) as info:
        read_path_set(_path_set(tmp_path, path))
    assert "paths.xml" in str(info.value)
    if "PointBasedPath" not in path:
        assert "/forceset/" in str(info.value) or "soleus_r" in str(info.value)


def test_path_set_file_level_errors(tmp_path):
    with pytest.raises(ModelError, match="second path for muscle 'soleus_r'"):
        read_path_set(_path_set(tmp_path, _path(), _path()))
    with pytest.raises(ModelError, match="file not found"):
        read_path_set(tmp_path / "absent.xml")
    (tmp_path / "broken.xml").write_text("<OpenSimDocument><Set_FunctionBasedPath_>")
    with pytest.raises(ModelError, match="not valid XML"):
        read_path_set(tmp_path / "broken.xml")
    with pytest.raises(ModelError, match="expected <Set_FunctionBasedPath_>.*found <ForceSet>"):
        read_path_set(_write(tmp_path, "forces.xml", "<ForceSet><objects/></ForceSet>"))


def test_check_path_set_against_the_model(tmp_path):
    paths = read_path_set(_path_set(tmp_path, _path()))
    check_path_set(paths, ["soleus_r", "tibant_r"], ["ankle_angle_r"], "m.osim")
    with pytest.raises(ModelError, match=r"muscles the model lacks: \['soleus_r'\]"):
        check_path_set(paths, ["tibant_r"], ["ankle_angle_r"], "m.osim")
    with pytest.raises(ModelError, match=r"coordinates the model lacks: \['ankle_angle_r'\]"):
        check_path_set(paths, ["soleus_r"], ["knee_angle_r"], "m.osim")


# ------------------------------------------------------------- force and geometry sets
def _model_names():
    root = ET.parse(MODEL).getroot()
    bodies = {b.get("name"): None for b in root.iter("Body")}
    coordinates = {c.get("name"): None for c in root.iter("Coordinate")}
    return bodies, coordinates


def _osim(bodies, coordinates):
    return OsimModel("m", "m.osim", np.array([0, -9.80665, 0]), bodies, [], coordinates, [], [],
                     {}, {}, [], [], [])


@needs_moco_3d
def test_moco_force_and_geometry_sets_as_in_the_file():
    expressions, contacts = read_force_set(EXPRESSIONS), read_force_set(CONTACTS)
    assert len(expressions.expression_forces) == 20 and not expressions.contacts
    assert len(contacts.contacts) == 12 and not contacts.expression_forces
    file_forces = {el.get("name"): el for el in ET.parse(CONTACTS).getroot().iter("SmoothSphereHalfSpaceForce")}
    for contact in contacts.contacts:
        el = file_forces[contact.name]
        assert contact.sphere == el.find("socket_sphere").text.split("/")[-1]
        assert contact.half_space == "floor"
        for key in ("stiffness", "dissipation", "static_friction", "dynamic_friction",
                    "viscous_friction", "transition_velocity", "hertz_smoothing",
                    "hunt_crossley_smoothing"):
            assert contact.parameters[key] == float(el.find(key).text), (contact.name, key)
    plain, lifted = read_contact_geometry_set(GEOMETRY), read_contact_geometry_set(
        GEOMETRY, MOCO_3D_SPHERE_LIFT)
    file_spheres = {el.get("name"): el for el in ET.parse(GEOMETRY).getroot().iter("ContactSphere")}
    assert set(lifted.spheres) == set(file_spheres) and len(file_spheres) == 12
    for name, el in file_spheres.items():
        location = np.array([float(v) for v in el.find("location").text.split()])
        assert np.allclose(plain.spheres[name].location, location, rtol=0, atol=1e-15)
        assert np.allclose(lifted.spheres[name].location - location, [0, 0.02, 0], rtol=0, atol=1e-15)
        assert lifted.spheres[name].radius == float(el.find("radius").text)
        assert lifted.spheres[name].body == el.find("socket_frame").text.split("/")[-1]
    floor = lifted.half_spaces["floor"]
    assert floor.body == "ground" and np.allclose(floor.location, 0)
    # OpenSim's half-space fills x > 0 of its frame (outward normal -x); rotated by the file's
    # -90 deg about z, that normal points up (+y): a level floor at y = 0.
    angle = floor.orientation[2]
    assert floor.orientation[:2].tolist() == [0, 0]
    assert np.allclose([-np.cos(angle), -np.sin(angle)], [0, 1], atol=1e-15)


@needs_moco_3d
def test_sets_added_to_the_model_with_every_reference_checked():
    bodies, coordinates = _model_names()
    osim = _osim(bodies, coordinates)
    geometry = read_contact_geometry_set(GEOMETRY, MOCO_3D_SPHERE_LIFT)
    forces = add_component_sets(osim, [geometry], [read_force_set(CONTACTS), read_force_set(EXPRESSIONS)])
    assert len(forces) == 20 and len(osim.contacts) == 12 and len(osim.spheres) == 12
    assert {c.sphere for c in osim.contacts} == set(osim.spheres)
    assert {f.coordinate for f in forces} <= set(coordinates)
    with pytest.raises(ModelError, match="ContactSphere names already in the model"):
        add_component_sets(osim, [geometry])
    with pytest.raises(ModelError, match="force names already in the model"):
        add_component_sets(osim, [], [read_force_set(CONTACTS)])
    without_calcn = _osim({b: None for b in bodies if b != "calcn_r"}, coordinates)
    with pytest.raises(ModelError, match="'heel_r' is attached to 'calcn_r', which is not a body"):
        add_component_sets(without_calcn, [geometry])
    with pytest.raises(ModelError, match="refers to unknown ContactSphere 'heel_r'"):
        add_component_sets(_osim(bodies, coordinates), [], [read_force_set(CONTACTS)])
    without_knee = _osim(bodies, {c: None for c in coordinates if c != "knee_angle_l"})
    with pytest.raises(ModelError, match="'PassiveKneeDamping_l' refers to unknown coordinate"):
        add_component_sets(without_knee, [], [read_force_set(EXPRESSIONS)])


def _force_set(tmp_path, body):
    return _write(tmp_path, "forces.xml", f'<ForceSet name="s"><objects>{body}</objects></ForceSet>')


EXPRESSION = ('<ExpressionBasedCoordinateForce name="{name}"><coordinate>knee_angle_r</coordinate>'
              '<expression>{expression}</expression>{extra}</ExpressionBasedCoordinateForce>')


def test_force_set_file_errors_and_notes(tmp_path):
    with pytest.raises(ModelError, match=r"forces.xml: <CoordinateLimitForce name=\"lim\">: "
                                         "unsupported force element"):
        read_force_set(_force_set(tmp_path, '<CoordinateLimitForce name="lim"/>'))
    with pytest.raises(ModelError) as info:
        read_force_set(_force_set(tmp_path, EXPRESSION.format(name="k", expression="-q*theta", extra="")))
    assert str(info.value).startswith('forces.xml: <ExpressionBasedCoordinateForce name="k">: ')
    assert "unknown symbol 'theta'" in str(info.value)
    with pytest.raises(ModelError, match="force names defined more than once"):
        read_force_set(_force_set(tmp_path, 2 * EXPRESSION.format(name="k", expression="q", extra="")))
    disabled = read_force_set(_force_set(tmp_path, EXPRESSION.format(
        name="off", expression="q", extra="<appliesForce>false</appliesForce>")))
    assert not disabled.expression_forces and "ignored disabled force 'off'" in disabled.ignored[0]
    default = read_force_set(_force_set(tmp_path, '<ExpressionBasedCoordinateForce name="zero">'
                                                  '<coordinate>knee_angle_r</coordinate>'
                                                  '</ExpressionBasedCoordinateForce>'))
    assert default.expression_forces[0].moment(0.4, 2.0) == 0.0   # OpenSim's default "0.0"


def test_contact_geometry_file_errors(tmp_path):
    def geometry(body):
        return _write(tmp_path, "geometry.xml",
                      f"<ContactGeometrySet><objects>{body}</objects></ContactGeometrySet>")
    sphere = ('<ContactSphere name="heel"><socket_frame>/bodyset/calcn_r</socket_frame>'
              '<location>0 0 0</location><radius>0.03</radius></ContactSphere>')
    with pytest.raises(ModelError, match=r"geometry.xml: <ContactMesh name=\"m\">: unsupported contact"):
        read_contact_geometry_set(geometry('<ContactMesh name="m"/>'))
    with pytest.raises(ModelError, match=r"contact geometry names defined more than once: \['heel'\]"):
        read_contact_geometry_set(geometry(2 * sphere))
    with pytest.raises(ModelError, match="has no <radius>"):
        read_contact_geometry_set(geometry(sphere.replace("<radius>0.03</radius>", "")))
    with pytest.raises(ModelError, match="sphere_lift must be finite"):
        read_contact_geometry_set(geometry(sphere), np.nan)


# ------------------------------------------------------------------------------ markers
# Bony landmarks that the model places mirror-symmetrically (cluster markers such as R.TH1 are
# stuck on anywhere and are left out).
LANDMARKS = ("Shoulder", "Clavicle", "Elbow", "MElbow", "Wrist", "ASIS", "PSIS", "Knee", "MKnee",
             "Ankle", "MAnkle", "Toe", "MT5", "Heel")


@needs_moco_3d
def test_model_markers_cover_the_measured_ones_and_mirror_left_right():
    markers = read_markers(MODEL)
    assert len(markers) == 65
    bodies, _ = _model_names()
    check_marker_bodies(markers, bodies, MODEL.name)
    trc_names = (MOCO_3D / "markers_walk.trc").read_text().splitlines()[3].split("\t")[2:]
    measured = {n for n in trc_names if n.strip()}
    assert len(measured) == 41 and measured <= set(markers)
    for landmark in LANDMARKS:
        right, left = markers[f"R.{landmark}"], markers[f"L.{landmark}"]
        assert right.body.endswith("_r") or right.body == left.body
        assert left.body == right.body.replace("_r", "_l")
        assert np.allclose(right.location * [1, 1, -1], left.location, rtol=0, atol=0.025), landmark


def _marker_set(tmp_path, body, name="markers.xml"):
    return _write(tmp_path, name, f"<MarkerSet><objects>{body}</objects></MarkerSet>")


def test_markers_in_both_file_formats_and_their_errors(tmp_path):
    markers = read_markers(_marker_set(tmp_path, (
        '<Marker name="A"><socket_parent_frame>/bodyset/pelvis</socket_parent_frame>'
        '<location>0.1 0.2 0.3</location><fixed>true</fixed></Marker>'
        '<Marker name="B"><body>tibia_r</body><location> -0.01 0 0.02</location></Marker>')))
    assert markers["A"].body == "pelvis" and markers["A"].location.tolist() == [0.1, 0.2, 0.3]
    assert markers["A"].fixed and not markers["B"].fixed and markers["B"].body == "tibia_r"
    with pytest.raises(ModelError, match=r"markers on unknown bodies: \{'B': 'tibia_r'\}"):
        check_marker_bodies(markers, ["pelvis"], "m.osim")
    with pytest.raises(ModelError, match="marker names must be unique"):
        read_markers(_marker_set(tmp_path, 2 * '<Marker name="A"><body>pelvis</body></Marker>'))
    with pytest.raises(ModelError, match="has no <body>"):
        read_markers(_marker_set(tmp_path, '<Marker name="A"><location>0 0 0</location></Marker>'))
    with pytest.raises(ModelError, match="<location> expected 3 finite numbers"):
        read_markers(_marker_set(tmp_path, '<Marker name="A"><body>pelvis</body>'
                                           '<location>0 0</location></Marker>'))
    with pytest.raises(ModelError, match="expected <Marker>"):
        read_markers(_marker_set(tmp_path, '<Body name="A"/>'))
    with pytest.raises(ModelError, match="the model has no <MarkerSet>"):
        read_markers(_write(tmp_path, "m.osim", '<Model name="m"><BodySet/></Model>'))
