"""Model benchmark: size and evaluation cost of the gait model's implicit dynamics.

One node function holds everything a collocation point of a muscle-driven tracking problem needs
from the model: the multibody residual ID(q, qd, qdd) - contact - passive - muscle moments - tau,
the De Groote compliant-tendon equilibrium of the 18 muscles and their activation dynamics. It is
mapped over ``nodes`` points with ``Function.map`` and evaluated with its Jacobian and the
Hessian of its Lagrangian: variant "sx" on casadi's SX virtual machine, variant "jit" from C
compiled as the solver's ``jit=True`` compiles its per-point functions
(:func:`collocation.codegen.compile_functions`: one generated file, gcc -O1).
Rows "3d-sx" and "3d-jit" time the same on :func:`spatial_gait_model`, the planar model lifted
into 3-D (18 coordinates) on the spatial algebra; rows "osim3d-sx" and "osim3d-jit" on Moco's
3-D walking model (:func:`moco_3d_model`: 33 coordinates, 31 independent, 80 muscles, 12 contact
spheres), when the shared OpenSim data is there, with the issue's target for building its node
functions (residual, Jacobian, Lagrangian Hessian). Each row also times the Hessian of the
Lagrangian lam' r, what Ipopt's exact Hessian evaluates at every collocation point.
"""
import contextlib
import copy
import os
import tempfile
import time
import warnings
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np

from collocation.codegen import compile_functions
from problems.musculoskeletal import (Coordinate, CustomJoint, Frame, Model, MusclePath, PinJoint,
                                      Segment, TransformAxis, gait_model)
from problems.musculoskeletal.splines import LinearFunction

REPEATS = 20
DATA_3D = Path(__file__).resolve().parents[3] / "shared" / "data" / "opensim" / "moco_3d_walking"
FUNCTION_BUILD_TARGET_S = 10.0   # issue 12: the 3-D model's per-point functions and derivatives
HIP_Z = 0.08555243     # m, hip_r location_in_parent z of gait10dof18musc_subject01.osim (OpenSim)
# principal moments (x, y, z) of a 3-D segment as multiples of the planar I_zz: illustrative values
# for timing, not anatomical data
INERTIA_SHAPE = (1.0, 0.2, 1.0)


def node_function(model):
    """casadi Function (x, u) -> implicit residuals; x = [q, qd, a, ft], u = [qdd, e, dft, tau]."""
    nq, nm = model.nq, model.nm
    q, qd, qdd, tau = (ca.SX.sym(n, nq) for n in ("q", "qd", "qdd", "tau"))
    a, ft, e, dft = (ca.SX.sym(n, nm) for n in ("a", "ft", "e", "dft"))
    lmt, vmt = model.muscle_tendon_lengths(q), model.muscle_tendon_velocities(q, qd)
    forces = ca.vertcat(*[ft[k] * m.max_isometric_force for k, m in enumerate(model.muscles)])
    multibody = model.dynamics_residual(q, qd, qdd, tau + model.muscle_generalized_forces(q, forces))
    # (model.muscle_generalized_forces is one reverse sweep; moment_arms(q) @ forces costs ~50 % more)
    tendon = ca.vertcat(*[m.compliant_equilibrium(a[k], ft[k], dft[k], lmt[k], vmt[k])
                          for k, m in enumerate(model.muscles)])
    activation = ca.vertcat(*[m.activation_rate(e[k], a[k]) for k, m in enumerate(model.muscles)])
    x, u = ca.vertcat(q, qd, a, ft), ca.vertcat(qdd, e, dft, tau)
    residual = ca.cse(ca.vertcat(multibody, tendon, activation))
    return ca.Function("node", [x, u], [residual], ["x", "u"], ["r"])


def _rotations(names, axes):
    identity = LinearFunction(1.0, 0.0)
    return [TransformAxis(axis, identity, (name,)) for name, axis in zip(names, axes)]


def _spatial_joints(planar):
    """ground_pelvis and hips with three rotations (z, x, y: OpenSim's gait-model order), knees
    pins, ankles two rotations (z, x), offsets of the planar model with the hips HIP_Z apart."""
    c = lambda name, rotational=True: Coordinate(name, -3.0, 3.0, rotational=rotational)   # noqa: E731
    z, x, y = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)
    standing = planar.coordinate("pelvis_ty").default
    pelvis, shifts = ["pelvis_tilt", "pelvis_list", "pelvis_rotation"], ["pelvis_tx", "pelvis_ty", "pelvis_tz"]
    coordinates = [c(n) for n in pelvis] + [c(n, False) for n in shifts]
    coordinates[4] = Coordinate("pelvis_ty", -1.0, 2.0, standing, rotational=False)
    joints = [CustomJoint("ground_pelvis", "ground", "pelvis", coordinates,
                          rotations=_rotations(pelvis, (z, x, y)), translations=_rotations(shifts, (x, y, z)))]
    for side, sign in (("r", 1.0), ("l", -1.0)):
        hip = [f"hip_flexion_{side}", f"hip_adduction_{side}", f"hip_rotation_{side}"]
        ankle = [f"ankle_angle_{side}", f"subtalar_angle_{side}"]
        location = lambda joint: planar.joint(f"{joint}_{side}").parent_offset.location   # noqa: E731
        joints += [CustomJoint(f"hip_{side}", "pelvis", f"femur_{side}", [c(n) for n in hip],
                               rotations=_rotations(hip, (z, x, y)),
                               parent_offset=Frame(location("hip") + [0.0, 0.0, sign * HIP_Z])),
                   PinJoint(f"knee_{side}", f"femur_{side}", f"tibia_{side}", c(f"knee_angle_{side}"),
                            parent_offset=location("knee")),
                   CustomJoint(f"ankle_{side}", f"tibia_{side}", f"calcn_{side}", [c(n) for n in ankle],
                               rotations=_rotations(ankle, (z, x)), parent_offset=location("ankle"))]
    return joints


def spatial_gait_model():
    """The default gait model lifted into 3-D for timing: 18 coordinates (6 at the pelvis, 3 per
    hip, 1 per knee, 2 per ankle), segments with 3x3 inertias (INERTIA_SHAPE x the planar I_zz),
    the 18 muscles with their pelvis points moved to the hip's side, and three contact spheres per
    foot (heel, and the toe sphere 2 cm to each side)."""
    planar = gait_model()
    segments = [Segment(s.name, s.mass, np.append(s.com, 0.0), np.diag(INERTIA_SHAPE) * s.inertia)
                for s in planar.segments]
    muscles = []
    for muscle in planar.muscles:
        sign = 1.0 if muscle.name.endswith("_r") else -1.0
        points = []
        for point in muscle.path.points:
            point = copy.copy(point)
            if point.segment == "pelvis":
                point.location = point.location + [0.0, 0.0, sign * HIP_Z]
            points.append(point)
        muscles.append(replace(muscle, path=MusclePath(points)))
    contacts = []
    for sphere in planar.contacts:
        offsets = (0.0,) if sphere.name.startswith("heel") else (-0.02, 0.02)
        contacts += [replace(sphere, name=f"{sphere.name}_{k}", location=np.append(sphere.location, dz))
                     for k, dz in enumerate(offsets)]
    return Model(segments, _spatial_joints(planar), muscles, contacts, planar.passive,
                 name="gait18dof18musc_3d")


def moco_3d_model(data_dir=DATA_3D):
    """subject_walk_scaled.osim as Moco's example3DWalking builds it: function-based muscle paths,
    the contact spheres (raised as Moco raises them) and the expression-based passive moments."""
    from problems.musculoskeletal.osim import OsimImportWarning, load_osim
    from problems.musculoskeletal.osim.component_sets import MOCO_3D_SPHERE_LIFT

    folder = Path(data_dir)
    sets = {kind: folder / f"subject_walk_scaled_{kind}.xml" for kind in
            ("FunctionBasedPathSet", "ContactForceSet", "ContactGeometrySet",
             "ExpressionBasedCoordinateForceSet")}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimImportWarning)
        return load_osim(folder / "subject_walk_scaled.osim", dimension=3,
                         path_set=sets["FunctionBasedPathSet"],
                         force_sets=(sets["ContactForceSet"], sets["ExpressionBasedCoordinateForceSet"]),
                         contact_geometry_sets=(sets["ContactGeometrySet"],),
                         sphere_lift=MOCO_3D_SPHERE_LIFT)


def _sample_inputs(model, nodes, rng):
    nq, nm = model.nq, model.nm
    q0 = np.array([c.default for c in model.coordinates])
    x = np.vstack([q0[:, None] + rng.uniform(-0.2, 0.2, (nq, nodes)) * 0.1,
                   rng.uniform(-1, 1, (nq, nodes)), rng.uniform(0.05, 0.5, (nm, nodes)),
                   rng.uniform(0.05, 0.5, (nm, nodes))])
    u = np.vstack([rng.uniform(-5, 5, (nq, nodes)), rng.uniform(0, 1, (nm, nodes)),
                   rng.uniform(-1, 1, (nm, nodes)), rng.uniform(-10, 10, (nq, nodes))])
    return x, u


def _time(fun, args):
    fun(*args)                                   # warm-up
    start = time.perf_counter()
    for _ in range(REPEATS):
        fun(*args)
    return (time.perf_counter() - start) / REPEATS


def _measure(functions, nodes, jit):
    """Preparation time (with ``jit``: C code generation and gcc, as ``solve(..., jit=True)``
    compiles its per-point functions, in a fresh cache) and evaluation time, total and per node,
    of each function mapped over `nodes` (functions: name -> (Function, its input arrays))."""
    start = time.perf_counter()
    evaluated = [function for function, _ in functions.values()]
    if jit:
        with tempfile.TemporaryDirectory() as cache, _cache_directory(cache):
            evaluated = compile_functions(evaluated)
    mapped = dict(zip(functions, (function.map(nodes) for function in evaluated)))
    result = {"prepare_s": time.perf_counter() - start}
    for name, (_, inputs) in functions.items():
        seconds = _time(mapped[name], inputs)
        result[f"{name}_s"], result[f"{name}_per_node_us"] = seconds, 1e6 * seconds / nodes
    return result


@contextlib.contextmanager
def _cache_directory(path):
    """COLLOCATION_CACHE set to `path` for the duration."""
    previous = os.environ.get("COLLOCATION_CACHE")
    os.environ["COLLOCATION_CACHE"] = path
    try:
        yield
    finally:
        if previous is None:
            os.environ.pop("COLLOCATION_CACHE", None)
        else:
            os.environ["COLLOCATION_CACHE"] = previous


def derivative_functions(node):
    """(Jacobian of the residual with respect to [x, u], Hessian of the Lagrangian lam' r with
    respect to [x, u]: what Ipopt asks of a collocation point), with their build times."""
    x, u = node.sx_in(0), node.sx_in(1)
    z, residual = ca.vertcat(x, u), node(x, u)
    lam = ca.SX.sym("lam", residual.numel())
    start = time.perf_counter()
    jacobian = ca.Function("node_jac", [x, u], [ca.jacobian(residual, z)])
    jacobian_s = time.perf_counter() - start
    hessian = ca.Function("node_hess", [x, u, lam], [ca.hessian(ca.dot(lam, residual), z)[0]])
    return jacobian, hessian, jacobian_s, time.perf_counter() - start - jacobian_s


def run(nodes=100, jit=False, build=gait_model):
    """Benchmark dict: build times, graph sizes, evaluation times over ``nodes`` (SX virtual
    machine, and JIT-compiled C with gcc -O1 when ``jit``) of the residual, its Jacobian and the
    Hessian of its Lagrangian, for the model ``build()`` makes."""
    start = time.perf_counter()
    model = build()
    model_s = time.perf_counter() - start
    start = time.perf_counter()
    node = node_function(model)
    residual_s = time.perf_counter() - start
    jacobian, hessian, jacobian_s, hessian_s = derivative_functions(node)
    x, u = _sample_inputs(model, nodes, np.random.default_rng(0))
    lam = np.random.default_rng(1).normal(size=(node.nnz_out(0), nodes))
    functions = {"residual": (node, (x, u)), "jacobian": (jacobian, (x, u)),
                 "hessian": (hessian, (x, u, lam))}
    result = {
        "suite": "model", "model": model.name, "nodes": nodes, "nq": model.nq, "nm": model.nm,
        "contacts": len(model.contacts), "model_build_s": model_s,
        "residual_build_s": residual_s, "jacobian_build_s": jacobian_s, "hessian_build_s": hessian_s,
        "function_build_s": residual_s + jacobian_s + hessian_s,
        "residual_outputs": int(node.nnz_out(0)), "inputs": int(node.nnz_in(0) + node.nnz_in(1)),
        "residual_instructions": int(node.n_instructions()),
        "residual_nodes": int(node.n_nodes()),
        "jacobian_instructions": int(jacobian.n_instructions()),
        "jacobian_nnz": int(jacobian.sparsity_out(0).nnz()),
        "hessian_instructions": int(hessian.n_instructions()),
        "hessian_nnz": int(hessian.sparsity_out(0).nnz()),
        "sx": _measure(functions, nodes, jit=False),
    }
    if jit:
        result["jit"] = _measure(functions, nodes, jit=True)
    return result


def _models():
    """(row prefix, model builder, function-build target in s or None) of the benchmark."""
    models = [("", gait_model, None), ("3d-", spatial_gait_model, None)]
    if DATA_3D.is_dir():
        models.append(("osim3d-", moco_3d_model, FUNCTION_BUILD_TARGET_S))
    return models


def rows(quick=False):
    """Flat benchmark rows (one per model and evaluation variant) for tabular reports; ``quick``:
    20 nodes, no code generation."""
    out = []
    for prefix, build, target in _models():
        result = run(nodes=20 if quick else 100, jit=not quick, build=build)
        common = {k: v for k, v in result.items() if not isinstance(v, dict)}
        if target is not None:
            common.update(target_function_build_s=target,
                          meets_target=bool(result["function_build_s"] <= target))
        out += [{"report": "model", "variant": prefix + variant, **common, **result[variant]}
                for variant in ("sx", "jit") if variant in result]
    return out

if __name__ == "__main__":
    import json
    print(json.dumps([run(jit=True, build=build) for _, build, _ in _models()], indent=2))
