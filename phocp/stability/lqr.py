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

:func:`controller` makes of it a :class:`phocp.Controller`, which :func:`phocp.simulate`
runs as a sampled-data loop (the controls' own signals plus ``-K_k xi_k``, held over each
step, ``xi_k`` the :func:`deviation` from the orbit in the chart); :func:`closed_loop` is
one such run, sampled at the steps.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..simulation.simulate import Controller, _input_signal, simulate
from .floquet import _Chart, _flow, _start, _system, multistep

__all__ = ["Linearisation", "PeriodicLQR", "linearise", "periodic_riccati", "periodic_lqr", "controller",
           "deviation", "closed_loop"]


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
    """The periodic LQR of a :class:`Linearisation`: Riccati solutions ``P`` (on ``states``),
    gains ``K`` (``u_k = -K[k] x_k``, on every chart state), the closed loop's per-period
    multipliers and its spectral radius, and the weights ``Q``, ``R`` they are for."""
    linearisation: Linearisation
    P: list
    K: list
    multipliers: np.ndarray
    states: list = None     # the chart states Q and P are on (all when None); K spans every state
    Q: np.ndarray = None    # the weights P and K solve for (on ``states``, on the controls)
    R: np.ndarray = None

    @property
    def spectral_radius(self) -> float:
        return float(np.abs(self.multipliers).max())


RTOL = 1e-10   # the steps' integrator: the A_k to about 1e-8, as the monodromy


def _chosen(system, controls) -> list:
    """The names in ``system.u_names`` of ``controls`` (names of u_names, or their joints)."""
    names = list(system.u_names)
    match = lambda n, c: n == c or n.split("[")[0] in (c, f"u:{c}")   # noqa: E731
    chosen = [n for c in controls for n in names if match(n, c)]
    missing = [c for c in controls if not any(match(n, c) for n in names)]
    if missing or not chosen:
        raise ValueError(f"linearise: controls {missing or list(controls)} are no inputs of the model; "
                         f"its inputs are {names} (Input drives, motors)")
    return chosen


def _step_jacobian(system, h: float, chosen: list, inputs, x0) -> ca.Function:
    """``(x, du, t0) -> (x(t0 + h), dx(t0 + h)/dx, dx(t0 + h)/d du)``: CVODES over one step of
    ``h`` from ``x`` at ``t0`` with the chosen inputs' perturbation ``du`` held, its
    Jacobians by forward sensitivities (one forward seed per state and per input), built once."""
    u_of = _input_signal(system, inputs)
    e = system.explicit()
    du = ca.SX.sym("du", len(chosen))
    E = np.zeros((len(system.u_names), len(chosen)))
    for j, n in enumerate(chosen):
        E[list(system.u_names).index(n), j] = 1.0
    tau, offset = ca.SX.sym("tau"), ca.SX.sym("offset")
    ode = ca.substitute(e["ode"], e["u"], u_of(e["t"]) + ca.DM(E) @ du)
    dae = {"t": tau, "x": e["x"], "p": ca.vertcat(du, offset), "ode": ca.substitute(ode, e["t"], tau + offset)}
    F = ca.integrator("step", "cvodes", dae, 0.0, h, {"reltol": RTOL, "abstol": RTOL * 1e-2,
                                                      "max_num_steps": 200000,
                                                      **multistep(system, x0, u_of)})
    X, DU, T0 = ca.MX.sym("x", e["x"].numel()), ca.MX.sym("du", len(chosen)), ca.MX.sym("t0")
    xf = F(x0=X, p=ca.vertcat(DU, T0))["xf"]
    XU = ca.vertcat(X, DU)
    J = ca.jtimes(xf, XU, ca.DM.eye(XU.numel()))   # forward mode, every direction in one integration
    n = e["x"].numel()
    return ca.Function("step", [X, DU, T0], [xf, J[:, :n], J[:, n:]], ["x", "du", "t0"], ["xf", "A", "B"])


def linearise(target, period: float, steps: int, controls, x0=None, inputs=None,
              start: float = 0.0) -> Linearisation:
    """``A_k``, ``B_k`` over ``steps`` equal steps of one ``period`` of the orbit from ``x0``
    (module docstring); ``controls``: the inputs perturbed, by name of ``system.u_names``
    (``u:<joint>`` of an Input drive, a motor's voltage) or of their joint. The full state's
    Jacobians of each step are taken to the chart by the chain rule: ``A_k = (d local /
    dx at x_(k+1)) (dx_(k+1)/dx_k) (d retract / d xi at x_k)``."""
    system = _system(target)
    if not isinstance(steps, int) or steps < 1:
        raise ValueError(f"linearise: steps must be a positive integer, got {steps!r}")
    x0 = _start(system, x0, "linearise")
    h = period / steps
    chosen = _chosen(system, controls)
    step = _step_jacobian(system, h, chosen, inputs, x0)
    chart = _Chart(system, x0, _flow(system, _input_signal(system, inputs))["ode"], system.explicit()["x"])
    xi, xs = ca.SX.sym("xi", chart.n), ca.SX.sym("x", len(x0))
    A, B, x, orbit = [], [], x0, [x0]
    for k in range(steps):
        nxt, Jx, Ju = (np.array(v, float) for v in step(x, np.zeros(len(chosen)), start + k * h))
        nxt = nxt.ravel()
        R = np.array(ca.evalf(ca.jacobian(chart.at(x).retract(xi), xi)), float)   # constant in xi
        L = np.array(ca.evalf(ca.substitute(ca.jacobian(chart.at(nxt).local(xs), xs), xs, ca.DM(nxt))), float)
        A.append(L @ Jx @ R)
        B.append(L @ Ju)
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


def periodic_lqr(target, period: float, steps: int, controls, Q, R, states=None, **orbit) -> PeriodicLQR:
    """The periodic LQR of the orbit (:func:`linearise`'s arguments, ``orbit``: ``x0``,
    ``inputs``, ``start``): ``Q`` on the chart's states, or on ``states`` alone (names of
    them, in that order), ``R`` on the controls. ``states``: the subsystem weighed and fed
    back, which the other states must not drive (a symmetric flight's longitudinal states,
    whose lateral ones the symmetric inputs cannot move; the position along the flight and
    the work, which nothing reads); its gains on the others are zero. The multipliers are
    the whole closed loop's."""
    lin = linearise(target, period, steps, controls, **orbit)
    idx = _subsystem(lin, states)
    A = [Ak[np.ix_(idx, idx)] for Ak in lin.A]
    Q, R = _weight(Q, len(idx), "Q", semi=True), _weight(R, len(lin.controls), "R", semi=False)
    P, K_sub = periodic_riccati(A, [Bk[idx] for Bk in lin.B], Q, R)
    K = []
    for Ks in K_sub:
        Kk = np.zeros((len(lin.controls), len(lin.states)))
        Kk[:, idx] = Ks
        K.append(Kk)
    M = np.eye(len(lin.states))
    for Ak, Bk, Kk in zip(lin.A, lin.B, K):
        M = (Ak - Bk @ Kk) @ M
    return PeriodicLQR(lin, P, K, np.linalg.eigvals(M), [lin.states[i] for i in idx], Q, R)


COUPLING_TOL = 1e-9   # |A_k[sub, rest]| / max |A_k| under which the rest does not drive the subsystem


def _subsystem(lin: Linearisation, states) -> list:
    """The chart indices of ``states`` (all when None), refused by name when unknown or
    driven by the states left out."""
    if states is None:
        return list(range(len(lin.states)))
    unknown = [s for s in states if s not in lin.states]
    if unknown or not states:
        raise ValueError(f"periodic_lqr: states {unknown or list(states)} are no chart states of the orbit; "
                         f"its states are {lin.states}")
    idx = [lin.states.index(s) for s in states]
    rest = [i for i in range(len(lin.states)) if i not in idx]
    for k, Ak in enumerate(lin.A):
        c = np.abs(Ak[np.ix_(idx, rest)])
        if c.size and c.max() > COUPLING_TOL * max(1.0, np.abs(Ak).max()):
            i, j = np.unravel_index(np.argmax(c), c.shape)
            raise ValueError(f"periodic_lqr: the states left out drive the subsystem: {lin.states[rest[j]]} "
                             f"moves {lin.states[idx[i]]} by {c[i, j]:.2e} in step {k}; include it in states")
    return idx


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


def _gains(lqr: PeriodicLQR) -> None:
    """Refuse a schedule whose gains do not fit its linearisation, naming the first misfit."""
    lin = lqr.linearisation
    shape = (len(lin.controls), len(lin.states))
    if len(lqr.K) != len(lin.A) or len(lin.orbit) != len(lin.A) + 1:
        raise ValueError(f"controller: {len(lqr.K)} gains and {len(lin.orbit)} orbit states for "
                         f"{len(lin.A)} steps a period; need one gain a step and the orbit at each step's ends")
    for k, K in enumerate(lqr.K):
        if np.shape(K) != shape or not np.all(np.isfinite(K)):
            raise ValueError(f"controller: gain K[{k}] has shape {np.shape(K)}, needs {shape} (one row per "
                             f"control {lin.controls}, one column per chart state), all finite")


def _reference(lqr: PeriodicLQR, advance) -> tuple:
    """``(h, N, orbit, shift)``: the schedule's step, steps a period, the orbit's state at
    each step's start and what it advances by each period (``advance``: {state name:
    amount}, e.g. the rotor's angle and the distance flown)."""
    lin = lqr.linearisation
    x_names = lin.chart.system_names
    shift = np.zeros(len(lin.orbit[0]))
    for state, amount in dict(advance or {}).items():
        if state not in x_names or state.startswith("quat:"):
            raise ValueError(f"controller: advance names {state!r}, which is no state of the orbit "
                             f"(its states: {x_names}; a rotation does not advance)")
        shift[x_names.index(state)] = float(amount)
    return float(lin.times[1] - lin.times[0]), len(lin.A), np.asarray(lin.orbit, float), shift


def deviation(lqr: PeriodicLQR, t: float, x, advance=None) -> np.ndarray:
    """The state ``x`` at time ``t`` (a step's start) less the orbit's at that phase, in the
    chart's coordinates (a rotation as its rotation vector), the orbit advanced by
    ``advance`` each period."""
    h, N, orbit, shift = _reference(lqr, advance)
    k = _step_of(lqr, t)
    ref = orbit[k % N] + (k // N) * shift
    return np.array(ca.evalf(lqr.linearisation.chart.at(ref).local(ca.DM(np.asarray(x, float)))), float).ravel()


def _step_of(lqr: PeriodicLQR, t: float) -> int:
    lin = lqr.linearisation
    h = float(lin.times[1] - lin.times[0])
    s = (t - float(lin.times[0])) / h
    if abs(s - round(s)) > 1e-6:
        raise ValueError(f"controller: t = {t:g} s is not a sample of the schedule (every {h:g} s from "
                         f"{lin.times[0]:g} s)")
    return int(round(s))


def controller(lqr: PeriodicLQR, advance: dict | None = None, name: str = "periodic LQR") -> Controller:
    """The periodic LQR as a :class:`phocp.Controller` for :func:`phocp.simulate`: at the
    samples ``t_k`` (the linearisation's steps) it sets its controls to their own signals
    (the orbit's, ``u_orbit(t)``) plus ``-K_(k mod N) xi_k`` held over the step, ``xi_k``
    the state's :func:`deviation` from the orbit's state at that phase (in the chart's
    coordinates), the orbit advanced by ``advance`` ({state: amount}) each period. Refused:
    gains that do not fit the linearisation (one ``(controls, states)`` matrix a step), an
    orbit whose start is not on the simulation's samples (``start`` a multiple of the step)."""
    _gains(lqr)
    lin = lqr.linearisation
    h, N, _, _ = _reference(lqr, advance)
    _step_of(lqr, 0.0)

    def law(t, x):
        return -lqr.K[_step_of(lqr, t) % N] @ deviation(lqr, t, x, advance)
    return Controller(tuple(lin.controls), h, law, period=N * h, name=name)


def closed_loop(target, lqr: PeriodicLQR, periods: int, kick=None, inputs=None, feedback: bool = True,
                advance: dict | None = None) -> dict:
    """The orbit flown under the periodic LQR for ``periods`` periods from the orbit's start
    plus ``kick`` (a perturbation of the full state vector, a gust's effect): a run of
    :func:`phocp.simulate` with :func:`controller` (``feedback=False``: without it, open
    loop), sampled at the steps. Returns ``{"t", "x" (full states at the steps), "deviation"
    (|xi| at the steps), "u" (the feedback), "result" (the run)}``."""
    lin = lqr.linearisation
    system = _system(target)
    N, h = len(lin.A), float(lin.times[1] - lin.times[0])
    x = np.array(lin.orbit[0], float) + (0 if kick is None else np.asarray(kick, float))
    law = controller(lqr, advance) if feedback else None
    res = simulate(system, periods * N * h, dt=h, x0=x, inputs=inputs, controller=law, rtol=RTOL,
                   atol=RTOL * 1e-2, segment=N * h)
    dev = [np.linalg.norm(deviation(lqr, t, xt, advance)) for t, xt in zip(res.t, res["x"])]
    u = np.column_stack([res[f"control/{c}"] for c in lin.controls]) if feedback else \
        np.zeros((len(res.t), len(lin.controls)))
    return {"t": res.t, "x": res["x"], "deviation": np.array(dev), "u": u, "result": res}
