"""Write a model as an OpenSim 4.x ``.osim`` file that the OpenSim GUI opens and
:func:`~problems.musculoskeletal.osim.load_osim` reads back with the same dynamics (planar models
with the default ``dimension=2``, 3-D ones with ``dimension=3``).

``write_osim(model, path)`` writes: every segment as a Body (mass, COM, inertia; a planar
segment's single moment I_zz also as I_xx and I_yy, which keeps the inertia physical and cannot
change motion in the x-y plane); every WeldJoint as a WeldJoint and every other joint as a
CustomJoint whose SpatialTransform has the joint's translations (translation1..3, along the
parent offset frame's axes) and rotations (rotation1..3, body-fixed), each a Constant,
LinearFunction or one of the model's spline functions of one coordinate, the unused axes
Constant 0 about the remaining unit axes; the offsets as PhysicalOffsetFrames; coordinate
couplers as CoordinateCouplerConstraints; muscles as DeGrooteFregly2016Muscle (min_control: the
minimum activation) with their PathPoint, ConditionalPathPoint and MovingPathPoint paths or their
FunctionBasedPath (MultivariatePolynomialFunction, OpenSim 4.5); contact spheres as
SmoothSphereHalfSpaceForce against a ContactHalfSpace on ground; PassiveJoint elements (and
imported expression forces) as ExpressionBasedCoordinateForce; coordinate actuators as
CoordinateActuator; markers as a MarkerSet. Anything else (transform axes of several
coordinates, other path or function types, other passive elements) raises ModelError naming the
element.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import casadi as ca
import numpy as np

from collocation.files import write_atomic
from problems.errors import ModelError
from problems.musculoskeletal.algebra.geometry import Rotation
from problems.musculoskeletal.expression_force import ExpressionCoordinateForce
from problems.musculoskeletal.function_based_path import FunctionBasedPath, MultivariatePolynomial
from problems.musculoskeletal.joints import CustomJoint, WeldJoint
from problems.musculoskeletal.muscles.degroote2016 import TENDON_C1, TENDON_C3
from problems.musculoskeletal.passive.joint_limits import PassiveJoint
from problems.musculoskeletal.paths.points import ConditionalPathPoint, MovingPathPoint
from problems.musculoskeletal.splines import (Constant, LinearFunction, MultiplierFunction,
                                              PolynomialFunction, SimmSpline)

VERSION = "40000"
_UNIT_AXES = np.eye(3)


def _numbers(values) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _sub(parent, tag, text=None, **attributes):
    element = ET.SubElement(parent, tag, attributes)
    if text is not None:
        element.text = text if isinstance(text, str) else _numbers(text)
    return element


def _set(root, tag: str):
    """The <objects> of a new <tag name="tag in lower case"> (OpenSim's component sets)."""
    return _sub(_sub(root, tag, name=tag.lower()), "objects")


def _padded(values) -> np.ndarray:
    values = np.ravel(np.asarray(values, dtype=float))
    return np.append(values, np.zeros(3 - values.size))


def write_osim(model, path, control_bounds: dict | None = None) -> Path:
    """Write `model` to `path` (atomically). `control_bounds`: muscle -> (min, max) excitation
    (default: its minimum activation..1), e.g. a paralysed muscle's fixed excitation."""
    document = ET.Element("OpenSimDocument", Version=VERSION)
    root = _sub(document, "Model", name=model.name)
    _sub(root, "gravity", (0.0, -float(model.gravity), 0.0))
    _sub(root, "credits", f"written by problems.musculoskeletal.osim.writer from the model {model.name!r}")
    bodies = _set(root, "BodySet")
    for segment in model.segments.values() if isinstance(model.segments, dict) else model.segments:
        _body(bodies, segment)
    joints = _set(root, "JointSet")
    joint_of = {}
    for joint in model.joints:
        _joint(joints, joint)
        joint_of.update({c: joint.name for c in joint.coordinate_names})
    _couplers(root, model.couplers.values())
    forces = _set(root, "ForceSet")
    for muscle in model.muscles:
        bounds = (control_bounds or {}).get(muscle.name, (muscle.min_activation, 1.0))
        _muscle(forces, muscle, joint_of, bounds)
    for element in model.passive:
        _passive(forces, element)
    for actuator in model.actuators:
        holder = _sub(forces, "CoordinateActuator", name=actuator.name)
        _sub(holder, "coordinate", actuator.coordinate)          # a name, not a path (OpenSim 4)
        _sub(holder, "optimal_force", [actuator.optimal_force])
        _sub(holder, "min_control", [actuator.min_control])
        _sub(holder, "max_control", [actuator.max_control])
    _markers(root, model.markers)
    _contacts(root, forces, model.contacts)
    ET.indent(document, space="  ")
    text = '<?xml version="1.0" encoding="UTF-8" ?>\n' + ET.tostring(document, encoding="unicode") + "\n"
    return write_atomic(path, text)


def _body(parent, segment) -> None:
    body = _sub(parent, "Body", name=segment.name)
    _sub(body, "mass", [segment.mass])
    _sub(body, "mass_center", _padded(segment.com))
    if np.ndim(segment.inertia) == 0:
        inertia = [segment.inertia] * 3 + [0.0] * 3
    else:
        m = np.asarray(segment.inertia)
        inertia = [m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2]]
    _sub(body, "inertia", inertia)


def _frame_path(segment: str) -> str:
    return "/ground" if segment == "ground" else f"/bodyset/{segment}"


def _joint(parent, joint) -> None:
    element = _sub(parent, "WeldJoint" if isinstance(joint, WeldJoint) else "CustomJoint", name=joint.name)
    _sub(element, "socket_parent_frame", f"{joint.parent}_offset")
    _sub(element, "socket_child_frame", f"{joint.child}_offset")
    coordinates = _sub(element, "coordinates")
    for c in joint.coordinates:
        coordinate = _sub(coordinates, "Coordinate", name=c.name)
        _sub(coordinate, "default_value", [c.default])
        _sub(coordinate, "range", (c.lower, c.upper))
        _sub(coordinate, "clamped", "true")
        _sub(coordinate, "locked", "true" if c.locked else "false")
    frames = _sub(element, "frames")
    for segment, offset in ((joint.parent, joint.parent_offset), (joint.child, joint.child_offset)):
        frame = _sub(frames, "PhysicalOffsetFrame", name=f"{segment}_offset")
        _sub(frame, "socket_parent", _frame_path(segment))
        _sub(frame, "translation", offset.location)
        _sub(frame, "orientation", offset.orientation)
    if isinstance(joint, WeldJoint):
        return
    transform = _sub(element, "SpatialTransform")
    rotations, translations = _transform_axes(joint)
    for kind, axes in (("rotation", rotations), ("translation", translations)):
        for k, (axis, coordinate, function) in enumerate(_completed(axes), start=1):
            holder = _sub(transform, "TransformAxis", name=f"{kind}{k}")
            _sub(holder, "coordinates", coordinate or "")
            _sub(holder, "axis", axis)
            _function(_sub(holder, "function"), function)


def _couplers(root, couplers) -> None:
    """CoordinateCouplerConstraints: dependent = function(independent), scale factor 1."""
    if not couplers:
        return
    constraints = _set(root, "ConstraintSet")
    for coupler in couplers:
        element = _sub(constraints, "CoordinateCouplerConstraint", name=coupler.name)
        _sub(element, "isEnforced", "true")
        _function(_sub(element, "coupled_coordinates_function"), coupler.function)
        _sub(element, "independent_coordinate_names", coupler.independent)
        _sub(element, "dependent_coordinate_name", coupler.dependent)
        _sub(element, "scale_factor", [1.0])


def _transform_axes(joint):
    """([(axis, coordinate or None, function)] rotations, translations) of a joint."""
    if isinstance(joint, CustomJoint):
        def axes(items):
            if any(len(a.coordinates) > 1 for a in items):
                raise ModelError(f"joint {joint.name!r}: a transform axis of several coordinates is not written")
            return [(np.asarray(a.axis, float), a.coordinates[0] if a.coordinates else None, a.function)
                    for a in items]
        return axes(joint.rotations), axes(joint.translations)
    q = ca.SX.sym("q", len(joint.coordinates))
    rotations, translations = [], []
    for motion in joint.motion(q):
        rotating = isinstance(motion, Rotation)
        if not rotating and rotations:
            raise ModelError(f"joint {joint.name!r}: a translation after a rotation has no CustomJoint form")
        value = motion.angle if rotating else motion.distance
        (rotations if rotating else translations).append(
            (np.asarray(motion.axis, float), *_linear(joint, q, value)))
    return rotations, translations


def _linear(joint, q, value):
    """(coordinate or None, Constant / LinearFunction) of a joint motion linear in one coordinate."""
    gradient = ca.Function("gradient", [q], [ca.jacobian(value, q)])
    samples = [np.ravel(gradient(point)) for point in (np.zeros(q.numel()), np.full(q.numel(), 0.37))]
    offset = float(ca.Function("value", [q], [value])(np.zeros(q.numel())))
    slope = samples[0]
    if not np.allclose(samples[0], samples[1], rtol=0, atol=1e-12) or np.count_nonzero(slope) > 1:
        raise ModelError(f"joint {joint.name!r}: a motion that is not linear in one coordinate is not written")
    if not slope.any():
        return None, Constant(offset)
    k = int(np.flatnonzero(slope)[0])
    return joint.coordinates[k].name, LinearFunction(float(slope[k]), offset)


def _completed(axes):
    """Three independent axes: the joint's, then Constant 0 about unit axes that keep the set
    independent."""
    axes = list(axes)
    for unit in _UNIT_AXES:
        if len(axes) == 3:
            break
        if np.linalg.matrix_rank(np.array([a for a, _, _ in axes] + [unit])) == len(axes) + 1:
            axes.append((unit, None, Constant(0.0)))
    return axes


def _function(holder, function) -> None:
    if isinstance(function, Constant):
        _sub(_sub(holder, "Constant"), "value", [function.value])
    elif isinstance(function, LinearFunction):
        _sub(_sub(holder, "LinearFunction"), "coefficients", (function.slope, function.intercept))
    elif isinstance(function, PolynomialFunction):
        _sub(_sub(holder, "PolynomialFunction"), "coefficients", function.coefficients)
    elif isinstance(function, SimmSpline):
        spline = _sub(holder, "SimmSpline")
        _sub(spline, "x", function.x)
        _sub(spline, "y", function.y)
    elif isinstance(function, MultiplierFunction):
        multiplier = _sub(holder, "MultiplierFunction")
        _function(_sub(multiplier, "function"), function.function)
        _sub(multiplier, "scale", [function.scale])
    else:
        raise ModelError(f"function {function!r}: only Constant, LinearFunction, PolynomialFunction, "
                         "SimmSpline and MultiplierFunction are written")


def _muscle(parent, muscle, joint_of, bounds) -> None:
    element = _sub(parent, "DeGrooteFregly2016Muscle", name=muscle.name)
    _sub(element, "min_control", [bounds[0]])
    _sub(element, "max_control", [bounds[1]])
    if isinstance(muscle.path, FunctionBasedPath):
        _function_based_path(element, muscle, joint_of)
    elif hasattr(muscle.path, "points"):
        points = _sub(_sub(_sub(element, "GeometryPath", name="path"), "PathPointSet"), "objects")
        for k, point in enumerate(muscle.path.points, start=1):
            _path_point(points, point, f"{muscle.name}-P{k}", joint_of)
    else:
        raise ModelError(f"muscle {muscle.name!r}: a {type(muscle.path).__name__} path has no "
                         "OpenSim form here (supported: path points, FunctionBasedPath)")
    numbers = {"max_isometric_force": muscle.max_isometric_force,
               "optimal_fiber_length": muscle.optimal_fiber_length,
               "tendon_slack_length": muscle.tendon_slack_length,
               "pennation_angle_at_optimal": muscle.pennation_angle,
               "max_contraction_velocity": muscle.max_contraction_velocity,
               "activation_time_constant": muscle.activation_time_constant,
               "deactivation_time_constant": muscle.deactivation_time_constant,
               # De Groote 2016: tendon force = c1 exp(kT (l - c2)) - c3 is 1 at strain ln((1 + c3)/c1)/kT
               "tendon_strain_at_one_norm_force": math.log((1 + TENDON_C3) / TENDON_C1) / muscle.tendon_stiffness,
               "passive_fiber_strain_at_one_norm_force": muscle.passive_fiber_strain,
               "fiber_damping": muscle.fiber_damping,
               "activation_dynamics_smoothing": muscle.activation_smoothing}
    if muscle.active_force_width_scale != 1.0:          # OpenSim's default 1
        numbers["active_force_width_scale"] = muscle.active_force_width_scale
    for key, value in numbers.items():
        _sub(element, key, [value])
    if muscle.ignore_passive_fiber_force:                # OpenSim's default false
        _sub(element, "ignore_passive_fiber_force", "true")
    _sub(element, "ignore_tendon_compliance", "false")


def _function_based_path(parent, muscle, joint_of) -> None:
    """OpenSim 4.5's FunctionBasedPath: coordinate paths and a MultivariatePolynomialFunction."""
    polynomial = muscle.path.length_function
    if not isinstance(polynomial, MultivariatePolynomial):
        raise ModelError(f"muscle {muscle.name!r}: only a MultivariatePolynomial length function "
                         f"is written, got {type(polynomial).__name__}")
    path = _sub(parent, "FunctionBasedPath", name="path")
    _sub(path, "coordinate_paths", " ".join(_coordinate_path(c, joint_of) for c in muscle.path.coordinates))
    function = _sub(_sub(path, "length_function"), "MultivariatePolynomialFunction")
    _sub(function, "coefficients", polynomial.coefficients)
    _sub(function, "dimension", str(polynomial.dimension))
    _sub(function, "order", str(polynomial.order))


def _coordinate_path(coordinate, joint_of) -> str:
    return f"/jointset/{joint_of[coordinate]}/{coordinate}"


def _path_point(parent, point, name, joint_of) -> None:
    kind = ("ConditionalPathPoint" if isinstance(point, ConditionalPathPoint)
            else "MovingPathPoint" if isinstance(point, MovingPathPoint) else "PathPoint")
    element = _sub(parent, kind, name=name)
    _sub(element, "location", _padded(point.location))
    _sub(element, "socket_parent_frame", _frame_path(point.segment))
    if kind == "ConditionalPathPoint":
        _sub(element, "range", point.range)
        _sub(element, "socket_coordinate", _coordinate_path(point.coordinate, joint_of))
    elif kind == "MovingPathPoint":      # OpenSim takes every component from its function: the
        first = next(iter(point.moving.values()))[0]           # fixed ones become constants
        for k, axis in enumerate("xyz"):
            coordinate, function = point.moving.get(k, (first, Constant(float(point.location[k]))))
            _function(_sub(element, f"{axis}_location"), function)
            _sub(element, f"socket_{axis}_coordinate", _coordinate_path(coordinate, joint_of))


def _number(value: float) -> str:
    return repr(float(value)) if value >= 0 else f"({float(value)!r})"


def passive_expression(element: PassiveJoint) -> str:
    """The PassiveJoint's moment as an ExpressionBasedCoordinateForce expression of q and qdot
    (same formula as PassiveJoint.generalized_force)."""
    n = _number
    return (f"-{n(element.stiffness)}*(q-{n(element.rest_angle)})-{n(element.damping)}*qdot"
            f"-{n(element.limit_upper_moment)}*exp({n(element.limit_upper_rate)}*(q-{n(element.limit_upper)}))"
            f"+{n(element.limit_lower_moment)}*exp(-{n(element.limit_lower_rate)}*(q-{n(element.limit_lower)}))")


def _passive(parent, element) -> None:
    if isinstance(element, PassiveJoint):
        name, expression = f"passive_{element.coordinate}", passive_expression(element)
    elif isinstance(element, ExpressionCoordinateForce):
        name, expression = element.name, element.expression
    else:
        raise ModelError(f"passive element {type(element).__name__} on {element.coordinate!r} has no "
                         "OpenSim form here (supported: PassiveJoint, ExpressionCoordinateForce)")
    force = _sub(parent, "ExpressionBasedCoordinateForce", name=name)
    _sub(force, "coordinate", element.coordinate)                # a name, not a path (OpenSim 4)
    _sub(force, "expression", expression)


_CONTACT_NUMBERS = ("stiffness", "dissipation", "static_friction", "dynamic_friction", "viscous_friction",
                    "transition_velocity", "derivative_smoothing", "hertz_smoothing", "hunt_crossley_smoothing")


def _contacts(root, forces, contacts) -> None:
    if not contacts:
        return
    geometry = _set(root, "ContactGeometrySet")
    planes = {}
    for sphere in contacts:
        plane = planes.setdefault(sphere.plane.name, sphere.plane)
        if not plane.same_as(sphere.plane):
            raise ModelError(f"contact {sphere.name!r}: two different half-spaces named {plane.name!r}")
    for plane in planes.values():
        half = _sub(geometry, "ContactHalfSpace", name=plane.name)
        _sub(half, "socket_frame", "/ground")
        _sub(half, "location", plane.point)
        _sub(half, "orientation", _half_space_orientation(plane.normal))
    for sphere in contacts:
        element = _sub(geometry, "ContactSphere", name=sphere.name)
        _sub(element, "socket_frame", _frame_path(sphere.segment))
        _sub(element, "radius", [sphere.radius])
        _sub(element, "location", _padded(sphere.location))
        force = _sub(forces, "SmoothSphereHalfSpaceForce", name=f"contact_{sphere.name}")
        _sub(force, "socket_sphere", f"/contactgeometryset/{sphere.name}")
        _sub(force, "socket_half_space", f"/contactgeometryset/{sphere.plane.name}")
        for key in _CONTACT_NUMBERS:
            _sub(force, key, [getattr(sphere, key)])


def _half_space_orientation(normal):
    """Body-fixed X-Y-Z angles of a half-space frame whose x axis is the inward normal (OpenSim's
    half-space occupies x > 0 of its frame): Rz(c) alone for a normal in the x-y plane, else
    Ry(b) Rz(c), whose x axis is (cos b cos c, sin c, -sin b cos c)."""
    dx, dy, dz = -np.asarray(normal, float)
    if abs(dz) <= 1e-12:
        return 0.0, 0.0, math.atan2(dy, dx)
    return 0.0, math.atan2(-dz, dx), math.asin(max(-1.0, min(1.0, dy)))


def _markers(root, markers) -> None:
    if not markers:
        return
    holder = _set(root, "MarkerSet")
    for marker in markers:
        element = _sub(holder, "Marker", name=marker.name)
        _sub(element, "socket_parent_frame", _frame_path(marker.segment))
        _sub(element, "location", _padded(marker.location))
        _sub(element, "fixed", "false")
