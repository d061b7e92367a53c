#!/usr/bin/env python
"""Benchmark of predictive gait: the baseline and a plantarflexor-weakness continuation.

    python scripts/benchmark_prediction.py [--intervals 50] [--speed 1.3] [--steps 1.0 0.8 0.6 0.4]
                                           [--json PATH]

Solves the baseline (default warm start: inverse dynamics of the embedded trial, solved first at
the trial's own speed, then continued to the given speed; its time counts) at the given mesh,
then weakens the plantarflexors (soleus, gastrocnemius, both sides) step by step, each step
warm-started from the previous solution. Prints one JSON object: the machine and its load, per
solve the wall time (build + Ipopt), iterations, time per iteration, status and the gait
outcomes, plus the checks of the targets (TARGETS below). The problem is non-convex, so the
baseline is also re-solved from the first weakened solution and the better of its two local
optima is the reference. --repeat N solves the baseline N times and reports the median times.
Exit status 1 when a target is missed (the failed checks are printed on stderr).
"""
import argparse
import json
import statistics
import sys
import time

from problems.gait import cli     # first: it imports collocation, which sets one BLAS thread

#: The documented targets (README, "What-if studies"). Walking ranges from the literature:
#: stance % = 64.2 - 3.5 v +- 5 (Kirtley, Whittle & Jefferson 1985, J Biomed Eng 7:282; +-5 is two
#: between-subject SDs, see tests/test_link_segment.py); step length s/l = 1.1 sqrt(v / sqrt(g l))
#: +- 0.2 with l the leg length (Hof, Geelen & Van den Berg 1983, J Biomech 16:523), l = 0.53 of
#: body height (Winter 2009, Fig. 4.1); vertical GRF peaks near 1.2 body weights at 1.5 m/s
#: (Keller et al. 1996, Clin Biomech 11:253), here 1.0-1.4 BW with a mid-stance dip; swing knee
#: flexion 60.5 +- 10 deg (Schwartz, Rozumalski & Trost 2008, J Biomech 41:1639).
TARGETS = {"baseline_wall_s": 120.0, "continuation_step_wall_s": 60.0, "stance_tolerance": 5.0,
           "step_length_tolerance": 0.2, "leg_length_fraction": 0.53, "vgrf_peaks_bw": (1.0, 1.4),
           "knee_flexion_swing_deg": (50.5, 70.5)}


def parse_arguments(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--intervals", type=cli.positive_int, default=50)
    parser.add_argument("--speed", type=cli.positive_float, default=1.3)
    parser.add_argument("--steps", type=float, nargs="+", default=[0.8, 0.6, 0.4],
                        help="plantarflexor strength factors after the baseline (default 0.8 0.6 0.4)")
    parser.add_argument("--repeat", type=cli.positive_int, default=1,
                        help="solve the baseline this many times, report median times (default 1)")
    parser.add_argument("--json", help="also write the JSON here")
    return parser.parse_args(argv)


def row(label, result):
    from problems.gait.results.metrics import prediction_metrics

    m = prediction_metrics(result)
    keys = ["status", "success", "iterations", "wall_s", "total_iterations", "total_wall_s",
            "speed_stage", "stride_length_m", "stride_time_s", "stride_time_at_bound",
            "stance_fraction", "vgrf_peaks_bw", "peak_vgrf_bw", "knee_flexion_swing_max_deg",
            "peak_ankle_plantarflexion_moment_Nm_per_kg",
            "peak_ankle_plantarflexion_muscle_moment_Nm_per_kg", "metabolic_cost_J_per_kg_m"]
    out = {"case": label, **{k: m[k] for k in keys}}
    out["build_s"] = result.solution.build_s
    out["t_per_iter_s"] = (m["wall_s"] - result.solution.build_s) / max(m["iterations"], 1)
    return out


def walking_checks(baseline, speed, height) -> dict:
    """The baseline's gait against the literature ranges of TARGETS."""
    peaks = baseline["vgrf_peaks_bw"] or [float("nan")] * 3
    stance = 64.2 - 3.5 * speed
    leg = TARGETS["leg_length_fraction"] * height
    step = 1.1 * (speed / (9.81 * leg) ** 0.5) ** 0.5 * leg
    low, high = TARGETS["vgrf_peaks_bw"]
    knee_low, knee_high = TARGETS["knee_flexion_swing_deg"]
    return {
        f"stance_{stance:.1f}_pm_5_percent": abs(100 * baseline["stance_fraction"] - stance) <= TARGETS["stance_tolerance"],
        f"stride_length_{2 * step:.2f}_pm_{2 * 0.2 * leg:.2f}_m":
            abs(baseline["stride_length_m"] - 2 * step) <= 2 * TARGETS["step_length_tolerance"] * leg,
        f"vgrf_double_hump_peaks_{low:g}_{high:g}_bw": bool(low <= peaks[0] <= high and low <= peaks[2] <= high
                                                           and peaks[1] < min(peaks[0], peaks[2])),
        f"knee_flexion_swing_{knee_low:g}_{knee_high:g}_deg": knee_low <= baseline["knee_flexion_swing_max_deg"] <= knee_high,
    }


def checks(first, baseline, steps, speed, height):
    """first: the baseline solved from the default warm start (timed); baseline: the better optimum."""
    moments = [baseline] + steps
    converged = [r for r in moments if r["success"]]
    return {
        "baseline_converged": first["success"],
        f"baseline_wall_le_{TARGETS['baseline_wall_s']:g}_s": first["total_wall_s"] <= TARGETS["baseline_wall_s"],
        f"continuation_steps_le_{TARGETS['continuation_step_wall_s']:g}_s":
            all(r["wall_s"] <= TARGETS["continuation_step_wall_s"] for r in steps),
        "all_steps_converged": all(r["success"] for r in steps),
        **walking_checks(baseline, speed, height),
        "weakness_lowers_plantarflexor_muscle_moment": len(converged) > 1 and all(
            b["peak_ankle_plantarflexion_muscle_moment_Nm_per_kg"]
            < a["peak_ankle_plantarflexion_muscle_moment_Nm_per_kg"]
            for a, b in zip(converged, converged[1:])),
    }


def timed(label, *args):
    """(result, row) of predict(*args), the row with the process CPU time of the whole call
    (wall times grow with the machine's load, CPU times much less)."""
    from problems.gait.ocp.prediction import predict
    cpu = time.process_time()
    result = predict(*args)
    out = row(label, result)
    out["total_cpu_s"] = time.process_time() - cpu
    return result, out


def timed_baseline(model, settings, repeat):
    """The baseline solved `repeat` times: (first result, its row with median times over the runs)."""
    solved = [timed("baseline", model, [], settings) for _ in range(repeat)]
    first = solved[0][1]
    for key in ("wall_s", "total_wall_s", "total_cpu_s"):
        first[f"{key}_runs"] = [r[key] for _, r in solved]
        first[key] = statistics.median(first[f"{key}_runs"])
    return solved[0][0], first


@cli.command
def main(argv=None) -> int:
    args = parse_arguments(argv)
    from problems.gait.ocp.prediction import PredictionSettings, default_model, embedded_reference, predict

    settings = PredictionSettings(speed=args.speed, intervals=args.intervals)
    settings.validate()
    machine = cli.machine()
    model = default_model()
    baseline, first = timed_baseline(model, settings, args.repeat)
    rows, steps_solutions = [], []
    guess = baseline.solution if baseline.solution.success else "inverse_dynamics"
    for strength in args.steps:
        label = f"weaken:plantarflexors={strength:g}"
        result, step = timed(label, model, [label], settings, guess)
        rows.append(step)
        if result.solution.success:
            guess = result.solution
            steps_solutions.append(result.solution)
    base = first
    # The problem is non-convex: re-solve the baseline from the first weakened solution too and
    # keep the better local optimum (lower objective), so the trend is not a local-optimum artefact.
    restart = None
    if rows and steps_solutions:
        again = predict(model, [], settings, steps_solutions[0])
        restart = row("baseline restarted from the first step", again)
        restart["objective"] = again.solution.objective
        base["objective"] = baseline.solution.objective
        if again.solution.success and again.solution.objective < baseline.solution.objective:
            base, restart = restart, base
    verdict = checks(first, base, rows, args.speed, embedded_reference().height)
    report = {"machine": {**machine, "load_average_at_end": cli.machine()["load_average_1_5_15_min"]},
              "intervals": args.intervals, "speed_m_per_s": args.speed, "scheme": settings.scheme,
              "actuation": settings.actuation, "repeat": args.repeat, "baseline": base,
              "other_baseline_optimum": restart, "continuation": rows, "checks": verdict}
    text = json.dumps(report, indent=2, default=float)
    print(text)
    if args.json:
        from collocation.files import write_atomic
        from pathlib import Path
        write_atomic(Path(args.json), text)
    missed = [name for name, ok in verdict.items() if not ok]
    if missed:
        print(f"targets missed: {', '.join(missed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
