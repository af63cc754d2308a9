"""A solution on one grid as the primal-dual start of the same problem on a finer one.

Solving a problem first on a coarser grid and starting the fine NLP from that optimum
(primal and multipliers) can spare IPOPT most of its fine-grid iterations: on
``min_time_yaw``, N = 100 takes 32 from the N = 50 optimum against 308 from the hand
profiles. The coarse optimum must be near the fine one: from N = 25, whose polynomials
overshoot the rate limits by 70 % between its points, N = 100 took 338. And as with any
warm start, which optimum IPOPT reaches, and how fast, is partly chance (from the N = 75
optimum of the same chain, 268 iterations to a worse one). :func:`refine` moves an
optimum onto another transcription of the same statement (another N; the same degree and
scheme):

- *variables*: the states are the coarse interval's polynomial (degree d through ``x_k``
  and its roots) evaluated at the fine grid and collocation times; algebraic unknowns,
  controls and slacks the polynomial of degree d - 1 through their root values (exact for
  the controls: it is how the collocation reads them); the horizon is kept.
- *multipliers*: a collocation row ``sum_r C x - h ode = 0`` has the multiplier ``B_j p(t)``,
  ``p`` the costate, whatever h; a point row (algebraic, slack, path) and a variable bound
  at a collocation point have ``h B_j`` times a density; a continuity row the costate at
  the grid point. Each is divided by its weight, interpolated linearly in time, and
  multiplied by the fine grid's weight (a bound at a grid point: h times a density); the
  rows at the ends (periodicity, final conditions, means, orbit) are the same rows on
  both grids and keep their multipliers.

IPOPT's multipliers belong to its scaled NLP: they are converted through both
transcriptions' scales (the objective's scale depends on N when there are slacks).
"""
from __future__ import annotations

import numpy as np

from .collocation import lagrange_basis
from .solution import Solution, WarmStart, _signature

__all__ = ["refine"]


def _row_counts(tr):
    """``(n_point, n_cont, n_tail)``: the rows of one collocation point (collocation,
    algebraic, slack, path), of continuity per interval, and after the intervals (the rows
    are the intervals in turn, each its d points then its continuity, then the tail)."""
    N, d = tr.method.N, tr.method.degree
    n_cont = 0 if tr.method.tableau.ends_on_root else tr.layout.Xc.shape[2]
    n_point = sum(stop - start for name, start, stop in tr.groups
                  if name in ("collocation", "algebraic", "positive power slack", "path")) // (N * d)
    return n_point, n_cont, len(tr.lbg) - N * (d * n_point + n_cont)


def _interp(t_new, t_old, values):
    """``values`` (n_old, ...) at times ``t_old``, linearly interpolated to ``t_new`` (held
    constant beyond the ends)."""
    flat = values.reshape(len(t_old), -1)
    out = np.column_stack([np.interp(t_new, t_old, flat[:, i]) for i in range(flat.shape[1])]) \
        if flat.shape[1] else np.zeros((len(t_new), 0))
    return out.reshape((len(t_new),) + values.shape[1:])


def _times(N: int, T: float, roots: np.ndarray):
    """Grid and collocation times (flattened) of N intervals over T."""
    h = T / N
    return h * np.arange(N + 1), ((np.arange(N)[:, None] + roots[None, :]) * h).ravel()


def _variables(sol: Solution, tr) -> np.ndarray:
    """The coarse optimum's polynomials at the fine grid and collocation times (physical)."""
    old, tab, d = sol.transcription, tr.method.tableau, tr.method.degree
    No, Nn, T = old.method.N, tr.method.N, sol.horizon
    Lo, Ln, w_old = old.layout, tr.layout, sol.w
    tg, tc = _times(Nn, T, tab.roots)
    middles = np.repeat((np.arange(Nn) + 0.5) * T / Nn, d)

    def on_coarse(t, middle):
        """The coarse interval of each time (that of its fine interval's middle, so that a
        fine interval reads one polynomial) and the time's place on it."""
        k = np.minimum((middle * No / T).astype(int), No - 1)
        return k, t * No / T - k
    states = np.concatenate([w_old[Lo.X[:No]][:, None, :], w_old[Lo.Xc]], axis=1)  # (No, d + 1, nx)
    w = np.zeros(Ln.n_w)
    ends = np.maximum(tg - 0.5 * T / Nn, 0.0)   # a grid point reads the interval it ends
    for idx, t, mid in ((Ln.X, tg, ends), (Ln.Xc.reshape(Nn * d, -1), tc, middles)):
        k, s = on_coarse(t, mid)
        basis = lagrange_basis(tab.tau, s).T                                  # (n, d + 1)
        w[idx] = np.einsum("nr,nri->ni", basis, states[k])
    k, s = on_coarse(tc, middles)
    basis = lagrange_basis(tab.roots, s).T                                      # (n, d)
    for name in ("Uc", "Sc"):
        Io, In = getattr(Lo, name), getattr(Ln, name)
        w[In.reshape(Nn * d, In.shape[2])] = np.einsum("nr,nri->ni", basis, w_old[Io][k])
    if Ln.T is not None:
        w[Ln.T] = w_old[Lo.T]
    # the algebraic unknowns solved afresh at the fine points: interpolated, they leave
    # residuals of the size of the accelerations' change over an interval
    X_full = np.zeros((Nn * d, len(tr.system.x_names)))
    X_full[:, tr.xc] = w[Ln.Xc].reshape(Nn * d, -1)
    w[Ln.Zc] = tr.system.solve_z(tc, X_full, w[Ln.Uc].reshape(Nn * d, Ln.Uc.shape[2])).reshape(Ln.Zc.shape)
    w[Ln.Sc] = np.maximum(w[Ln.Sc], 0.0)
    return w


def _multipliers(sol: Solution, tr):
    """``(lam_x, lam_g)`` of the fine NLP from the coarse optimum's (module docstring), in
    the fine NLP's scaling."""
    old, tab, d = sol.transcription, tr.method.tableau, tr.method.degree
    No, Nn, T = old.method.N, tr.method.N, sol.horizon
    ho, hn = T / No, T / Nn
    Lo, Ln, nx = old.layout, tr.layout, tr.layout.Xc.shape[2]
    n_point, n_cont, n_tail = _row_counts(old)
    if _row_counts(tr)[::2] != (n_point, n_tail):
        raise ValueError("refine: the transcriptions' rows differ in more than the grid")
    tgo, tco = _times(No, T, tab.roots)
    tg, tc = _times(Nn, T, tab.roots)
    rescale = old.objective_scale / tr.objective_scale   # IPOPT's multipliers are of the scaled objective
    lam = sol.lam_g * rescale
    per = lam[:No * (d * n_point + n_cont)].reshape(No, d * n_point + n_cont)
    points, cont = per[:, :d * n_point].reshape(No, d, n_point), per[:, d * n_point:]
    collocation = np.arange(n_point) < nx          # B_j p; the point rows h B_j times a density
    density = points / (tab.B[None, :, None] * np.where(collocation, 1.0, ho))
    fine = _interp(tc, tco, density.reshape(No * d, n_point)).reshape(Nn, d, n_point) * \
        tab.B[None, :, None] * np.where(collocation, 1.0, hn)
    lam_g = np.concatenate([np.hstack([fine.reshape(Nn, d * n_point), _interp(tg[1:], tgo[1:], cont)]).ravel(),
                            lam[len(lam) - n_tail:]])
    # bounds, per physical unit of each variable
    lx = sol.lam_x * rescale / old.scale
    lam_x = np.zeros(Ln.n_w)
    pts_o = np.concatenate([Lo.Xc, Lo.Zc, Lo.Uc, Lo.Sc], axis=2).reshape(No * d, -1)
    pts_n = np.concatenate([Ln.Xc, Ln.Zc, Ln.Uc, Ln.Sc], axis=2).reshape(Nn * d, -1)
    B_o, B_n = np.tile(tab.B, No)[:, None], np.tile(tab.B, Nn)[:, None]
    lam_x[pts_n] = _interp(tc, tco, lx[pts_o] / (ho * B_o)) * hn * B_n
    if not tab.ends_on_root:   # (Radau's grid states are its last roots, done above)
        lam_x[Ln.X[1:]] = _interp(tg[1:], tgo[1:], lx[Lo.X[1:]] / ho) * hn
    lam_x[Ln.X[0]] = lx[Lo.X[0]]
    if Ln.T is not None:
        lam_x[Ln.T] = lx[Lo.T]
    return lam_x * tr.scale, lam_g


def refine(sol: Solution, tr) -> WarmStart:
    """The optimum ``sol`` moved onto transcription ``tr`` of the same statement on another
    grid (module docstring): a :class:`WarmStart` to pass as ``tr.solve(guess=...)``."""
    old = sol.transcription
    if old.statement.model is not tr.statement.model or old.statement.controls != tr.statement.controls:
        raise ValueError("refine: the transcriptions state problems on different models or controls")
    mo, mn = old.method, tr.method
    if (mo.degree, mo.scheme) != (mn.degree, mn.scheme):
        raise ValueError(f"refine: both grids need the same degree and scheme, got {mo.degree} "
                         f"{mo.scheme!r} and {mn.degree} {mn.scheme!r}")
    for k in ("x", "z", "u", "s", "alg"):
        if not np.array_equal(old.scales[k], tr.scales[k]):
            raise ValueError(f"refine: the transcriptions scale their {k!r} rows differently")
    lam_x, lam_g = _multipliers(sol, tr)
    return WarmStart(_variables(sol, tr), lam_x, lam_g, _signature(tr))
