"""``spatial_model``: a parsed model kept in 3-D (the ``dimension=3`` branch of load_osim).

Every OpenSim body is a segment (mass, COM and the full inertia about the COM, products included);
a WeldJoint stays a WeldJoint, every other joint becomes a CustomJoint with the joint's
SpatialTransform axes (translations along the joint's parent-frame axes, then the rotations in
file order, body-fixed: Simbody's FunctionBasedMobilizer, see problems.musculoskeletal.joints)
between its parent and child offset frames. Axes whose function is the constant 0 are dropped
(exact). CoordinateCouplerConstraints become CoordinateCouplers (the dependent coordinate is
eliminated by substitution). Muscle paths are the file's point paths on their own bodies, or the
FunctionBasedPaths of a path set; a muscle with wrap objects needs the latter. Contact spheres and
markers stay on their bodies.
"""
from __future__ import annotations

from pathlib import Path

from problems.errors import ModelError
from problems.musculoskeletal.joints import (CoordinateCoupler, CustomJoint, Frame, Segment,
                                             TransformAxis, WeldJoint)
from problems.musculoskeletal.markers import Marker
from problems.musculoskeletal.model import Model
from problems.musculoskeletal.multibody import GROUND
from problems.musculoskeletal.osim.contact import (PlacedContactSphere, model_contact,
                                                   spatial_ground_plane)
from problems.musculoskeletal.osim.document import OsimModel
from problems.musculoskeletal.osim.elements import driven_by, model_actuators, model_coordinates
from problems.musculoskeletal.osim.functions import unscaled
from problems.musculoskeletal.osim.muscles import model_muscle
from problems.musculoskeletal.osim.paths import body_point, model_point
from problems.musculoskeletal.osim.tree import check_tree
from problems.musculoskeletal.paths.points import MusclePath
from problems.musculoskeletal.splines import Constant


def spatial_model(osim: OsimModel, paths=None, passive=(), markers=None) -> Model:
    """The 3-D Model of a parsed model; `paths`: {muscle: FunctionBasedPath} replacing point paths,
    `passive`: extra passive elements (e.g. ExpressionCoordinateForces), `markers`: {name:
    OsimMarker}."""
    source = Path(osim.source).name
    gravity = check_tree(osim, source)
    segments = [Segment(b.name, b.mass, b.com, b.inertia) for b in osim.bodies.values()]
    joints = [_joint(joint, osim.coordinates) for joint in osim.joints]
    couplers = [CoordinateCoupler(c.name, c.dependent, c.independent, c.function)
                for c in osim.couplers]
    muscles = [model_muscle(source, m, _path(source, m, paths or {})) for m in osim.muscles]
    contacts = [_contact(source, osim, force) for force in osim.contacts]
    if osim.limit_forces:
        raise ModelError(f"{source}: CoordinateLimitForce {[f.name for f in osim.limit_forces]} "
                         "is not supported; replace it with a PassiveJoint by hand")
    return Model(segments, joints, muscles, contacts, passive, gravity=gravity, name=osim.name,
                 actuators=model_actuators(osim.actuators), couplers=couplers, dimension=3,
                 markers=[Marker(m.name, m.body, m.location) for m in (markers or {}).values()])


def _joint(joint, coordinates):
    offsets = dict(parent_offset=Frame(joint.parent_frame.location, joint.parent_frame.orientation),
                   child_offset=Frame(joint.child_frame.location, joint.child_frame.orientation))
    if joint.kind == "WeldJoint":
        return WeldJoint(joint.name, joint.parent, joint.child, **offsets)
    axes = {"rotation": [], "translation": []}
    for axis in joint.axes:
        function = unscaled(axis.function)
        if axis.coordinate is None and isinstance(function, Constant) and function(0.0) == 0.0:
            continue
        axes[axis.kind].append(TransformAxis(tuple(float(v) for v in axis.axis), axis.function,
                                             driven_by(axis.coordinate)))
    return CustomJoint(joint.name, joint.parent, joint.child,
                       model_coordinates(joint.coordinates, coordinates), axes["rotation"],
                       axes["translation"], **offsets)


def _path(source, muscle, paths):
    if muscle.name in paths:
        return paths[muscle.name]
    if muscle.wraps:
        raise ModelError(f"{source}: muscle {muscle.name!r} wraps over {muscle.wraps[0]!r}: wrap "
                         "objects are not supported; give a FunctionBasedPathSet (path_set=) with "
                         "a path for the muscle")
    return MusclePath([model_point(f"{source}: muscle {muscle.name!r}", body_point(p))
                       for p in muscle.path])


def _contact(source, osim, force):
    sphere = osim.spheres[force.sphere]
    if sphere.body == GROUND:
        raise ModelError(f"{source}: ContactSphere {sphere.name!r} is fixed to ground; spheres "
                         "must move with a segment")
    plane = spatial_ground_plane(source, osim.half_spaces[force.half_space])
    return model_contact(PlacedContactSphere(force.name, sphere.body, sphere.location,
                                             sphere.radius, plane, dict(force.parameters)))
