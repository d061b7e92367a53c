"""The model's ConstraintSet: CoordinateCouplerConstraint with one independent coordinate, which
the model eliminates by substitution (dependent = scale_factor * f(independent), opensim-core
CoordinateCouplerConstraint); any other enforced constraint is a ModelError."""
from __future__ import annotations

from dataclasses import dataclass

from problems.errors import ModelError
from problems.musculoskeletal.osim.functions import parse_function
from problems.musculoskeletal.osim.xml_reader import last_name, set_objects
from problems.musculoskeletal.splines import MultiplierFunction


@dataclass
class OsimCoupler:
    name: str
    dependent: str
    independent: str
    function: object           # dependent = function(independent), scale factor included


def parse_constraints(rd, constraint_set, coordinates, ignored):
    """OsimCouplers of a <ConstraintSet>; disabled constraints are noted in `ignored`."""
    couplers = []
    for el in set_objects(constraint_set):
        if not rd.flag(el, "isEnforced", True) or rd.flag(el, "isDisabled", False):
            ignored.append(f"ignored constraint {el.get('name')!r} ({el.tag}, not enforced)")
            continue
        if el.tag != "CoordinateCouplerConstraint":
            raise ModelError(f"{rd.where(el)}: unsupported constraint (supported: "
                             "CoordinateCouplerConstraint)")
        independent = [last_name(n) for n in rd.text(el, "independent_coordinate_names").split()]
        if len(independent) != 1:
            raise ModelError(f"{rd.where(el)}: {len(independent)} independent coordinates "
                             f"{independent}; one is supported (eliminated by substitution)")
        dependent = last_name(rd.text(el, "dependent_coordinate_name"))
        for name in (dependent, independent[0]):
            if name not in coordinates:
                raise ModelError(f"{rd.where(el)}: unknown coordinate {name!r}")
        holder = el.find("coupled_coordinates_function")
        if holder is None:
            raise ModelError(f"{rd.where(el)} has no <coupled_coordinates_function>")
        function = parse_function(rd, holder, f"constraint {el.get('name')!r}")
        scale = rd.number(el, "scale_factor", 1.0)
        couplers.append(OsimCoupler(el.get("name"), dependent, independent[0],
                                    function if scale == 1.0 else MultiplierFunction(function, scale)))
    return couplers
