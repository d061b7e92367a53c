"""``load_osim`` (parse_osim + planarize + to_model) and the mapping of a planar reduction onto
the problems.musculoskeletal model classes."""
from __future__ import annotations

import warnings
from pathlib import Path

from problems.errors import ModelError
from problems.musculoskeletal.actuators import CoordinateActuator
from problems.musculoskeletal.joints import Coordinate, CustomJoint, Frame, Segment, TransformAxis
from problems.musculoskeletal.model import Model
from problems.musculoskeletal.osim.contact import model_contact
from problems.musculoskeletal.osim.document import parse_osim
from problems.musculoskeletal.osim.muscles import model_muscle
from problems.musculoskeletal.osim.planar import PlanarModel, planarize


class OsimImportWarning(UserWarning):
    """Something in an .osim file was ignored because it cannot change the dynamics."""


def load_osim(path) -> Model:
    """Model of a planar .osim file (parse_osim + planarize + to_model).

    Emits one OsimImportWarning listing what was ignored (and why it is safe)."""
    planar = planarize(parse_osim(path))
    model = to_model(planar)
    if planar.ignored:
        warnings.warn(f"{Path(planar.source).name}: " + "; ".join(planar.ignored),
                      OsimImportWarning, stacklevel=2)
    return model


def to_model(planar: PlanarModel) -> Model:
    """Build the casadi Model from a planar reduction."""
    source = Path(planar.source).name
    if planar.limit_forces:
        names = [f.name for f in planar.limit_forces]
        raise ModelError(f"{source}: CoordinateLimitForce {names} has no exact counterpart in "
                         "problems.musculoskeletal.passive (exponential limit moments); replace it "
                         "with a PassiveJoint by hand")
    muscles = [model_muscle(source, m, points) for m, points in planar.muscles]
    contacts = [model_contact(c) for c in planar.contacts]
    actuators = [CoordinateActuator(a.name, a.coordinate, a.optimal_force, a.min_control,
                                    a.max_control) for a in planar.actuators]
    return Model(_model_segments(planar), _model_joints(planar), muscles, contacts, planar.expression_forces,
                 gravity=planar.gravity, name=planar.name, actuators=actuators, bodies=planar.bodies)


def _model_joints(planar: PlanarModel):
    """CustomJoints of the planar joints: their TransformAxes about +-z and along in-plane axes."""
    coordinates = {c.name: c for c in planar.coordinates}
    joints = []
    for joint in planar.joints:
        coords = [Coordinate(name, coordinates[name].lower, coordinates[name].upper,
                             coordinates[name].default, coordinates[name].locked,
                             coordinates[name].rotational) for name in joint.coordinates]
        driven = lambda coordinate: () if coordinate is None else (coordinate,)     # noqa: E731
        rotations = [TransformAxis((0.0, 0.0, sign), function, driven(coordinate))
                     for sign, coordinate, function in joint.rotations]
        translations = [TransformAxis((dx, dy, 0.0), function, driven(coordinate))
                        for (dx, dy), coordinate, function in joint.translations]
        joints.append(CustomJoint(joint.name, joint.parent, joint.child, coords, rotations,
                                  translations, parent_offset=_frame(joint.parent_offset),
                                  child_offset=_frame(joint.child_offset)))
    return joints


def _frame(offset):
    return Frame(offset.origin, offset.angle)


def _model_segments(planar: PlanarModel):
    return [Segment(s.name, s.mass, s.com, s.inertia) for s in planar.segments.values()]
