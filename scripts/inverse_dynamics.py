#!/usr/bin/env python
"""Inverse dynamics of a treadmill trial averaged over its gait cycles, or of any OpenSim model.

Default (no --model): writes DIR/inverse_dynamics.csv (time, cycle_percent, right hip/knee/ankle angles in degrees,
link-segment moments in N m/kg, powers in W/kg, intersegmental joint forces in N/kg with SDs
across cycles, and joint reaction forces including muscle forces in N/kg from static
optimization on the gait model) and DIR/inverse_dynamics.png (angles, moments and powers ± SD
against % gait cycle in the clinical convention: extensor and plantarflexor moments positive).
Default data: the embedded trial.

With --model M.osim --coordinates C.sto [--external-loads L.xml] [--path-set SET.xml]
[--lowpass HZ], as OpenSim's inverse dynamics tool: DIR/inverse_dynamics.sto (OpenSim's columns
<coordinate>_moment in N m and <coordinate>_force in N, the model's independent coordinates),
DIR/inverse_dynamics.csv (the same, the leg moments per body mass in clinical signs and the
% gait cycle of each foot) and DIR/inverse_dynamics.png (the leg moments of both legs per body
mass); prints the pelvis residuals and the peak leg moments as JSON.
"""
import argparse
import json
import sys
import warnings

from pathlib import Path

from problems.errors import DataError  # noqa: E402
from problems.gait import cli  # noqa: E402
from problems.gait.analysis import inverse_dynamics, joint_reactions, trial  # noqa: E402
from problems.gait.analysis.model_inverse_dynamics import motion_inverse_dynamics  # noqa: E402
from problems.gait.analysis.static_optimization import solve_static_optimization  # noqa: E402
from problems.gait.data import dataset  # noqa: E402
from problems.gait.data.raw_trial import read_raw_trial  # noqa: E402
from problems.musculoskeletal import gait_model  # noqa: E402
from collocation.files import write_atomic  # noqa: E402
from problems.gait.results import convention  # noqa: E402
from problems.gait.results.convention import Band  # noqa: E402
from problems.gait.results.normative import clinical_inverse_dynamics  # noqa: E402
from problems.gait.results.plots import plot_page  # noqa: E402
from problems.gait.data.validation import GapWarning  # noqa: E402
from problems.gait.results.inverse_dynamics_files import write_model_inverse_dynamics  # noqa: E402
from problems.musculoskeletal.osim import load_osim  # noqa: E402

JOINTS = (("hip", "hip_flexion_r"), ("knee", "knee_flexion_r"), ("ankle", "ankle_dorsiflexion_r"))
HEADER = """# Link-segment inverse dynamics (Winter 2009), right leg, mean of {cycles} gait cycles
# source: {source}; body_mass_kg: {mass}; markers and force low-pass {cutoff:g} Hz
# time: s from right heel strike; cycle_percent: % of the gait cycle
# angles (deg): hip flexion, knee flexion, ankle dorsiflexion positive
# moments (N m/kg, internal, acting on the distal segment): positive in the same directions as
#   the angles (hip flexor, knee flexor, ankle dorsiflexor); a plantarflexor moment is negative
# powers (W/kg) = moment * joint angular velocity (positive = generation)
# <joint>_force_x/_y (N/kg): intersegmental force of the proximal on the distal segment, x forward, y up
# <joint>_reaction_x/_y (N/kg): joint reaction on the distal segment with the muscle forces of
#   static optimization (min sum a^2, force-length-velocity muscles) on the planar gait model
#   (generalized inverse dynamics of the averaged cycle; negative y = compression from above)
# <column>_sd: standard deviation across cycles
"""


def output_columns():
    columns = ["time", "cycle_percent"] + [angle for _, angle in JOINTS]
    for quantity in ("moment", "power", "force_x", "force_y"):
        columns += [f"{joint}_{quantity}_r" for joint, _ in JOINTS]
    return columns


def muscle_joint_reactions(reduced):
    """Right-leg joint reactions (N/kg) with static-optimization muscle forces, on the cycle grid."""
    table = trial.build_gait_table(reduced)
    model = gait_model(body_mass=table.body_mass, height=table.meta["height_m"])
    warm = inverse_dynamics.warm_start_arrays(model, table)
    q, qd, qdd = (frame.to_numpy() for frame in (warm.q, warm.qd, warm.qdd))
    optimum = solve_static_optimization(model, q, qd, warm.tau.to_numpy(), force_model="flv")
    if not optimum.success:
        raise DataError(f"static optimization did not converge ({optimum.status}); no joint reactions")
    reactions = joint_reactions.joint_reaction_forces(model, q, qd, qdd, warm.loads, optimum.forces.to_numpy(),
                                                      joints=["hip_r", "knee_r", "ankle_r"])
    return {f"{joint}_reaction_{axis}_r": reactions[f"{joint}_r_{axis}"].to_numpy() / model.body_mass
            for joint, _ in JOINTS for axis in "xy"}


def plot(mean, sd, path, stance_percent, source):
    """The right leg's angles, moments and powers (mean, SD band) in the clinical convention."""
    table = clinical_inverse_dynamics(mean, sd).assign(
        **{q.key: mean[f"{q.key}_r"] for q in convention.KINEMATICS if f"{q.key}_r" in mean},
        **{f"{q.key}_sd": sd[f"{q.key}_r"] for q in convention.KINEMATICS if f"{q.key}_r" in sd})
    band = Band(table, f"{Path(source).name}, spread over its gait cycles", tracked=None)
    return plot_page("inverse_dynamics", {"r": table}, {"r": stance_percent}, band, path,
                     note="link-segment inverse dynamics (Winter 2009) of the measured trial")


MODEL_OPTIONS = ("coordinates", "external_loads", "path_set", "lowpass")


def parse_arguments(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default=str(dataset.default_raw_trial_path()),
                        help="raw trial file (layout of data/gait_trial/rawdata.txt; default: the "
                             "embedded trial)")
    parser.add_argument("--body-mass", type=cli.positive_float, default=dataset.BODY_MASS_KG,
                        help=f"kg (default {dataset.BODY_MASS_KG:g}, the embedded trial's subject)")
    parser.add_argument("--cutoff", type=cli.positive_float, default=trial.CUTOFF_HZ,
                        help=f"low-pass cutoff in Hz (default {trial.CUTOFF_HZ:g})")
    parser.add_argument("--model", help="an OpenSim .osim model: inverse dynamics of --coordinates")
    parser.add_argument("--coordinates", help="with --model: coordinates .sto/.mot (e.g. inverse kinematics)")
    parser.add_argument("--external-loads", help="with --model: OpenSim ExternalLoads .xml (and the data "
                                                 "file it names)")
    parser.add_argument("--path-set", help="with --model: a FunctionBasedPathSet .xml for the model's "
                                           "muscle paths (needed when paths have wrap objects)")
    parser.add_argument("--lowpass", type=cli.positive_float,
                        help="with --model: low-pass cutoff (Hz) for the coordinates (default: none)")
    parser.add_argument("--out", required=True, help="output directory")
    args = parser.parse_args(argv)
    given = [f"--{o.replace('_', '-')}" for o in MODEL_OPTIONS if getattr(args, o) is not None]
    if args.model is None and given:
        parser.error(f"{', '.join(given)} need --model")
    if args.model is not None and args.coordinates is None:
        parser.error("--model needs --coordinates")
    return args


def model_inverse_dynamics(args, outputs):
    """OpenSim's inverse dynamics tool on any model; the summary printed as JSON."""
    model = load_osim(args.model, dimension=3, path_set=args.path_set)
    result = motion_inverse_dynamics(model, args.coordinates, args.external_loads, args.lowpass)
    sources = {"coordinates": args.coordinates, "loads": args.external_loads or "none",
               "lowpass": "none" if args.lowpass is None else f"{args.lowpass:g} Hz"}
    summary = write_model_inverse_dynamics(model, result, outputs.path, sources)
    outputs.finish()
    print(json.dumps(summary, indent=1))
    return cli.CONVERGED


def trial_inverse_dynamics(args, outputs):
    """Link-segment inverse dynamics of the raw trial, averaged over its cycles; JSON summary."""
    out = outputs.path
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GapWarning)
        raw = read_raw_trial(args.data, args.body_mass)
    reduced = trial.reduce_trial(raw, cutoff=args.cutoff)
    mean, sd = trial.average_inverse_dynamics(reduced)
    reactions = muscle_joint_reactions(reduced)
    columns = output_columns()
    table = mean[columns].copy()
    for column in columns[2:]:
        table[f"{column}_sd"] = sd[column]
    for column, values in reactions.items():
        table[column] = mean[column] = values
        sd[column] = 0.0 * values                  # one averaged cycle: no spread
    out.mkdir(parents=True, exist_ok=True)
    header = HEADER.format(cycles=len(reduced.events.heel_strikes) - 1, source=args.data,
                           mass=args.body_mass, cutoff=args.cutoff)
    write_atomic(out / "inverse_dynamics.csv", header + table.to_csv(index=False, float_format="%.6g"))
    stance = reduced.events.stance_fractions().mean()
    plot(mean, sd, out / "inverse_dynamics.png", 100 * float(stance), args.data)
    outputs.finish()
    print(json.dumps({"csv": str(out / "inverse_dynamics.csv"), "png": str(out / "inverse_dynamics.png"),
                      "peak_plantarflexor_moment_N_m_per_kg": round(float(-mean["ankle_moment_r"].min()), 3),
                      "peak_swing_knee_flexion_deg": round(float(mean["knee_flexion_r"].max()), 2),
                      "stance_percent": round(100 * float(stance), 2),
                      "peak_knee_reaction_N_per_kg": round(float(-table["knee_reaction_y_r"].min()), 2)}, indent=1))
    return cli.CONVERGED


@cli.command
def main(argv=None):
    args = parse_arguments(argv)
    outputs = cli.OutputDirectory(args.out)
    run = trial_inverse_dynamics if args.model is None else model_inverse_dynamics
    return run(args, outputs)


if __name__ == "__main__":
    sys.exit(main())
