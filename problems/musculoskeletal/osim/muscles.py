"""Muscles: DeGrooteFregly2016Muscle (and the muscle types Moco converts to it) read from the file
and mapped onto problems.musculoskeletal.Muscle."""
from __future__ import annotations

from dataclasses import dataclass, field

from problems.errors import ModelError
from problems.musculoskeletal.muscles.degroote2016 import (TENDON_STRAIN, Muscle,
                                                           tendon_stiffness_from_strain)
from problems.musculoskeletal.osim.paths import parse_geometry_path

NATIVE_MUSCLE = "DeGrooteFregly2016Muscle"
CONVERTED_MUSCLES = ("Millard2012EquilibriumMuscle", "Millard2012AccelerationMuscle",
                     "Thelen2003Muscle", "RigidTendonMuscle")
_REQUIRED_NUMBERS = ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length")
_MUSCLE_NUMBERS = _REQUIRED_NUMBERS + (
    "pennation_angle_at_optimal", "max_contraction_velocity", "activation_time_constant",
    "deactivation_time_constant", "tendon_strain_at_one_norm_force", "fiber_damping",
    "active_force_width_scale", "activation_dynamics_smoothing")
# OpenSim's DeGrooteFregly2016Muscle default activation_dynamics_smoothing: 0.1, "the model's
# original value" (De Groote et al. 2016; OpenSim CHANGELOG), used when the file has none.
OPENSIM_ACTIVATION_SMOOTHING = 0.1


@dataclass
class OsimMuscle:
    name: str
    kind: str
    parameters: dict
    path: list
    wraps: list = field(default_factory=list)     # names of the wrap objects of its path


def parse_muscle(rd, el):
    """OsimMuscle of a muscle element: the numbers and flags it sets, and its path."""
    path, wraps = parse_geometry_path(rd, el)
    parameters = {}
    for key in _MUSCLE_NUMBERS:
        if key in _REQUIRED_NUMBERS or el.find(key) is not None:
            parameters[key] = rd.number(el, key)
    parameters["ignore_passive_fiber_force"] = rd.flag(el, "ignore_passive_fiber_force", False)
    return OsimMuscle(el.get("name"), el.tag, parameters, path, wraps)


def model_muscle(source, muscle: OsimMuscle, path):
    """problems.musculoskeletal.Muscle of a parsed muscle and its path (a paths.Path)."""
    p = muscle.parameters
    where = f"{source}: muscle {muscle.name!r}"
    if p.get("active_force_width_scale", 1.0) != 1.0:
        raise ModelError(f"{where}: active_force_width_scale {p['active_force_width_scale']} != 1 "
                         "is not supported")
    if p["ignore_passive_fiber_force"]:
        raise ModelError(f"{where}: ignore_passive_fiber_force=true is not supported")
    optional = {"pennation_angle": "pennation_angle_at_optimal",
                "max_contraction_velocity": "max_contraction_velocity",
                "activation_time_constant": "activation_time_constant",
                "deactivation_time_constant": "deactivation_time_constant",
                "fiber_damping": "fiber_damping"}
    kwargs = {ours: p[theirs] for ours, theirs in optional.items() if theirs in p}
    kwargs["activation_smoothing"] = p.get("activation_dynamics_smoothing",
                                           OPENSIM_ACTIVATION_SMOOTHING)
    if muscle.kind == NATIVE_MUSCLE:
        kwargs["tendon_stiffness"] = tendon_stiffness_from_strain(
            p.get("tendon_strain_at_one_norm_force", TENDON_STRAIN))
    else:
        kwargs.pop("fiber_damping", None)
    try:
        return Muscle(muscle.name, p["max_isometric_force"], p["optimal_fiber_length"],
                      p["tendon_slack_length"], path=path, **kwargs)
    except ModelError as error:                     # name the file and the element
        raise ModelError(f"{where}: {error}") from None
