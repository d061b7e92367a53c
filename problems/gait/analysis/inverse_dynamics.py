"""Generalized inverse dynamics of measured motion through a CasADi model, and warm-start arrays.

``generalized_inverse_dynamics`` evaluates ``model.inverse_dynamics`` over all frames at once
(one CasADi Function, ``map``-ped) with ground reactions applied at world points (the centre of
pressure). ``warm_start_arrays`` turns a gait-cycle table into q, qd, qdd and tau on any time grid
(periodic splines of one cycle), the seed of tracking and predictive problems.
"""
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from problems.errors import DataError
from problems.gait.data.gait_table import to_model_coordinates, with_left_side
from problems.gait.data.reduction import derivative
from problems.musculoskeletal.multibody import Kinematics


@dataclass
class ExternalLoad:
    """A force on `segment` at a world point (e.g. a ground reaction at the CoP) and a free moment,
    over n frames, in the world frame: planar models take (n, 2) force and point and an (n,)
    moment about z, 3-D models (n, 3) each."""
    segment: str
    force: np.ndarray            # (n, 2) or (n, 3) N, world frame
    point: np.ndarray            # (n, 2) or (n, 3) m, world frame
    moment: np.ndarray = None    # (n,) N m about z, or (n, 3) N m, world frame (None = 0)


def _load_layout(model):
    """(rows of a force and of a point, rows of a moment) of the model's algebra."""
    space = model.algebra.SPACE
    return space, 1 if space == 2 else 3


def inverse_dynamics_function(model, segments=()):
    """CasADi Function (q, qd, qdd, loads) -> tau; loads = [force, point, moment] per segment in
    the world frame ([fx, fy, px, py, mz] planar, [f (3), p (3), m (3)] in 3-D)."""
    q, qd, qdd = (ca.SX.sym(name, model.nq) for name in ("q", "qd", "qdd"))
    space, moment_rows = _load_layout(model)
    width = 2 * space + moment_rows
    loads = ca.SX.sym("loads", width * len(segments))
    kinematics = Kinematics(model, q)
    point_forces, moments = [], []
    for k, segment in enumerate(segments):
        block = loads[width * k: width * (k + 1)]
        force, point, moment = block[:space], block[space: 2 * space], block[2 * space:]
        point_forces.append((segment, kinematics.to_local(segment, point), force))
        moments.append((segment, moment))
    tau = model.inverse_dynamics(q, qd, qdd, point_forces, moments)
    return ca.Function("inverse_dynamics_with_loads", [q, qd, qdd, loads], [tau])


def _packed_load(load, n, space, moment_rows):
    """(n, 2 space + moment_rows) columns [force, point, moment] of a load; DataError on bad data."""
    try:
        moment = np.zeros((n, moment_rows)) if load.moment is None else \
            np.asarray(load.moment, float).reshape(n, moment_rows)
        block = np.column_stack([np.asarray(load.force, float).reshape(n, space),
                                 np.asarray(load.point, float).reshape(n, space), moment])
    except ValueError:
        raise DataError(f"generalized_inverse_dynamics: load on '{load.segment}' needs force and "
                        f"point of shape ({n}, {space}) and a moment of {n} x {moment_rows} values, "
                        f"got {np.shape(load.force)}, {np.shape(load.point)}, "
                        f"{np.shape(load.moment)}") from None
    if not np.all(np.isfinite(block)):
        raise DataError(f"generalized_inverse_dynamics: load on '{load.segment}' is not finite")
    return block


def generalized_inverse_dynamics(model, q, qd, qdd, loads=()):
    """Generalized forces (n, nq) that produce the motion (q, qd, qdd: (n, nq)) under the loads."""
    q, qd, qdd = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qd, qdd))
    n = len(q)
    for name, array in (("q", q), ("qd", qd), ("qdd", qdd)):
        if array.shape != (n, model.nq) or not np.all(np.isfinite(array)):
            raise DataError(f"generalized_inverse_dynamics: {name} must be finite with shape ({n}, "
                            f"{model.nq}) (frames x {model.coordinate_names}), got {array.shape}")
    layout = _load_layout(model)
    columns = [_packed_load(load, n, *layout) for load in loads]
    packed = np.hstack(columns) if columns else np.zeros((n, 0))
    function = inverse_dynamics_function(model, [load.segment for load in loads]).map(n)
    return np.array(function(q.T, qd.T, qdd.T, packed.T)).T


def coordinate_derivatives(time, q):
    """(q, qd, qdd) of sampled coordinates by finite differences."""
    time, q = np.asarray(time, float), np.asarray(q, float)
    return q, derivative(q, time), derivative(q, time, 2)


def periodic_splines(time, values):
    """Cubic splines of one cycle (rows of `values` over `time`, last row = next cycle start).

    Each column is split into a linear trend (q(T) - q(0) over the cycle, e.g. forward pelvis
    travel or the small mismatch of an averaged cycle) and a periodic cubic spline of the rest.
    Returns a function t -> (q, qd, qdd), t taken modulo the cycle with the trend continued.
    """
    time, values = np.asarray(time, float), np.asarray(values, float)
    period = time[-1] - time[0]
    slope = (values[-1] - values[0]) / period
    periodic = values - np.outer(time - time[0], slope)
    periodic[-1] = periodic[0]
    spline = CubicSpline(time - time[0], periodic, axis=0, bc_type="periodic")

    def evaluate(t):
        t = np.asarray(t, float) - time[0]
        q = spline(t) + np.outer(t, slope)
        return q, spline(t, 1) + slope, spline(t, 2)
    return evaluate


@dataclass
class WarmStart:
    """Motion and generalized forces of a gait table on a time grid (DataFrames indexed by time)."""
    q: pd.DataFrame
    qd: pd.DataFrame
    qdd: pd.DataFrame
    tau: pd.DataFrame            # generalized forces (N m or N), model.coordinate_names
    loads: list                  # the ExternalLoad list used (ground reactions on the feet)

    @property
    def time(self):
        return self.q.index.to_numpy()


def _ankle_joint(model, side):
    coordinate = f"ankle_angle_{side}"
    for joint in model.joints:
        if coordinate in joint.coordinate_names:
            return joint
    raise DataError(f"warm_start_arrays: the model has no joint with coordinate '{coordinate}'")


def lowest_contact_height(model, q, side=None):
    """Minimum over the contact spheres (of foot `side`, or all) of (centre height - radius) at q."""
    heights = [model.point_position(s.segment, s.location, q)[1] - s.radius
               for s in model.contacts if side is None or s.foot == side]
    lowest = heights[0]
    for h in heights[1:]:
        lowest = ca.fmin(lowest, h)
    return lowest


def periodic_double_integral(time, acceleration):
    """Zero-mean periodic position whose second derivative is `acceleration` (minus its mean).

    `time` is a uniform grid over one cycle whose last row repeats the first; the position is
    found by division in the Fourier domain.
    """
    a = np.asarray(acceleration, float)[:-1]
    period = time[-1] - time[0]
    spectrum = np.fft.rfft(a - a.mean())
    omega = 2 * np.pi * np.fft.rfftfreq(len(a), d=period / len(a))
    spectrum[1:] /= -omega[1:] ** 2
    position = np.fft.irfft(spectrum, n=len(a))
    return np.append(position, position[0])


def _function_of_q(model, name, expression_of_q):
    q = ca.SX.sym("q", model.nq)
    return ca.Function(name, [q], [expression_of_q(q)])


def _consistent_translations(model, time, q, grf_sum, speed):
    """pelvis_tx/ty such that the whole-body CoM moves as the measured GRF accelerate it.

    CoM acceleration = (sum of GRF) / m - g; its periodic double integral plus speed x time
    gives the CoM path; the pelvis translation is that minus the CoM offset of the pose (the
    CoM is linear in the pelvis translation). The height constant puts the lowest contact
    sphere on the ground on average.
    """
    names = model.coordinate_names
    ix, iy = names.index("pelvis_tx"), names.index("pelvis_ty")
    q = q.copy()
    q[:, ix] = q[:, iy] = 0.0
    offset = np.array(_function_of_q(model, "com", model.center_of_mass).map(len(time))(q.T)).T
    ax = grf_sum[:, 0] / model.body_mass
    ay = grf_sum[:, 1] / model.body_mass - model.gravity
    x, y = periodic_double_integral(time, ax), periodic_double_integral(time, ay)
    q[:, ix] = speed * (time - time[0]) + x - offset[:, 0] + offset[0, 0]
    q[:, iy] = y - offset[:, 1]
    clearance = _function_of_q(model, "lowest_contact", lambda qs: lowest_contact_height(model, qs))
    lowest = np.array(clearance.map(len(time))(q.T)).ravel()
    q[:, iy] -= lowest.mean()
    return q


def table_coordinates(model, table):
    """Model coordinates (time (n,), q (n, nq)) of a gait table on its own time grid.

    Coordinates the table lacks keep the model default. With the GRF of both feet, a speed in
    the header and contact spheres in the model, pelvis_tx/ty are made consistent with the GRF
    (see :func:`_consistent_translations`); otherwise pelvis_tx = speed x time when missing.
    """
    measured = to_model_coordinates(table)
    data = with_left_side(table).data
    time = measured["time"].to_numpy()
    q = np.tile([c.default for c in model.coordinates], (len(time), 1))
    names = model.coordinate_names
    for column in measured.columns.drop("time"):
        if column in names:
            q[:, names.index(column)] = measured[column].to_numpy()
    speed = float(table.meta.get("speed_m_per_s", 0.0))
    has_grf = all(f"grf_{a}_{s}" in data for a in "xy" for s in "rl")
    if {"pelvis_tx", "pelvis_ty"} <= set(names) and has_grf and model.contacts:
        weight = model.body_mass * model.gravity
        grf_sum = weight * np.column_stack([data["grf_x_r"] + data["grf_x_l"], data["grf_y_r"] + data["grf_y_l"]])
        q = _consistent_translations(model, time, q, grf_sum, speed)
    elif "pelvis_tx" in names and "pelvis_tx" not in measured:
        q[:, names.index("pelvis_tx")] = speed * time
    return time, q


def warm_start_arrays(model, table, times=None):
    """q, qd, qdd, tau and the ground loads of a gait table on `times` (default: the table's times).

    Ground reactions (table columns in body weights, scaled by the model's weight) act on the
    foot (the child of the ankle joint) at the CoP, ``cop_x_<side>`` forward of the ankle joint
    centre on the ground (y = 0); without cop columns the CoP is the ankle's ground projection.
    """
    time, q_table = table_coordinates(model, table)
    data = with_left_side(table).data
    times = time if times is None else np.asarray(times, float)
    q, qd, qdd = periodic_splines(time, q_table)(times)
    weight = model.body_mass * model.gravity
    period = time[-1] - time[0]
    loads = []
    for side in ("r", "l"):
        if f"grf_y_{side}" not in data:
            continue
        joint = _ankle_joint(model, side)
        def sample(column):
            return np.interp(times, time[:-1], data[column].to_numpy()[:-1], period=period)
        force = weight * np.column_stack([sample(f"grf_x_{side}"), sample(f"grf_y_{side}")])
        position = _point_positions(model, joint.child, joint.child_offset.location[:2], q)
        cop_x = position[:, 0] + (sample(f"cop_x_{side}") if f"cop_x_{side}" in data else 0.0)
        loads.append(ExternalLoad(joint.child, force, np.column_stack([cop_x, np.zeros_like(cop_x)])))
    tau = generalized_inverse_dynamics(model, q, qd, qdd, loads)
    index = pd.Index(times, name="time")
    frames = [pd.DataFrame(values, index=index, columns=model.coordinate_names) for values in (q, qd, qdd, tau)]
    return WarmStart(*frames, loads=loads)


def _point_positions(model, segment, local_point, q):
    """World positions (n, 2) of a point fixed in `segment` over the frames of q (n, nq)."""
    qs = ca.SX.sym("q", model.nq)
    function = ca.Function("point", [qs], [model.point_position(segment, ca.DM(local_point), qs)])
    return np.array(function.map(len(q))(np.asarray(q, float).T)).T
