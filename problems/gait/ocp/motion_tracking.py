"""Tracking a recorded motion with Moco's goals: OpenSim Moco's MocoTrack for any model.

The problem is the shared gait OCP (:func:`problems.gait.ocp.problem.build_gait_ocp`) over a window
of the data, and the cost is Moco's, term by term (OpenSim/Moco/MocoGoal; MocoTrack):

    J = w_s ∫ Σ_i w_q,i (q_i - q̂_i)² + w_qd,i (q̇_i - q̂̇_i)² dt        MocoStateTrackingGoal
      + w_c ∫ Σ_controls u² dt                                        MocoControlGoal
      + w_f ∫ Σ_feet |F - F̂|² dt / (m g)                             MocoContactTrackingGoal

over every coordinate of the model, coupled ones included (MocoTrack tracks the coupled
coordinates' values appended to the data, ``TabOpAppendCoupledCoordinateValues``: a dependent
coordinate's reference is its coupler function of the independent coordinate's data, whatever the
file holds for it), with the reference speeds the time derivatives of the reference coordinates
(MocoTrack's ``track_reference_position_derivatives``), per-coordinate weights 1 unless set (0
for coordinates the data lacks), the controls every actuation block's unitless controls (excitations, coordinate
actuators), F the sum of a foot's contact forces and F̂ the ExternalLoads force applied to that
foot. Options of MocoTrack and its problem are fields of :class:`MotionTrackingSetup`: bounds,
initial states bounded around the data, symmetric or periodic boundaries.

    reference = reference_from_opensim("coordinates.sto", "grf_walk.xml", model=model, window=(0.48, 1.61))
    result = track_motion(model, reference, MotionTrackingSetup(state_weight=0.05), intervals=57)
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd

from collocation import solve
from problems.gait.ocp import costs
from problems.gait.ocp.naming import grf_column, name
from problems.gait.ocp.problem import GaitOCP, build_gait_ocp
from problems.gait.ocp.reference import TrackingReference
from problems.gait.ocp.tracking import TrackingProblem, TrackingResult

REFERENCE_SAMPLES = 1000     # the NLP's reference: linear interpolation of this many samples of the
                             # data's cubic splines (interpolation error < 1e-5 rad; cheap per point)


@dataclass(frozen=True)
class MotionTrackingSetup:
    """MocoTrack's options (module docstring); bounds and boundaries as in ``build_gait_ocp``.

    value_weights / speed_weights: {coordinate: weight} within the state-tracking goal.
    initial_tolerance: (values, speeds) — the initial state within this much of the data (rad or
    m, rad/s or m/s), as Moco's example bounds it; None: free.
    """
    state_weight: float = 1.0
    control_weight: float = 1.0
    contact_weight: float = 1.0
    value_weights: dict = field(default_factory=dict)
    speed_weights: dict = field(default_factory=dict)
    actuation: object = "rigid"
    boundary: str = "free"
    boundary_controls: tuple = ()
    bounds: dict = field(default_factory=dict)
    initial_tolerance: tuple | None = None
    residual_bound: float | None = None
    reserve_bound: float | None = None


def reference_symbolic(reference: TrackingReference, gp: GaitOCP, samples: int = REFERENCE_SAMPLES):
    """(q̂, q̂̇ in the order of ``model.full_coordinate_names``, {foot: F̂ (N)}) as SX of the OCP's
    time: linear interpolants of dense samples of the reference's splines; coordinates without
    data are 0; coupled coordinates follow their independent coordinate's reference."""
    grid = np.linspace(0.0, reference.duration, samples)
    t = gp.ocp.t - gp.ocp.t0

    def spline(label, columns):
        return ca.interpolant(label, "linear", [grid], np.column_stack(columns).ravel())(t)

    def coordinate(c, order):
        signal = name("q", c)
        return reference.derivative(signal, grid, order) if signal in reference.signals else 0 * grid
    tracked = {}
    for side, reaction in gp.grf.items():
        columns = [grf_column(axis, side) for axis in "xyz"[:reaction.force.numel()]]
        if all(c in reference.signals for c in columns):
            tracked[side] = columns
    values = [reference.body_weight * reference.value(c, grid) for cs in tracked.values() for c in cs]
    grf, row = {}, 0
    stacked = spline("grf_ref", values) if values else None
    for side, columns in tracked.items():
        grf[side] = stacked[row:row + len(columns)]
        row += len(columns)
    independent = gp.model.coordinate_names
    q_ref, qd_ref = gp.model.full_coordinates(spline("q_ref", [coordinate(c, 0) for c in independent]),
                                              spline("qd_ref", [coordinate(c, 1) for c in independent]))
    return q_ref, qd_ref, grf


def _has_data(gp: GaitOCP, reference, coordinate: str) -> bool:
    """Whether the reference gives the coordinate (a coupled one: its independent coordinate)."""
    coupler = gp.model.couplers.get(coordinate)
    return name("q", coupler.independent if coupler else coordinate) in reference.signals


def _weights(gp: GaitOCP, reference, chosen: dict):
    """Per-coordinate weights of every coordinate (1, or 0 without data, unless chosen); None when
    all are 1."""
    weights = [chosen.get(c, 1.0 if _has_data(gp, reference, c) else 0.0)
               for c in gp.model.full_coordinate_names]
    return None if all(w == 1.0 for w in weights) else weights


def build_motion_tracking(model, reference: TrackingReference, setup: MotionTrackingSetup) -> GaitOCP:
    """The gait OCP of `reference`'s window with Moco's tracking goals (``gp.cost``)."""
    gp = build_gait_ocp(model, reference.duration, actuation=setup.actuation, boundary=setup.boundary,
                        pelvis_shift=None, pelvis_tx_start=None, residual_bound=setup.residual_bound,
                        reserve_bound=setup.reserve_bound, bounds=setup.bounds,
                        boundary_controls=setup.boundary_controls, start_time=reference.start_time)
    if setup.initial_tolerance is not None:
        _bound_initial_state(gp, reference, *setup.initial_tolerance)
    q_ref, qd_ref, grf_ref = reference_symbolic(reference, gp)
    q, qd = gp.model.full_coordinates(gp.q, gp.qd)
    costs.minimize(gp, [
        costs.state_tracking(q, qd, q_ref, qd_ref, setup.state_weight,
                             _weights(gp, reference, setup.value_weights),
                             _weights(gp, reference, setup.speed_weights)),
        costs.control_effort(gp, setup.control_weight),
        costs.contact_tracking(gp, grf_ref, setup.contact_weight)])
    return gp


def _bound_initial_state(gp: GaitOCP, reference, value_tolerance: float, speed_tolerance: float):
    """q(t0) and q̇(t0) within the tolerances of the data at the window's start."""
    ocp = gp.ocp
    for c in gp.coordinates:
        signal = name("q", c)
        if signal in reference.signals:
            for kind, value, tolerance in (("q", reference.value(signal, 0.0), value_tolerance),
                                           ("qd", reference.derivative(signal, 0.0), speed_tolerance)):
                value = float(value)
                ocp.boundary(ocp.at_t0(gp.coordinate_symbol(kind, c)), value - tolerance, value + tolerance)


def tracked_states_guess(gp: GaitOCP, reference: TrackingReference, activation: float = 0.05,
                         points: int = 201) -> pd.DataFrame:
    """Moco's ``apply_tracked_states_to_guess``: the data's q, q̇, q̈ (coordinates it has); each
    actuation block's naive guess (constant activations and excitations); every other variable at
    its default guess."""
    times = np.linspace(0.0, reference.duration, points)
    columns = {}
    for block in gp.actuation:
        columns.update(block.standing_guess(gp, points, activation))
    for c in gp.coordinates:
        signal = name("q", c)
        if signal in reference.signals:
            columns[signal] = reference.value(signal, times)
            columns[name("qd", c)] = reference.derivative(signal, times)
            columns[name("qdd", c)] = reference.derivative(signal, times, 2)
    return pd.DataFrame(columns, index=pd.Index(gp.ocp.t0 + times, name="time"))


def track_motion(model, reference: TrackingReference, setup: MotionTrackingSetup = MotionTrackingSetup(),
                 *, scheme: str = "radau3", intervals: int = 50, guess=None, tol: float = 1e-2,
                 constraint_tol: float = 1e-4, max_iter: int = 3000, verbose: bool = False,
                 ipopt_options: dict | None = None, jit: bool = False, progress=None) -> TrackingResult:
    """Build and solve a motion-tracking problem (Moco's example tolerances by default: 1e-2 and
    a constraint tolerance of 1e-4); `guess`: None for :func:`tracked_states_guess`, a function
    ``(gp, reference) -> guess`` (e.g. :func:`~problems.gait.ocp.warm_start.inverse_dynamics_guess`),
    or anything ``collocation.solve`` accepts."""
    gp = build_motion_tracking(model, reference, setup)
    guess = tracked_states_guess if guess is None else guess
    label = guess.__name__.replace("_", " ") if callable(guess) else type(guess).__name__
    guess = guess(gp, reference) if callable(guess) else guess
    solution = solve(gp.ocp, scheme=scheme, intervals=intervals, guess=guess, tol=tol,
                     max_iter=max_iter, verbose=verbose, jit=jit,
                     ipopt_options={"constr_viol_tol": constraint_tol, **(ipopt_options or {})},
                     progress=progress, stage="motion tracking")
    tracked = [s for s in reference.signals if s.startswith("q_") and s[2:] in gp.coordinates]
    return TrackingResult(problem=TrackingProblem(gp, reference, tracked), solution=solution, guess=label)
