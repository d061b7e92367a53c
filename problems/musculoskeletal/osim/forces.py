"""The model's force elements (ForceSet, ComponentSet, 4.x components): muscles,
CoordinateActuator, SmoothSphereHalfSpaceForce, CoordinateLimitForce and
ExpressionBasedCoordinateForce; anything else is an error."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.expression_force import ExpressionCoordinateForce
from problems.musculoskeletal.osim.contact import parse_contact_geometry, parse_smooth_contact
from problems.musculoskeletal.osim.muscles import CONVERTED_MUSCLES, NATIVE_MUSCLE, parse_muscle
from problems.musculoskeletal.osim.xml_reader import last_name, set_objects

_LIMIT_FORCE_NUMBERS = ("upper_stiffness", "upper_limit", "lower_stiffness", "lower_limit",
                        "damping", "transition")


@dataclass
class OsimCoordinateActuator:
    name: str
    coordinate: str
    optimal_force: float
    min_control: float
    max_control: float


@dataclass
class OsimCoordinateLimitForce:
    name: str
    coordinate: str
    parameters: dict           # OpenSim units: stiffness N*m/deg, limits and transition deg, damping N*m*s/deg


def parse_forces(rd, model_el, spheres, half_spaces, ignored):
    """(muscles, actuators, contacts, limit_forces, expression_forces) of <Model> `model_el`.

    Contact geometry listed among the components is added to `spheres` / `half_spaces`; notes on
    disabled forces and converted muscles are appended to `ignored`."""
    components = model_el.find("components")
    forces = (set_objects(model_el.find("ForceSet")) + set_objects(model_el.find("ComponentSet"))
              + ([] if components is None else [c for c in components if isinstance(c.tag, str)]))
    muscles, actuators, contacts, limit_forces, expression_forces = [], [], [], [], []
    converted = []
    for el in forces:
        if el.tag in ("ContactSphere", "ContactHalfSpace"):
            parse_contact_geometry(rd, el, spheres, half_spaces)
            continue
        if not rd.flag(el, "appliesForce", True) or rd.flag(el, "isDisabled", False):
            ignored.append(f"ignored disabled force {el.get('name')!r} ({el.tag})")
            continue
        if el.tag == NATIVE_MUSCLE or el.tag in CONVERTED_MUSCLES:
            muscles.append(parse_muscle(rd, el))
            if el.tag != NATIVE_MUSCLE:
                converted.append(el.get("name"))
        elif el.tag == "CoordinateActuator":
            actuators.append(OsimCoordinateActuator(
                el.get("name"), last_name(rd.text(el, "coordinate")),
                rd.number(el, "optimal_force", 1.0), rd.number(el, "min_control", -np.inf),
                rd.number(el, "max_control", np.inf)))
        elif el.tag == "SmoothSphereHalfSpaceForce":
            contacts.append(parse_smooth_contact(rd, el))
        elif el.tag == "CoordinateLimitForce":
            limit_forces.append(OsimCoordinateLimitForce(
                el.get("name"), last_name(rd.text(el, "coordinate")),
                {k: rd.number(el, k) for k in _LIMIT_FORCE_NUMBERS}))
        elif el.tag == "ExpressionBasedCoordinateForce":
            expression_forces.append(parse_expression_force(rd, el))
        else:
            raise ModelError(f"{rd.where(el)}: unsupported force element <{el.tag}>")
    if converted:
        kinds = ", ".join(sorted({m.kind for m in muscles if m.kind != NATIVE_MUSCLE}))
        ignored.append(f"converted {len(converted)} muscles ({kinds}) to {NATIVE_MUSCLE}: parameters "
                       "and paths kept, force curves of De Groote et al. (2016)")
    return muscles, actuators, contacts, limit_forces, expression_forces


def parse_expression_force(rd, el) -> ExpressionCoordinateForce:
    """An <ExpressionBasedCoordinateForce> (the expression checked by its parser)."""
    # OpenSim's default expression is "0.0" (ExpressionBasedCoordinateForce::constructProperties)
    try:
        return ExpressionCoordinateForce(el.get("name"), last_name(rd.text(el, "coordinate")),
                                         rd.text(el, "expression", "0.0"))
    except ModelError as err:
        raise ModelError(f"{rd.where(el)}: {err}") from None
