"""Gait summaries of a model's inverse dynamics (:mod:`.model_inverse_dynamics`): the
floating-base (pelvis) residuals, the leg moments per body mass with clinical signs, their peaks,
and each foot's gait cycle from its ground reaction.

Clinical signs, as the planar inverse-dynamics report has them: internal moments positive for
hip flexion, hip adduction, hip internal rotation, knee flexion and ankle dorsiflexion. OpenSim's
leg coordinates are positive in these directions on both sides (the left axes are mirrored),
except the knee, whose sign differs between models (gait2392: negative in flexion; Rajagopal
2016: positive): flexion is the direction of the coordinate's larger range (a knee flexes to
about 120 degrees and extends by less than 10).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pandas as pd

from problems.gait.data.events import gait_events
from problems.gait.data.external_loads import GROUND

#: (coordinate prefix, clinical name) of the leg moments; coordinates are <prefix>_<side>
LEG_MOMENTS = (("hip_flexion", "hip flexion"), ("hip_adduction", "hip adduction"),
               ("hip_rotation", "hip internal rotation"), ("knee_angle", "knee flexion"),
               ("ankle_angle", "ankle dorsiflexion"))
SIDES = ("r", "l")


def clinical_sign(model, coordinate: str) -> float:
    """+1 or -1: the sign that makes the coordinate's moment positive in the clinical direction."""
    if not coordinate.startswith("knee_angle"):
        return 1.0
    c = model.coordinate(coordinate)
    return 1.0 if abs(c.upper) >= abs(c.lower) else -1.0


def leg_moments(model, result) -> pd.DataFrame:
    """Leg moments (N m/kg, clinical signs) of both sides: columns <prefix>_<side> for the leg
    coordinates the model has."""
    table = pd.DataFrame({"time": result.time})
    for prefix, _ in LEG_MOMENTS:
        for side in SIDES:
            name = f"{prefix}_{side}"
            if name in model.coordinate_names:
                moment = result.forces[f"{name}_moment"].to_numpy()
                table[name] = clinical_sign(model, name) * moment / model.body_mass
    return table


def peaks(table: pd.DataFrame) -> dict:
    """column -> {"max", "min"} over the frames."""
    return {c: {"max": float(table[c].max()), "min": float(table[c].min())}
            for c in table.columns if c != "time"}


def _center_of_mass_height(model, q):
    qs = ca.SX.sym("q", model.nq)
    com = ca.Function("com", [qs], [model.center_of_mass(qs)]).map(len(q))
    return float(np.mean(np.array(com(np.asarray(q).T))[1]))


def floating_base_residuals(model, result) -> dict:
    """RMS and peak |generalized force| of every floating-base coordinate: forces in % of body
    weight, moments in % of body weight x the mean centre-of-mass height (Hicks et al. 2015's
    normalization), with the weight and height used."""
    weight = model.body_mass * model.gravity
    height = _center_of_mass_height(model, result.q)
    out = {"body_weight_N": weight, "com_height_m": height}
    for coordinate in model.floating_base:
        rotational = coordinate.rotational
        column = f"{coordinate.name}_{'moment' if rotational else 'force'}"
        values = result.forces[column].to_numpy()
        scale = 100.0 / (weight * height if rotational else weight)
        out[coordinate.name] = {"unit": "% BW x COM height" if rotational else "% BW",
                                "rms": float(np.sqrt(np.mean(values ** 2)) * scale),
                                "peak": float(np.abs(values).max() * scale)}
    return out


def _vertical_forces(result) -> dict:
    """side -> (time, vertical force) of the loads on that side's bodies (names ending _r / _l):
    the data over its whole time range for forces given in ground (a ground-reaction file), else
    the force turned into ground over the motion's frames."""
    signals = {}
    for side in SIDES:
        given = [f for f in result.external.forces if f.applied_to_body.endswith(f"_{side}")] \
            if result.external is not None else []
        if given and all(f.force_expressed_in_body == GROUND and f.force is not None for f in given):
            signals[side] = (result.external.time, np.sum([f.force[:, 1] for f in given], axis=0))
            continue
        vertical = [load.force[:, 1] for load in result.loads if load.segment.endswith(f"_{side}")]
        if vertical:
            signals[side] = (result.time, np.sum(vertical, axis=0))
    return signals


def foot_events(result) -> dict:
    """side -> GaitEvents of the foot's vertical ground reaction (see _vertical_forces)."""
    return {side: gait_events(t, force) for side, (t, force) in _vertical_forces(result).items()}


def cycle_percent(time, events: dict) -> dict:
    """side -> % gait cycle at `time` (None without a heel strike of that side or without one
    complete cycle of either side): between two heel strikes of the side the share of that
    cycle; before the first and after the last, cycles of the median stride time of all sides."""
    time = np.asarray(time, float)
    strides = [np.diff(e.heel_strikes) for e in events.values() if len(e.heel_strikes) >= 2]
    if not strides:
        return {side: None for side in SIDES}
    stride = float(np.median(np.concatenate(strides)))
    out = {}
    for side in SIDES:
        strikes = events[side].heel_strikes if side in events else ()
        if len(strikes) == 0:
            out[side] = None
            continue
        before = int(np.ceil(max(0.0, strikes[0] - time[0]) / stride)) + 1
        after = int(np.ceil(max(0.0, time[-1] - strikes[-1]) / stride)) + 1
        grid = np.concatenate([strikes[0] - stride * np.arange(before, 0, -1), strikes,
                               strikes[-1] + stride * np.arange(1, after + 1)])
        k = np.searchsorted(grid, time, side="right") - 1
        out[side] = 100.0 * (time - grid[k]) / (grid[k + 1] - grid[k])
    return out
