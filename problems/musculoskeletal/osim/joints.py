"""OpenSim joints and their coordinates, as in the file: PinJoint, SliderJoint, PlanarJoint,
UniversalJoint, GimbalJoint, FreeJoint, WeldJoint and CustomJoint (SpatialTransform axes driven
by functions of one coordinate), each as its SpatialTransform axes, in the
3.x layout (joint inside the child body, location_in_parent) and the 4.x one (JointSet, socket
frames, PhysicalOffsetFrame)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.osim.functions import axis_function, parse_function_element, unscaled
from problems.musculoskeletal.osim.xml_reader import last_name, set_objects
from problems.musculoskeletal.splines import Constant, LinearFunction

_Z, _X, _Y = np.array([0.0, 0, 1]), np.array([1.0, 0, 0]), np.array([0.0, 1, 0])
_OPENSIM_DEFAULT_RANGE = (-10.0, 10.0)     # OpenSim Coordinate::constructProperties default <range>
# The joints with fixed axes, per coordinate in OpenSim's order: (motion, axis in the joint's parent
# frame). Simbody's mobilizers (Pin: z; Slider: x; Universal: x then the new y; Gimbal and Free:
# body-fixed X-Y-Z after translations along the parent axes; Planar: z, then x, y translations).
_FIXED_AXES = {
    "PinJoint": [("rotation", _Z)],
    "SliderJoint": [("translation", _X)],
    "PlanarJoint": [("rotation", _Z), ("translation", _X), ("translation", _Y)],
    "UniversalJoint": [("rotation", _X), ("rotation", _Y)],
    "GimbalJoint": [("rotation", _X), ("rotation", _Y), ("rotation", _Z)],
    "FreeJoint": [("rotation", _X), ("rotation", _Y), ("rotation", _Z),
                  ("translation", _X), ("translation", _Y), ("translation", _Z)],
    "WeldJoint": [],
}


@dataclass
class OsimCoordinate:
    name: str
    lower: float
    upper: float
    default: float
    locked: bool
    rotational: bool = True


@dataclass
class OsimAxis:
    """One SpatialTransform axis: rotation about / translation along `axis` by function(coordinate)."""
    kind: str                  # "rotation" or "translation"
    axis: np.ndarray           # (3,) unit vector in the joint's parent frame
    coordinate: str | None     # None: the function is a constant
    function: object


@dataclass
class OsimFrame:
    location: np.ndarray       # (3,)
    orientation: np.ndarray    # (3,) body-fixed X-Y-Z Euler angles


@dataclass
class OsimJoint:
    name: str
    kind: str
    parent: str
    child: str
    parent_frame: OsimFrame    # joint frame in the parent body
    child_frame: OsimFrame     # joint frame in the child body
    coordinates: list
    axes: list                 # OsimAxis, rotations first, in file order


def parse_joint(rd, el, legacy_child=None):
    """OsimJoint of a joint element; legacy_child: the 3.x body that holds the joint."""
    name = el.get("name")
    if rd.flag(el, "reverse", False):
        raise ModelError(f"{rd.where(el)}: reversed joints are not supported")
    if legacy_child is not None:
        parent, child = rd.text(el, "parent_body"), legacy_child
        parent_frame = OsimFrame(rd.vector(el, "location_in_parent", 3, (0, 0, 0)),
                                 rd.vector(el, "orientation_in_parent", 3, (0, 0, 0)))
        child_frame = OsimFrame(rd.vector(el, "location", 3, (0, 0, 0)),
                                rd.vector(el, "orientation", 3, (0, 0, 0)))
        coord_els = set_objects(el.find("CoordinateSet"))
    else:
        parent, parent_frame = _socket_frame(rd, el, "socket_parent_frame")
        child, child_frame = _socket_frame(rd, el, "socket_child_frame")
        holder = el.find("coordinates")
        coord_els = [] if holder is None else [c for c in holder if c.tag == "Coordinate"]
    coords = [_parse_coordinate(rd, c, name) for c in coord_els]
    names = [c.name for c in coords]
    kind = el.tag
    if kind == "CustomJoint":
        axes = _parse_spatial_transform(rd, el, names)
        for coord in coords:
            coord.rotational = any(a.kind == "rotation" and a.coordinate == coord.name for a in axes)
    elif kind in _FIXED_AXES:
        layout = _FIXED_AXES[kind]
        _expect_coordinates(rd, el, names, len(layout))
        linear = LinearFunction(1.0, 0.0)
        axes = [OsimAxis(motion, axis, names[k], linear) for k, (motion, axis) in enumerate(layout)]
        axes.sort(key=lambda a: a.kind != "rotation")          # rotations first, as CustomJoint
        for coord, (motion, _) in zip(coords, layout):
            coord.rotational = motion == "rotation"
    else:
        raise ModelError(f"{rd.where(el)}: unsupported joint type <{kind}> (supported: "
                         f"{', '.join(list(_FIXED_AXES) + ['CustomJoint'])})")
    return OsimJoint(name, kind, last_name(parent), last_name(child), parent_frame, child_frame,
                     coords, axes)


def _parse_coordinate(rd, el, joint_name):
    if rd.flag(el, "prescribed", False):
        raise ModelError(f"{rd.where(el)} in joint {joint_name!r}: prescribed coordinates are not supported")
    lower, upper = rd.vector(el, "range", 2, _OPENSIM_DEFAULT_RANGE)
    if lower > upper:
        raise ModelError(f"{rd.where(el)}: range lower {lower} > upper {upper}")
    return OsimCoordinate(el.get("name"), lower, upper, rd.number(el, "default_value", 0.0),
                          rd.flag(el, "locked", False),
                          rd.text(el, "motion_type", "rotational") != "translational")


def _expect_coordinates(rd, el, names, n):
    if len(names) != n:
        raise ModelError(f"{rd.where(el)}: expected {n} coordinates, found {names}")


def _socket_frame(rd, joint_el, socket):
    """(body name, joint frame in that body) of a 4.x joint socket."""
    target = last_name(rd.text(joint_el, socket))
    frames = joint_el.find("frames")
    for frame in ([] if frames is None else frames):
        if frame.get("name") == target:
            if frame.tag != "PhysicalOffsetFrame":
                raise ModelError(f"{rd.where(frame)}: unsupported frame type")
            return (last_name(rd.text(frame, "socket_parent")),
                    OsimFrame(rd.vector(frame, "translation", 3, (0, 0, 0)),
                              rd.vector(frame, "orientation", 3, (0, 0, 0))))
    return target, OsimFrame(np.zeros(3), np.zeros(3))


def _parse_spatial_transform(rd, el, coordinate_names):
    transform = el.find("SpatialTransform")
    if transform is None:
        raise ModelError(f"{rd.where(el)} has no <SpatialTransform>")
    axes = []
    for axis_el in transform.findall("TransformAxis"):
        what = f"joint {el.get('name')!r} {axis_el.get('name')}"
        coords = rd.text(axis_el, "coordinates", " ").split()
        if len(coords) > 1:
            raise ModelError(f"{rd.source}: {what} is driven by {coords}; one coordinate at most is supported")
        coordinate = coords[0] if coords else None
        if coordinate is not None and coordinate not in coordinate_names:
            raise ModelError(f"{rd.source}: {what} refers to {coordinate!r}, not a coordinate of the joint")
        element = axis_function(rd, axis_el, what)
        if element is None:
            if coordinate is not None:
                raise ModelError(f"{rd.source}: {what} has a coordinate but no <function>")
            function = Constant(0.0)
        else:
            function = parse_function_element(rd, element, what)
        if coordinate is None and not isinstance(unscaled(function), Constant):
            raise ModelError(f"{rd.source}: {what} has a non-constant function but no coordinate")
        kind = "rotation" if axis_el.get("name", "").startswith("rotation") else "translation"
        axis = rd.vector(axis_el, "axis", 3)
        norm = np.linalg.norm(axis)
        if norm == 0:
            raise ModelError(f"{rd.source}: {what} has a zero axis")
        axes.append(OsimAxis(kind, axis / norm, coordinate, function))
    return axes
