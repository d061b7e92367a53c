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


def foot_events(result) -> dict:
    """side -> GaitEvents from the vertical (y) force of the loads on that side's segments
    (names ending _r / _l)."""
    events = {}
    for side in SIDES:
        vertical = [load.force[:, 1] for load in result.loads if load.segment.endswith(f"_{side}")]
        if vertical:
            events[side] = gait_events(result.time, np.sum(vertical, axis=0))
    return events


def cycle_percent(time, events) -> np.ndarray | None:
    """% of the first complete gait cycle (NaN outside it), or None without one."""
    strikes = events.heel_strikes if events is not None else ()
    if len(strikes) < 2:
        return None
    start, stop = strikes[0], strikes[1]
    percent = 100.0 * (np.asarray(time) - start) / (stop - start)
    return np.where((percent >= 0) & (percent <= 100), percent, np.nan)
