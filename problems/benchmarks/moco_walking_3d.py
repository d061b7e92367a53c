"""OpenSim Moco's example3DWalking as benchmark problems: MocoTrack of a measured 3-D walk,
torque-driven and muscle-driven; the reference optimum is Moco's own solve.

The model, data and problem are those of ``example3DWalking.cpp`` (Moco 4.6,
``../shared/data/opensim/moco_3d_walking``):

* model (``main()``): ``subject_walk_scaled.osim`` with minimum muscle excitation and activation 0,
  the expression-based passive moments, the contact geometry with every sphere raised 2 cm in its
  body frame, the six-sphere contact force set of each foot;
* torque-driven: a CoordinateActuator on each ``mtp_angle`` (optimal force 10, controls ±1), the
  muscles removed, reserves as ``ModOpAddReserves(500, 1.0, true, true)`` (none on coordinates
  already actuated, none on the pelvis);
* muscle-driven: rigid tendons, DeGroote-Fregly 2016 muscles without passive fibre force, the
  active force-length curve 1.5 times wider, paths from the FunctionBasedPathSet; periodic values
  (but the forward translation), speeds, activations, excitations and actuator controls;
* MocoTrack over t = 0.48-1.61 s, mesh interval 0.02 s (57 Legendre-Gauss-Radau degree-3
  intervals), goals state tracking 0.05 (``pelvis_ty`` value 0, speed 0.1), control effort 0.1,
  contact tracking 5e-3 of ``grf_walk.xml`` per foot (calcaneus and toe spheres); mtp within
  ±1 rad and ±20 rad/s; the initial state within 0.05 (values) and 0.1 (speeds) of the data;
  Ipopt tolerance 1e-2, constraint tolerance 1e-4.

The patella's coupled coordinates are eliminated by substitution (Moco projects them with the
Bordalba et al. 2023 method; its projection term is zero at its optimum).
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from collocation import solve
from problems.gait.ocp.actuation import CoordinateActuators, RigidTendonMuscles
from problems.gait.ocp.motion_tracking import (MotionTrackingSetup, build_motion_tracking,
                                               tracked_states_guess)
from problems.gait.ocp.naming import name
from problems.gait.ocp.reference import TrackingReference, reference_from_opensim
from problems.musculoskeletal.osim import OsimImportWarning, load_osim
from problems.musculoskeletal import operators

DATA_3D = Path(__file__).resolve().parents[3] / "shared" / "data" / "opensim" / "moco_3d_walking"
MODEL_FILE = "subject_walk_scaled.osim"
PATH_SET = "subject_walk_scaled_FunctionBasedPathSet.xml"
FORCE_SETS = ("subject_walk_scaled_ExpressionBasedCoordinateForceSet.xml",
              "subject_walk_scaled_ContactForceSet.xml")
GEOMETRY_SET = "subject_walk_scaled_ContactGeometrySet.xml"
COORDINATES = "coordinates.sto"
EXTERNAL_LOADS = "grf_walk.xml"
EMG = "electromyography.sto"

# example3DWalking.cpp
SPHERE_LIFT = 0.02                  # m, every contact sphere raised in its body frame
WINDOW = (0.48, 1.61)               # s
MESH_INTERVAL = 0.02                # s
INTERVALS = math.ceil(round((WINDOW[1] - WINDOW[0]) / MESH_INTERVAL, 9))      # 57
TOLERANCE, CONSTRAINT_TOLERANCE = 1e-2, 1e-4
WEIGHTS = {"state_tracking": 0.05, "control_effort": 0.1, "contact_tracking": 5e-3}
VALUE_WEIGHTS, SPEED_WEIGHTS = {"pelvis_ty": 0.0}, {"pelvis_ty": 0.1}
INITIAL_TOLERANCE = (0.05, 0.1)     # rad or m, rad/s or m/s
MTP_BOUNDS = {"q": (-1.0, 1.0), "qd": (-20.0, 20.0)}
TOE_ACTUATOR = {"optimal_force": 10.0, "bound": 1.0}
RESERVES = {"optimal_force": 500.0, "bound": 1.0}
ACTIVE_WIDTH_SCALE = 1.5
TOE_COORDINATES = ("mtp_angle_r", "mtp_angle_l")
ACTIVATION_GUESS = 0.05             # initial activations and excitations (as the 2-D benchmark)
# MUMPS without its permuting scaling, as in the 2-D benchmark: measured here, same iterations and
# optimum, Ipopt's own time 20.0 -> 16.5 s (torque-driven) and 118 -> 80 s (muscle-driven)
IPOPT_OPTIONS = {"constr_viol_tol": CONSTRAINT_TOLERANCE, "mumps_permuting_scaling": 0}

# Moco's results (the headers of its solution files; example3DWalking.cpp: a 4.7 GHz 12-core /
# 24-thread desktop)
MOCO = {"torque": {"success": True, "iterations": 317, "wall_s": 276.0, "objective": 0.031786,
                   "terms": {"control_effort": 0.010098, "contact_tracking": 0.004899,
                             "state_tracking": 0.016789}},
        "muscle": {"success": True, "iterations": 240, "wall_s": 1937.0, "objective": 0.113103,
                   "terms": {"control_effort": 0.078257, "contact_tracking": 0.008788,
                             "state_tracking": 0.026058}}}


def base_model_3d(data_dir: Path = DATA_3D):
    """The model of ``main()``: passive moments, raised contact spheres, minimum activation 0."""
    data_dir = Path(data_dir)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        model = load_osim(data_dir / MODEL_FILE, dimension=3, path_set=data_dir / PATH_SET,
                          force_sets=[data_dir / f for f in FORCE_SETS],
                          contact_geometry_sets=[data_dir / GEOMETRY_SET], sphere_lift=SPHERE_LIFT)
    return operators.set_min_activation(model, 0.0)


def torque_model_3d(model):
    """Toe actuators, no muscles, reserves (``runTrackingStudy(model, false)``)."""
    bound = TOE_ACTUATOR["bound"]
    model = operators.add_coordinate_actuators(model, TOE_COORDINATES, TOE_ACTUATOR["optimal_force"],
                                               -bound, bound)
    model = operators.remove_muscles(model)
    return operators.add_reserves(model, RESERVES["optimal_force"], RESERVES["bound"],
                                  skip_existing=True, skip_ground_children=True)


def muscle_model_3d(model):
    """No passive fibre force, a 1.5 times wider active force-length curve."""
    model = operators.ignore_passive_fiber_force(model)
    return operators.scale_active_fiber_force_width(model, ACTIVE_WIDTH_SCALE)


def load_reference_3d(model, data_dir: Path = DATA_3D) -> TrackingReference:
    """coordinates.sto (unfiltered, as Moco reads it) and grf_walk.xml over the window."""
    data_dir = Path(data_dir)
    return reference_from_opensim(data_dir / COORDINATES, data_dir / EXTERNAL_LOADS, model=model,
                                  window=WINDOW)


def setup_3d(muscle_driven: bool) -> MotionTrackingSetup:
    """MocoTrack's settings of the example (module docstring)."""
    bounds = {name(kind, c): bound for kind, bound in MTP_BOUNDS.items() for c in TOE_COORDINATES}
    setup = MotionTrackingSetup(
        state_weight=WEIGHTS["state_tracking"], control_weight=WEIGHTS["control_effort"],
        contact_weight=WEIGHTS["contact_tracking"], value_weights=VALUE_WEIGHTS,
        speed_weights=SPEED_WEIGHTS, actuation=[CoordinateActuators()], boundary="free",
        bounds=bounds, initial_tolerance=INITIAL_TOLERANCE, residual_bound=None, reserve_bound=None)
    if not muscle_driven:
        return setup
    return replace(setup, actuation=[RigidTendonMuscles(), CoordinateActuators()],
                   boundary="periodic", boundary_controls=("exc", "ctrl"))


def tracking_3d(model, reference: TrackingReference, muscle_driven: bool):
    """The GaitOCP of the example's MocoTrack with its three goals (``gp.cost``)."""
    return build_motion_tracking(model, reference, setup_3d(muscle_driven))


def states_guess(gp, solution, points: int = 201) -> pd.DataFrame:
    """The example's guess of the muscle-driven problem: the states q, q̇ (and q̈) of a solution
    (the torque-driven one), every actuation block's naive guess (controls zero in Moco: here the
    blocks' small constant excitations and activations)."""
    times = np.linspace(gp.ocp.t0, solution.tf, points)
    states, controls = solution.interpolate(times)
    columns = {}
    for block in gp.actuation:
        columns.update(block.standing_guess(gp, points, ACTIVATION_GUESS))
    for c in gp.coordinates:
        columns[name("q", c)] = states[name("q", c)].to_numpy()
        columns[name("qd", c)] = states[name("qd", c)].to_numpy()
        columns[name("qdd", c)] = controls[name("qdd", c)].to_numpy()
    return pd.DataFrame(columns, index=pd.Index(times, name="time"))


def solve_tracking_3d(gp, guess, *, verbose: bool = False, jit: bool = False, max_iter: int = 3000,
                      progress=None, stage: str = "Moco 3-D tracking"):
    """(Solution, CPU seconds) of one of the example's problems (`progress`: as ``solve``'s)."""
    cpu = time.process_time()
    solution = solve(gp.ocp, scheme="radau3", intervals=INTERVALS, guess=guess, tol=TOLERANCE,
                     max_iter=max_iter, verbose=verbose, jit=jit, ipopt_options=IPOPT_OPTIONS,
                     progress=progress, stage=stage)
    return solution, time.process_time() - cpu


def initial_guess(gp, reference: TrackingReference):
    """Moco's ``apply_tracked_states_to_guess`` equivalent (the data's q, q̇, q̈)."""
    return tracked_states_guess(gp, reference, ACTIVATION_GUESS)
