"""``planarize``: a parsed model reduced to the x-y plane (see the package docstring).

Checks that every joint moves in the plane (rotations about z only, no coordinate-driven
translation along z, frame orientations about z only); welded bodies are merged into their parent
(mass, COM and inertia combined exactly); each remaining body is a segment whose joint keeps its
rotations about +-z and its in-plane translations; path points and contact spheres are placed on
the segments."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.multibody import GROUND
from problems.musculoskeletal.osim.contact import PlacedContactSphere, ground_plane
from problems.musculoskeletal.osim.document import OsimModel
from problems.musculoskeletal.osim.frames import PLANAR_TOL, Offset2D, planar_frame
from problems.musculoskeletal.osim.joints import OsimJoint
from problems.musculoskeletal.osim.paths import PlacedPathPoint
from problems.musculoskeletal.osim.tree import check_tree


@dataclass
class PlanarJoint:
    """OpenSim joint reduced to the plane: rotations about +-z and translations along directions
    fixed in the joint's parent frame (OpenSim's SpatialTransform), each a function of one
    coordinate (or a constant)."""
    name: str
    parent: str                 # segment name or "ground"
    child: str
    parent_offset: Offset2D     # joint parent frame in the parent segment frame
    child_offset: Offset2D      # joint child frame in the child segment frame
    coordinates: list           # names of the coordinates this joint owns
    rotations: list             # (sign, coordinate | None, function)
    translations: list          # ((dx, dy), coordinate | None, function)


@dataclass
class PlanarSegment:
    name: str
    mass: float
    com: np.ndarray             # (2,) in the segment frame
    inertia: float              # I_zz about the COM


@dataclass
class PlanarModel:
    name: str
    source: str
    gravity: float              # magnitude, acting along -y
    segments: dict              # name -> PlanarSegment, parents before children
    joints: list                # PlanarJoint, one per segment, same order
    coordinates: list           # OsimCoordinate in joint order
    muscles: list               # (OsimMuscle, [PlacedPathPoint])
    actuators: list
    contacts: list              # PlacedContactSphere
    limit_forces: list
    ignored: list
    bodies: dict                # every body -> the segment it is part of (welded bodies merged)


def _planar_axes(joint: OsimJoint, source: str):
    """Split a joint's axes into planar rotations and translations and its constant z shift."""
    rotations, translations, z_shift = [], [], 0.0
    for axis in joint.axes:
        where = f"{source}: joint {joint.name!r} {axis.kind} axis {axis.axis.tolist()}"
        constant = axis.coordinate is None
        value = float(axis.function(0.0)) if constant else None
        if axis.kind == "rotation":
            if abs(abs(axis.axis[2]) - 1) < PLANAR_TOL:
                rotations.append((float(np.sign(axis.axis[2])), axis.coordinate, axis.function))
            elif not (constant and value == 0.0):
                raise ModelError(f"{where}: rotation about an axis other than z is not planar")
        else:
            if abs(axis.axis[2]) > PLANAR_TOL:
                if not constant:
                    raise ModelError(f"{where}: coordinate-driven translation along z is not planar")
                z_shift += axis.axis[2] * value
            if np.any(np.abs(axis.axis[:2]) > PLANAR_TOL):
                translations.append(((float(axis.axis[0]), float(axis.axis[1])), axis.coordinate,
                                     axis.function))
    return rotations, translations, z_shift


@dataclass
class _Placement:
    """Where the planar reduction put each OpenSim body."""
    body_offsets: dict          # body -> (segment or ground, Offset2D of the body frame in it)
    segment_z: dict             # segment -> world z of its frame
    parts: dict                 # segment -> bodies merged into it

    def of(self, body):
        """(segment or ground, body frame in it, world z of the body frame)."""
        segment, pose = self.body_offsets[body]
        return segment, pose, self.segment_z.get(segment, 0.0) + pose.z


def _check_planar_content(osim: OsimModel, source):
    """ModelError for what only the 3-D import supports: wrap objects and constraints."""
    if osim.wrap_objects:
        raise ModelError(f"{source}: wrap objects on {list(osim.wrap_objects)} are not supported "
                         "(they change muscle paths)")
    if osim.couplers:
        raise ModelError(f"{source}: constraints {[c.name for c in osim.couplers]} are not "
                         "supported in a planar import (load_osim(..., dimension=3) eliminates "
                         "coordinate couplers)")
    wrapped = [m.name for m in osim.muscles if m.wraps]
    if wrapped:
        raise ModelError(f"{source}: muscles {wrapped}: path wrapping is not supported")


def _place_joints(osim: OsimModel, source):
    """(PlanarJoints parents first, _Placement): welded bodies merged into their parent."""
    place = _Placement({GROUND: (GROUND, Offset2D())}, {GROUND: 0.0}, {})
    joints, pending = [], list(osim.joints)
    while pending:
        ready = [j for j in pending if j.parent in place.body_offsets]
        if not ready:
            raise ModelError(f"{source}: joints {[j.name for j in pending]} are not connected to ground")
        for joint in ready:
            pending.remove(joint)
            parent_segment, parent_body_pose = place.body_offsets[joint.parent]
            in_parent = parent_body_pose.compose(
                planar_frame(joint.parent_frame, f"{source}: joint {joint.name!r} parent frame"))
            child_frame = planar_frame(joint.child_frame, f"{source}: joint {joint.name!r} child frame")
            if joint.kind == "WeldJoint":
                place.body_offsets[joint.child] = (parent_segment, in_parent.compose(child_frame.inverse()))
                place.parts.setdefault(parent_segment, []).append(joint.child)
                continue
            rotations, translations, z_shift = _planar_axes(joint, source)
            joints.append(PlanarJoint(joint.name, parent_segment, joint.child,
                                      Offset2D(in_parent.angle, in_parent.origin),
                                      Offset2D(child_frame.angle, child_frame.origin),
                                      joint.coordinates, rotations, translations))
            place.segment_z[joint.child] = float(place.segment_z[parent_segment] + in_parent.z
                                                 + z_shift - child_frame.z)
            place.body_offsets[joint.child] = (joint.child, Offset2D())
            place.parts.setdefault(joint.child, []).insert(0, joint.child)
    return joints, place


def _place_contacts(osim: OsimModel, source, place):
    contacts = []
    for force in osim.contacts:
        sphere = osim.spheres[force.sphere]
        segment, pose, _ = place.of(sphere.body)
        if segment == GROUND:
            raise ModelError(f"{source}: ContactSphere {sphere.name!r} is fixed to ground; "
                             "spheres must move with a segment")
        contacts.append(PlacedContactSphere(
            force.name, segment, pose.apply(sphere.location[:2]), sphere.radius,
            ground_plane(source, osim.half_spaces[force.half_space], place.body_offsets),
            dict(force.parameters)))
    return contacts


def planarize(osim: OsimModel) -> PlanarModel:
    """Reduce a parsed model to planar segments, joints and paths (see the module docstring)."""
    source = Path(osim.source).name
    _check_planar_content(osim, source)
    gravity = check_tree(osim, source)
    joints, place = _place_joints(osim, source)
    segments = {joint.child: _merge_bodies(
        joint.child, [(osim.bodies[b], place.body_offsets[b][1]) for b in place.parts[joint.child]])
        for joint in joints}
    ignored = list(osim.ignored)
    if place.parts.get(GROUND):
        ignored.append(f"ignored bodies welded to ground {place.parts[GROUND]} (no effect on dynamics)")
    muscles = []
    for muscle in osim.muscles:
        points = []
        for p in muscle.path:
            segment, pose, z = place.of(p.body)
            points.append(PlacedPathPoint(p.name, segment, np.asarray(p.location, float), z, pose,
                                          dict(p.moving), p.condition))
        muscles.append((muscle, points))
    kept = {name for j in joints for name in j.coordinates}
    coordinates = [c for name, c in osim.coordinates.items() if name in kept]
    return PlanarModel(osim.name, osim.source, gravity, segments, joints, coordinates, muscles,
                       list(osim.actuators), _place_contacts(osim, source, place),
                       list(osim.limit_forces), ignored,
                       {body: segment for body, (segment, _) in place.body_offsets.items()
                        if segment != GROUND})


def _merge_bodies(name, bodies_and_offsets):
    """One rigid segment from bodies given with their frames in the segment frame (exact)."""
    mass = sum(b.mass for b, _ in bodies_and_offsets)
    coms = [pose.apply(b.com[:2]) for b, pose in bodies_and_offsets]
    com = (sum(b.mass * c for (b, _), c in zip(bodies_and_offsets, coms)) / mass
           if mass > 0 else np.zeros(2))
    inertia = sum(b.inertia[2] + b.mass * float(np.sum((c - com) ** 2))
                  for (b, _), c in zip(bodies_and_offsets, coms))
    return PlanarSegment(name, float(mass), com, float(inertia))
