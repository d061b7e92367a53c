"""Our solve of a Moco example next to Moco's own result: the records of ``summary.json``
(``scripts/compare_moco.py``, ``scripts/compare_moco_3d.py``)."""
from __future__ import annotations

import statistics

from collocation.codegen import cache_dir


def run_record(solution, cpu_s: float, compiled: bool) -> dict:
    """Timings of one solve; compiled: it built a new JIT library (a cold run)."""
    return {"wall_s": solution.wall_s, "cpu_s": cpu_s, "build_s": solution.build_s,
            "iterations": solution.iterations, "objective": solution.objective,
            "compiled": compiled}


def summary(solution, terms: dict, cpu_s: float, moco: dict, runs=None, jit: bool = False) -> dict:
    """Our result next to Moco's (`moco`: success, iterations, wall_s, objective, terms); cpu_s:
    process time of the solve (the machine is shared, so wall time includes waiting for a core;
    gcc runs in a child process, outside cpu_s).

    runs: run_record of repeated identical solves; wall_s, cpu_s and build_s are then medians over
    the runs that did not compile, the compiling (cold) run is reported with compile_s, the extra
    build time it took."""
    runs = runs or [run_record(solution, cpu_s, False)]
    warm = [r for r in runs if not r["compiled"]] or runs
    cold = [r for r in runs if r["compiled"]]
    median = {key: statistics.median(r[key] for r in warm) for key in ("wall_s", "cpu_s", "build_s")}
    ours = {"success": solution.success, "status": solution.status,
            "iterations": solution.iterations, **median,
            "time_per_iteration_s": median["wall_s"] / max(solution.iterations, 1),
            "objective": solution.objective, "terms": terms, "max_defect": solution.max_defect,
            "max_path_violation": solution.max_path_violation, "jit": jit, "runs": runs}
    for share in ("nlp_eval_s", "ipopt_s"):
        if hasattr(solution, share):
            ours[share] = getattr(solution, share)
    if cold:
        ours["cold_wall_s"] = cold[0]["wall_s"]
        ours["compile_s"] = cold[0]["build_s"] - median["build_s"]
    gap = (solution.objective - moco["objective"]) / moco["objective"]
    wall = median["wall_s"]
    return {"ours": ours, "moco": moco, "objective_relative_difference": gap,
            "speedup_wall": moco["wall_s"] / wall if wall > 0 else None}


def jit_libraries() -> set:
    """Compiled JIT libraries in the engine's cache (to tell a compiling run from a cached one)."""
    return set(cache_dir().glob("*.so")) if cache_dir().is_dir() else set()
