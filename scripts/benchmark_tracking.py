#!/usr/bin/env python
"""Benchmark gait tracking: warm start vs naive guess, exact vs limited-memory Hessian, and the
Moco 2D walking comparison case. Prints one JSON object (and writes it with --json PATH).

    python scripts/benchmark_tracking.py                 # every case (several minutes)
    python scripts/benchmark_tracking.py --quick         # 20 intervals, no Hessian comparison
    python scripts/benchmark_tracking.py --cases warm torque --repeat 3   # medians of 3 solves

Cases: ``warm`` (default tracking of the embedded trial: compliant tendons, 50 Hermite-Simpson
intervals, tol 1e-4, inverse-dynamics warm start), ``naive`` (same from the standing guess),
``limited_memory`` (warm, limited-memory Hessian), ``torque`` (torque-driven, warm), ``moco``
(Moco's 2D walking reference, half cycle 0.47 s, symmetric, tracked with our gait model; Moco's
own solve: compare_moco.MOCO). The report starts with the machine and its load; wall times
are medians over --repeat solves (every run's in ``wall_s_runs``). Exit status 1 if a case did
not converge.
"""
import argparse
import json
import statistics
import sys
import time
from pathlib import Path

# collocation first: it sets one BLAS/OpenMP thread before numpy is imported
from collocation.files import json_safe, write_atomic
from problems.benchmarks.moco_walking import DATA_2D as DEFAULT_DATA, FINAL_TIME, MOCO
from problems.gait import cli

MOCO_BODY_MASS = 62.0    # kg: sum of the body masses in 2D_gait.osim
MOCO_HEIGHT = 1.65       # m: Winter's femur length 0.245 H matches 2D_gait.osim's 0.404 m femur
CASES = ("warm", "naive", "limited_memory", "torque", "moco")


def run_case(name, intervals, tol, moco_data=DEFAULT_DATA):
    from problems.gait.ocp import costs
    from problems.gait.ocp.tracking import track_gait
    from problems.gait.results.metrics import tracking_errors
    from problems.gait.results.tables import derived_tables

    options = {"warm": {}, "naive": {"guess": "standing"}, "limited_memory": {"hessian": "limited-memory"},
               "torque": {"actuation": "torque"}, "moco": {}}[name]
    data, model = None, None
    if name == "moco":
        model = moco_model()
        data = moco_reference(model, moco_data)
    cpu = time.process_time()
    result = track_gait(data, model, intervals=intervals, tol=tol, **options)
    cpu = time.process_time() - cpu
    solution, problem = result.solution, result.problem
    errors = tracking_errors(problem.gait, problem.reference, derived_tables(problem.gait, solution))
    row = {"case": name, "actuation": [type(b).__name__ for b in problem.gait.actuation], "guess": result.guess,
           "hessian": options.get("hessian", "exact"), "intervals": intervals, "scheme": solution.scheme,
           "tol": tol, "success": solution.success, "status": solution.status,
           "iterations": solution.iterations, "wall_s": solution.wall_s, "cpu_s": cpu,
           "build_s": solution.build_s,
           "nlp_eval_s": solution.nlp_eval_s, "ipopt_s": solution.ipopt_s,
           "s_per_iteration": solution.wall_s / max(solution.iterations, 1),
           "objective": solution.objective, "objective_terms": costs.values(problem.gait, solution),
           "mean_rms_angle_deg": errors["mean_rms_angle_deg"], "rms_angle_deg": errors["rms_angle_deg"],
           "rms_grf_bw": errors["rms_grf_bw"], "max_defect": solution.max_defect}
    if name == "moco":
        row["moco"] = {**MOCO, "s_per_iteration": MOCO["wall_s"] / MOCO["iterations"]}
        row["speedup_vs_moco_wall"] = MOCO["wall_s"] / solution.wall_s
    return row


def repeated_case(name, intervals, tol, repeat, moco_data):
    """run_case `repeat` times: the first run's row with the median wall and CPU times."""
    runs = [run_case(name, intervals, tol, moco_data) for _ in range(repeat)]
    row = runs[0]
    for key in ("wall_s", "cpu_s"):
        row[f"{key}_runs"] = [r[key] for r in runs]
        row[key] = statistics.median(row[f"{key}_runs"])
    row["s_per_iteration"] = row["wall_s"] / max(row["iterations"], 1)
    return row


def moco_reference(model, folder=DEFAULT_DATA):
    from problems.gait.ocp.reference import reference_from_opensim

    coordinates, grf = folder / "referenceCoordinates.sto", folder / "referenceGRF.xml"
    if not coordinates.exists():
        raise FileNotFoundError(f"{coordinates} (the Moco example data) is not available")
    reference = reference_from_opensim(coordinates, grf, model=model, lowpass_hz=6.0, symmetric=True)
    if abs(reference.duration - FINAL_TIME) > 1e-3:
        raise ValueError(f"{coordinates}: expected a half cycle of {FINAL_TIME} s")
    return reference


def moco_model():
    from problems.musculoskeletal import gait_model
    return gait_model(body_mass=MOCO_BODY_MASS, height=MOCO_HEIGHT)


@cli.command
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", nargs="+", choices=CASES, default=None)
    parser.add_argument("--intervals", type=cli.positive_int, default=50)
    parser.add_argument("--tol", type=cli.positive_float, default=1e-4)
    parser.add_argument("--repeat", type=cli.positive_int, default=1,
                        help="solves per case, median wall time reported (default 1)")
    parser.add_argument("--quick", action="store_true", help="20 intervals, no limited-memory case")
    parser.add_argument("--moco-data", type=Path, default=DEFAULT_DATA,
                        help="folder of Moco's 2D walking example (the moco case)")
    parser.add_argument("--json", help="also write the JSON here")
    args = parser.parse_args(argv)
    intervals = 20 if args.quick else args.intervals
    cases = args.cases or [c for c in CASES if not (args.quick and c == "limited_memory")]
    rows, machine = [], cli.machine()
    for case in cases:
        try:
            rows.append(repeated_case(case, intervals, args.tol, args.repeat, args.moco_data))
        except FileNotFoundError as missing:
            rows.append({"case": case, "skipped": str(missing)})
        print(json.dumps(json_safe(rows[-1])), file=sys.stderr, flush=True)
    by_case = {row["case"]: row for row in rows}
    comparison = {}
    if "iterations" in by_case.get("warm", {}) and "iterations" in by_case.get("naive", {}):
        warm, naive = by_case["warm"], by_case["naive"]
        comparison = {"warm_fewer_iterations": warm["iterations"] < naive["iterations"],
                      "iterations_warm_vs_naive": [warm["iterations"], naive["iterations"]],
                      "wall_s_warm_vs_naive": [warm["wall_s"], naive["wall_s"]]}
    machine["load_average_at_end"] = cli.machine()["load_average_1_5_15_min"]
    report = json_safe({"machine": machine, "repeat": args.repeat, "rows": rows,
                        "warm_vs_naive": comparison})
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        write_atomic(Path(args.json), text)
    failed = [row["case"] for row in rows if row.get("success") is False]
    if failed:
        print(f"not converged: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
