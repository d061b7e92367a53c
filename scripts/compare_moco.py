"""OpenSim Moco's 2D walking example, solved with this toolbox on the imported model.

The problems are :mod:`problems.benchmarks.moco_walking` (Moco's example2DWalking.cpp
``gaitTracking`` and, with ``--predict``, ``gaitPrediction`` warm-started from the tracking
solution); this program times them and compares them with Moco's own solve.

    python scripts/compare_moco.py --out results/moco [--predict] [--jit] [--repeat 3] [--data DIR]

writes ``DIR/summary.json`` (our success, status, iterations, wall_s, objective and its terms next to
Moco's), and ``DIR/tracking/`` (and ``DIR/prediction/``) solutions. ``--repeat N`` solves the
tracking N times and reports median times (the machine is shared); with ``--jit`` the per-point
derivative functions are compiled with gcc and cached on disk (``collocation.codegen``): a run
that compiles is reported separately as the cold run (``compile_s``), the median over the others.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from collocation import solve
from collocation.files import write_atomic
from problems.benchmarks.moco_report import jit_libraries, run_record, summary
from problems.benchmarks.moco_walking import (ACTIVATION_GUESS, DATA_2D, INTERVALS, MOCO, TOLERANCE,
                                              ipopt_options_2d, load_model_2d, load_reference_2d,
                                              prediction_2d, solve_tracking_2d)
from problems.gait import cli
from problems.gait.ocp import costs


@cli.command
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    parser.add_argument("--data", type=Path, default=DATA_2D,
                        help="folder with 2D_gait.osim, referenceCoordinates.sto, referenceGRF.sto")
    parser.add_argument("--hessian", choices=("exact", "limited-memory"), default="exact")
    parser.add_argument("--linear-solver", choices=("mumps", "spral"), default="mumps",
                        help="Ipopt's sparse linear solver (both ship with the casadi wheel)")
    parser.add_argument("--activation-guess", type=float, default=ACTIVATION_GUESS,
                        help="initial activations and excitations (0.01-1)")
    parser.add_argument("--predict", action="store_true", help="also solve the prediction")
    parser.add_argument("--jit", action="store_true",
                        help="compile the per-point derivative functions with gcc (cached on disk)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="solve the tracking this many times, report median times")
    parser.add_argument("--verbose", action="store_true")
    args = parser.parse_args(argv)
    if not (args.data / "2D_gait.osim").is_file():
        parser.error(f"--data: {args.data} has no 2D_gait.osim")
    if not 0.01 <= args.activation_guess <= 1.0:
        parser.error(f"--activation-guess: expected a value in [0.01, 1], got {args.activation_guess}")
    if args.repeat < 1:
        parser.error(f"--repeat: expected a positive integer, got {args.repeat}")
    out = cli.OutputDirectory(args.out)
    model = load_model_2d(args.data)                  # bad model or reference files: exit 2 now
    load_reference_2d(args.data, model)
    runs = []
    for _ in range(args.repeat):
        libraries = jit_libraries()
        model, gp, solution, cpu_s = solve_tracking_2d(
            args.data, args.hessian, args.linear_solver, args.verbose, args.activation_guess,
            args.jit)
        runs.append(run_record(solution, cpu_s, bool(jit_libraries() - libraries)))
    result = {"tracking": summary(solution, costs.values(gp, solution), cpu_s, MOCO, runs,
                                  args.jit),
              "activation_guess": args.activation_guess, "hessian": args.hessian,
              "ipopt_options": ipopt_options_2d(args.linear_solver), "machine": cli.machine()}
    out.start_writing()
    solution.save(args.out / "tracking")
    if args.predict:
        prediction = prediction_2d(model)
        cpu = time.process_time()
        libraries = jit_libraries()
        predicted = solve(prediction.ocp, scheme="hermite_simpson", intervals=INTERVALS,
                          guess=solution, hessian=args.hessian, tol=TOLERANCE, max_iter=3000,
                          verbose=args.verbose, ipopt_options=ipopt_options_2d(args.linear_solver),
                          jit=args.jit)
        predicted.save(args.out / "prediction")
        result["prediction"] = {"success": predicted.success, "status": predicted.status,
                                "iterations": predicted.iterations, "wall_s": predicted.wall_s,
                                "cpu_s": time.process_time() - cpu, "build_s": predicted.build_s,
                                "jit": args.jit, "compiled": bool(jit_libraries() - libraries),
                                "objective": predicted.objective, "final_time": predicted.tf}
    write_atomic(args.out / "summary.json", json.dumps(result, indent=2, default=float))
    out.finish()
    print(json.dumps(result, indent=2, default=float))
    return 0 if solution.success and result.get("prediction", {"success": True})["success"] else 1


if __name__ == "__main__":
    sys.exit(main())
