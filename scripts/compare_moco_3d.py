"""OpenSim Moco's 3-D walking example, solved with this toolbox on the imported model.

The problems are :mod:`problems.benchmarks.moco_walking_3d` (Moco's example3DWalking.cpp:
MocoTrack of a measured walk, torque-driven, then muscle-driven from the torque-driven solution);
this program times them and compares them with Moco's own solves.

    python scripts/compare_moco_3d.py --out results/moco3d [--torque-only] [--jit] [--repeat N]
        [--muscle-guess torque|inverse-dynamics|both] [--data DIR]

writes ``DIR/summary.json`` (``torque.ours``, ``torque.moco``, ``muscle.ours``, ``muscle.moco``:
success, status, iterations, wall_s, cpu_s, build_s, objective, terms; tracking errors; the
activations against EMG), and per problem ``DIR/torque/``, ``DIR/muscle/``: tables, ``.sto``
files and ``model.osim`` that open in OpenSim, plots (kinematics, kinetics, GRF, activations,
activations against EMG), the solution; a live progress line per solve on stderr (``--quiet``:
none). ``--muscle-guess both`` also solves the muscle-driven problem from our own warm start
(inverse dynamics and static optimization of the data), reported as ``muscle.ours_inverse_dynamics``.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd

from collocation.files import json_safe, write_atomic
from problems.benchmarks import moco_walking_3d as mw
from problems.benchmarks.moco_report import jit_libraries, run_record, summary
from problems.gait import cli
from problems.gait.data.io import read_sto
from problems.gait.ocp import costs
from problems.gait.ocp.warm_start import inverse_dynamics_guess
from problems.gait.results import electromyography
from problems.gait.results.files import write_outputs


def parse_arguments(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    parser.add_argument("--data", type=Path, default=mw.DATA_3D,
                        help=f"folder with {mw.MODEL_FILE} and the example's files (default: {mw.DATA_3D})")
    parser.add_argument("--torque-only", action="store_true", help="solve the torque-driven problem only")
    parser.add_argument("--muscle-guess", choices=("torque", "inverse-dynamics", "both"), default="torque",
                        help="the muscle-driven problem's initial guess: the torque-driven solution's "
                             "states (Moco's example, default), inverse dynamics + static "
                             "optimization, or both (two solves)")
    parser.add_argument("--jit", action="store_true",
                        help="compile the per-point derivative functions with gcc (cached on disk)")
    parser.add_argument("--repeat", type=cli.positive_int, default=1,
                        help="solve each problem this many times, report median times (default 1)")
    parser.add_argument("--max-iter", type=cli.positive_int, default=3000,
                        help="Ipopt iteration limit (default 3000)")
    parser.add_argument("--no-plots", action="store_true", help="write no figures")
    parser.add_argument("--verbose", action="store_true", help="show Ipopt's iterations")
    cli.add_quiet(parser)
    args = parser.parse_args(argv)
    missing = [f for f in (mw.MODEL_FILE, mw.PATH_SET, mw.GEOMETRY_SET, *mw.FORCE_SETS,
                           mw.COORDINATES, mw.EXTERNAL_LOADS) if not (args.data / f).is_file()]
    if missing:
        parser.error(f"--data: {args.data} lacks {missing}")
    return args


def solve_repeated(gp, guess, args, stage: str) -> tuple:
    """(last Solution, run records) of ``--repeat`` identical solves."""
    runs = []
    for _ in range(args.repeat):
        libraries = jit_libraries()
        solution, cpu_s = mw.solve_tracking_3d(gp, guess, verbose=args.verbose, jit=args.jit,
                                               max_iter=args.max_iter, progress=cli.progress(args),
                                               stage=stage)
        runs.append(run_record(solution, cpu_s, bool(jit_libraries() - libraries)))
    return solution, runs


def report(gp, reference, solution, runs, moco: dict, directory: Path, guess: str, args) -> dict:
    """Files of one solve in `directory`, and its record of summary.json."""
    written = write_outputs(gp, solution, directory, reference=reference, guess=guess,
                            plots=not args.no_plots)
    record = summary(solution, costs.values(gp, solution), runs[-1]["cpu_s"], moco, runs, args.jit)
    record["guess"] = guess
    record["tracking"] = {key: written[key] for key in ("rms_angle_deg", "mean_rms_angle_deg",
                                                        "rms_translation_m", "rms_grf_bw",
                                                        "rms_grf_bw_components")}
    return record


def compare_with_emg(gp, solution, data: Path, directory: Path, plots: bool) -> dict:
    """Activations of the muscle-driven solution against the example's EMG envelopes."""
    emg, _ = read_sto(data / mw.EMG)
    activations = pd.DataFrame(gp.muscles.tables(gp, solution)["activations"],
                               index=pd.Index(solution.time, name="time"))
    result = electromyography.compare(activations, emg, source=str(data / mw.EMG))
    if plots:
        electromyography.plot(activations, emg, result, directory / "activations_emg.png")
    return result


def muscle_driven(base, torque_solution, args) -> dict:
    """The muscle-driven problem from the guesses ``--muscle-guess`` names."""
    model = mw.muscle_model_3d(base)
    reference = mw.load_reference_3d(model, args.data)
    gp = mw.tracking_3d(model, reference, muscle_driven=True)
    guesses = {"torque": ("torque-driven solution's states", lambda: mw.states_guess(gp, torque_solution)),
               "inverse-dynamics": ("inverse dynamics + static optimization",
                                    lambda: inverse_dynamics_guess(gp, reference))}
    chosen = ["torque", "inverse-dynamics"] if args.muscle_guess == "both" else [args.muscle_guess]
    records = {}
    for key in chosen:
        label, make = guesses[key]
        solution, runs = solve_repeated(gp, make(), args, f"muscle-driven, guess: {label}")
        directory = args.out / ("muscle" if key == chosen[0] else "muscle_inverse_dynamics")
        records[key] = report(gp, reference, solution, runs, mw.MOCO["muscle"], directory, label, args)
        records[key]["emg"] = compare_with_emg(gp, solution, args.data, directory, not args.no_plots)
    result = records[chosen[0]]
    if len(chosen) > 1:
        result["ours_inverse_dynamics"] = records[chosen[1]]["ours"]
    return result


@cli.command
def main(argv=None) -> int:
    args = parse_arguments(argv)
    out = cli.OutputDirectory(args.out)
    base = mw.base_model_3d(args.data)                       # bad model files: exit 2 now
    model = mw.torque_model_3d(base)
    reference = mw.load_reference_3d(model, args.data)
    gp = mw.tracking_3d(model, reference, muscle_driven=False)
    solution, runs = solve_repeated(gp, mw.initial_guess(gp, reference), args, "torque-driven")
    out.start_writing()
    result = {"torque": report(gp, reference, solution, runs, mw.MOCO["torque"], args.out / "torque",
                               "tracked states", args)}
    if not args.torque_only:
        result["muscle"] = muscle_driven(base, solution, args)
    result.update({"intervals": mw.INTERVALS, "scheme": "radau3", "tolerance": mw.TOLERANCE,
                   "constraint_tolerance": mw.CONSTRAINT_TOLERANCE, "machine": cli.machine()})
    write_atomic(args.out / "summary.json", json.dumps(json_safe(result), indent=2))
    out.finish()
    for case in ("torque", "muscle"):
        if case in result:
            ours, moco = result[case]["ours"], result[case]["moco"]
            print(f"{case}: {ours['status']}, {ours['iterations']} iterations, {ours['wall_s']:.1f} s "
                  f"wall (Moco {moco['iterations']}, {moco['wall_s']:.0f} s), objective "
                  f"{ours['objective']:.6g} (Moco {moco['objective']:.6g}, "
                  f"{100 * result[case]['objective_relative_difference']:+.2f} %)")
    solved = [result[c]["ours"]["success"] for c in ("torque", "muscle") if c in result]
    return cli.CONVERGED if all(solved) else cli.NOT_CONVERGED


if __name__ == "__main__":
    sys.exit(main())
