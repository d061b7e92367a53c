"""Files of a model's inverse dynamics (:mod:`problems.gait.analysis.model_inverse_dynamics`):
``inverse_dynamics.sto`` (OpenSim's columns, N m and N), ``inverse_dynamics.csv`` (the same with
the leg moments per body mass in clinical signs and the % gait cycle of each foot) and
``inverse_dynamics.png`` (the leg moments of both sides per body mass, against % gait cycle when
the loads give each foot its heel strikes, a line per cycle, otherwise against time)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from collocation.files import save_figure, write_atomic
from problems.gait.analysis import gait_kinetics
from problems.gait.data.io import write_sto
from problems.gait.results.plots import pyplot

CSV_HEADER = """# Inverse dynamics of {coordinates} with model {model} (body mass {mass:.3f} kg)
# external loads: {loads}; coordinates low-pass: {lowpass}
# <coordinate>_moment (N m), <coordinate>_force (N): generalized forces of the independent coordinates
# leg_<coordinate> (N m/kg): internal leg moments per body mass, positive for hip flexion, hip adduction,
#   hip internal rotation, knee flexion and ankle dorsiflexion
# cycle_percent_<side>: % gait cycle of that foot (from its heel strikes; empty without them)
"""


def _broken(x, y):
    """x, y with a NaN where x wraps (a new cycle), so that no line is drawn across."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    wraps = np.flatnonzero(np.diff(x) < 0) + 1
    return np.insert(x, wraps, np.nan), np.insert(y, wraps, np.nan)


def plot_leg_moments(legs, cycles, path) -> None:
    """One panel per leg moment, right (solid) and left (dashed)."""
    plt = pyplot()
    names = [(p, label) for p, label in gait_kinetics.LEG_MOMENTS
             if any(f"{p}_{s}" in legs for s in gait_kinetics.SIDES)]
    by_cycle = all(cycles[s] is not None for s in gait_kinetics.SIDES)
    figure, axes = plt.subplots(len(names), 1, figsize=(6, 2.2 * max(1, len(names))),
                                sharex=True, squeeze=False)
    for axis, (prefix, label) in zip(axes[:, 0], names):
        for side, style in zip(gait_kinetics.SIDES, ("-", "--")):
            if f"{prefix}_{side}" in legs:
                x = cycles[side] if by_cycle else legs["time"]
                axis.plot(*_broken(x, legs[f"{prefix}_{side}"]), style, label=f"{side} side")
        axis.axhline(0, color="k", lw=0.5)
        axis.set_ylabel(f"{label}\n(N m/kg)", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set_xlabel("% gait cycle" if by_cycle else "time (s)")
    figure.tight_layout()
    save_figure(figure, path, dpi=100)
    plt.close(figure)


def write_model_inverse_dynamics(model, result, directory, sources: dict) -> dict:
    """Write the three files into `directory` (created); `sources`: coordinates, loads, lowpass
    (for the CSV header). Returns the summary: files, residuals, peak leg moments."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    write_sto(directory / "inverse_dynamics.sto", result.forces, name="Inverse Dynamics")
    legs = gait_kinetics.leg_moments(model, result)
    cycles = gait_kinetics.cycle_percent(result.time, gait_kinetics.foot_events(result))
    table = result.forces.copy()
    for column in legs.columns.drop("time"):
        table[f"leg_{column}"] = legs[column].to_numpy()
    for side, percent in cycles.items():
        table[f"cycle_percent_{side}"] = np.nan if percent is None else percent
    header = CSV_HEADER.format(model=model.name, mass=model.body_mass, **sources)
    write_atomic(directory / "inverse_dynamics.csv", header + table.to_csv(index=False, float_format="%.6g"))
    plot_leg_moments(legs, cycles, directory / "inverse_dynamics.png")
    return {"files": [str(directory / f"inverse_dynamics.{e}") for e in ("sto", "csv", "png")],
            "coordinates": model.coordinate_names, "defaulted_coordinates": result.defaulted,
            "residuals": gait_kinetics.floating_base_residuals(model, result),
            "peak_leg_moments_N_m_per_kg": gait_kinetics.peaks(legs)}
