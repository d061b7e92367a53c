"""Foot-floor contact: SmoothSphereHalfSpaceForce with its ContactSphere and ContactHalfSpace, read
from the file, placed on the planar segments, and mapped onto problems.musculoskeletal.ContactSphere
against a HalfSpace."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.contact import smooth_sphere
from problems.musculoskeletal.contact.base import HalfSpace
from problems.musculoskeletal.algebra.spatial import euler_xyz
from problems.musculoskeletal.contact.smooth_sphere import ContactSphere
from problems.musculoskeletal.multibody import GROUND
from problems.musculoskeletal.osim.frames import planar_frame
from problems.musculoskeletal.osim.joints import OsimFrame
from problems.musculoskeletal.osim.xml_reader import last_name

# SmoothSphereHalfSpaceForce properties and OpenSim's defaults (opensim-core
# SmoothSphereHalfSpaceForce::constructProperties). No default dissipation: OpenSim's 0 s/m leaves
# the Hunt-Crossley switch 2 / (3 c) undefined, so the file must set it.
_CONTACT_DEFAULTS = {"stiffness": 1.0, "dissipation": None, "static_friction": 0.0,
                     "dynamic_friction": 0.0, "viscous_friction": 0.0, "transition_velocity": 0.01,
                     "derivative_smoothing": smooth_sphere.DERIVATIVE_SMOOTHING,
                     "hertz_smoothing": smooth_sphere.HERTZ_SMOOTHING,
                     "hunt_crossley_smoothing": smooth_sphere.HUNT_CROSSLEY_SMOOTHING}


@dataclass
class OsimContactSphere:
    name: str
    body: str
    location: np.ndarray
    radius: float


@dataclass
class OsimHalfSpace:
    name: str
    body: str
    location: np.ndarray
    orientation: np.ndarray


@dataclass
class OsimSmoothContact:
    name: str
    sphere: str
    half_space: str
    parameters: dict


@dataclass
class PlacedContactSphere:
    name: str
    segment: str
    location: np.ndarray        # in the segment frame: (3,), or (2,) in a planar model (z dropped:
    #                             it cannot change the contact)
    radius: float
    plane: HalfSpace
    parameters: dict            # SmoothSphereHalfSpaceForce parameters


def parse_contact_geometry(rd, el, spheres, half_spaces):
    """Add a ContactSphere or ContactHalfSpace element to `spheres` or `half_spaces` (by name)."""
    body = last_name(rd.text(el, "socket_frame", "") or rd.text(el, "body_name"))
    location = rd.vector(el, "location", 3, (0, 0, 0))
    orientation = rd.vector(el, "orientation", 3, (0, 0, 0))
    if el.tag == "ContactSphere":
        spheres[el.get("name")] = OsimContactSphere(el.get("name"), body, location, rd.number(el, "radius"))
    elif el.tag == "ContactHalfSpace":
        half_spaces[el.get("name")] = OsimHalfSpace(el.get("name"), body, location, orientation)
    else:
        raise ModelError(f"{rd.where(el)}: unsupported contact geometry <{el.tag}>")


def parse_smooth_contact(rd, el):
    """OsimSmoothContact of a SmoothSphereHalfSpaceForce (OpenSim's defaults where absent)."""
    return OsimSmoothContact(
        el.get("name"), last_name(rd.text(el, "socket_sphere")),
        last_name(rd.text(el, "socket_half_space")),
        {k: rd.number(el, k, default) for k, default in _CONTACT_DEFAULTS.items()})


def ground_plane(source, floor: OsimHalfSpace, body_offsets):
    """HalfSpace of a ContactHalfSpace fixed to ground, in the x-y plane;
    body_offsets: OpenSim body -> (segment, Offset2D of the body frame in the segment)."""
    segment, pose = body_offsets[floor.body]
    if segment != GROUND:
        raise ModelError(f"{source}: ContactHalfSpace {floor.name!r} must be fixed to ground")
    frame = pose.compose(planar_frame(OsimFrame(floor.location, floor.orientation),
                                      f"{source}: ContactHalfSpace {floor.name!r}"))
    # OpenSim's half-space occupies x > 0 of its frame (Simbody's contact normal is its +x), so the
    # outward normal is -x of the frame
    normal = (-np.cos(frame.angle), -np.sin(frame.angle), 0.0)
    return HalfSpace((*frame.origin, 0.0), normal, floor.name)


def spatial_ground_plane(source, floor: OsimHalfSpace):
    """HalfSpace of a ContactHalfSpace fixed to ground, in 3-D: the outward normal is -x of its
    frame (body-fixed X-Y-Z orientation), as in ground_plane."""
    if floor.body != GROUND:
        raise ModelError(f"{source}: ContactHalfSpace {floor.name!r} must be fixed to ground")
    normal = tuple(float(v) for v in -euler_xyz(floor.orientation)[:, 0])
    return HalfSpace(tuple(float(v) for v in floor.location), normal, floor.name)


def model_contact(sphere: PlacedContactSphere):
    """problems.musculoskeletal.ContactSphere of a placed contact sphere."""
    foot = sphere.segment.rsplit("_", 1)[-1] if sphere.segment[-2:] in ("_r", "_l") else sphere.segment
    keys = ("stiffness", "dissipation", "static_friction", "dynamic_friction", "viscous_friction",
            "transition_velocity", "hertz_smoothing", "hunt_crossley_smoothing",
            "derivative_smoothing")
    return ContactSphere(sphere.name, sphere.segment, sphere.location, sphere.radius, foot=foot,
                         plane=sphere.plane, **{k: sphere.parameters[k] for k in keys})
