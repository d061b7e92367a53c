"""Model elements that the planar and the 3-D import build alike from the parsed descriptions:
coordinates of a joint and coordinate actuators."""
from __future__ import annotations

from problems.musculoskeletal.actuators import CoordinateActuator
from problems.musculoskeletal.joints import Coordinate


def model_coordinates(names, coordinates):
    """Coordinates (problems.musculoskeletal) of the named OsimCoordinates (`coordinates`: by name)."""
    return [Coordinate(name, coordinates[name].lower, coordinates[name].upper,
                       coordinates[name].default, coordinates[name].locked,
                       coordinates[name].rotational) for name in names]


def model_actuators(actuators):
    """CoordinateActuators of parsed OsimCoordinateActuators."""
    return [CoordinateActuator(a.name, a.coordinate, a.optimal_force, a.min_control, a.max_control)
            for a in actuators]


def driven_by(coordinate):
    """TransformAxis coordinates of an axis driven by `coordinate` (None: a constant)."""
    return () if coordinate is None else (coordinate,)
