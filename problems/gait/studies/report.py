"""A study's summary table (``summary.csv``) and comparison plots (``plots/``)."""
from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from collocation.files import save_figure, write_atomic
from problems.gait.results import convention, stride
from problems.gait.results.normative import read_normative
from problems.gait.results.plots import pyplot
from problems.gait.studies.config import BASELINE, Study, case_directory

SUMMARY_FILE = "summary.csv"
SUMMARY_COLUMNS = ["case", "alterations", "success", "status", "iterations", "wall_s",
                   "total_iterations", "total_wall_s", "speed_m_per_s", "stride_length_m", "stride_time_s",
                   "stride_time_at_bound", "stance_fraction",
                   "peak_hip_moment_Nm_per_kg", "peak_knee_moment_Nm_per_kg",
                   "peak_ankle_plantarflexion_moment_Nm_per_kg", "peak_vgrf_bw",
                   "knee_flexion_swing_max_deg", "mean_activation", "effort",
                   "metabolic_cost_J_per_kg_m", "objective", "warm_start"]


def write_summary(study: Study, out_dir, done: dict):
    """One row per case (finished ones), in study order, written atomically as summary.csv."""
    rows = []
    for case in study.cases:
        result = done.get(case.name)
        if result is None:
            continue
        row = {k: result.get(k, math.nan) for k in SUMMARY_COLUMNS}
        row["case"] = case.name
        row["alterations"] = " ".join(case.alterations)
        row["warm_start"] = Path(result["warm_start"]).name if result.get("warm_start") else "default"
        rows.append(row)
    frame = pd.DataFrame(rows, columns=SUMMARY_COLUMNS)
    write_atomic(Path(out_dir) / SUMMARY_FILE, frame.to_csv(index=False))
    return frame


# ----------------------------------------------------------------------------- plots

#: Columns of each case's ``gait_cycle.csv`` (written by the solver) compared with the baseline,
#: with the clinical quantity (convention) each one is and the sign from the column to it.
COMPARED = [("hip_flexion_r_deg", "hip_flexion", 1.0), ("knee_flexion_r_deg", "knee_flexion", 1.0),
            ("ankle_dorsiflexion_r_deg", "ankle_dorsiflexion", 1.0), ("grf_y_r_bw", "grf_y", 1.0),
            ("ankle_plantarflexion_moment_r_Nm_per_kg", "ankle_moment", 1.0),
            ("knee_extension_moment_r_Nm_per_kg", "knee_moment", 1.0)]
CYCLE_TABLE = "gait_cycle.csv"


def _comparison_figure(plt, baseline, data, case: str, band):
    """The right side's cycle of a case against the baseline's, in the clinical convention, with
    the embedded trial's band (not tracked) and each one's toe-off."""
    fig, axes = plt.subplots(2, 3, figsize=(12, 7))
    for ax, (column, key, sign) in zip(axes.flat, COMPARED):
        convention.draw_band(ax, band, key)
        for table, label, style in ((baseline, BASELINE, dict(color="k", ls="--")), (data, case, dict(color="C3"))):
            if column in table:
                ax.plot(table["cycle_percent"], sign * table[column], lw=1.6, label=label, **style)
                time, vgrf = table["cycle_percent"].to_numpy(), table["grf_y_r_bw"].to_numpy()
                ax.axvline(stride.contact_events(time, vgrf)[1], lw=0.8, label=f"{label} toe-off", **style)
        convention.format_axes(ax, convention.QUANTITIES[key])
    convention.page_title(fig, f"{case} vs {BASELINE} (right side)", band,
                          "predictions compared with the embedded trial")
    convention.page_legend(fig, axes.flat)
    return fig


def plot_study(study: Study, out_dir, done: dict, summary) -> list:
    """``plots/<case>_vs_baseline.png`` for every successful case with a successful baseline, and
    ``plots/summary.png`` (key outcomes per case, from the `summary` table). Returns the files
    written."""
    plt = pyplot()
    out_dir = Path(out_dir)
    plots = out_dir / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    written, band = [], read_normative()
    baseline_table = case_directory(out_dir, BASELINE) / CYCLE_TABLE
    baseline = pd.read_csv(baseline_table) if done.get(BASELINE, {}).get("success") and baseline_table.exists() else None
    for case in study.cases:
        table = case_directory(out_dir, case.name) / CYCLE_TABLE
        if case.name == BASELINE or baseline is None or not done.get(case.name, {}).get("success") or not table.exists():
            continue
        data = pd.read_csv(table)
        fig = _comparison_figure(plt, baseline, data, case.name, band)
        fig.tight_layout(rect=(0, 0.07, 1, 0.9))
        written.append(save_figure(fig, plots / f"{case.name}_vs_baseline.png"))
        plt.close(fig)
    ok = summary[summary["success"] == True]  # noqa: E712 (pandas element-wise)
    if len(ok):
        metrics = ["stride_length_m", "stance_fraction", "peak_ankle_plantarflexion_moment_Nm_per_kg",
                   "mean_activation", "metabolic_cost_J_per_kg_m", "knee_flexion_swing_max_deg"]
        fig, axes = plt.subplots(2, 3, figsize=(12, 6))
        for ax, metric in zip(axes.flat, metrics):
            ax.bar(range(len(ok)), pd.to_numeric(ok[metric], errors="coerce"), color="C0")
            ax.set_xticks(range(len(ok)), ok["case"], rotation=60, ha="right", fontsize=7)
            ax.set_title(metric, fontsize=9)
        fig.tight_layout()
        written.append(save_figure(fig, plots / "summary.png"))
        plt.close(fig)
    return written
