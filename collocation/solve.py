"""Transcribe an OCP, call Ipopt, and wrap the result in a :class:`Solution`."""
from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .checks import choice, positive_int, positive_number
from .errors import ProblemDefinitionError, SolveInterrupted
from .guess import check_guess, initial_guess
from .nlp import NLP, build_nlp, check_mesh, pack
from .problem import OCP
from .progress import ConsoleProgress, Monitor, stop_on_interrupt
from .refinement import (MAX_INTERVALS, MAX_PASSES, WARN_FACTOR, WARN_FLOOR, attach_estimate, refinement_loop,
                         warn_if_inaccurate)
from .scaling import problem_scales
from .solution import Solution
from .transcriptions import get_transcription

HESSIANS = {"exact": "exact", "limited-memory": "limited-memory"}


def _mesh(intervals, mesh) -> np.ndarray:
    if mesh is None:
        return np.linspace(0.0, 1.0, positive_int(intervals, "intervals") + 1)
    return check_mesh(mesh)


def transcribe(ocp: OCP, scheme="hermite_simpson", intervals: int = 50, mesh=None,
               degree: int | None = None, jit: bool = False, exact_hessian: bool = True) -> NLP:
    """The NLP of ``ocp`` on a uniform mesh of ``intervals`` or on the given normalized ``mesh``
    (with the Lagrangian Hessian for ``exact_hessian``)."""
    if not isinstance(ocp, OCP):
        raise ProblemDefinitionError(f"ocp: expected an OCP, got {type(ocp).__name__}")
    return build_nlp(ocp, get_transcription(scheme, degree), _mesh(intervals, mesh), jit=jit,
                     exact_hessian=exact_hessian)


def _ipopt_rejects(ipopt: dict) -> str | None:
    """Ipopt's complaint about ``ipopt`` on a one-variable problem, or None."""
    x = ca.SX.sym("x")
    try:
        ca.nlpsol("option_check", "ipopt", {"x": x, "f": x**2}, {"ipopt": ipopt, "print_time": False})
    except RuntimeError as err:
        return str(err).strip().splitlines()[-1]
    return None


def _check_ipopt(ipopt: dict) -> None:
    """Let Ipopt itself reject unknown options and bad values; name the first bad one."""
    complaint = _ipopt_rejects(ipopt)
    if complaint is None:
        return
    for name, value in ipopt.items():
        single = _ipopt_rejects({name: value, "print_level": 0, "sb": "yes"})
        if single is not None:
            raise ProblemDefinitionError(f"ipopt_options: {name}={value!r} rejected by Ipopt ({single})")
    raise ProblemDefinitionError(f"ipopt_options: {complaint}")


def solver_options(hessian="exact", tol=1e-6, max_iter=3000, verbose=False, extra=None,
                   scheme_options=None) -> dict:
    """nlpsol options for Ipopt, checked: quiet unless ``verbose``; then the scheme's linear-solver
    settings (``Transcription.ipopt_options``); ``extra`` Ipopt options win."""
    choice(hessian, "hessian", HESSIANS)
    positive_number(tol, "tol")
    max_iter = positive_int(max_iter, "max_iter", minimum=0)
    if extra is not None and (not isinstance(extra, dict) or not all(isinstance(k, str) for k in extra)):
        raise ProblemDefinitionError(f"ipopt_options: expected a dict of Ipopt option names, got {extra!r}")
    ipopt = {"tol": float(tol), "max_iter": max_iter, "hessian_approximation": HESSIANS[hessian],
             "print_level": 5 if verbose else 0, "sb": "yes", "mu_strategy": "adaptive",
             # METIS ordering: 1.7x faster MUMPS factorizations than the automatic choice on the
             # gait NLPs (tracking, 50 intervals: 23 s vs 39 s, same 87 iterations and optimum).
             "mumps_pivot_order": 5}
    ipopt.update(scheme_options or {})
    ipopt.update(extra or {})
    _check_ipopt(ipopt)
    return {"ipopt": ipopt, "print_time": bool(verbose)}


@dataclass
class _Settings:
    """Checked options of one solve (every NLP of a refinement shares them)."""

    hessian: str
    opts: dict
    scaling: object
    user_ipopt: dict
    jit: bool
    expand: bool
    progress: object = None


def _reporter(progress):
    """The progress callable: None, a callable, or True for a :class:`ConsoleProgress`."""
    if progress is None or progress is False:
        return None
    if progress is True:
        return ConsoleProgress()
    if not callable(progress):
        raise ProblemDefinitionError(f"progress: expected a callable, True or None, got {progress!r}")
    return progress


def solve(ocp: OCP, scheme="hermite_simpson", intervals: int = 50, mesh=None, degree=None,
          guess=None, hessian="exact", tol=1e-6, max_iter=3000, ipopt_options=None,
          verbose=False, jit=False, expand=False, scaling=None, refine=None, progress=None,
          stage: str = "solve") -> Solution:
    """Solve ``ocp`` by direct collocation with Ipopt.

    scheme: 'trapezoidal', 'hermite_simpson', 'radau' (with ``degree``) or 'radau<k>',
    'backward_euler'. guess: None, a Solution, a DataFrame indexed by time (a free final time
    in ``attrs['tf']``), or a dict (a free final time under 'tf').
    hessian: 'exact' or 'limited-memory'. ipopt_options: passed through to Ipopt.
    jit: compile the per-point derivative functions with gcc (cached on disk); expand: evaluate the NLP
    functions as one SX graph (derivatives are always assembled from per-point SX
    derivatives, see ``collocation.nlp``). scaling: None (the given scales) or 'bounds' (also
    scales derived from the bounds and the guess, :mod:`collocation.scaling`).
    refine: a tolerance; the mesh is refined (:func:`refine`) until the discretization-error
    estimate is below it. Every option and the guess are checked before the NLP is built.
    progress: a callable given a :class:`collocation.progress.Progress` at every Ipopt iteration
    and the verdict after the solve, or True for the console reporter
    (:class:`~collocation.progress.ConsoleProgress`); ``stage`` names the solve in it.

    The Solution carries the discretization-error estimate (``error_estimate``,
    :func:`collocation.refinement.estimate_error`); an :class:`~collocation.errors.AccuracyWarning`
    says when a converged solve's estimate exceeds ``refine`` or, without refinement,
    max(``WARN_FACTOR`` tol, ``WARN_FLOOR``) = max(1e3 tol, 1e-2). An Ipopt failure is returned
    as a Solution with ``success`` False, never raised. Ctrl-C during the solve raises
    :class:`~collocation.errors.SolveInterrupted` (:mod:`collocation.progress`).
    """
    if refine is not None:
        return _refined(ocp, scheme, intervals, mesh, refine, MAX_PASSES, MAX_INTERVALS, degree=degree,
                        guess=guess, hessian=hessian, ipopt_tol=tol, max_iter=max_iter, ipopt_options=ipopt_options,
                        verbose=verbose, jit=jit, expand=expand, scaling=scaling, progress=progress,
                        stage=stage)[0]
    transcription, mesh, settings = _checked(ocp, scheme, intervals, mesh, degree, hessian, tol, max_iter,
                                             ipopt_options, verbose, jit, expand, scaling, progress)
    sol = _solve_mesh(ocp, transcription, mesh, guess, settings, str(stage))
    threshold = max(WARN_FACTOR * float(tol), WARN_FLOOR)
    warn_if_inaccurate(sol, threshold, "max(1e3 tol, 1e-2)",
                       f"refine the mesh (more intervals, or solve(..., refine={threshold:.2g}))")
    return sol


def _checked(ocp, scheme, intervals, mesh, degree, hessian, tol, max_iter, ipopt_options, verbose, jit,
             expand, scaling, progress):
    """(transcription, mesh, settings): every option checked (ProblemDefinitionError otherwise)."""
    if not isinstance(ocp, OCP):
        raise ProblemDefinitionError(f"ocp: expected an OCP, got {type(ocp).__name__}")
    transcription = get_transcription(scheme, degree)
    mesh = _mesh(intervals, mesh)
    opts = solver_options(hessian, tol, max_iter, verbose, ipopt_options, transcription.ipopt_options)
    problem_scales(ocp, scaling)
    ocp.derivative_expression()                          # missing or unbalanced dynamics
    return transcription, mesh, _Settings(hessian, opts, scaling, dict(ipopt_options or {}), bool(jit),
                                          bool(expand), _reporter(progress))


def _solve_mesh(ocp: OCP, transcription, mesh, guess, settings: _Settings, stage: str) -> Solution:
    """One NLP on ``mesh``, solved; the options are already checked."""
    start = time.perf_counter()
    scales = problem_scales(ocp, settings.scaling)
    disc = transcription.discretize(mesh)
    seed = initial_guess(ocp, disc, guess)
    nlp = build_nlp(ocp, transcription, mesh, jit=settings.jit, exact_hessian=settings.hessian == "exact",
                    disc=disc, scales=scales, seed=seed)
    w0 = pack(nlp.layout, *seed)
    opts = {"ipopt": dict(settings.opts["ipopt"]), "print_time": settings.opts["print_time"]}
    if scales.automatic and "obj_scaling_factor" not in settings.user_ipopt:
        gradient = np.array(nlp.derivatives["grad_f"](w0, [])[1]).ravel()
        opts["ipopt"]["obj_scaling_factor"] = 1.0 / max(float(np.max(np.abs(gradient), initial=0.0)), 1e-12)
    opts.update(nlp.derivatives)
    monitor = Monitor(stage, settings.progress, opts["ipopt"]["tol"], start)
    solver = ca.nlpsol("collocation", "ipopt", nlp.problem,
                       {**opts, "expand": settings.expand, "iteration_callback": monitor})
    monitor.watch(solver)
    build_s = time.perf_counter() - start
    with stop_on_interrupt(monitor):
        try:
            result = solver(x0=w0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
            w, stats, error = np.array(result["x"]).ravel(), solver.stats(), None
        except RuntimeError as err:           # evaluation errors inside Ipopt: report, don't crash
            w, stats = w0, solver.stats()
            error = f"{str(err).splitlines()[-1]} (the trajectories are the initial guess)"
    _raise_if_stopped(monitor, stats)
    sol = _solution(nlp, w, stats, error, build_s, time.perf_counter() - start)
    attach_estimate(sol)
    if settings.progress is not None:
        settings.progress(monitor.event(start + sol.wall_s, sol.status, sol.success, sol.iterations,
                                        sol.objective))
    return sol


def _raise_if_stopped(monitor: Monitor, stats: dict) -> None:
    """SolveInterrupted after Ctrl-C (or a KeyboardInterrupt of the progress callable), the
    callable's own exception otherwise; the reporter first gets an ``Interrupted`` verdict."""
    error = monitor.error
    if error is not None and not isinstance(error, KeyboardInterrupt):
        raise error
    if monitor.interrupted or error is not None:
        iterations = int(stats.get("iter_count", 0))
        if monitor.progress is not None and error is None:
            monitor.progress(monitor.event(time.perf_counter(), "Interrupted", False, iterations))
        raise SolveInterrupted(monitor.stage, iterations) from None


def refine(ocp: OCP, scheme="hermite_simpson", intervals: int = 10, mesh=None, tol: float = 1e-4,
           max_passes: int = MAX_PASSES, max_intervals: int = MAX_INTERVALS, degree=None, guess=None,
           hessian="exact", ipopt_tol=1e-6, max_iter=3000, ipopt_options=None, verbose=False, jit=False, expand=False,
           scaling=None, progress=None, stage: str = "solve"):
    """Solve ``ocp`` on successively refined meshes until every interval's error estimate <= ``tol``.

    Starts from ``mesh`` (normalized breakpoints) or a uniform mesh of ``intervals``; each pass
    solves (warm-started from the previous pass, Ipopt tolerance ``ipopt_tol``), estimates the
    error of every interval and splits those above ``tol`` (:mod:`collocation.refinement`).
    Stops when the estimate meets ``tol`` on a successful solve, after ``max_passes`` solves,
    when the next mesh would exceed ``max_intervals``, or when the estimate stops decreasing
    (an oscillation, e.g. on a singular arc: ``info['mesh_message']`` says so). The other
    options are those of :func:`solve` (each pass reports progress as ``"<stage>, <n> intervals"``).

    Returns ``(solution, history)``: the last Solution (its ``info`` gains ``mesh_error``,
    ``mesh_tolerance``, ``mesh_converged`` and ``mesh_message``) and a DataFrame with one row per
    pass: pass, intervals, max_error, objective, success, status, iterations, build_s, wall_s.
    An AccuracyWarning says when the estimate did not reach ``tol``.
    """
    return _refined(ocp, scheme, intervals, mesh, tol, max_passes, max_intervals, degree=degree, guess=guess,
                    hessian=hessian, ipopt_tol=ipopt_tol, max_iter=max_iter, ipopt_options=ipopt_options,
                    verbose=verbose, jit=jit, expand=expand, scaling=scaling, progress=progress, stage=stage)


def _refined(ocp, scheme, intervals, mesh, tol, max_passes, max_intervals, *, degree, guess, hessian,
             ipopt_tol, max_iter, ipopt_options, verbose, jit, expand, scaling, progress, stage):
    positive_number(tol, "refine tol")
    positive_int(max_passes, "max_passes")
    positive_int(max_intervals, "max_intervals")
    transcription, mesh, settings = _checked(ocp, scheme, intervals, mesh, degree, hessian, ipopt_tol,
                                             max_iter, ipopt_options, verbose, jit, expand, scaling, progress)
    check_guess(ocp, guess)
    sol, history = refinement_loop(lambda m, g: _solve_mesh(ocp, transcription, m, g, settings,
                                                            f"{stage}, {len(m) - 1} intervals"), mesh,
                                   guess, tol, transcription.state_degree, max_passes, max_intervals)
    warn_if_inaccurate(sol, tol, "the refinement tolerance", sol.info["mesh_message"])
    return sol, history


def _solution(nlp: NLP, w: np.ndarray, stats: dict, error, build_s: float, wall_s: float) -> Solution:
    ocp, disc = nlp.ocp, nlp.disc
    X, U, XD, P, tf = (np.array(v) for v in nlp.unpack(w))
    tf = float(np.ravel(tf)[0])
    g = np.array(ca.Function("g", [nlp.problem["x"]], [nlp.problem["g"]])(w)).ravel()
    objective = float(ca.Function("f", [nlp.problem["x"]], [nlp.problem["f"]])(w))
    defect = g[nlp.is_defect]
    rest = ~nlp.is_defect
    violation = np.maximum(nlp.lbg[rest] - g[rest], g[rest] - nlp.ubg[rest])
    status = stats.get("return_status", "Unknown") if error is None else "Evaluation_Error"
    eval_s = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp_") and isinstance(v, float))
    col = np.flatnonzero(disc.collocated)
    times = ocp.t0 + disc.tau * (tf - ocp.t0)
    F = np.array(nlp.derivative.map(len(col))(X[:, col], U, np.tile(P, (1, len(col))),
                                              times[col][None, :], np.full((1, len(col)), tf),
                                              XD)) * (tf - ocp.t0)
    parameters, row = {}, 0
    for var in ocp.parameters:
        value = P[row:row + var.size].ravel()
        parameters[var.name] = float(value[0]) if var.size == 1 else value
        row += var.size
    info = {"success": status == "Solve_Succeeded", "status": status,
            "message": error or _MESSAGES.get(status, status),
            "iterations": int(stats.get("iter_count", 0)), "objective": objective,
            "wall_s": wall_s, "build_s": build_s, "nlp_eval_s": eval_s,
            "ipopt_s": max(wall_s - build_s - eval_s, 0.0),
            "max_defect": float(np.max(np.abs(defect))) if defect.size else 0.0,
            "max_path_violation": float(max(np.max(violation), 0.0)) if violation.size else 0.0,
            "intervals": len(nlp.mesh) - 1, "scheme": nlp.scheme.id}
    return Solution(scheme=nlp.scheme.id, mesh=nlp.mesh, tau=disc.tau, collocated=disc.collocated,
                    t0=ocp.t0, tf=tf, X=X, U=U, F=F, parameters=parameters,
                    state_names=ocp.state_names, control_names=ocp.control_names, info=info,
                    ocp=ocp)


_MESSAGES = {
    "Solve_Succeeded": "Optimal solution found within the tolerance.",
    "Solved_To_Acceptable_Level": "Stopped at the acceptable (looser) tolerance, not the requested one.",
    "Maximum_Iterations_Exceeded": "Ipopt reached the iteration limit before converging.",
    "Infeasible_Problem_Detected": "Ipopt found the constraints locally infeasible.",
    "Restoration_Failed": "Ipopt's feasibility restoration failed.",
    "Invalid_Number_Detected": "A problem function returned NaN or inf.",
    "Maximum_CpuTime_Exceeded": "Ipopt reached its time limit before converging.",
}
