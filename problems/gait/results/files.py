"""Result files of a gait solve: CSV tables, OpenSim ``.sto`` files, plots, the engine's solution
files under ``solution/`` and ``summary.json`` (written last, every file atomically).

Tables (:func:`problems.gait.results.tables.derived_tables`): ``angles.csv`` (deg / m),
``velocities.csv``, ``moments.csv``, ``grf.csv`` and each actuation block's (``activations.csv``,
``muscle_forces.csv``, ``reserves.csv``, ...). OpenSim files: ``coordinates.sto``
(inDegrees=yes), ``grf.sto`` (``ground_force_r_vx`` ...) and each block's (``activations.sto``).
Plots: ``angles.png`` (with the reference's ±SD band), ``grf.png``, ``activations.png``.
"""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import pandas as pd

from collocation.files import json_safe, write_atomic
from problems.gait.data import io
from problems.gait.ocp import costs
from problems.gait.ocp.prediction import PredictionResult, embedded_reference
from problems.gait.ocp.naming import AXES
from problems.gait.ocp.problem import GaitOCP
from problems.gait.ocp.tracking import TrackingResult
from problems.gait.results.plots import plot_activations, plot_angles, plot_grf
from problems.gait.results.metrics import prediction_metrics, tracking_errors
from problems.gait.results.resimulation import resimulate
from problems.gait.results.tables import derived_tables, gait_cycle_table


def write_outputs(gp: GaitOCP, solution, directory, *, reference, guess: str,
                  extra: dict | None = None, plots: bool = True) -> dict:
    """Every table, .sto file, plot and ``summary.json`` of a gait solve; errors against
    `reference` (the tracked data, or data to compare with). Returns the summary."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    tables = derived_tables(gp, solution)
    for table_name, table in tables.items():
        write_atomic(directory / f"{table_name}.csv", table.to_csv(index=False, float_format="%.8g"))
    _write_sto_files(gp, solution, tables, directory)
    solution.save(directory / "solution")
    summary = {
        "status": solution.status, "success": solution.success, "message": solution.message,
        "objective": solution.objective, "objective_terms": costs.values(gp, solution),
        "iterations": solution.iterations, "wall_s": solution.wall_s, "build_s": solution.build_s,
        "nlp_eval_s": solution.nlp_eval_s, "ipopt_s": solution.ipopt_s,
        "time_per_iteration_s": solution.wall_s / max(solution.iterations, 1),
        "intervals": int(len(solution.mesh) - 1), "scheme": solution.scheme,
        "actuation": [type(block).__name__ for block in gp.actuation], "boundary": gp.boundary,
        "guess": guess, "duration_s": float(reference.duration), "data": reference.source,
        "max_defect": solution.max_defect, "max_path_violation": solution.max_path_violation,
        **tracking_errors(gp, reference, tables), **(extra or {}),
        "resimulation": resimulate(gp, solution) if solution.success else "skipped: not converged",
    }
    if plots:
        plot_angles(gp, tables["angles"], reference, directory / "angles.png")
        plot_grf(tables["grf"], reference, directory / "grf.png")
        if "activations" in tables:
            plot_activations(tables["activations"], directory / "activations.png")
    write_atomic(directory / "summary.json", json.dumps(json_safe(summary), indent=2))
    return summary


def write_tracking(result: TrackingResult, directory, plots: bool = True) -> dict:
    """The files of a tracking result (see :func:`write_outputs`)."""
    problem = result.problem
    return write_outputs(problem.gait, result.solution, directory, reference=problem.reference,
                         guess=result.guess, plots=plots)


def write_prediction(result: PredictionResult, directory, plots: bool = True) -> dict:
    """The files of a prediction: those of :func:`write_outputs` compared with the embedded trial
    (not tracked), ``gait_cycle.csv`` and every outcome of
    :func:`~problems.gait.results.metrics.prediction_metrics` in ``summary.json``."""
    directory = Path(directory)
    problem, solution = result.problem, result.solution
    cycle = gait_cycle_table(problem.gait, solution)
    write_atomic(directory / "gait_cycle.csv", cycle.to_csv(index=False, float_format="%.6g"))
    settings = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(problem.settings).items()}
    extra = {**prediction_metrics(result), "duration_s": float(solution.tf - solution.t0),
             "alterations": [a.spec() for a in result.alterations], "settings": settings,
             "comparison_data": "tracking-error keys (rms_*) compare the prediction with the "
                                "embedded measured trial; they are not tracked"}
    return write_outputs(problem.gait, solution, directory, guess=result.guess, extra=extra,
                         reference=embedded_reference(symmetric=problem.cycles == 0.5),
                         plots=plots)


def _write_sto_files(gp: GaitOCP, solution, tables: dict, directory: Path) -> None:
    q = solution.evaluate(gp.q)
    coordinates = pd.DataFrame({"time": solution.time,
                                **{c: q[:, i] for i, c in enumerate(gp.coordinates)}})
    io.write_sto(directory / "coordinates.sto", coordinates, in_degrees=True, name="coordinates")
    grf = tables["grf"]
    forces = {"time": grf["time"]}
    zero = 0.0 * grf["time"]
    for side in gp.grf:             # OpenSim's GRF columns (a planar model's z components are 0)
        forces.update({f"ground_force_{side}_v{a}": grf.get(f"force_{a}_{side}_N", zero) for a in AXES})
        forces.update({f"ground_force_{side}_p{a}": grf.get(f"cop_{a}_{side}", zero) for a in AXES})
        forces.update({f"ground_torque_{side}_{a}": grf.get(f"free_moment_{side}_Nm", zero) if a == "y"
                       else zero for a in AXES})
    io.write_sto(directory / "grf.sto", pd.DataFrame(forces), name="grf")
    for block in gp.actuation:
        for file_name, columns in block.sto_files(gp, solution).items():
            io.write_sto(directory / file_name, pd.DataFrame({"time": solution.time, **columns}),
                         name=Path(file_name).stem)
