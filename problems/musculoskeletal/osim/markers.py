"""A model's MarkerSet (in an .osim file or a MarkerSet file of its own) as plain descriptions, for
forward-kinematics checks against measured marker trajectories (.trc)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.multibody import GROUND
from problems.musculoskeletal.osim.xml_file import document_element
from problems.musculoskeletal.osim.xml_reader import last_name, set_objects


@dataclass(frozen=True)
class OsimMarker:
    name: str
    body: str              # OpenSim body (or ground) the marker is fixed to
    location: np.ndarray   # (3,) in the body frame, m
    fixed: bool            # OpenSim's flag for the marker-placement step of scaling


def parse_markers(rd, marker_set_el) -> dict:
    """{name: OsimMarker} of a <MarkerSet>; the body is the last name of <socket_parent_frame>
    (4.x, e.g. '/bodyset/pelvis') or <body> (3.x)."""
    markers = {}
    for el in set_objects(marker_set_el):
        if el.tag != "Marker":
            raise ModelError(f"{rd.where(el)}: expected <Marker> in the MarkerSet")
        name = el.get("name")
        if not name or name in markers:
            raise ModelError(f"{rd.where(el)}: marker names must be unique and non-empty")
        frame = rd.text(el, "socket_parent_frame", "") or rd.text(el, "body")
        markers[name] = OsimMarker(name, last_name(frame), rd.vector(el, "location", 3, (0, 0, 0)),
                                   rd.flag(el, "fixed", False))
    return markers


def read_markers(path) -> dict:
    """{name: OsimMarker} of the MarkerSet in an .osim model or a MarkerSet file."""
    element, rd = document_element(path, ("Model", "MarkerSet"))
    marker_set = element if element.tag == "MarkerSet" else element.find("MarkerSet")
    if marker_set is None:
        raise ModelError(f"{rd.source}: the model has no <MarkerSet>")
    return parse_markers(rd, marker_set)


def check_marker_bodies(markers: dict, bodies, source: str):
    """ModelError naming the markers whose body is not one of `bodies` (ground is always known);
    a marker on an offset frame (e.g. '/bodyset/femur_r/offset') is reported here too."""
    unknown = {m.name: m.body for m in markers.values() if m.body not in bodies and m.body != GROUND}
    if unknown:
        raise ModelError(f"{source}: markers on unknown bodies: {unknown}")


def model_markers(path) -> dict:
    """{name: OsimMarker} of the MarkerSet of an .osim model ({} when it has none)."""
    element, rd = document_element(path, ("Model",))
    marker_set = element.find("MarkerSet")
    return {} if marker_set is None else parse_markers(rd, marker_set)
