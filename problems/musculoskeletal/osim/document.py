"""``parse_osim``: an .osim file (format 3.x or 4.x) as plain Python descriptions, numbers as in
the file; unsupported content raises ModelError, ignorable content is noted in ``ignored``."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.multibody import GROUND
from problems.musculoskeletal.osim.bodies import parse_body
from problems.musculoskeletal.osim.constraints import parse_constraints
from problems.musculoskeletal.osim.contact import parse_contact_geometry
from problems.musculoskeletal.osim.forces import parse_forces
from problems.musculoskeletal.osim.joints import parse_joint
from problems.musculoskeletal.osim.xml_reader import Reader, set_objects

_DISPLAY_GEOMETRY = ("Mesh", "DisplayGeometry", "Brick", "Cylinder", "Sphere", "Ellipsoid", "Cone",
                     "FrameGeometry")
# Sets and elements that cannot change the dynamics (only reported when non-empty).
_IGNORABLE = {"MarkerSet": "markers", "ControllerSet": "controllers", "ProbeSet": "probes",
              "credits": None, "publications": None,
              "length_units": None, "force_units": None, "defaults": None, "Ground": None,
              "assembly_accuracy": None, "validated_constraints": None}
# <Model> children read by parse_osim itself
_READ = ("BodySet", "JointSet", "ForceSet", "components", "ComponentSet", "ConstraintSet",
         "ContactGeometrySet", "gravity")


@dataclass
class OsimModel:
    name: str
    source: str
    gravity: np.ndarray
    bodies: dict
    joints: list
    coordinates: dict          # name -> OsimCoordinate, in joint order
    muscles: list
    actuators: list
    spheres: dict
    half_spaces: dict
    contacts: list
    limit_forces: list
    ignored: list              # human-readable notes on what was ignored and why
    couplers: list = field(default_factory=list)       # OsimCoupler
    wrap_objects: dict = field(default_factory=dict)   # body -> names of its wrap objects


def parse_osim(path) -> OsimModel:
    """Read an .osim file into plain descriptions; raises ModelError for unsupported content."""
    path = Path(path)
    model_el = _model_element(path)
    rd = Reader(path.name)
    bodies, joints, coordinates, wrap_objects = _bodies_and_joints(rd, model_el)
    spheres, half_spaces, ignored = {}, {}, []
    couplers = parse_constraints(rd, model_el.find("ConstraintSet"), coordinates, ignored)
    for geom in set_objects(model_el.find("ContactGeometrySet")):
        parse_contact_geometry(rd, geom, spheres, half_spaces)
    muscles, actuators, contacts, limit_forces = parse_forces(rd, model_el, spheres, half_spaces,
                                                              ignored)
    ignored += _ignored_elements(model_el)
    gravity = rd.vector(model_el, "gravity", 3, default=(0.0, -9.80665, 0.0))
    _check_joint_bodies(path.name, bodies, joints)
    _check_references(path.name, bodies, coordinates, muscles, actuators, spheres, half_spaces,
                      contacts, limit_forces)
    return OsimModel(model_el.get("name", path.stem), str(path), gravity, bodies, joints, coordinates,
                     muscles, actuators, spheres, half_spaces, contacts, limit_forces, ignored,
                     couplers, wrap_objects)


def _model_element(path):
    """The <Model> element of an .osim file."""
    if not path.is_file():
        raise ModelError(f"osim file not found: {path}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ModelError(f"{path}: not valid XML ({err})") from None
    model_el = root.find("Model") if root.tag == "OpenSimDocument" else root
    if model_el is None or model_el.tag != "Model":
        raise ModelError(f"{path}: expected <OpenSimDocument><Model>, got <{root.tag}>")
    return model_el


def _bodies_and_joints(rd, model_el):
    """(bodies by name, joints with coordinate names, coordinates by name in joint order,
    wrap object names by body)."""
    bodies, joints, wrap_objects = {}, [], {}
    for body_el in set_objects(model_el.find("BodySet")):
        if body_el.tag != "Body":
            raise ModelError(f"{rd.where(body_el)}: unsupported body type")
        if body_el.get("name") == GROUND:
            continue
        bodies[body_el.get("name")] = parse_body(rd, body_el)
        wraps = set_objects(body_el.find("WrapObjectSet"))
        if wraps:
            wrap_objects[body_el.get("name")] = [w.get("name") for w in wraps]
        legacy_joint = body_el.find("Joint")
        if legacy_joint is not None:
            joints += [parse_joint(rd, j, legacy_child=body_el.get("name"))
                       for j in legacy_joint if isinstance(j.tag, str)]
    joints += [parse_joint(rd, j) for j in set_objects(model_el.find("JointSet"))]
    coordinates = {}
    for joint in joints:
        for coord in joint.coordinates:
            if coord.name in coordinates:
                raise ModelError(f"{rd.source}: coordinate {coord.name!r} is defined twice")
            coordinates[coord.name] = coord
    for joint in joints:
        joint.coordinates = [c.name for c in joint.coordinates]
    return bodies, joints, coordinates, wrap_objects


def _ignored_elements(model_el):
    """Notes on the <Model> children and display geometry that cannot change the dynamics."""
    notes = []
    for el in model_el:
        if not isinstance(el.tag, str) or el.tag in _READ:
            continue
        if el.tag in _IGNORABLE:
            if _IGNORABLE[el.tag] and set_objects(el):
                notes.append(f"ignored {len(set_objects(el))} {_IGNORABLE[el.tag]} (no effect on dynamics)")
            continue
        notes.append(f"ignored <{el.tag}> (not read)")
    geometry = sum(1 for tag in _DISPLAY_GEOMETRY for _ in model_el.iter(tag))
    if geometry:
        notes.append(f"ignored {geometry} display geometry elements (no effect on dynamics)")
    return notes


def _check_joint_bodies(source, bodies, joints):
    """ModelError naming the joint and the name when a joint's parent or child is neither a body
    nor one of the joint's offset frames (those resolve to their bodies)."""
    known = set(bodies) | {GROUND}
    for joint in joints:
        for role in ("parent", "child"):
            if getattr(joint, role) not in known:
                raise ModelError(f"{source}: joint {joint.name!r} {role} refers to unknown body or "
                                 f"frame {getattr(joint, role)!r}")


def _check_references(source, bodies, coordinates, muscles, actuators, spheres, half_spaces,
                      contacts, limit_forces):
    known = set(bodies) | {GROUND}

    def need(kind, name, pool, where):
        if name not in pool:
            raise ModelError(f"{source}: {where} refers to unknown {kind} {name!r}")

    for m in muscles:
        for p in m.path:
            need("body", p.body, known, f"muscle {m.name!r} point {p.name!r}")
            if p.condition:
                need("coordinate", p.condition[0], coordinates, f"muscle {m.name!r} point {p.name!r}")
            for coordinate, _ in p.moving.values():
                need("coordinate", coordinate, coordinates, f"muscle {m.name!r} point {p.name!r}")
    for a in actuators:
        need("coordinate", a.coordinate, coordinates, f"actuator {a.name!r}")
    for f in limit_forces:
        need("coordinate", f.coordinate, coordinates, f"CoordinateLimitForce {f.name!r}")
    for s in list(spheres.values()) + list(half_spaces.values()):
        need("body", s.body, known, f"contact geometry {s.name!r}")
    for c in contacts:
        need("ContactSphere", c.sphere, spheres, f"contact force {c.name!r}")
        need("ContactHalfSpace", c.half_space, half_spaces, f"contact force {c.name!r}")
