"""``load_osim`` (parse_osim, then planarize + to_model or, in 3-D, spatial_model) and the mapping
of a planar reduction onto the problems.musculoskeletal model classes."""
from __future__ import annotations

import warnings
from pathlib import Path

from problems.errors import ModelError
from problems.musculoskeletal.joints import CustomJoint, Frame, Segment, TransformAxis
from problems.musculoskeletal.model import Model
from problems.musculoskeletal.osim.component_sets import (add_component_sets,
                                                          read_contact_geometry_set, read_force_set)
from problems.musculoskeletal.osim.contact import model_contact
from problems.musculoskeletal.osim.document import parse_osim
from problems.musculoskeletal.osim.elements import driven_by, model_actuators, model_coordinates
from problems.musculoskeletal.osim.markers import check_marker_bodies, model_markers
from problems.musculoskeletal.osim.muscles import model_muscle
from problems.musculoskeletal.osim.path_sets import check_path_set, read_path_set
from problems.musculoskeletal.osim.paths import model_point
from problems.musculoskeletal.osim.planar import PlanarModel, planarize
from problems.musculoskeletal.osim.spatial import spatial_model
from problems.musculoskeletal.paths.points import MusclePath


class OsimImportWarning(UserWarning):
    """Something in an .osim file was ignored because it cannot change the dynamics."""


def load_osim(path, *, dimension=2, path_set=None, force_sets=(), contact_geometry_sets=(),
              sphere_lift=0.0) -> Model:
    """Model of an .osim file. dimension=2: the planar reduction (parse_osim + planarize +
    to_model); dimension=3: the spatial model (parse_osim + spatial_model) with, as Moco's
    example3DWalking builds it, the muscle paths of a FunctionBasedPathSet file (`path_set`),
    the forces of ForceSet files (`force_sets`: ExpressionBasedCoordinateForce,
    SmoothSphereHalfSpaceForce), the geometry of ContactGeometrySet files
    (`contact_geometry_sets`) and every contact sphere raised by `sphere_lift` (m, along its
    body's y; Moco's example: component_sets.MOCO_3D_SPHERE_LIFT) and the model's markers.

    Emits one OsimImportWarning listing what was ignored (and why it is safe)."""
    if dimension not in (2, 3):
        raise ModelError(f"{Path(path).name}: dimension must be 2 or 3, got {dimension!r}")
    if dimension == 2 and (path_set is not None or force_sets or contact_geometry_sets
                           or sphere_lift):
        raise ModelError(f"{Path(path).name}: path_set, force_sets, contact_geometry_sets and "
                         "sphere_lift need dimension=3")
    osim = parse_osim(path)
    if dimension == 2:
        planar = planarize(osim)
        model = to_model(planar)
        ignored = planar.ignored
    else:
        model = _spatial(path, osim, path_set, force_sets, contact_geometry_sets, sphere_lift)
        ignored = [note for note in osim.ignored if " markers (" not in note]   # kept in 3-D
    if ignored:
        warnings.warn(f"{Path(osim.source).name}: " + "; ".join(ignored), OsimImportWarning,
                      stacklevel=2)
    return model


def _spatial(path, osim, path_set, force_sets, contact_geometry_sets, sphere_lift):
    geometry = [read_contact_geometry_set(p, sphere_lift) for p in contact_geometry_sets]
    for sphere in osim.spheres.values():
        sphere.location = sphere.location + [0.0, sphere_lift, 0.0]
    expression_forces = add_component_sets(osim, geometry, [read_force_set(p) for p in force_sets])
    paths = None
    if path_set is not None:
        paths = read_path_set(path_set)
        check_path_set(paths, [m.name for m in osim.muscles], osim.coordinates, Path(path_set).name)
    markers = model_markers(path)
    check_marker_bodies(markers, osim.bodies, Path(path).name)
    return spatial_model(osim, paths, expression_forces, markers)


def to_model(planar: PlanarModel) -> Model:
    """Build the casadi Model from a planar reduction."""
    source = Path(planar.source).name
    if planar.limit_forces:
        names = [f.name for f in planar.limit_forces]
        raise ModelError(f"{source}: CoordinateLimitForce {names} has no exact counterpart in "
                         "problems.musculoskeletal.passive (exponential limit moments); replace it "
                         "with a PassiveJoint by hand")
    muscles = [model_muscle(source, m, MusclePath([model_point(f"{source}: muscle {m.name!r}", p)
                                                   for p in points]))
               for m, points in planar.muscles]
    contacts = [model_contact(c) for c in planar.contacts]
    return Model(_model_segments(planar), _model_joints(planar), muscles, contacts,
                 gravity=planar.gravity, name=planar.name, actuators=model_actuators(planar.actuators),
                 bodies=planar.bodies)


def _model_joints(planar: PlanarModel):
    """CustomJoints of the planar joints: their TransformAxes about +-z and along in-plane axes."""
    coordinates = {c.name: c for c in planar.coordinates}
    joints = []
    for joint in planar.joints:
        rotations = [TransformAxis((0.0, 0.0, sign), function, driven_by(coordinate))
                     for sign, coordinate, function in joint.rotations]
        translations = [TransformAxis((dx, dy, 0.0), function, driven_by(coordinate))
                        for (dx, dy), coordinate, function in joint.translations]
        joints.append(CustomJoint(joint.name, joint.parent, joint.child,
                                  model_coordinates(joint.coordinates, coordinates), rotations,
                                  translations, parent_offset=_frame(joint.parent_offset),
                                  child_offset=_frame(joint.child_offset)))
    return joints


def _frame(offset):
    return Frame(offset.origin, offset.angle)


def _model_segments(planar: PlanarModel):
    return [Segment(s.name, s.mass, s.com, s.inertia) for s in planar.segments.values()]
