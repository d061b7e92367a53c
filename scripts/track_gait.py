#!/usr/bin/env python
"""Track measured gait: a gait-cycle table with the planar model, or an OpenSim trial with any
imported OpenSim model (MocoTrack's problem).

    python scripts/track_gait.py --out results/tracking
    python scripts/track_gait.py --data my_cycle.csv --intervals 50 --scheme radau3 --out DIR
    python scripts/track_gait.py --torque-driven --out DIR
    python scripts/track_gait.py --model M.osim [--path-set SET.xml] [--force-set F.xml ...]
        [--contact-geometry-set G.xml] --coordinates C.sto --external-loads L.xml
        [--torque-driven] [--t0 S --t1 S --mesh-interval S] --out DIR

With ``--model``: the model's coordinates (values and their time derivatives) and the foot
contacts' ground reactions are tracked with Moco's goals (:mod:`problems.gait.ocp.motion_tracking`,
the weights of Moco's example3DWalking by default), rigid-tendon muscles and the model's
coordinate actuators drive it (``--torque-driven``: the muscles removed, reserve actuators on every
other joint coordinate, as Moco's ModOpRemoveMuscles + ModOpAddReserves), Legendre-Gauss-Radau
collocation of degree 3 over intervals of ``--mesh-interval`` seconds.

Writes tables (CSV), one full stride for OpenSim (model.osim, coordinates.sto, states.sto, grf.mot +
external_loads.xml, activations.sto), clinical figures (kinematics, kinetics, grf, activations
.png against the tracked data) and DIR/summary.json; a live line per solve on stderr (--quiet:
none). Exit status: 0 converged, 1 Ipopt did not converge (files are still written, with
"success": false), 2 bad input, 130 interrupted (Ctrl-C: nothing written).
"""
import argparse
import math
import sys
from pathlib import Path

from problems.gait import cli     # first: it imports collocation, which sets one BLAS thread

MOCO_WEIGHTS = {"state": 0.05, "control": 0.1, "contact": 5e-3}      # example3DWalking.cpp
RESERVES = (500.0, 1.0)           # N·m optimal force, control bound (example3DWalking.cpp)


def parse_arguments(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", help="gait-cycle table CSV (default: the embedded trial)")
    parser.add_argument("--intervals", type=cli.positive_int, default=50, help="mesh intervals (default 50)")
    parser.add_argument("--scheme", default=None,
                        help="hermite_simpson (default for tables), trapezoidal, radau<k> (k = 1-9, "
                             "e.g. radau3, the default with --model; radau = radau3), backward_euler")
    actuation = parser.add_mutually_exclusive_group()
    actuation.add_argument("--torque-driven", action="store_true", help="ideal joint torques, no muscles")
    actuation.add_argument("--rigid-tendon", action="store_true", help="muscles with rigid tendons")
    parser.add_argument("--full-cycle", action="store_true",
                        help="track the whole cycle, periodic (default: symmetric half cycle)")
    parser.add_argument("--guess", choices=("inverse_dynamics", "standing", "tracked_states"), default=None,
                        help="initial guess (default: inverse dynamics + static optimization; with "
                             "--model and --torque-driven: the tracked states)")
    parser.add_argument("--hessian", choices=("exact", "limited-memory"), default="exact")
    parser.add_argument("--tol", type=cli.positive_float, default=None,
                        help="Ipopt tolerance (default 1e-4; with --model 1e-2, Moco's example)")
    parser.add_argument("--max-iter", type=cli.positive_int, default=1000, help="Ipopt iteration limit (default 1000)")
    parser.add_argument("--verbose", action="store_true", help="show Ipopt's iterations")
    cli.add_quiet(parser)
    parser.add_argument("--out", required=True, help="output directory")
    imported = parser.add_argument_group("an imported OpenSim model and trial")
    imported.add_argument("--model", type=Path, help="OpenSim model (.osim)")
    imported.add_argument("--path-set", type=Path, help="FunctionBasedPathSet .xml replacing the muscle paths")
    imported.add_argument("--force-set", type=Path, action="append", default=[],
                          help="ForceSet .xml added to the model (repeatable)")
    imported.add_argument("--contact-geometry-set", type=Path, action="append", default=[],
                          help="ContactGeometrySet .xml added to the model (repeatable)")
    imported.add_argument("--sphere-lift", type=float, default=0.0,
                          help="raise every contact sphere by this much in its body frame, m (default 0)")
    imported.add_argument("--coordinates", type=Path, help="coordinates .sto/.mot (inverse kinematics)")
    imported.add_argument("--external-loads", type=Path, help="OpenSim ExternalLoads .xml of the GRF")
    imported.add_argument("--t0", type=float, help="start of the tracked window, s (default: the file's)")
    imported.add_argument("--t1", type=float, help="end of the tracked window, s (default: the file's)")
    imported.add_argument("--mesh-interval", type=cli.positive_float, default=0.02,
                          help="mesh interval, s (default 0.02)")
    args = parser.parse_args(argv)
    if args.model is not None:
        if args.data or args.rigid_tendon or args.full_cycle:
            parser.error("--model: --data, --rigid-tendon and --full-cycle are options of the gait-cycle table")
        if args.coordinates is None or args.external_loads is None:
            parser.error("--model needs --coordinates and --external-loads")
        if args.guess == "standing":
            parser.error("--guess standing: with --model, expected tracked_states or inverse_dynamics")
    elif args.coordinates or args.external_loads or args.path_set or args.force_set:
        parser.error("--coordinates, --external-loads, --path-set and --force-set need --model")
    elif args.guess == "tracked_states":
        parser.error("--guess tracked_states needs --model")
    return args


def imported_model(args):
    """The model of ``--model`` with its sets; torque-driven: no muscles, reserves."""
    from problems.musculoskeletal import operators
    from problems.musculoskeletal.osim import load_osim
    model = load_osim(args.model, dimension=3, path_set=args.path_set, force_sets=args.force_set,
                      contact_geometry_sets=args.contact_geometry_set, sphere_lift=args.sphere_lift)
    if args.torque_driven:
        model = operators.remove_muscles(model)
        model = operators.add_reserves(model, *RESERVES, skip_existing=True, skip_ground_children=True)
    return model


def track_imported(args):
    """MocoTrack's problem on the imported model (module docstring)."""
    from problems.gait.ocp.actuation import CoordinateActuators, RigidTendonMuscles
    from problems.gait.ocp.motion_tracking import MotionTrackingSetup, track_motion
    from problems.gait.ocp.reference import reference_from_opensim
    from problems.gait.ocp.warm_start import inverse_dynamics_guess

    model = imported_model(args)
    window = None if args.t0 is None and args.t1 is None else (args.t0, args.t1)
    reference = reference_from_opensim(args.coordinates, args.external_loads, model=model,
                                       window=window)
    blocks = [CoordinateActuators()] if args.torque_driven else [RigidTendonMuscles(), CoordinateActuators()]
    setup = MotionTrackingSetup(state_weight=MOCO_WEIGHTS["state"], control_weight=MOCO_WEIGHTS["control"],
                                contact_weight=MOCO_WEIGHTS["contact"], actuation=blocks,
                                residual_bound=None, reserve_bound=None)
    intervals = max(1, math.ceil(round(reference.duration / args.mesh_interval, 9)))
    guess = args.guess or ("tracked_states" if args.torque_driven else "inverse_dynamics")
    return track_motion(model, reference, setup, scheme=args.scheme or "radau3", intervals=intervals,
                        guess=None if guess == "tracked_states" else inverse_dynamics_guess,
                        tol=args.tol or 1e-2, max_iter=args.max_iter, verbose=args.verbose,
                        progress=cli.progress(args))


@cli.command
def main(argv=None) -> int:
    args = parse_arguments(argv)
    from problems.gait.ocp.tracking import track_gait
    from problems.gait.results.files import write_tracking

    out = cli.OutputDirectory(args.out)
    if args.model is not None:
        result = track_imported(args)
    else:
        actuation = "torque" if args.torque_driven else "rigid" if args.rigid_tendon else "compliant"
        result = track_gait(args.data, actuation=actuation, symmetric=not args.full_cycle,
                            intervals=args.intervals, scheme=args.scheme or "hermite_simpson",
                            guess=args.guess or "inverse_dynamics", tol=args.tol or 1e-4,
                            hessian=args.hessian, max_iter=args.max_iter, verbose=args.verbose,
                            progress=cli.progress(args))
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
