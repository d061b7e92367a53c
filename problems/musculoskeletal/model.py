"""A musculoskeletal model: segment tree + muscles + contact elements + passive elements +
coordinate actuators, with every parameter reachable by a dotted name.

Dotted names (``model.parameter_names()`` lists them all): ``muscle.<muscle>.<field>`` (the
muscle's ``PARAMETERS``), ``segment.<segment>.<field>``, ``joint.<joint>.parent_<field>`` and
``child_<field>`` (the offset frames), ``contact.<element>.<field>`` (its ``PARAMETERS`` and
``location_<axis>``), ``actuator.<actuator>.optimal_force|min_control|max_control``,
``coordinate.<coordinate>.<field>`` and, for joints with one coordinate,
``joint.<joint>.<field>`` (the coordinate's PassiveJoint: stiffness, damping, rest_angle,
limit_*), and ``gravity``. Segment, offset and location fields depend on the algebra: planar
models have ``mass, inertia (I_zz), com_x, com_y``, offsets ``x, y, angle`` and locations
``location_x, location_y``; 3-D models ``mass, com_x|y|z, inertia_xx|yy|zz|xy|xz|yz``, offsets
``x, y, z, orientation_x|y|z`` and ``location_x|y|z``.
"""
import copy

import casadi as ca
import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.contact.base import GroundReaction, foot_reaction
from problems.musculoskeletal.joints import check_inertia
from problems.musculoskeletal.multibody import GROUND, Kinematics, MultibodyTree, _named
from problems.musculoskeletal.passive.joint_limits import PassiveJoint


class _Field:
    """One number of a model element: ``obj.attribute``, ``obj.attribute[index]`` or the
    symmetric matrix entries ``obj.attribute[i, j]`` and ``[j, i]``; ``check(value)`` raises
    ModelError for a bad value."""

    def __init__(self, obj, attribute, index=None, check=None):
        self.obj, self.attribute, self.index, self.check = obj, attribute, index, check

    def _scalar(self):
        return self.index is None or np.ndim(getattr(self.obj, self.attribute)) == 0

    def get(self):
        value = getattr(self.obj, self.attribute)
        return float(value) if self._scalar() else float(np.asarray(value)[self.index])

    def set(self, value):
        if self._scalar():
            setattr(self.obj, self.attribute, value)
            return
        array = getattr(self.obj, self.attribute)
        array[self.index] = value
        if isinstance(self.index, tuple):
            array[self.index[::-1]] = value


class Model(MultibodyTree):
    """Segments and joints (see :class:`MultibodyTree`) with forces acting on them."""

    def __init__(self, segments, joints, muscles=(), contacts=(), passive=(), gravity=9.81,
                 name="model", actuators=(), couplers=(), dimension=None, bodies=None, markers=()):
        contacts = list(contacts)
        super().__init__(segments, joints, gravity, couplers, dimension,
                         [(f"contact {c.name!r} plane", c.plane.normal) for c in contacts])
        self.name = name
        # bodies of a source model (e.g. OpenSim) merged into segments: body name -> segment name
        self.bodies = {**{s: s for s in self.segment_names}, **dict(bodies or {})}
        self.muscles = list(muscles)
        self.contacts = contacts
        self.passive = list(passive)
        self.actuators = list(actuators)
        self.markers = list(markers)
        self._check_references()

    def _check_references(self):
        for kind, items in (("muscle", self.muscles), ("contact", self.contacts),
                            ("actuator", self.actuators), ("marker", self.markers)):
            names = [i.name for i in items]
            if len(set(names)) != len(names):
                raise ModelError(f"{kind} names must be unique: {names}")
        for muscle in self.muscles:
            if muscle.path is None:
                raise ModelError(f"muscle {muscle.name!r} has no path")
            segments, coordinates = muscle.path.references()
            self._check_names(f"muscle {muscle.name!r}", segments, coordinates)
        for element in self.contacts:
            self._check_names(f"contact {element.name!r}", [element.segment], [])
            location = getattr(element, "location", None)
            if location is not None and np.size(location) < self.dimension:
                raise ModelError(f"contact {element.name!r}: a {self.dimension}-D model needs a "
                                 f"location of {self.dimension} coordinates, got {list(location)}")
        for foot in self.feet:
            planes = [c.plane for c in self.contacts if c.foot == foot]
            if any(not p.same_as(planes[0]) for p in planes):
                raise ModelError(f"the contact elements of foot {foot!r} act on different planes")
        for element in self.passive:
            self._check_names(f"passive element of {element.coordinate!r}", [], [element.coordinate])
        for marker in self.markers:
            self._check_names(f"marker {marker.name!r}", [marker.segment], [])
            if marker.location.size < self.dimension:
                raise ModelError(f"marker {marker.name!r}: a {self.dimension}-D model needs a "
                                 f"location of {self.dimension} coordinates")
        for actuator in self.actuators:
            self.coordinate_index(actuator.coordinate)

    def _check_names(self, where, segments, coordinates):
        try:
            for segment in segments:
                if segment != GROUND:
                    self.segment(segment)
            for coordinate in coordinates:
                self._full_index(coordinate)
        except ModelError as err:
            raise ModelError(f"{where}: {err}") from None

    # ---------------------------------------------------------------- naming
    @property
    def muscle_names(self):
        return [m.name for m in self.muscles]

    @property
    def nm(self):
        return len(self.muscles)

    def segment_of(self, body):
        """The segment a body of the source model is part of (a welded body: its parent's)."""
        if body not in self.bodies:
            raise ModelError(f"unknown body {body!r}; bodies are {sorted(self.bodies)}")
        return self.bodies[body]

    def muscle(self, name):
        return _named(self.muscles, name, "muscle")

    def contact(self, name):
        return _named(self.contacts, name, "contact element")

    def actuator(self, name):
        return _named(self.actuators, name, "actuator")

    @property
    def marker_names(self):
        return [m.name for m in self.markers]

    def marker_positions(self, q):
        """(SPACE, len(markers)) world positions of the markers at q."""
        return self._cached("markers", self._build_markers)(self._col(q))

    def _build_markers(self):
        (q,) = self._symbols("q")
        kinematics = Kinematics(self, q)
        columns = [kinematics.position(m.segment, ca.DM(m.location[:self.dimension]))
                   for m in self.markers]
        positions = ca.horzcat(*columns) if columns else ca.SX(self.dimension, 0)
        return ca.Function("marker_positions", [q], [ca.cse(positions)], ["q"], ["positions"])

    def actuator_generalized_forces(self, controls):
        """(nq,) generalized forces of the coordinate actuators' controls (len(actuators),)."""
        total = [0] * self.nq
        for k, actuator in enumerate(self.actuators):
            total[self.coordinate_index(actuator.coordinate)] += actuator.optimal_force * controls[k]
        return ca.vertcat(*total)

    @property
    def feet(self):
        return sorted({c.foot for c in self.contacts})

    def copy(self):
        """Deep copy (independent parameters; cached functions are rebuilt on demand)."""
        cache, self._cache = self._cache, {}
        try:
            return copy.deepcopy(self)
        finally:
            self._cache = cache

    # ------------------------------------------------------------ parameters
    def _target(self, name):
        """The _Field addressed by a dotted name."""
        parts = name.split(".") if isinstance(name, str) else []
        if parts == ["gravity"]:
            return _Field(self, "gravity", check=lambda v: v >= 0 or _bad(name, v, ">= 0 (m/s^2)"))
        kinds = {"muscle": self._muscle_field, "segment": self._segment_field,
                 "joint": self._joint_field, "coordinate": self._coordinate_field,
                 "actuator": self._actuator_field, "contact": self._contact_field}
        if len(parts) != 3 or parts[0] not in kinds:
            raise ModelError(f"unknown parameter {name!r}: expected 'kind.name.field' "
                             f"(kind: {', '.join(kinds)}) or 'gravity'")
        kind, owner, field = parts
        target = kinds[kind](name, owner, field)
        if target is None:
            raise ModelError(f"unknown parameter {name!r}: {kind} {owner!r} has no field {field!r}")
        return target

    def _muscle_field(self, name, owner, field):
        muscle = self.muscle(owner)
        return _checked(muscle, field) if field in muscle.PARAMETERS else None

    def _segment_field(self, name, owner, field):
        segment = self.segment(owner)
        if field not in self.algebra.SEGMENT_FIELDS:
            return None
        attribute, index = self.algebra.SEGMENT_FIELDS[field]
        if attribute == "mass":
            return _Field(segment, "mass", check=lambda v: v > 0 or _bad(name, v, "a positive mass (kg)"))
        if attribute == "com":
            return _Field(segment, "com", index)
        return _Field(segment, "inertia", index, check=lambda v: _check_inertia(segment, index, v, name))

    def _joint_field(self, name, owner, field):
        joint = self.joint(owner)
        side, _, rest = field.partition("_")
        if side in ("parent", "child") and rest in self.algebra.OFFSET_FIELDS:
            attribute, index = self.algebra.OFFSET_FIELDS[rest]
            return _Field(getattr(joint, f"{side}_offset"), attribute, index)
        if field in PassiveJoint.PARAMETERS:
            if len(joint.coordinates) != 1:
                raise ModelError(f"parameter {name!r}: joint {owner!r} has "
                                 f"{len(joint.coordinates)} coordinates; use "
                                 f"'coordinate.<name>.{field}'")
            return self._passive_field(joint.coordinates[0].name, field)
        return None

    def _coordinate_field(self, name, owner, field):
        self._full_index(owner)
        return self._passive_field(owner, field) if field in PassiveJoint.PARAMETERS else None

    def _actuator_field(self, name, owner, field):
        actuator = self.actuator(owner)
        return _checked(actuator, field) if field in actuator.PARAMETERS else None

    def _contact_field(self, name, owner, field):
        element = self.contact(owner)
        if field in self.algebra.LOCATION_FIELDS:
            return _Field(element, "location", self.algebra.LOCATION_FIELDS[field])
        return _checked(element, field) if field in element.PARAMETERS else None

    def _passive_field(self, coordinate, field):
        """The field of the coordinate's PassiveJoint (a new one, added on set, if it has none)."""
        elements = [p for p in self.passive if isinstance(p, PassiveJoint) and p.coordinate == coordinate]
        if len(elements) > 1:
            raise ModelError(f"coordinate {coordinate!r} has {len(elements)} PassiveJoint elements; "
                             f"'{field}' is ambiguous")
        return _checked(elements[0] if elements else PassiveJoint(coordinate), field)

    def get_parameter(self, name):
        return self._target(name).get()

    def set_parameter(self, name, value):
        """Set a parameter by dotted name; raises ModelError for unknown names or bad values."""
        target = self._target(name)
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ModelError(f"parameter {name!r} must be a number, got {value!r}") from None
        if not np.isfinite(value):
            raise ModelError(f"parameter {name!r} must be finite, got {value}")
        if target.check is not None:
            target.check(value)
        target.set(value)
        if isinstance(target.obj, PassiveJoint) and all(p is not target.obj for p in self.passive):
            self.passive.append(target.obj)
        self.invalidate()

    def parameter_names(self):
        algebra = self.algebra
        names = ["gravity"]
        names += [f"muscle.{m.name}.{f}" for m in self.muscles for f in m.PARAMETERS]
        names += [f"segment.{s}.{f}" for s in self.segment_names for f in algebra.SEGMENT_FIELDS]
        for joint in self.joints:
            names += [f"joint.{joint.name}.{side}_{f}" for side in ("parent", "child")
                      for f in algebra.OFFSET_FIELDS]
            if len(joint.coordinates) == 1:
                names += [f"joint.{joint.name}.{f}" for f in PassiveJoint.PARAMETERS]
        names += [f"coordinate.{c}.{f}" for c in self.full_coordinate_names for f in PassiveJoint.PARAMETERS]
        names += [f"contact.{c.name}.{f}" for c in self.contacts
                  for f in tuple(algebra.LOCATION_FIELDS) + tuple(c.PARAMETERS)]
        names += [f"actuator.{a.name}.{f}" for a in self.actuators for f in a.PARAMETERS]
        return names

    # ------------------------------------------------------------ muscles
    def muscle_tendon_lengths(self, q):
        return self._cached("lmt", self._build_lengths)(self._col(q))

    def _build_lengths(self):
        (q,) = self._symbols("q")
        kinematics = Kinematics(self, q)
        lengths = ca.vertcat(*[m.path.length(kinematics) for m in self.muscles]) \
            if self.muscles else ca.SX(0, 1)
        return ca.Function("muscle_tendon_lengths", [q], [ca.cse(lengths)], ["q"], ["lmt"])

    def muscle_tendon_velocities(self, q, qd):
        return self._cached("vmt", self._build_velocities)(self._col(q), self._col(qd, "qd"))

    def _build_velocities(self):
        q, qd = self._symbols("q", "qd")
        return ca.Function("muscle_tendon_velocities", [q, qd],
                           [ca.jtimes(self.muscle_tendon_lengths(q), q, qd)], ["q", "qd"], ["vmt"])

    def moment_arms(self, q):
        """(nq, nm) moment arms -d lmt / d q (m for rotational coordinates)."""
        return self._cached("moment_arms", self._build_moment_arms)(self._col(q))

    def _build_moment_arms(self):
        (q,) = self._symbols("q")
        return ca.Function("moment_arms", [q], [-ca.jacobian(self.muscle_tendon_lengths(q), q).T],
                           ["q"], ["moment_arms"])

    def muscle_generalized_forces(self, q, tendon_forces):
        """(nq,) generalized forces of tendon forces (N): moment_arms(q) @ forces, evaluated as
        one reverse-mode sweep -(d lmt/d q)^T forces."""
        fun = self._cached("muscle_moments", self._build_muscle_moments)
        return fun(self._col(q), ca.reshape(tendon_forces, self.nm, 1))

    def _build_muscle_moments(self):
        (q,) = self._symbols("q")
        forces = ca.SX.sym("forces", self.nm)
        moments = -ca.jtimes(self.muscle_tendon_lengths(q), q, forces, True)
        return ca.Function("muscle_generalized_forces", [q, forces], [ca.cse(moments)])

    # ------------------------------------------------------------ passive
    def passive_moments(self, q, qd):
        """(nq,) sum of the passive elements' generalized forces."""
        return self._cached("passive", self._build_passive)(self._col(q), self._col(qd, "qd"))

    def _build_passive(self):
        q, qd = self._symbols("q", "qd")
        full, rate = self._expand_motion(q, qd)
        totals = [0] * len(self.full_coordinate_names)
        for element in self.passive:
            i = self._full_index(element.coordinate)
            totals[i] = totals[i] + element.generalized_force(full[i], rate[i])
        return ca.Function("passive_moments", [q, qd], [self._reduce(ca.vertcat(*totals), q)],
                           ["q", "qd"], ["tau"])

    # ------------------------------------------------------------ contact
    def _build_contact(self):
        q, qd = self._symbols("q", "qd")
        kinematics, space = Kinematics(self, q, qd), self.algebra.SPACE
        loads = {c.name: c.loads(kinematics) for c in self.contacts}
        every = [load for c in self.contacts for load in loads[c.name]]
        forces = ca.horzcat(*[sum(load.force for load in loads[c.name]) for c in self.contacts]) \
            if every else ca.SX(space, 0)
        reactions = []
        for foot in self.feet:
            elements = [c for c in self.contacts if c.foot == foot]
            reactions.append(foot_reaction(self.algebra, elements[0].plane,
                                           [load for c in elements for load in loads[c.name]]))
        tau = self.generalized_forces(q, [(load.segment, load.local, load.force) for load in every]) \
            if every else ca.SX.zeros(self.nq)
        totals = ca.horzcat(*[r[0] for r in reactions]) if reactions else ca.SX(space, 0)
        cops = ca.horzcat(*[r[1] for r in reactions]) if reactions else ca.SX(space, 0)
        free = ca.vertcat(*[r[2] for r in reactions]) if reactions else ca.SX(0, 1)
        return ca.Function("contact", [q, qd], [forces, totals, cops, free, tau], ["q", "qd"],
                           ["forces", "totals", "centers_of_pressure", "free_moments", "tau"])

    def contact_forces(self, q, qd):
        """dict foot -> GroundReaction (force, centre of pressure, free moment, per element)."""
        forces, totals, cops, free, _ = self._cached("contact", self._build_contact)(
            self._col(q), self._col(qd, "qd"))
        result = {}
        for k, foot in enumerate(self.feet):
            elements = {c.name: forces[:, j] for j, c in enumerate(self.contacts) if c.foot == foot}
            result[foot] = GroundReaction(totals[:, k], cops[:, k], free[k], elements)
        return result

    def contact_generalized_forces(self, q, qd):
        return self._cached("contact", self._build_contact)(self._col(q), self._col(qd, "qd"))[4]

    # ------------------------------------------------------------ dynamics
    def dynamics_residual(self, q, qd, qdd, tau):
        """ID(q, qd, qdd) - contact - passive - tau (nq,): zero when tau (joint torques and
        muscle moments) produces qdd."""
        fun = self._cached("residual", self._build_residual)
        return fun(self._col(q), self._col(qd, "qd"), self._col(qdd, "qdd"), self._col(tau, "tau"))

    def _build_residual(self):
        q, qd, qdd, tau = self._symbols("q", "qd", "qdd", "tau")
        residual = (self.inverse_dynamics(q, qd, qdd) - self.contact_generalized_forces(q, qd)
                    - self.passive_moments(q, qd) - tau)
        return ca.Function("dynamics_residual", [q, qd, qdd, tau], [ca.cse(residual)],
                           ["q", "qd", "qdd", "tau"], ["residual"])

    def applied_forces(self, q, qd):
        """Contact plus passive generalized forces (nq,)."""
        return self.contact_generalized_forces(q, qd) + self.passive_moments(q, qd)


def _checked(element, field):
    """The _Field of a parameter its element validates itself."""
    return _Field(element, field, check=lambda v: element.validate(field, v))


def _check_inertia(segment, index, value, name):
    if np.ndim(segment.inertia) == 0:
        if not value >= 0:
            _bad(name, value, ">= 0 (kg m^2)")
        return
    trial = np.array(segment.inertia, dtype=float)
    trial[index] = trial[index[::-1]] = value
    check_inertia(trial, f"parameter {name!r} = {value}")


def _bad(name, value, expected):
    raise ModelError(f"parameter {name!r} must be {expected}, got {value}")
