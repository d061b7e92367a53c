"""Validation of a gait solution by forward dynamics: does the solution's actuation, applied to
the model, reproduce its motion?"""
from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from problems.gait.ocp.naming import name
from problems.gait.ocp.problem import GaitOCP

#: The open-loop window simulation stops once an angle has drifted this far from the solution:
#: the model has fallen (walking is unstable without feedback) and integrating on only costs time.
FALLEN_DEG = 45.0


def resimulate(gp: GaitOCP, solution, samples_per_interval: int = 8, rtol: float = 1e-6,
               atol: float = 1e-7) -> dict:
    """Validate the motion by forward dynamics (scipy Radau, adaptive and stiff-capable).

    The model's multibody dynamics — with its contact and passive forces responding to the
    simulated state — are driven by the solution's actuator generalized forces (muscles,
    reserves, residuals, torques) as a function of time, taken from the scheme's own
    interpolation. Two drifts are reported (max |q_sim − q_sol|, rotations in deg, translations
    in m): ``interval_*`` restarts at every mesh node from the solution's state and integrates
    one interval (the discretization error of the transcription); ``window_*`` integrates the
    whole window open-loop from the initial state (includes the instability of walking, which
    amplifies any error) until an angle has drifted ``FALLEN_DEG`` (``window_fallen_at_s``: when,
    or None).
    """
    ocp, model, n = gp.ocp, gp.model, len(gp.coordinates)
    tau = ca.SX.sym("tau", n)
    bias = model.dynamics_residual(gp.q, gp.qd, ca.SX.zeros(n), tau)
    qdd = ca.solve(model.mass_matrix(gp.q), -bias)
    state = ca.vertcat(gp.q, gp.qd)
    accel = ca.Function("qdd", [gp.q, gp.qd, tau], [qdd])
    jacobian = ca.Function("state_jacobian", [gp.q, gp.qd, tau], [ca.jacobian(ca.vertcat(gp.qd, qdd), state)])
    nodes = solution.t0 + np.asarray(solution.mesh) * (solution.tf - solution.t0)
    dense = np.unique(np.concatenate([np.linspace(a, b, samples_per_interval + 1)
                                      for a, b in zip(nodes[:-1], nodes[1:])]))
    states, controls = solution.interpolate(dense)
    moment = ca.Function("moment", [ocp.x, ocp.u, ocp.t, ocp.tf_symbol()], [gp.generalized_forces])
    table = np.array(moment.map(len(dense))(states.to_numpy().T, controls.to_numpy().T,
                                            dense[None, :], np.full((1, len(dense)), solution.tf))).T
    q_ref = states[[name("q", c) for c in gp.coordinates]].to_numpy()
    qd_ref = states[[name("qd", c) for c in gp.coordinates]].to_numpy()
    rotation = np.array(gp.rotational)

    def rhs(t, x):
        torque = [np.interp(t, dense, table[:, i]) for i in range(n)]
        return np.concatenate([x[n:], np.array(accel(x[:n], x[n:], torque)).ravel()])

    def jac(t, x):
        torque = [np.interp(t, dense, table[:, i]) for i in range(n)]
        return np.array(jacobian(x[:n], x[n:], torque))

    def fallen(t, x):
        """Zero when the open-loop angles have drifted FALLEN_DEG from the solution's."""
        q = np.array([np.interp(t, dense, q_ref[:, i]) for i in range(n)])
        return FALLEN_DEG - float(np.degrees(np.abs(x[:n] - q)[rotation].max(initial=0.0)))
    fallen.terminal = True

    def simulate(t0, t1, events=None):
        """(|q_sim - q_sol| at the dense points reached, the time an event stopped it or None)."""
        rows = (dense >= t0 - 1e-12) & (dense <= t1 + 1e-12)
        start = int(np.flatnonzero(rows)[0])
        sim = solve_ivp(rhs, (t0, t1), np.concatenate([q_ref[start], qd_ref[start]]), method="Radau",
                        t_eval=dense[rows], rtol=rtol, atol=atol, jac=jac, events=events)
        if sim.status == -1:
            return np.full((int(rows.sum()), n), np.inf), None
        stopped = float(sim.t_events[0][0]) if events is not None and sim.t_events[0].size else None
        return np.abs(sim.y[:n].T - q_ref[rows][:sim.y.shape[1]]), stopped

    def summary(drift):
        if drift.size == 0:
            return 0.0, 0.0
        return (float(np.degrees(drift[:, rotation].max())) if rotation.any() else 0.0,
                float(drift[:, ~rotation].max()) if (~rotation).any() else 0.0)

    interval = np.vstack([simulate(a, b)[0] for a, b in zip(nodes[:-1], nodes[1:])])
    window, fell = simulate(nodes[0], nodes[-1], fallen)
    (ia, it), (wa, wt) = summary(interval), summary(window)
    return {"interval_max_angle_drift_deg": ia, "interval_max_translation_drift_m": it,
            "window_max_angle_drift_deg": wa, "window_max_translation_drift_m": wt,
            "window_fallen_at_s": fell}
