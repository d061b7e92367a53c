"""Physical plausibility limits of gait data: values outside them are unit or export errors.

The limits are deliberately wide — beyond the passive range of motion of the joints and beyond
running forces — so that pathological gait always passes and only impossible numbers (radians
labelled degrees, newtons labelled body weights, grams labelled kilograms, 1e300) are refused.
Sources (README, "Plausibility limits"):

- joint angles: passive ranges of motion of healthy people: hip flexion about 120 deg, knee
  flexion about 140 deg (Boone & Azen 1979, J Bone Joint Surg Am 61:756), ankle dorsiflexion
  23-25 deg and plantarflexion 56-67 deg (Soucie et al. 2011, Haemophilia 17:500, ages 2-69);
  the limits add 20-40 deg for marker and model offsets, hip extension and knee hyperextension;
- vertical GRF per foot: peaks rise from 1.2 body weights (walking at 1.5 m/s) to ~2.5 BW
  (running at 6 m/s) and stay there in sprinting (Keller et al. 1996, Clin Biomech 11:253); 4 BW
  leaves room for impacts; below -0.2 BW the force is the foot's on the plate (sign flipped);
- fore-aft GRF: walking uses a friction ratio of ~0.2 of the vertical force (Gronqvist et al.
  2001, Ergonomics 44:1167); 1 BW is five times that at 1 BW of vertical force;
- speed 0.05-3 m/s: walking turns into running at ~2 m/s (Thorstensson & Roberthson 1987, Acta
  Physiol Scand 131:211); 3 m/s also catches km/h written as m/s above 3 km/h;
- stance fraction: walking has double support, so stance is more than half of the cycle
  (running, with flight phases, is below); 0.95 leaves room for very slow pathological gait;
- cycle duration 0.4-5 s, body mass 5-300 kg, height 0.5-2.5 m: a factor of 2 or more beyond
  walking stride times and beyond the mass and stature of any walking person (NHANES reference
  tables, Fryar et al. 2012, Vital Health Stat 11(252)), so a unit error (ms, g, cm, mm) is caught;
- centre of pressure within 0.5 m of the ankle: a foot is 0.152 of body height (Winter 2009,
  Fig. 4.1), 0.38 m at 2.5 m.
"""
from __future__ import annotations

import numpy as np

from problems.errors import DataError

#: column (gait table, degrees / body weights / metres) -> (lower, upper)
COLUMN_LIMITS = {
    "hip_flexion": (-60.0, 160.0), "knee_flexion": (-30.0, 175.0),
    "ankle_dorsiflexion": (-90.0, 60.0), "pelvis_tilt": (-90.0, 90.0),
    "grf_x": (-1.0, 1.0), "grf_y": (-0.2, 4.0), "cop_x": (-0.5, 0.5),
    "pelvis_tx": (-10.0, 10.0), "pelvis_ty": (0.2, 2.5),
}
#: header key -> (lower, upper, unit)
META_LIMITS = {
    "body_mass_kg": (5.0, 300.0, "kg"), "height_m": (0.5, 2.5, "m"),
    "speed_m_per_s": (0.05, 3.0, "m/s"), "cycle_duration_s": (0.4, 5.0, "s"),
    "stance_fraction": (0.5, 0.95, "of the cycle"), "cycles": (1.0, 1e4, "cycles"),
}
#: OpenSim coordinate -> (gait-table column, sign): the model angles the limits apply to
#: OpenSim coordinate -> gait-table column whose limits bound its magnitude (models differ in sign:
#: gait2392's knee_angle is negative in flexion, the Rajagopal et al. 2016 walker knee's positive).
OPENSIM_ANGLES = {"hip_flexion": "hip_flexion", "knee_angle": "knee_flexion",
                  "ankle_angle": "ankle_dorsiflexion"}


def _limits_of(column: str):
    base = column[:-2] if column.endswith(("_r", "_l")) else column
    return COLUMN_LIMITS.get(base)


def check_columns(data, source: str) -> None:
    """Every known column of a gait table (``<column>_sd`` excluded) within its limits."""
    for column in data.columns:
        limits = _limits_of(column)
        if limits is None:
            continue
        values = np.asarray(data[column], dtype=float)
        outside = np.flatnonzero((values < limits[0]) | (values > limits[1]))
        if outside.size:
            i = outside[np.argmax(np.abs(values[outside]))]
            raise DataError(f"{source}: column '{column}' = {values[i]:g} at time "
                            f"{data['time'].iloc[i]:g} s is outside the plausible range "
                            f"{limits[0]:g} to {limits[1]:g} (units: README, 'Plausibility limits')")


def check_meta(meta: dict, source: str) -> None:
    """Header values within their limits (the positive-number check comes first)."""
    for key, (low, high, unit) in META_LIMITS.items():
        if key in meta and not low <= meta[key] <= high:
            raise DataError(f"{source}: header '{key}: {meta[key]:g}' is outside the plausible range "
                            f"{low:g} to {high:g} {unit}")


def check_sd(data, source: str) -> None:
    """Standard deviations are >= 0 and smaller than the plausible range of their column."""
    for column in data.columns:
        if not column.endswith("_sd"):
            continue
        values = np.asarray(data[column], dtype=float)
        limits = _limits_of(column[:-3])
        top = np.inf if limits is None else limits[1] - limits[0]
        bad = np.flatnonzero((values < 0) | (values > top))
        if bad.size:
            raise DataError(f"{source}: column '{column}' = {values[bad[0]]:g} at time "
                            f"{data['time'].iloc[bad[0]]:g} s: a standard deviation must be >= 0"
                            + ("" if limits is None else f" and below {top:g}"))


def check_angle_units(frame, columns, source: str, in_degrees: bool) -> None:
    """OpenSim joint angles (radians in `frame`) within the magnitude of the gait-table limits,
    and moving by more than pi degrees somewhere (a gait never stays within +-3 deg at every
    joint): mislabelled ``inDegrees`` is refused with the likely cause."""
    checked = []
    for column in columns:
        name = column.strip("/").split("/")[-2] if "/" in column.strip("/") else column
        base, side = (name[:-2], name[-2:]) if name.endswith(("_r", "_l")) else (name, "")
        if base not in OPENSIM_ANGLES:
            continue
        table_column = OPENSIM_ANGLES[base]
        degrees = np.degrees(np.asarray(frame[column], dtype=float))
        bound = max(abs(limit) for limit in COLUMN_LIMITS[table_column])
        outside = np.flatnonzero(np.abs(degrees) > bound)
        if outside.size:
            i = outside[np.argmax(np.abs(degrees[outside]))]
            value, unit = (degrees[i], "deg") if in_degrees else (np.radians(degrees[i]), "rad")
            hint = "check the units" if in_degrees else "the file says inDegrees=no: are they degrees?"
            raise DataError(f"{source}: column '{column}' = {value:g} {unit} at time "
                            f"{frame['time'].iloc[i]:g} s is outside the plausible range of "
                            f"{table_column}{side} (magnitude up to {bound:g} deg); {hint}")
    checked.append(np.abs(degrees).max())
    if in_degrees and checked and max(checked) <= np.pi:
        raise DataError(f"{source}: the joint angles never exceed {np.pi:.2f} degrees although the "
                        "file says inDegrees=yes: they look like radians")
