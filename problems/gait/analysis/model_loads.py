"""OpenSim ExternalLoads (:mod:`problems.gait.data.external_loads`) on a model: the
:class:`~problems.gait.analysis.inverse_dynamics.ExternalLoad` list of its generalized inverse
dynamics over the frames of a motion.

As OpenSim's ExternalForce::computeForce does: the force and the torque, given in
``force_expressed_in_body``, are turned into the ground frame; the point, given in
``point_expressed_in_body``, is placed in the ground frame, and without a point the force acts at
the origin of ``applied_to_body``; the torque is a free moment on that body. The frame of a body
is taken from the model at each frame's coordinates. The data columns are sampled at the motion's
times by linear interpolation (OpenSim fits splines; at the data's own sample times both give the
samples). A planar model takes the x and y of forces and points and the z of torques.

A body the model merged into another segment (welded) has no frame of its own here: a load
expressed in one, or applied to one without a point, is a DataError; a load applied to one at a
point given in ground (the usual ground reaction) acts on the segment it is part of.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from problems.errors import DataError
from problems.gait.analysis.inverse_dynamics import ExternalLoad
from problems.gait.data.external_loads import GROUND, ExternalForce, ExternalLoads
from problems.musculoskeletal.multibody import Kinematics

TIME_TOLERANCE = 1e-9     # s: motion times this far outside the load data still count as inside


def model_loads(model, loads: ExternalLoads, time, q) -> list:
    """ExternalLoad (world frame) of every ExternalForce of `loads` at the motion's frames
    (`time` (n,) s, `q` (n, nq) independent coordinates); DataError naming the file and the
    force for an unknown body, a body without a frame, or times outside the load data."""
    time, q = np.asarray(time, float), np.atleast_2d(np.asarray(q, float))
    loads.check_bodies(model.bodies)
    if time[0] < loads.time[0] - TIME_TOLERANCE or time[-1] > loads.time[-1] + TIME_TOLERANCE:
        raise DataError(f"{loads.source}: the motion's times [{time[0]:g}, {time[-1]:g}] s leave "
                        f"the load data's [{loads.time[0]:g}, {loads.time[-1]:g}] s of "
                        f"{loads.datafile}")
    return [_model_load(model, loads, force, time, q) for force in loads.forces]


def _sampled(loads, values, time):
    """(n, 3) columns sampled at `time` (zeros when the force has no such data)."""
    if values is None:
        return np.zeros((len(time), 3))
    return np.column_stack([np.interp(time, loads.time, column) for column in values.T])


def _model_load(model, loads, force: ExternalForce, time, q):
    segment = model.segment_of(force.applied_to_body)
    function = _world_function(model, loads.source, force).map(len(time))
    local = [_sampled(loads, values, time).T for values in (force.force, force.point, force.torque)]
    world_force, world_point, world_moment = (np.array(v).T for v in function(q.T, *local))
    space = model.algebra.SPACE
    moment = world_moment[:, 0] if space == 2 else world_moment
    return ExternalLoad(segment, world_force, world_point, moment)


def _frame(model, source, force, role):
    """The model's segment whose frame is the body `force.<role>` (ground for ground)."""
    body = getattr(force, role)
    if body == GROUND:
        return GROUND
    segment = model.segment_of(body)
    if segment != body:
        raise DataError(f"{source}: ExternalForce {force.name!r}: {role} {body!r} is welded into "
                        f"segment {segment!r} of the model and has no frame of its own; express "
                        f"the data in ground or in {segment!r}")
    return segment


def _world_function(model, source, force: ExternalForce):
    """casadi Function (q, force, point, torque in their frames, 3 each) -> (force, point in
    ground (SPACE each), torque in ground (3, or the z component planar))."""
    q = ca.SX.sym("q", model.nq)
    f, p, t = (ca.SX.sym(name, 3) for name in ("f", "p", "t"))
    poses = Kinematics(model, q).poses
    space = model.algebra.SPACE
    force_frame = poses[_frame(model, source, force, "force_expressed_in_body")]
    if force.point is None:
        point = poses[_frame(model, source, force, "applied_to_body")].position
    else:
        point = poses[_frame(model, source, force, "point_expressed_in_body")].apply(p)[:space]
    world_force = force_frame.rotate(f)[:space]
    torque = force_frame.rotate(t) if space == 3 else t[2]
    return ca.Function(f"load_{force.name}", [q, f, p, t], [world_force, point, torque])
