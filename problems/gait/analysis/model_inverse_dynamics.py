"""Inverse dynamics of a measured motion of any model from OpenSim files, as OpenSim's
InverseDynamicsTool does it: coordinates (.sto/.mot, e.g. inverse kinematics), optionally
low-pass filtered, differentiated twice, and the ExternalLoads (.xml + data file) applied; the
generalized forces named as OpenSim names them, ``<coordinate>_moment`` (N m) for rotational
and ``<coordinate>_force`` (N) for translational coordinates.

Differences from OpenSim, on purpose: the coordinates are differentiated by second-order finite
differences (OpenSim differentiates GCV splines of the samples); coupled coordinates (e.g. the
patella's ``knee_angle_r_beta``) are not read but follow their independent coordinate through
the model's coupler, and the report holds the independent coordinates only (a coupled one's
generalized force is part of its independent coordinate's, see
:mod:`problems.musculoskeletal.multibody`). As OpenSim does, a coordinate the file lacks stays at
its default value (listed in ``MotionInverseDynamics.defaulted``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from problems.errors import DataError
from problems.gait.analysis.inverse_dynamics import generalized_inverse_dynamics
from problems.gait.analysis.model_loads import model_loads
from problems.gait.data import io
from problems.gait.data.external_loads import ExternalLoads, read_external_loads
from problems.gait.data.reduction import derivative, lowpass

MIN_FRAMES = 4      # finite differences of second order need four samples


def generalized_force_column(model, name: str) -> str:
    """OpenSim's inverse-dynamics column of a coordinate."""
    return f"{name}_moment" if model.coordinate(name).rotational else f"{name}_force"


def _in_model_units(model, frame, header, columns):
    """Angles of the model's rotational coordinates in radians: read_sto converted the columns it
    judged rotational by their names; here the model's coordinate types decide."""
    if not header["in_degrees"]:
        return frame
    converted = set(header["rotational"])
    for label, name in columns.items():
        rotational = model.coordinate(name).rotational
        if rotational and label not in converted:
            frame[label] = np.deg2rad(frame[label])
        elif not rotational and label in converted:
            frame[label] = np.rad2deg(frame[label])
    return frame


def read_coordinates(model, path):
    """(time (n,), q (n, nq) of the independent coordinates, coordinates left at their default)
    of a coordinates file; DataError naming the file when it has none of the model's coordinates,
    repeats one, or has fewer than MIN_FRAMES rows."""
    frame, header = io.read_sto(path)
    names = set(model.coordinate_names)
    columns = {label: io.coordinate_name(label) for label in frame.columns if label != "time"}
    columns = {label: name for label, name in columns.items() if name in names}
    found = list(columns.values())
    repeated = sorted({n for n in found if found.count(n) > 1})
    if repeated:
        raise DataError(f"{path}: coordinates {repeated} appear in more than one column")
    if not columns:
        raise DataError(f"{path}: no column holds a coordinate of model {model.name!r} "
                        f"({model.coordinate_names[:4]} ...); labels are {list(frame.columns)[:6]} ...")
    if len(frame) < MIN_FRAMES:
        raise DataError(f"{path}: {len(frame)} rows; inverse dynamics needs at least {MIN_FRAMES}")
    frame = _in_model_units(model, frame, header, columns)
    q = np.tile([c.default for c in model.coordinates], (len(frame), 1))
    by_name = {name: label for label, name in columns.items()}
    for k, name in enumerate(model.coordinate_names):
        if name in by_name:
            q[:, k] = frame[by_name[name]].to_numpy()
    defaulted = [n for n in model.coordinate_names if n not in by_name]
    return frame["time"].to_numpy(dtype=float), q, defaulted


@dataclass
class MotionInverseDynamics:
    """Motion, loads and generalized forces over the frames of a coordinates file."""
    time: np.ndarray
    q: np.ndarray                  # (n, nq) rad and m, model.coordinate_names
    qd: np.ndarray
    qdd: np.ndarray
    forces: pd.DataFrame           # time and OpenSim's <coordinate>_moment / _force columns
    loads: list                    # ExternalLoad, world frame
    defaulted: list                # coordinates the file lacks (held at their default)
    external: ExternalLoads | None = None     # the loads as read


def motion_inverse_dynamics(model, coordinates, external_loads=None, lowpass_hz=None):
    """Generalized forces of the motion in the file `coordinates` under the ExternalLoads file
    `external_loads` (None: no external loads); `lowpass_hz`: zero-lag Butterworth cutoff for the
    coordinates before differentiation (None: as read)."""
    time, q, defaulted = read_coordinates(model, coordinates)
    if lowpass_hz is not None:
        rate = (len(time) - 1) / (time[-1] - time[0])
        try:
            q = lowpass(q, rate, lowpass_hz)
        except DataError as error:
            raise DataError(f"{coordinates}: {error}") from None
    qd, qdd = derivative(q, time), derivative(q, time, 2)
    external = None if external_loads is None else read_external_loads(external_loads)
    loads = [] if external is None else model_loads(model, external, time, q)
    tau = generalized_inverse_dynamics(model, q, qd, qdd, loads)
    columns = [generalized_force_column(model, name) for name in model.coordinate_names]
    forces = pd.DataFrame(tau, columns=columns)
    forces.insert(0, "time", time)
    return MotionInverseDynamics(time, q, qd, qdd, forces, loads, defaulted, external)
