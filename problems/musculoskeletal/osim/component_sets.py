"""Force and contact-geometry sets kept in files of their own, added to an imported model the way
Moco's example3DWalking.cpp does (subject_walk_scaled_ExpressionBasedCoordinateForceSet.xml,
_ContactGeometrySet.xml and _ContactForceSet.xml added to subject_walk_scaled.osim).

- ``read_force_set(path)``: a <ForceSet> of ExpressionBasedCoordinateForce (as
  problems.musculoskeletal.expression_force.ExpressionCoordinateForce) and
  SmoothSphereHalfSpaceForce (osim.contact.OsimSmoothContact) entries.
- ``read_contact_geometry_set(path, sphere_lift)``: a <ContactGeometrySet> of ContactSphere and
  ContactHalfSpace (osim.contact.OsimContactSphere / OsimHalfSpace). ``sphere_lift`` (m) is added
  to the y coordinate of every sphere's location in its body frame: the example raises every
  geometry except the one named "floor" by 0.02 m "so that the bottom of the spheres are better
  aligned with the ground"; here the lift applies to the ContactSpheres (the same elements there).
- ``add_component_sets(osim, geometry_sets, force_sets)``: merges them into a parsed OsimModel and
  checks every reference.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.multibody import GROUND
from problems.musculoskeletal.osim.contact import parse_contact_geometry, parse_smooth_contact
from problems.musculoskeletal.osim.forces import parse_expression_force
from problems.musculoskeletal.osim.xml_file import document_element
from problems.musculoskeletal.osim.xml_reader import set_objects

MOCO_3D_SPHERE_LIFT = 0.02   # m, example3DWalking.cpp (Moco 4.5): location[1] += 0.02


@dataclass
class ForceSetFile:
    source: str
    expression_forces: list          # ExpressionCoordinateForce
    contacts: list                   # OsimSmoothContact
    ignored: list = field(default_factory=list)


@dataclass
class ContactGeometryFile:
    source: str
    spheres: dict                    # name -> OsimContactSphere
    half_spaces: dict                # name -> OsimHalfSpace


def read_force_set(path) -> ForceSetFile:
    """The supported force elements of a <ForceSet> file; ModelError naming the file and element
    for any other element type or a malformed expression."""
    set_el, rd = document_element(path, ("ForceSet",))
    result = ForceSetFile(rd.source, [], [])
    for el in set_objects(set_el):
        if el.tag not in ("ExpressionBasedCoordinateForce", "SmoothSphereHalfSpaceForce"):
            raise ModelError(f"{rd.where(el)}: unsupported force element <{el.tag}> in a force set "
                             "file (supported: ExpressionBasedCoordinateForce, "
                             "SmoothSphereHalfSpaceForce)")
        if not rd.flag(el, "appliesForce", True) or rd.flag(el, "isDisabled", False):
            result.ignored.append(f"{rd.source}: ignored disabled force {el.get('name')!r}")
        elif el.tag == "SmoothSphereHalfSpaceForce":
            result.contacts.append(parse_smooth_contact(rd, el))
        else:
            result.expression_forces.append(parse_expression_force(rd, el))
    _check_unique(rd.source, "force", [f.name for f in result.expression_forces + result.contacts])
    return result


def read_contact_geometry_set(path, sphere_lift: float = 0.0) -> ContactGeometryFile:
    """ContactSpheres and ContactHalfSpaces of a <ContactGeometrySet> file, every sphere raised by
    `sphere_lift` (m) along its body's y axis (MOCO_3D_SPHERE_LIFT reproduces Moco's example)."""
    set_el, rd = document_element(path, ("ContactGeometrySet",))
    if not np.isfinite(sphere_lift):
        raise ModelError(f"{rd.source}: sphere_lift must be finite, got {sphere_lift}")
    spheres, half_spaces = {}, {}
    elements = set_objects(set_el)
    _check_unique(rd.source, "contact geometry", [el.get("name") for el in elements])
    for el in elements:
        if el.tag not in ("ContactSphere", "ContactHalfSpace"):
            raise ModelError(f"{rd.where(el)}: unsupported contact geometry <{el.tag}> "
                             "(supported: ContactSphere, ContactHalfSpace)")
        parse_contact_geometry(rd, el, spheres, half_spaces)
    for sphere in spheres.values():
        sphere.location = sphere.location + np.array([0.0, sphere_lift, 0.0])
    return ContactGeometryFile(rd.source, spheres, half_spaces)


def add_component_sets(osim, geometry_sets=(), force_sets=()):
    """Add the contact geometry and contact forces of the files to `osim` (an OsimModel from
    parse_osim, changed in place) and return the expression forces for the model; ModelError for
    a name defined twice or a reference to a body, coordinate or geometry that does not exist."""
    for geometry in geometry_sets:
        for kind, new, existing in (("ContactSphere", geometry.spheres, osim.spheres),
                                    ("ContactHalfSpace", geometry.half_spaces, osim.half_spaces)):
            _check_new(geometry.source, kind, new, existing)
            for item in new.values():
                if item.body not in osim.bodies and item.body != GROUND:
                    raise ModelError(f"{geometry.source}: {kind} {item.name!r} is attached to "
                                     f"{item.body!r}, which is not a body of {osim.source}")
            existing.update(new)
    expression_forces = list(osim.expression_forces)
    for forces in force_sets:
        _check_new(forces.source, "force", {c.name: c for c in forces.contacts},
                   {c.name: c for c in osim.contacts})
        for contact in forces.contacts:
            _need(forces.source, contact.name, "ContactSphere", contact.sphere, osim.spheres)
            _need(forces.source, contact.name, "ContactHalfSpace", contact.half_space,
                  osim.half_spaces)
        for force in forces.expression_forces:
            _need(forces.source, force.name, "coordinate", force.coordinate, osim.coordinates)
        osim.contacts.extend(forces.contacts)
        osim.ignored.extend(forces.ignored)
        expression_forces.extend(forces.expression_forces)
    _check_unique(f"{Path(osim.source).name} and its force set files", "expression force",
                  [f.name for f in expression_forces])
    return expression_forces


def _check_unique(source, kind, names):
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ModelError(f"{source}: {kind} names defined more than once: {repeated}")


def _check_new(source, kind, new, existing):
    clash = sorted(set(new) & set(existing))
    if clash:
        raise ModelError(f"{source}: {kind} names already in the model: {clash}")


def _need(source, owner, kind, name, pool):
    if name not in pool:
        raise ModelError(f"{source}: {owner!r} refers to unknown {kind} {name!r}")
