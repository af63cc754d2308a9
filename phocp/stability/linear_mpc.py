"""Linear MPC along a periodic orbit: the periodic LQR's problem over a finite window with
bounds on the inputs, one QP a sample, as a :class:`phocp.Controller`.

At the sample ``k`` (phase ``k mod N`` of the period) the state's deviation ``xi_0`` from
the orbit (:func:`.lqr.deviation`, in the chart, on the LQR's subsystem) starts the QP

    min  sum_(j<H) xi_j' Q xi_j + du_j' R du_j  +  xi_H' P_(k+H) xi_H
    s.t. xi_(j+1) = A_(k+j) xi_j + B_(k+j) du_j,   lower_(k+j) <= du_j <= upper_(k+j)

on the orbit's sampled linearisation (:func:`.lqr.linearise`: the held inputs' exact
zero-order-hold maps), ``P`` the periodic Riccati solution, and its first ``du_0`` is held
over the sample, added to the inputs' own signals as the LQR's ``-K_k xi_k`` is. With
``P`` at the window's end the unconstrained QP is the infinite-horizon problem cut by
dynamic programming, so its first move is the LQR's ``-K_k xi_0`` for any window ``H``;
the bounds are what it adds (a motor controller's voltage range): where one is active the
QP trades the later moves for it. The states are condensed out (``xi = Phi xi_0 + Gamma
du``, one dense QP of ``H`` moves a phase, its matrices made once per phase); it is the QP
that real-time iteration (:mod:`phocp.ocp.mpc`) solves at the orbit itself, with the
linearisation kept at the orbit instead of moved along the prediction.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..simulation.simulate import Controller
from .lqr import PeriodicLQR, _reference, _step_of, deviation

__all__ = ["LinearMPC", "linear_mpc"]


@dataclass
class LinearMPC:
    """The controller (:class:`phocp.Controller`) and, per sample it ran, the wall time of the
    law (deviation and QP) and whether the QP succeeded."""
    controller: Controller
    horizon: int
    step_time_s: list = field(default_factory=list)
    qp_success: list = field(default_factory=list)


def _condensed(A, B, Q, R, P_end):
    """``(H, G)``: the window's cost ``0.5 du' H du + xi_0' G du + ...`` in the moves alone."""
    n, m, steps = A[0].shape[0], B[0].shape[1], len(A)
    Phi, Gam = [np.eye(n)], [np.zeros((n, m * steps))]
    for j in range(steps):
        G = A[j] @ Gam[-1]
        G[:, j * m:(j + 1) * m] = B[j]
        Gam.append(G)
        Phi.append(A[j] @ Phi[-1])
    H = np.kron(np.eye(steps), R)
    G0 = np.zeros((n, m * steps))
    for j in range(1, steps + 1):
        W = P_end if j == steps else Q
        H = H + Gam[j].T @ W @ Gam[j]
        G0 = G0 + Phi[j].T @ W @ Gam[j]
    return 2 * H, 2 * G0


def linear_mpc(lqr: PeriodicLQR, horizon: int, lower=None, upper=None, advance: dict | None = None,
               name: str = "linear MPC", qp: str = "qrqp") -> LinearMPC:
    """The linear MPC of the module docstring, with the LQR's own weights ``lqr.Q``,
    ``lqr.R`` (those its Riccati solution, the window's end cost, is the cost-to-go of):
    ``horizon`` the window in samples, ``lower``/``upper`` the bounds on the held
    corrections at each phase ((N, controls) or broadcastable; default none), ``advance``
    as for :func:`.lqr.controller`, ``qp`` a CasADi conic. Refused: a window that is not a
    positive whole number of samples, bounds of the wrong shape or with lower above upper."""
    lin = lqr.linearisation
    h, N, _, _ = _reference(lqr, advance)
    _step_of(lqr, 0.0)
    if not isinstance(horizon, (int, np.integer)) or horizon < 1:
        raise ValueError(f"linear_mpc: horizon must be a positive whole number of samples, got {horizon!r}")
    states = lqr.states or lin.states
    idx = [lin.states.index(s) for s in states]
    m = len(lin.controls)
    Q, R = lqr.Q, lqr.R
    try:
        lo = np.broadcast_to(-np.inf if lower is None else np.asarray(lower, float), (N, m)).copy()
        hi = np.broadcast_to(np.inf if upper is None else np.asarray(upper, float), (N, m)).copy()
    except ValueError:
        raise ValueError(f"linear_mpc: lower and upper must be ({N}, {m}) bounds (a phase, a control), "
                         f"or broadcast to it") from None
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
        raise ValueError("linear_mpc: bounds must be numbers with lower <= upper at every phase")
    A = [Ak[np.ix_(idx, idx)] for Ak in lin.A]
    B = [Bk[idx] for Bk in lin.B]
    phases = []
    for k in range(N):
        win = [(k + j) % N for j in range(horizon)]
        Hk, Gk = _condensed([A[i] for i in win], [B[i] for i in win], Q, R, lqr.P[(k + horizon) % N])
        phases.append((Hk, Gk, np.concatenate([lo[i] for i in win]), np.concatenate([hi[i] for i in win])))
    opts = {"error_on_fail": False}
    if qp == "qrqp":
        opts.update(print_iter=False, print_header=False, print_info=False)
    solver = ca.conic("linear_mpc", qp, {"h": ca.Sparsity.dense(m * horizon, m * horizon)}, opts)
    out = LinearMPC(None, int(horizon))

    def law(t, x):
        t0 = time.perf_counter()
        Hk, Gk, lb, ub = phases[_step_of(lqr, t) % N]
        xi = deviation(lqr, t, x, advance)[idx]
        r = solver(h=Hk, g=Gk.T @ xi, lbx=lb, ubx=ub)
        out.qp_success.append(bool(solver.stats().get("success", False)))
        out.step_time_s.append(time.perf_counter() - t0)
        return np.array(r["x"]).ravel()[:m]
    out.controller = Controller(tuple(lin.controls), h, law, period=N * h, name=name)
    return out
