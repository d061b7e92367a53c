"""Muscle geometry paths: GeometryPath with PathPoint, ConditionalPathPoint and MovingPathPoint,
read from the file, placed on the planar segments (or, in 3-D, on their own bodies), and mapped
onto problems.musculoskeletal.paths."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.osim.frames import Offset2D
from problems.musculoskeletal.osim.functions import parse_function
from problems.musculoskeletal.osim.xml_reader import last_name, set_objects
from problems.musculoskeletal.paths.points import ConditionalPathPoint, MovingPathPoint, PathPoint


@dataclass
class OsimPathPoint:
    name: str
    body: str
    location: np.ndarray                       # (3,)
    condition: tuple | None = None             # (coordinate, lower, upper): active inside the range
    moving: dict = field(default_factory=dict)  # axis index -> (coordinate, function)


@dataclass
class PlacedPathPoint:
    """A muscle path point: its OpenSim body's location (3,), moving axes {axis: (coordinate,
    function)}, optional activity range (coordinate, lower, upper), and where that body sits in its
    segment (planar reduction: a merged body's offset and world z; 3-D: the body itself)."""
    name: str
    segment: str
    location: np.ndarray                   # (3,) in the OpenSim body frame
    z: float                               # world z of the OpenSim body frame
    offset: Offset2D                       # OpenSim body frame in the segment frame
    moving: dict = field(default_factory=dict)
    condition: tuple | None = None


def parse_geometry_path(rd, muscle_el):
    """(OsimPathPoints, names of the wrap objects) of a muscle's <GeometryPath> (at least two
    points)."""
    geometry = muscle_el.find("GeometryPath")
    if geometry is None:
        raise ModelError(f"{rd.where(muscle_el)} has no <GeometryPath>")
    wraps = [last_name(rd.text(w, "wrap_object", "") or rd.text(w, "socket_wrap_object", "")
                       or w.get("name", "?"))
             for w in set_objects(geometry.find("PathWrapSet"))]
    path = [_parse_path_point(rd, p) for p in set_objects(geometry.find("PathPointSet"))]
    if len(path) < 2:
        raise ModelError(f"{rd.where(muscle_el)}: a path needs at least 2 points, found {len(path)}")
    return path, wraps


def _parse_path_point(rd, el):
    body = last_name(rd.text(el, "socket_parent_frame", "") or rd.text(el, "body"))
    point = OsimPathPoint(el.get("name"), body, rd.vector(el, "location", 3, (0, 0, 0)))
    if el.tag == "ConditionalPathPoint":
        coordinate = rd.text(el, "socket_coordinate", "") or rd.text(el, "coordinate")
        lower, upper = rd.vector(el, "range", 2)
        point.condition = (last_name(coordinate), lower, upper)
    elif el.tag == "MovingPathPoint":
        for i, axis in enumerate("xyz"):
            holder = el.find(f"{axis}_location")
            if holder is None:
                continue
            coordinate = (rd.text(el, f"socket_{axis}_coordinate", "")
                          or rd.text(el, f"{axis}_coordinate"))
            point.moving[i] = (last_name(coordinate),
                               parse_function(rd, holder,
                                              f"MovingPathPoint {el.get('name')!r} {axis}_location"))
    elif el.tag != "PathPoint":
        raise ModelError(f"{rd.where(el)}: unsupported path point type <{el.tag}>")
    return point


def model_point(where, point: PlacedPathPoint):
    """The problems.musculoskeletal.paths point of a placed path point; where: the muscle.
    Its z is the world z of the OpenSim body frame plus its own (constant in a planar model; 0
    plus its own in 3-D, where the body is the segment)."""
    offset = point.offset
    location = np.append(offset.apply(point.location[:2]), point.z + float(point.location[2]))
    if point.condition is not None:
        coordinate, lower, upper = point.condition
        return ConditionalPathPoint(point.segment, location, coordinate, (lower, upper))
    if not point.moving:
        return PathPoint(point.segment, location)
    if offset.angle != 0.0 and ({0, 1} & set(point.moving)):
        raise ModelError(f"{where}: MovingPathPoint {point.name!r} on a body welded at an angle "
                         "to its segment is not supported")
    kwargs = {}
    for axis, (coordinate, function) in point.moving.items():
        shift = offset.origin[axis] if axis < 2 else point.z
        name = "xyz"[axis]
        kwargs[name] = function if shift == 0.0 else (lambda v, f=function, c=shift: c + f(v))
        kwargs[f"{name}_coordinate"] = coordinate
    return MovingPathPoint(point.segment, location, **kwargs)


def body_point(point: OsimPathPoint):
    """A path point on its own body, as the 3-D import keeps every body as a segment."""
    return PlacedPathPoint(point.name, point.body, np.asarray(point.location, float), 0.0,
                           Offset2D(), dict(point.moving), point.condition)
