#!/usr/bin/env python
"""Track a measured gait cycle with the planar musculoskeletal model.

    python scripts/track_gait.py --out results/tracking
    python scripts/track_gait.py --data my_cycle.csv --intervals 50 --scheme radau3 --out DIR
    python scripts/track_gait.py --torque-driven --out DIR

Writes tables (CSV), OpenSim .sto files, PNG plots and DIR/summary.json; a live line per solve
on stderr (--quiet: none). Exit status: 0 converged, 1 Ipopt did not converge (files are still
written, with "success": false), 2 bad input, 130 interrupted (Ctrl-C: nothing written).
"""
import argparse
import sys

from problems.gait import cli     # first: it imports collocation, which sets one BLAS thread


def parse_arguments(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", help="gait-cycle table CSV (default: the embedded trial)")
    parser.add_argument("--intervals", type=cli.positive_int, default=50, help="mesh intervals (default 50)")
    parser.add_argument("--scheme", default="hermite_simpson",
                        help="hermite_simpson (default), trapezoidal, radau<k> (k = 1-9, e.g. "
                             "radau3; radau = radau3), backward_euler")
    actuation = parser.add_mutually_exclusive_group()
    actuation.add_argument("--torque-driven", action="store_true", help="ideal joint torques, no muscles")
    actuation.add_argument("--rigid-tendon", action="store_true", help="muscles with rigid tendons")
    parser.add_argument("--full-cycle", action="store_true",
                        help="track the whole cycle, periodic (default: symmetric half cycle)")
    parser.add_argument("--guess", choices=("inverse_dynamics", "standing"), default="inverse_dynamics",
                        help="initial guess (default: inverse dynamics + static optimization)")
    parser.add_argument("--hessian", choices=("exact", "limited-memory"), default="exact")
    parser.add_argument("--tol", type=cli.positive_float, default=1e-4, help="Ipopt tolerance (default 1e-4)")
    parser.add_argument("--max-iter", type=cli.positive_int, default=1000, help="Ipopt iteration limit (default 1000)")
    parser.add_argument("--verbose", action="store_true", help="show Ipopt's iterations")
    cli.add_quiet(parser)
    parser.add_argument("--out", required=True, help="output directory")
    return parser.parse_args(argv)


@cli.command
def main(argv=None) -> int:
    args = parse_arguments(argv)
    from problems.gait.ocp.tracking import track_gait
    from problems.gait.results.files import write_tracking

    out = cli.OutputDirectory(args.out)
    actuation = "torque" if args.torque_driven else "rigid" if args.rigid_tendon else "compliant"
    result = track_gait(args.data, actuation=actuation, symmetric=not args.full_cycle,
                        intervals=args.intervals, scheme=args.scheme, guess=args.guess,
                        tol=args.tol, hessian=args.hessian, max_iter=args.max_iter,
                        verbose=args.verbose, progress=cli.progress(args))
    out.start_writing()
    summary = write_tracking(result, args.out)
    out.finish()
    angles = ", ".join(f"{k} {v:.1f}" for k, v in summary["rms_angle_deg"].items())
    print(f"{summary['status']}: {summary['iterations']} iterations, {summary['wall_s']:.1f} s, "
          f"objective {summary['objective']:.5g}")
    print(f"RMS angle error (deg): {angles}")
    if summary["rms_grf_bw"] is not None:
        print(f"RMS GRF error: {summary['rms_grf_bw']:.3f} body weights")
    return cli.exit_status(summary, args.out)


if __name__ == "__main__":
    sys.exit(main())
