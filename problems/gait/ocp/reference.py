"""Measured signals a tracking problem follows, in model units, over the tracked window.

A :class:`TrackingReference` holds joint coordinates (``q_<coordinate>``, rad / m) and ground
reaction forces (``grf_x_r`` ... in body weights) sampled in time, their standard deviations where
the data has them, and the tracked window: the first half of the cycle for a symmetric half-cycle
problem, the whole cycle for a periodic one. It is built from a gait-cycle table
(:func:`reference_from_table`) or from OpenSim files — coordinates ``.sto`` and ExternalLoads
``.xml`` — such as Moco's walking examples (:func:`reference_from_opensim`). Every check happens
here, before any OCP is built.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from problems.errors import DataError
from problems.gait.data import io, plausibility
from problems.gait.data.gait_table import (_TO_MODEL, GRAVITY, GaitTable, read_gait_table,
                                           to_model_coordinates, validate_gait_table, with_left_side)
from problems.gait.data.external_loads import read_external_loads
from problems.gait.data.reduction import lowpass
from problems.gait.ocp import naming
from problems.gait.ocp.naming import grf_column

GRF_COLUMNS = tuple(grf_column(axis, side) for side in "rl" for axis in "xy")   # the planar tables'
MIN_SAMPLES = 4           # cubic interpolation of the data needs at least 4 samples in the window
MIN_INTERVAL_S = 2e-3     # mesh intervals shorter than 2 ms resolve nothing a 100 Hz lab records


@dataclass
class TrackingReference:
    """Sampled signals (``time``, ``signals``, ``sd``) and the tracked window [0, duration]."""
    time: np.ndarray
    duration: float
    signals: dict
    sd: dict = field(default_factory=dict)
    body_mass: float = 75.0
    height: float | None = None
    speed: float | None = None
    symmetric: bool = True
    source: str = "reference"
    start_time: float = 0.0           # s: the data's time at the reference's time 0
    body_weight: float | None = None  # N: the GRF signals' unit (default body_mass × GRAVITY)

    def __post_init__(self):
        if self.body_weight is None:
            self.body_weight = self.body_mass * GRAVITY

    @property
    def coordinates(self) -> list:
        return [naming.parse(s)[1] for s in self.signals if s.startswith("q_")]

    @property
    def grf_columns(self) -> list:
        return [name for name in self.signals if name.startswith("grf_")]

    def value(self, name: str, times) -> np.ndarray:
        """Cubic-spline interpolation of a signal (``q_<coordinate>`` or ``grf_...``) at `times`."""
        return CubicSpline(self.time, self.signals[name])(np.asarray(times, dtype=float))

    def derivative(self, name: str, times, order: int = 1) -> np.ndarray:
        return CubicSpline(self.time, self.signals[name])(np.asarray(times, dtype=float), order)

    def symbolic(self, name: str, t, sd: bool = False):
        """The signal (or its SD) at the casadi time symbol `t`: a cubic B-spline interpolant."""
        values = self.sd[name] if sd else self.signals[name]
        spline = ca.interpolant(f"{'sd_' if sd else ''}{name}", "bspline", [self.time],
                                np.asarray(values, dtype=float))
        return spline(t)

    def check_mesh(self, intervals: int) -> None:
        """Raise DataError if the window is too short for `intervals` mesh intervals."""
        if not isinstance(intervals, (int, np.integer)) or intervals < 1:
            raise DataError(f"intervals: expected a positive integer, got {intervals!r}")
        samples = int(np.sum(self.time <= self.duration + 1e-12))
        if samples < MIN_SAMPLES:
            raise DataError(f"{self.source}: the tracked window 0-{self.duration:g} s holds {samples} "
                            f"data samples; at least {MIN_SAMPLES} are needed")
        if self.duration / intervals < MIN_INTERVAL_S:
            raise DataError(
                f"{self.source}: the tracked window of {self.duration:g} s is too short for "
                f"{intervals} mesh intervals ({1e3 * self.duration / intervals:.2g} ms each, minimum "
                f"{1e3 * MIN_INTERVAL_S:g} ms); use at most {int(self.duration / MIN_INTERVAL_S)} intervals")


def reference_from_table(table: GaitTable | str, symmetric: bool = True) -> TrackingReference:
    """Reference from a gait-cycle table (path or :class:`GaitTable`); left side built by a
    half-cycle shift where absent. Symmetric: window = first half of the cycle."""
    if isinstance(table, GaitTable):
        source = "gait table"
        validate_gait_table(table, source)
    elif isinstance(table, (str, os.PathLike)):
        source = str(table)
        table = read_gait_table(table)
    else:
        raise DataError(f"gait table: expected a GaitTable or a path to a gait-cycle CSV, "
                        f"got {type(table).__name__}")
    full = with_left_side(table).data
    coordinates = to_model_coordinates(table)
    time = coordinates["time"].to_numpy(dtype=float)
    signals, sd = {}, {}
    for column, (coordinate, factor) in _TO_MODEL.items():
        if coordinate in coordinates:
            signals[naming.name("q", coordinate)] = coordinates[coordinate].to_numpy(dtype=float)
            if f"{column}_sd" in full:
                sd[naming.name("q", coordinate)] = _positive_sd(full, column, source) * abs(factor)
    for column in GRF_COLUMNS:
        if column in full:
            signals[column] = full[column].to_numpy(dtype=float)
            if f"{column}_sd" in full:
                sd[column] = _positive_sd(full, column, source)
    if "pelvis_tx" not in coordinates and "speed_m_per_s" not in table.meta:
        raise DataError(f"{source}: without a 'pelvis_tx' column the header needs "
                        "'# speed_m_per_s: <value>' to set the walking speed")
    cycle = float(time[-1])
    return TrackingReference(time=time, duration=cycle / 2 if symmetric else cycle,
                             signals=signals, sd=sd, body_mass=float(table.meta["body_mass_kg"]),
                             height=table.meta.get("height_m"), speed=table.meta.get("speed_m_per_s"),
                             symmetric=symmetric, source=source)


def reference_from_opensim(coordinates_path, external_loads=None, *, model, window=None,
                           lowpass_hz: float | None = None, symmetric: bool = False) -> TrackingReference:
    """Reference from OpenSim files: a coordinates ``.sto``/``.mot`` (columns
    ``/jointset/<joint>/<coordinate>/value`` or plain coordinate names; speeds and other columns are
    not read) and an ExternalLoads ``.xml`` whose forces, applied to a body that carries one foot's
    contact elements, become that foot's GRF in body weights (the components the model's contact
    has). `window`: (start, end) in the file's time (default: the whole file); the reference's
    time 0 is its start (``start_time``). Coordinates are low-pass filtered at `lowpass_hz` if given
    (Moco's 2-D example filters at 6 Hz)."""
    frame, header = io.read_sto(coordinates_path)
    values = [c for c in frame.columns if io.is_rotational(c) and io.coordinate_name(c)]
    plausibility.check_angle_units(frame, values, str(coordinates_path), header["in_degrees"])
    time = frame["time"].to_numpy(dtype=float)
    start, end = (time[0], time[-1]) if window is None else (float(window[0]), float(window[1]))
    if not time[0] - 1e-9 <= start < end <= time[-1] + 1e-9:
        raise DataError(f"{coordinates_path}: window {start:g}-{end:g} s is outside the file's "
                        f"{time[0]:g}-{time[-1]:g} s")
    fs = (len(time) - 1) / (time[-1] - time[0])
    signals = {}
    for column in frame.columns.drop("time"):
        coordinate = io.coordinate_name(column)
        if coordinate is None:
            continue      # speeds and other outputs are not tracked
        values = frame[column].to_numpy(dtype=float)
        signals[naming.name("q", coordinate)] = lowpass(values, fs, lowpass_hz) if lowpass_hz else values
    if not signals:
        raise DataError(f"{coordinates_path}: no coordinate value columns")
    weight = float(model.body_mass) * float(model.gravity)
    if external_loads is not None:
        signals.update(_ground_reactions(external_loads, model, time, weight))
    keep = (time >= start - 1e-9) & (time <= end + 1e-9)
    return TrackingReference(time=time[keep] - start, duration=end - start,
                             signals={k: v[keep] for k, v in signals.items()},
                             body_mass=float(model.body_mass), body_weight=weight,
                             symmetric=symmetric, source=str(coordinates_path), start_time=start)


def _ground_reactions(path, model, time, weight) -> dict:
    """GRF signals (body weights) of each foot from an ExternalLoads file, at `time`."""
    loads = read_external_loads(path)
    feet = {}
    for sphere in model.contacts:
        feet.setdefault(sphere.segment, sphere.foot)
    q, qd = ca.SX.sym("q", model.nq), ca.SX.sym("qd", model.nq)
    components = next(iter(model.contact_forces(q, qd).values())).force.numel()
    signals = {}
    for force in loads.forces:
        side = feet.get(model.bodies.get(force.applied_to_body))
        if side is None or force.force is None:
            raise DataError(f"{loads.source}: ExternalForce {force.name!r} is applied to "
                            f"{force.applied_to_body!r}, which carries no contact element of the "
                            f"model (contact bodies: {sorted(feet)}), or has no force")
        if force.force_expressed_in_body != "ground":
            raise DataError(f"{loads.source}: ExternalForce {force.name!r} is expressed in "
                            f"{force.force_expressed_in_body!r}; expected ground")
        for k, axis in enumerate(naming.AXES[:components]):
            signals[grf_column(axis, side)] = np.interp(time, loads.time, force.force[:, k]) / weight
    plausibility.check_columns(pd.DataFrame({"time": time, **signals}),
                               f"{loads.source} (body weights of {model.body_mass:g} kg)")
    return signals


def _positive_sd(data, column, source) -> np.ndarray:
    values = data[f"{column}_sd"].to_numpy(dtype=float)
    bad = np.flatnonzero(~(values > 0))
    if bad.size:
        raise DataError(f"{source}: column '{column}_sd' must be > 0 (a standard deviation), "
                        f"got {values[bad[0]]:g} at time {data['time'].iloc[bad[0]]:g} s")
    return values
