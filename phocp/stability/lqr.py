"""Periodic feedback: the discrete-time periodic LQR along an orbit.

:func:`linearise` cuts one period of an orbit into ``steps`` intervals and takes, on each,
``x_(k+1) = A_k x_k + B_k u_k``: the state's perturbation in the chart of
:mod:`.floquet` and a perturbation ``u_k`` of the chosen inputs (Input drives, motors'
voltages) held over the interval, from CVODES's forward sensitivities (one forward seed
per state and per input). The product of the A_k is the orbit's monodromy.

:func:`periodic_riccati` solves the periodic Riccati recursion
``P_k = Q + A_k' P_(k+1) A_k - A_k' P_(k+1) B_k (R + B_k' P_(k+1) B_k)^-1 B_k' P_(k+1) A_k``
(indices modulo the period) by sweeping it backward period after period until ``P_0``
repeats, and returns the ``P_k`` and gains ``K_k = (R + B_k' P_(k+1) B_k)^-1 B_k' P_(k+1) A_k``:
``u_k = -K_k x_k`` minimises ``sum x' Q x + u' R u`` over an infinite horizon (Bittanti,
Colaneri & De Nicolao, The Periodic Riccati Equation, 1991). :func:`periodic_lqr` puts the
two together and gives the closed loop's multipliers, the eigenvalues of
``prod (A_k - B_k K_k)``.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..simulation.simulate import _input_signal
from .floquet import _Chart, _flow, _start, _system

__all__ = ["Linearisation", "PeriodicLQR", "linearise", "periodic_riccati", "periodic_lqr", "closed_loop"]


@dataclass
class Linearisation:
    """One period cut into ``len(A)`` steps: ``A[k]``, ``B[k]`` on ``states`` (the chart's) and
    ``controls`` (the inputs perturbed), over the step from ``times[k]`` to ``times[k + 1]``."""
    A: list
    B: list
    times: np.ndarray
    states: list
    controls: list
    orbit: np.ndarray = None        # (steps + 1, n_x): the full state at each step's start
    chart: object = None            # the chart the A_k, B_k are written in (about the orbit)

    @property
    def monodromy(self) -> np.ndarray:
        M = np.eye(len(self.states))
        for A in self.A:
            M = A @ M
        return M


@dataclass
class PeriodicLQR:
    """The periodic LQR of a :class:`Linearisation`: Riccati solutions ``P``, gains ``K``
    (``u_k = -K[k] x_k``), the closed loop's per-period multipliers and its spectral radius."""
    linearisation: Linearisation
    P: list
    K: list
    multipliers: np.ndarray

    @property
    def spectral_radius(self) -> float:
        return float(np.abs(self.multipliers).max())


def _stepper(system, steps_h: float, controls, x0, inputs) -> tuple:
    """``(F, chosen, chart)``: CVODES over one step of ``steps_h`` with the chosen inputs'
    perturbation ``du`` held and the step's start time as parameters (``p = (du, t0)``)."""
    names = list(system.u_names)
    match = lambda n, c: n == c or n.split("[")[0] in (c, f"u:{c}")   # noqa: E731
    chosen = [n for c in controls for n in names if match(n, c)]
    missing = [c for c in controls if not any(match(n, c) for n in names)]
    if missing or not chosen:
        raise ValueError(f"linearise: controls {missing or list(controls)} are no inputs of the model; "
                         f"its inputs are {names} (Input drives, motors)")
    u_of = _input_signal(system, inputs)
    e = system.explicit()
    du = ca.SX.sym("du", len(chosen))
    E = np.zeros((len(names), len(chosen)))
    for j, n in enumerate(chosen):
        E[names.index(n), j] = 1.0
    tau, offset = ca.SX.sym("tau"), ca.SX.sym("offset")
    ode = ca.substitute(e["ode"], e["u"], u_of(e["t"]) + ca.DM(E) @ du)
    dae = {"t": tau, "x": e["x"], "p": ca.vertcat(du, offset), "ode": ca.substitute(ode, e["t"], tau + offset)}
    F = ca.integrator("step", "cvodes", dae, 0.0, steps_h, {"reltol": RTOL, "abstol": RTOL * 1e-2,
                                                           "max_num_steps": 200000})
    return F, chosen, _Chart(system, x0, _flow(system, u_of)["ode"], e["x"])


RTOL = 1e-10   # the steps' integrator: the A_k to about 1e-8, as the monodromy


def linearise(target, period: float, steps: int, controls, x0=None, inputs=None,
              start: float = 0.0) -> Linearisation:
    """``A_k``, ``B_k`` over ``steps`` equal steps of one ``period`` of the orbit from ``x0``
    (module docstring); ``controls``: the inputs perturbed, by name of ``system.u_names``
    (``u:<joint>`` of an Input drive, a motor's voltage) or of their joint."""
    system = _system(target)
    if not isinstance(steps, int) or steps < 1:
        raise ValueError(f"linearise: steps must be a positive integer, got {steps!r}")
    x0 = _start(system, x0, "linearise")
    h = period / steps
    F, chosen, chart = _stepper(system, h, controls, x0, inputs)
    xi, du = ca.SX.sym("xi", chart.n), ca.SX.sym("du", len(chosen))
    A, B, x, orbit = [], [], x0, [x0]
    for k in range(steps):
        xk1 = F(x0=chart.at(x).retract(xi), p=ca.vertcat(du, start + k * h))["xf"]
        nxt = np.array(ca.Function("xf", [xi, du], [xk1])(np.zeros(chart.n), np.zeros(len(chosen))), float).ravel()
        out = chart.at(nxt).local(xk1)
        seeds_x, seeds_u = ca.DM.eye(chart.n), ca.DM.eye(len(chosen))
        Ak = ca.horzcat(*[ca.jtimes(out, xi, seeds_x[:, j]) for j in range(chart.n)])
        Bk = ca.horzcat(*[ca.jtimes(out, du, seeds_u[:, j]) for j in range(len(chosen))])
        Ak, Bk = ca.Function("AB", [xi, du], [Ak, Bk])(np.zeros(chart.n), np.zeros(len(chosen)))
        A.append(np.array(Ak, float))
        B.append(np.array(Bk, float))
        x = nxt
        orbit.append(nxt)
    return Linearisation(A, B, start + h * np.arange(steps + 1), chart.names, chosen, np.array(orbit), chart)


def periodic_riccati(A: list, B: list, Q, R, tol: float = 1e-12, max_periods: int = 100000) -> tuple:
    """``(P, K)``: the periodic Riccati solution and gains of ``A_k``, ``B_k`` (module
    docstring), swept backward until ``P_0`` changes by less than ``tol`` of its size."""
    N, n = len(A), A[0].shape[0]
    Q, R = _weight(Q, n, "Q", semi=True), _weight(R, B[0].shape[1], "R", semi=False)
    P_next = Q.copy()
    for _ in range(max_periods):
        P, K = [None] * N, [None] * N
        for k in reversed(range(N)):
            Pn = P_next if k == N - 1 else P[k + 1]
            G = R + B[k].T @ Pn @ B[k]
            K[k] = np.linalg.solve(G, B[k].T @ Pn @ A[k])
            P[k] = Q + A[k].T @ Pn @ (A[k] - B[k] @ K[k])
            P[k] = 0.5 * (P[k] + P[k].T)
        if np.abs(P[0] - P_next).max() <= tol * max(1.0, np.abs(P[0]).max()):
            return P, K
        P_next = P[0]
    raise ValueError(f"periodic_riccati: no periodic solution after {max_periods} periods (is the "
                     f"orbit stabilisable by these inputs?)")


def periodic_lqr(target, period: float, steps: int, controls, Q, R, **orbit) -> PeriodicLQR:
    """The periodic LQR of the orbit (:func:`linearise`'s arguments, ``orbit``: ``x0``,
    ``inputs``, ``start``): ``Q`` on the chart's states, ``R`` on the controls."""
    lin = linearise(target, period, steps, controls, **orbit)
    P, K = periodic_riccati(lin.A, lin.B, Q, R)
    M = np.eye(len(lin.states))
    for A, Bk, Kk in zip(lin.A, lin.B, K):
        M = (A - Bk @ Kk) @ M
    return PeriodicLQR(lin, P, K, np.linalg.eigvals(M))


def _weight(W, n: int, name: str, semi: bool) -> np.ndarray:
    W = np.atleast_2d(np.asarray(W, float))
    if W.shape == (1, 1) and n > 1:
        W = W[0, 0] * np.eye(n)
    if W.shape != (n, n) or not np.all(np.isfinite(W)):
        raise ValueError(f"{name} must be a finite {n}x{n} matrix (or a number), got shape {W.shape}")
    if np.abs(W - W.T).max() > 1e-12 * max(1.0, np.abs(W).max()):
        raise ValueError(f"{name} must be symmetric")
    low = float(np.linalg.eigvalsh(W).min())
    if low < (-1e-12 if semi else 1e-12) * max(1.0, np.abs(W).max()):
        raise ValueError(f"{name} must be positive {'semi' if semi else ''}definite; its least eigenvalue is {low:.3g}")
    return W


def closed_loop(target, lqr: PeriodicLQR, periods: int, kick=None, inputs=None, feedback: bool = True) -> dict:
    """The orbit flown under the periodic LQR for ``periods`` periods from the orbit's start
    plus ``kick`` (a perturbation of the full state vector, a gust's effect): at each step k
    the controls add ``-K_k xi_k`` (``xi_k``: the state's deviation from the orbit's, in the
    chart) to the orbit's ``inputs``, held over the step (a sampled controller); with
    ``feedback=False`` the same flight open loop. Returns ``{"t", "x" (full states at the
    steps), "deviation" (|xi| at the steps), "u" (the feedback)}``."""
    lin = lqr.linearisation
    system = _system(target)
    N, h = len(lin.A), float(lin.times[1] - lin.times[0])
    F, chosen, _ = _stepper(system, h, lin.controls, lin.orbit[0], inputs)
    x = np.array(lin.orbit[0], float) + (0 if kick is None else np.asarray(kick, float))
    ts, xs, dev, us = [], [], [], []
    for step in range(periods * N):
        k = step % N
        xi = np.array(ca.evalf(lin.chart.at(lin.orbit[k]).local(ca.DM(x))), float).ravel()
        du = -lqr.K[k] @ xi if feedback else np.zeros(len(chosen))
        ts.append(lin.times[0] + step * h)
        xs.append(x)
        dev.append(float(np.linalg.norm(xi)))
        us.append(du)
        x = np.array(F(x0=x, p=np.concatenate([du, [ts[-1]]]))["xf"], float).ravel()
    return {"t": np.array(ts), "x": np.array(xs), "deviation": np.array(dev), "u": np.array(us)}
