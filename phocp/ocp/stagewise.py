"""A collocation NLP, and the QP of its real-time iteration step, in stage-wise form: for a
Riccati interior-point QP solver (hpipm, :class:`StageQp`) and an NLP solver built on the
same recursion (fatrop, :class:`StageNlp`).

hpipm (Frison & Diehl 2020) solves a QP whose variables are stages ``[x0 u0 x1 u1 ... xN]``,
each stage's rows its own but for the *gap* rows ``x_{k+1} = A_k x_k + B_k u_k + b_k``, and
whose Hessian has no entry between stages: its cost grows with N, not N^3. A collocation
QP is almost that (interval k: its grid state X[k] and its points' unknowns) but for four
things, each made stage-wise here by an exact change of variables:

- *condensing*: each interval's states and algebraic unknowns at its roots (Xc, Zc) are
  solved from its own collocation and algebraic rows (square and, for an index-1 DAE on a
  short interval, regular), so they are affine in the interval's start state, its controls
  and slacks (and a free horizon); those rows leave the QP, the bounds on the eliminated
  unknowns (a joint range at the roots) become rows of the stage;
- a *global* variable (a free horizon) becomes a state carried along, ``G_{k+1} = G_k``;
- a row that couples stages not next to each other (periodicity ``X[N] - X[0]``, a mean, an
  orbit's return) is *accumulated*: a state carries its partial sum from its first stage
  to its last, where it is bounded;
- the Hessian between stages (the jerk's jump between intervals: constant, the same at
  every step, which each step checks) is *carried* at its rank: per pair of stages its
  block ``C = U (S V')`` by SVD, the combinations ``U' z`` of the earlier stage's
  variables a state of the later one (one per control for the jerk; in the NLP, whose
  Hessian is not constant, the earlier variables themselves are copied);
- a fixed start state (MPC's measured state) and a shrinking horizon's elapsed intervals
  are constants: no row reads them as variables.

The continuity rows ``X[k+1] = D_0 X[k] + sum D_r Xc[k, r]`` are the gaps. The transformed
QP has the solution of the original one, and its multipliers give the original's: a gap's
(sign turned), an accumulated row's at its last stage, a condensed row's from the
stationarity of the unknowns it eliminated (``lam_E = -C^-T (H dw + g + J_R^T lam_R +
lam_x)_V``). Every map is fixed by the patterns at construction: a step reads values.

:class:`StageNlp` applies the same plan to the NLP itself, without condensing (the roots'
unknowns are controls of their stage, their rows its own): a
:class:`phocp.ocp.nlp.BlockNLP` again, its blocks reading their stage's copies, its gaps
``x_{k+1} - F(x_k, u_k)`` as fatrop reads them.

What it does on bat_turn (``benchmarks/stagewise.py``, results/benchmarks/stagewise.json):
the stage-wise QP takes hpipm 13-15 iterations at N = 10 and 18-20 at N = 40, on stages of
23 states (17 grid states and 6 jerk combinations, one per control; the periodicity is the
last stage's, the start being fixed) and 42 controls (6 controls and 8 slacks at 3 roots);
the stage-wise NLP (47 states, 105 controls a stage) is slower for IPOPT than the original
(its copies and sums fill MUMPS's factor) and fatrop does not converge on it in 200
iterations (it stalls about 1e-2 from IPOPT's optimum, 1e-8 above it in the objective).
"""
from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import scipy.sparse as sp

from .nlp import BlockNLP

__all__ = ["StageQp", "StageNlp"]

INF = {"inf": 1e6}   # what hpipm takes for an infinite bound: scaled variables are O(1); 1e8 (CasADi's default) stalled it
_ROLES = {"state": 0, "control": 1, "eliminated": 2, "global": 3}


class StageQp:
    """The stage-wise form of the QPs of ``tr``'s real-time iteration (Hessian pattern
    ``h_pattern``, constraint Jacobian pattern ``a_pattern``, scaled variables), solved by
    hpipm (``options``: its CasADi options). :meth:`solve` takes the QP as
    :class:`phocp.ocp.mpc.RtiQp` forms it and returns its step and multipliers. Leading
    intervals whose variables are all fixed (a shrinking horizon's elapsed ones,
    :func:`phocp.ocp.mpc.pinned`) are constants: their rows drop out, and the QP of the
    remaining stages (made once per such start) starts at the first free interval. A fixed
    start state (the measured state of MPC) is a constant too."""

    def __init__(self, tr, h_pattern: ca.Sparsity, a_pattern: ca.Sparsity, options: dict | None = None):
        L, N = tr.layout, tr.method.N
        n, m = L.n_w, len(tr.lbg)
        stage, role = _stages(tr)
        kind = tr.row_kinds
        per = tr.interval_rows
        self.E = [np.arange(k * per, (k + 1) * per)[np.isin(kind[k * per:(k + 1) * per], ["collocation", "algebraic"])]
                  for k in range(N)]
        self.V = [np.flatnonzero((stage == k) & (role == _ROLES["eliminated"])) for k in range(N)]
        if any(len(e) != len(v) for e, v in zip(self.E, self.V)):
            raise ValueError("hpipm's stage-wise QP: an interval's collocation and algebraic rows do not "
                             "match its unknowns at the roots")
        self.stage, self.role, self.N, self.n, self.m = stage, role, N, n, m
        self.patterns, self.bounded = (h_pattern, a_pattern), np.isfinite(tr.lbx) | np.isfinite(tr.ubx)
        self.a_rows, self.a_cols = (np.array(v, int) for v in a_pattern.get_triplet())
        self.options = dict(INF, **(options or {}))
        self.X = L.X
        self.forms = {}   # by the first free interval and whether its start is fixed, made at their first QP

    def solve(self, h, a, g, lba, uba, lbx, ubx, lam_a0=None, lam_x0=None):
        """The QP ``min dw'h dw / 2 + g'dw, lba <= a dw <= uba, lbx <= dw <= ubx`` (the
        arguments as CasADi's conic names them, the multipliers' guesses unused; the
        collocation and algebraic rows equalities but in fixed intervals):
        ``(dw, lam_a, lam_x, stats)``."""
        lba, uba, lbx, ubx = (np.asarray(v, float).ravel() for v in (lba, uba, lbx, ubx))
        fixed = lbx == ubx
        first = 0
        while first < self.N and fixed[self.stage == first].all():
            first += 1
        if first == self.N:
            raise ValueError("hpipm's stage-wise QP: every interval's variables are fixed")
        key = (first, bool(fixed[self.X[first]].all()))
        if key not in self.forms:
            self.forms[key] = _Form(self, *key, (h, a, g, lba, lbx))
        self.last = self.forms[key]
        return self.last.solve(h, a, g, lba, uba, lbx, ubx)


class _Form:
    """The stage-wise QP from interval ``first`` on, its start state fixed (``fixed_start``:
    a constant, like the elapsed intervals, so that no row reads it as a variable: a
    periodicity is then a row of the last stage) or not: condensing, lifting, hpipm."""

    def __init__(self, qp: StageQp, first: int, fixed_start: bool, values):
        N, n, m = qp.N, qp.n, qp.m
        E, V = qp.E[first:], qp.V[first:]
        self.F = np.flatnonzero((qp.stage >= 0) & (qp.stage < first))
        if fixed_start:
            self.F = np.union1d(self.F, qp.X[first])
        self.E, self.V = np.concatenate(E), np.concatenate(V)
        self.K = np.flatnonzero((qp.role != _ROLES["eliminated"]) & ~np.isin(np.arange(n), self.F))
        touched = np.unique(qp.a_rows[~np.isin(qp.a_cols, self.F)])      # rows with a free variable
        self.R = np.setdiff1d(touched, self.E)
        self.Vb = self.V[qp.bounded[self.V]]
        self._condensing(n, m, *qp.patterns, E, V)
        self._lift(qp.stage[self.K] - first, qp.role[self.K], N - first, self.condense(*values)[0])
        self.solver = ca.conic(f"rti_stagewise_{first}", "hpipm", {"h": self.h_sp, "a": self.a_sp},
                               dict(qp.options, N=N - first, nx=self.nx, nu=self.nu, ng=self.ng, error_on_fail=False))

    # -- condensing: the roots' unknowns solved from their own rows --------------------
    def _condensing(self, n, m, h_pattern, a_pattern, E, V):
        H, J = ca.MX.sym("H", h_pattern), ca.MX.sym("J", a_pattern)
        grad, lba, lbd = ca.MX.sym("grad", n), ca.MX.sym("lba", m), ca.MX.sym("lbd", n)
        z = ca.MX.sym("z", len(self.K))
        Jk, dF = J[:, self.K.tolist()], lbd[self.F.tolist()]      # a fixed variable's step: its bound
        parts, order = [z, dF], [self.K, self.F]
        for e, v in zip(E, V):
            C, rhs = J[e.tolist(), v.tolist()], lba[e.tolist()] - ca.mtimes(Jk[e.tolist(), :], z)
            if len(self.F):
                rhs -= ca.mtimes(J[e.tolist(), self.F.tolist()], dF)
            parts.append(ca.solve(C, rhs, "lapacklu", {}))
            order.append(v)
        place = np.argsort(np.concatenate(order))
        dw = ca.vertcat(*parts)[place.tolist()]
        T = ca.jacobian(dw, z)
        t = ca.substitute(dw, z, ca.DM.zeros(z.shape))
        JR = J[self.R.tolist(), :]
        A = ca.vertcat(ca.mtimes(JR, T), T[self.Vb.tolist(), :])
        offset = ca.vertcat(ca.mtimes(JR, t), t[self.Vb.tolist()])
        Hz = ca.mtimes([T.T, H, T])
        gz = ca.mtimes(T.T, ca.mtimes(H, t) + grad)
        self.condense = ca.Function("condense", [H, J, grad, lba, lbd], [Hz, gz, A, offset])
        # the multipliers: of the kept rows and bounds as they are, of the condensed rows by stationarity
        lam_r, lam_z = ca.MX.sym("lam_r", len(self.R) + len(self.Vb)), ca.MX.sym("lam_z", len(self.K))
        lam_x = ca.MX(n, 1)
        lam_x[self.K.tolist()] = lam_z
        lam_x[self.Vb.tolist()] = lam_r[len(self.R):]
        stationary = ca.mtimes(H, dw) + grad + ca.mtimes(JR.T, lam_r[:len(self.R)]) + lam_x
        lam_a = ca.MX(m, 1)
        lam_a[self.R.tolist()] = lam_r[:len(self.R)]
        for e, v in zip(E, V):
            lam_a[e.tolist()] = -ca.solve(J[e.tolist(), v.tolist()].T, stationary[v.tolist()], "lapacklu", {})
        if len(self.F):   # a fixed variable's bound multiplier: what balances its stationarity
            lam_x[self.F.tolist()] = -(ca.mtimes(H, dw) + grad + ca.mtimes(J.T, lam_a))[self.F.tolist()]
        self.recover = ca.Function("recover", [H, J, grad, lba, lbd, z, lam_r, lam_z], [dw, lam_a, lam_x])
        self.hz_sp, self.az_sp = self.condense.sparsity_out(0), self.condense.sparsity_out(2)

    # -- lifting: stages, gaps, carried and accumulated states -------------------------
    def _lift(self, zs, zr, N, Hz):
        ar, ac = (np.array(v, int) for v in self.az_sp.get_triplet())
        hr, hc = (np.array(v, int) for v in self.hz_sp.get_triplet())
        glob = zr == _ROLES["global"]
        cross = ~glob[hr] & ~glob[hc] & (zs[hr] != zs[hc])   # the Hessian between stages: low rank, constant
        self.cross, self.cross_values = np.flatnonzero(cross), np.array(Hz.nonzeros())[cross]
        combos, Hk = _couplings(zs, hr[cross], hc[cross], self.cross_values)
        plan = _Plan(zs, zr, N, self.az_sp.size1(), ar, ac, hr[~cross], hc[~cross], combos)
        stage = np.where(glob[ac], -1, zs[ac])
        e = np.array(spread(plan, ar, stage, lambda q, k: plan.at(ac[q], k)) + plan.constants, dtype=float)
        self.a_sp, order = _pattern(len(plan.bounds), plan.n, e[:, 0].astype(int), e[:, 1].astype(int))
        self.a_src, self.a_fac = e[order, 2].astype(int), e[order, 3]
        self.row_of = np.array([-1 if r is None else r for r, _ in plan.bounds]), np.array([s for _, s in plan.bounds])
        Hr, Hc = plan.hessian(hr[~cross], hc[~cross])
        Kr, Kc, Kv = plan.coupling_hessian(Hk)
        self.h_sp, order = _pattern(plan.n, plan.n, np.r_[Hr, Kr], np.r_[Hc, Kc])
        src = np.r_[np.flatnonzero(~cross), np.full(len(Kr), -1)][order]
        self.h_src, self.h_const = src, np.r_[np.zeros(len(Hr)), Kv][order]
        self.nx, self.nu, self.ng, self.n_y, self.home = plan.nx, plan.nu, plan.ng, plan.n, plan.home

    def solve(self, H, J, grad, lba, uba, lbx, ubx):
        """:meth:`StageQp.solve` in this form."""
        if np.any(lba[self.E] != uba[self.E]):
            raise ValueError("hpipm's stage-wise QP: a collocation or algebraic row of a free interval is not "
                             "an equality")
        Hz, gz, Az, off = self.condense(H, J, grad, lba, lbx)
        off = np.array(off).ravel()
        lo = np.concatenate([lba[self.R], lbx[self.Vb]]) - off
        hi = np.concatenate([uba[self.R], ubx[self.Vb]]) - off
        a_nz = np.array(Az.nonzeros())
        A = np.where(self.a_src >= 0, a_nz[np.maximum(self.a_src, 0)], 1.0) * self.a_fac
        rows, sign = self.row_of
        pick = np.maximum(rows, 0)
        lbA = np.where(rows < 0, 0.0, np.where(sign > 0, lo[pick], -hi[pick]))
        ubA = np.where(rows < 0, 0.0, np.where(sign > 0, hi[pick], -lo[pick]))
        gy = np.zeros(self.n_y)
        gy[self.home] = np.array(gz).ravel()
        lby, uby = np.full(self.n_y, -np.inf), np.full(self.n_y, np.inf)
        lby[self.home], uby[self.home] = lbx[self.K], ubx[self.K]
        h_nz = np.array(Hz.nonzeros())
        if not np.allclose(h_nz[self.cross], self.cross_values, rtol=1e-12, atol=0.0):
            raise ValueError("hpipm's stage-wise QP: the Hessian between stages changed (the form carries its "
                             "first value: a constant quadratic form, the jerk's, is all it may hold)")
        Hy = np.where(self.h_src >= 0, h_nz[np.maximum(self.h_src, 0)], self.h_const)
        r = self.solver(h=ca.DM(self.h_sp, Hy), a=ca.DM(self.a_sp, A),
                        g=gy, lba=lbA, uba=ubA, lbx=lby, ubx=uby)
        y, lam_y, lam_g = (np.array(r[k]).ravel() for k in ("x", "lam_x", "lam_a"))
        lam_r = np.zeros(len(lo))
        lam_r[rows[rows >= 0]] = (lam_g * sign)[rows >= 0]
        dw, lam_a, lam_x = self.recover(H, J, grad, lba, lbx, y[self.home], lam_r, lam_y[self.home])
        st = self.solver.stats()
        return (np.array(dw).ravel(), np.array(lam_a).ravel(), np.array(lam_x).ravel(),
                {"success": bool(st.get("success", False)), "iterations": int(st.get("iter_count", -1)),
                 "status": str(st.get("return_status", ""))})


class _Plan:
    """Where each variable sits in the stage-wise problem and what each of its rows is:
    for variables with stages ``zs`` (-1 for a global) and roles ``zr``, ``nrow`` rows reading
    the variables ``(ar, ac)``, a Hessian coupling ``(hr, hc)`` (both triangles; each pair
    carried as a copy of the earlier variable) and ``couplings`` carried as combinations
    (:func:`_couplings`).

    The variables are ordered stage by stage, ``x_k`` (the grid states a gap reaches, the
    globals' copies, the carried copies, the partial sums, the couplings' combinations) then
    ``u_k``; ``pos`` maps ``("z", i)``, ``("g", i, k)``, ``("c", i, k)``, ``("s", r, k)``,
    ``("k", coupling, q, k)`` to a position, ``home``
    each variable to where it is bounded and read at its own stage. ``rows`` lists the rows
    in hpipm's order (gaps into ``x_{k+1}``, then stage k's own rows) as ``(kind, r, k)``:
    "gap" (row r, sign turned), "sum" (a partial sum's step: stage k's part of row r),
    "own" (row r whole), "end" (stage k's part of row r plus its partial sum), "copy";
    ``constants`` the entries no row of the problem gives (the -1 of a gap, a copy's
    terms, a partial sum's), ``bounds`` per row ``(r, sign)`` or ``(None, 0)``."""

    def __init__(self, zs, zr, N, nrow, ar, ac, hr, hc, couplings=()):
        glob = zr == _ROLES["global"]
        self.couplings = couplings
        row_stages = [sorted(set(zs[ac[(ar == r) & ~glob[ac]]])) for r in range(nrow)]
        claimed, gap_rows = {}, set()                                 # state var -> its gap row
        for r, S in enumerate(row_stages):
            if len(S) == 2 and S[1] == S[0] + 1:
                nxt = ac[(ar == r) & (zs[ac] == S[1]) & ~glob[ac]]
                if len(nxt) == 1 and zr[nxt[0]] == _ROLES["state"] and int(nxt[0]) not in claimed:
                    claimed[int(nxt[0])] = r
                    gap_rows.add(r)
        zr = zr.copy()
        for i in np.flatnonzero((zr == _ROLES["state"]) & (zs > 0)):
            if int(i) not in claimed:
                zr[i] = _ROLES["control"]       # a grid state no gap reaches: a control of its stage
        acc = {r: (S[0], S[-1]) for r, S in enumerate(row_stages) if len(S) > 1 and r not in gap_rows}
        carry = {}
        for i, j in zip(hr, hc):
            if not (glob[i] or glob[j]) and zs[i] < zs[j]:
                carry[int(i)] = max(carry.get(int(i), 0), int(zs[j]))
        G = np.flatnonzero(glob)
        self.pos, names, self.nx, self.nu, start = {}, [], [], [], []
        for k in range(N + 1):
            start.append(len(names))
            xs = [("z", int(i)) for i in np.flatnonzero((zs == k) & (zr == _ROLES["state"]))]
            xs += [("g", int(i), k) for i in G]
            xs += [("c", i, k) for i, last in sorted(carry.items()) if zs[i] < k <= last]
            xs += [("s", r, k) for r, (a, b) in sorted(acc.items()) if a < k <= b]
            xs += [("k", c, q, k) for c, (a, b, _, U) in enumerate(couplings) if a < k <= b for q in range(U.shape[1])]
            us = [("z", int(i)) for i in np.flatnonzero((zs == k) & (zr == _ROLES["control"]))]
            if k == N and us:
                raise ValueError("the stage-wise form: the last grid state has variables no gap reaches")
            for v in xs + us:
                self.pos[v] = len(names)
                names.append(v)
            self.nx.append(len(xs)), self.nu.append(len(us))
        self.n, self.names, self.zs, self.glob, self.acc = len(names), names, zs, glob, acc
        self.home = np.array([self.pos[("g", int(i), 0)] if glob[i] else self.pos[("z", int(i))]
                              for i in range(len(zs))], int)
        self.rows, self.constants, self.bounds, self.ng = [], [], [], []
        for k in range(N + 1):
            if k < N:      # gaps into x_{k+1}, in its order
                for v in names[start[k + 1]:start[k + 1] + self.nx[k + 1]]:
                    self._gap(v, k, claimed)
            first = len(self.bounds)
            for r, S in enumerate(row_stages):
                if len(S) <= 1 and (S[0] if S else 0) == k:
                    self._row("own", r, k, (r, 1.0))
                elif r in acc and acc[r][1] == k:
                    self._row("end", r, k, (r, 1.0))
                    self.constants.append((len(self.bounds) - 1, self.pos[("s", r, k)], -1, 1.0))
            self.ng.append(len(self.bounds) - first)

    def _row(self, kind, r, k, bound):
        self.rows.append((kind, r, k))
        self.bounds.append(bound)

    def _gap(self, v, k, claimed):
        row, to = len(self.bounds), self.pos[v]
        if v[0] == "z":
            return self._row("gap", claimed[v[1]], k, (claimed[v[1]], -1.0))
        if v[0] == "s":
            r, (a, _) = v[1], self.acc[v[1]]
            self._row("sum", r, k, (None, 0.0))
            if k > a:
                self.constants.append((row, self.pos[("s", r, k)], -1, 1.0))
        elif v[0] == "k" and self.couplings[v[1]][0] == k:   # a coupling's combination of stage k's variables
            _, _, I, U = self.couplings[v[1]]
            self._row("copy", None, k, (None, 0.0))
            self.constants += [(row, self.at(i, k), -1, u) for i, u in zip(I, U[:, v[2]])]
        else:   # a global's or a carried copy (or combination): at stage k, again
            self._row("copy", None, k, (None, 0.0))
            self.constants.append((row, self.pos[v[:-1] + (k,)] if v[0] == "k" else self.at(v[1], k), -1, 1.0))
        self.constants.append((row, to, -1, -1.0))

    def at(self, i, k) -> int:
        """Where variable i is read in stage k (its own place, a global's or a carried copy)."""
        i = int(i)
        if self.glob[i]:
            return self.pos[("g", i, k)]
        return self.pos[("z", i)] if self.zs[i] >= k else self.pos[("c", i, k)]

    def coupling_hessian(self, M):
        """The places and values of the couplings' Hessian entries: combination q of coupling
        c (carried to its later stage b) times its later variables, ``M[c]`` (r, |J|), both
        triangles."""
        R, C, vals = [], [], []
        for c, ((a, b, _, _), (J, Mc)) in enumerate(zip(self.couplings, M)):
            for q in range(Mc.shape[0]):
                for j, v in zip(J, Mc[q]):
                    R += [self.pos[("k", c, q, b)], self.at(j, b)]
                    C += [self.at(j, b), self.pos[("k", c, q, b)]]
                    vals += [v, v]
        return np.array(R, int), np.array(C, int), np.array(vals, float)

    def hessian(self, hr, hc):
        """The places of Hessian entries (hr, hc): at the later of the two variables' stages."""
        s = np.maximum(np.where(self.glob[hr], 0, self.zs[hr]), np.where(self.glob[hc], 0, self.zs[hc]))
        return (np.array([self.at(i, k) for i, k in zip(hr, s)], int),
                np.array([self.at(j, k) for j, k in zip(hc, s)], int))


def _couplings(zs, hr, hc, values):
    """The Hessian entries between stages (``hr``, ``hc``, ``values``; both triangles) as
    low-rank couplings: per pair of stages a < b, the block ``C`` (earlier variables I,
    later J) factored ``U (S V')`` (SVD, rank to round-off), so that ``z_I' C z_J`` is
    ``c' M z_J`` with ``c = U' z_I`` carried from stage a to b: ``([(a, b, I, U)], [(J, M)])``.
    The jerk's jump couples a control's last root to the next interval's first: rank one
    per control, where copying every root would carry three."""
    up = zs[hr] < zs[hc]
    out, M = [], []
    for a, b in sorted(set(zip(zs[hr[up]], zs[hc[up]]))):
        sel = up & (zs[hr] == a) & (zs[hc] == b)
        I, J = np.unique(hr[sel]), np.unique(hc[sel])
        C = np.zeros((len(I), len(J)))
        C[np.searchsorted(I, hr[sel]), np.searchsorted(J, hc[sel])] = values[sel]
        U, S, Vt = np.linalg.svd(C, full_matrices=False)
        r = int((S > 1e-12 * S.max()).sum()) if S.size and S.max() > 0 else 0
        out.append((int(a), int(b), I, U[:, :r]))
        M.append((J, S[:r, None] * Vt[:r]))
    return out, M


def spread(plan: _Plan, nz_row, nz_stage, col) -> list:
    """The lifted entries ``(row, col(q, k), q, factor)`` of the nonzeros q of the original
    rows (``nz_row[q]``, at stage ``nz_stage[q]``, -1 for a global's): a row whole where it
    is a gap (its sign turned) or a stage's own, a stage's part of it in a partial sum's
    step (a global's part at the row's end)."""
    by_row = {}
    for q, r in enumerate(nz_row):
        by_row.setdefault(int(r), []).append(q)
    out = []
    for lifted, (kind, r, k) in enumerate(plan.rows):
        for q in by_row.get(r, []) if r is not None else []:
            st = nz_stage[q]
            if kind in ("sum", "end") and not (st == k or (kind == "end" and st < 0)):
                continue
            out.append((lifted, col(q, k), q, -1.0 if kind == "gap" else 1.0))
    return out


class StageNlp:
    """``tr``'s NLP itself in stage-wise form (the plan of :class:`StageQp` without the
    condensing: the roots' unknowns are controls of their stage, their rows its own), as a
    :class:`phocp.ocp.nlp.BlockNLP` whose blocks read their stage's copies, for an NLP
    solver that exploits stages (fatrop) or IPOPT; :meth:`lift` and :meth:`unlift` carry a
    point of ``tr``'s NLP across, :meth:`solver` makes the solver."""

    def __init__(self, tr):
        stage, role = _stages(tr)
        role = np.where(role == _ROLES["eliminated"], _ROLES["control"], role)
        d, nlp = tr.functions["derivatives"], tr.nlp
        if "jac_g" not in d:
            raise ValueError("the stage-wise NLP needs the structured derivatives (Ipopt(structured=True))")
        ar, ac = (np.array(v, int) for v in d["jac_g"].sparsity_out(1).get_triplet())
        hu = d["hess_lag"].sparsity_out(0)
        hr, hc = (np.array(v, int) for v in hu.get_triplet())
        self.plan = plan = _Plan(stage, role, tr.method.N, len(tr.lbg), ar, ac, np.r_[hr, hc], np.r_[hc, hr])
        glob = plan.glob
        A, B = nlp.A.tocoo(), nlp.B.tocoo()
        phi_stage = np.concatenate([np.repeat(_instance_stages(b, stage), b.n_out) for b in nlp.blocks]) \
            if nlp.blocks else np.zeros(0, int)
        # phi entries are laid out instance by instance within a block (offset + m n_out + o)
        ea = np.array(spread(plan, A.row, np.where(glob[A.col], -1, stage[A.col]),
                             lambda q, k: plan.at(A.col[q], k)) + plan.constants, float).reshape(-1, 4)
        vals = np.where(ea[:, 2] >= 0, A.data[np.maximum(ea[:, 2], 0).astype(int)], 1.0) * ea[:, 3]
        m, n = len(plan.bounds), plan.n
        A2 = sp.csr_matrix((vals, (ea[:, 0].astype(int), ea[:, 1].astype(int))), shape=(m, n))
        eb = np.array(spread(plan, B.row, phi_stage[B.col], lambda q, k: B.col[q]), float).reshape(-1, 4)
        B2 = sp.csr_matrix((B.data[eb[:, 2].astype(int)] * eb[:, 3], (eb[:, 0].astype(int), eb[:, 1].astype(int))),
                           shape=(m, nlp.n_phi))
        # fatrop's gaps read x_{k+1} - F(x_k, u_k): hpipm's turned round
        turn = sp.diags([-1.0 if kind in ("gap", "sum", "copy") else 1.0 for kind, _, _ in plan.rows])
        A2, B2 = turn @ A2, turn @ B2
        blocks = [replace(b, index=np.array([[plan.at(i, k) for i in b.index[:, j]]
                                             for j, k in enumerate(_instance_stages(b, stage))], int).T.reshape(b.index.shape))
                  for b in nlp.blocks]
        a = np.zeros(n)
        a[plan.home] = nlp.a
        Q = nlp.Q.tocoo()
        Qr, Qc = plan.hessian(Q.row, Q.col)
        self.nlp = BlockNLP(n, blocks, A2, B2, nlp.c, a, sp.csr_matrix((Q.data, (Qr, Qc)), shape=(n, n)), nlp.n_p)
        self.tr = tr
        rows, sign = (np.array([-1 if r is None else r for r, _ in plan.bounds]),
                      np.array([s_ for _, s_ in plan.bounds]))
        pick = np.maximum(rows, 0)
        self.lbg = np.where(rows < 0, 0.0, tr.lbg[pick])    # a gap (sign > 0 once turned) as its row
        self.ubg = np.where(rows < 0, 0.0, tr.ubg[pick])
        self.lbx, self.ubx = np.full(n, -np.inf), np.full(n, np.inf)
        self.lbx[plan.home], self.ubx[plan.home] = tr.lbx, tr.ubx
        self._g = ca.Function("g", *_fg(self.nlp))

    def lift(self, w) -> np.ndarray:
        """The stage-wise point of ``tr``'s (scaled) point ``w``: copies equal their
        variables, partial sums the sums of their rows' parts, so that every new row holds."""
        plan, w = self.plan, np.asarray(w, float)
        y = np.zeros(plan.n)
        y[plan.home] = w
        for v, i in plan.pos.items():
            if v[0] in ("g", "c"):
                y[i] = w[v[1]]
        p = [self.tr.time_offset] * self.nlp.n_p
        g = np.array(self._g(y, p)).ravel()   # a partial sum's step, the sums at 0: minus its part
        for row, (kind, r, k) in enumerate(plan.rows):
            if kind == "sum":
                before = y[plan.pos[("s", r, k)]] if ("s", r, k) in plan.pos else 0.0
                y[plan.pos[("s", r, k + 1)]] = before - g[row]
        return y

    def unlift(self, y) -> np.ndarray:
        """``tr``'s point from a stage-wise one."""
        return np.asarray(y, float)[self.plan.home]

    def solver(self, name: str = "fatrop", options: dict | None = None) -> ca.Function:
        """``nlpsol`` on the stage-wise NLP: "fatrop" (its stages given) or "ipopt" (with
        ``tr``'s IPOPT settings and the blocks' structured derivatives)."""
        nlp_dict, derivs = self.nlp.functions(name != "fatrop", False)
        if name == "fatrop":   # it takes no derivative functions: CasADi's own of the NLP's graph
            opts = dict(structure_detection="manual", N=len(self.plan.nx) - 1, nx=self.plan.nx,
                        nu=self.plan.nu, ng=self.plan.ng)
        else:
            opts = dict(self.tr.settings.casadi_options(), **derivs)
        return ca.nlpsol(f"stagewise_{name}", name, nlp_dict, dict(opts, **(options or {})))


def _fg(nlp: BlockNLP):
    W, P = ca.MX.sym("w", nlp.n_w), ca.MX.sym("p", nlp.n_p)
    return [W, P], [nlp.expressions(W, P)[1]]


def _instance_stages(block, stage) -> np.ndarray:
    """The stage of each instance of ``block``: the latest of the variables it reads (0 for globals only)."""
    st = stage[block.index]
    return np.maximum(st.max(axis=0), 0)


def _stages(tr):
    """Each NLP variable's stage (its interval; -1 for a global: a free horizon) and role: the
    grid states, the roots' states and algebraic unknowns (condensed in the QP), the controls
    and slacks."""
    L, N = tr.layout, tr.method.N
    if tr.method.tableau.ends_on_root:
        raise ValueError("the stage-wise form needs roots inside the interval (Legendre): with Radau "
                         "the last root's state is the next grid state")
    stage, role = np.full(L.n_w, -1), np.full(L.n_w, _ROLES["global"])
    for k in range(N + 1):
        stage[L.X[k]], role[L.X[k]] = k, _ROLES["state"]
    for A, r in ((L.Xc, "eliminated"), (L.Zc, "eliminated"), (L.Uc, "control"), (L.Sc, "control")):
        for k in range(N):
            stage[A[k].ravel()], role[A[k].ravel()] = k, _ROLES[r]
    return stage, role


def _pattern(nrow, ncol, R, C):
    """A CasADi sparsity from triplets, and the triplets' order in it (column-major)."""
    key = C.astype(np.int64) * nrow + R
    order = np.argsort(key, kind="stable")
    if len(np.unique(key)) != len(key):
        raise ValueError("hpipm's stage-wise QP: two entries fell on one place")
    return ca.Sparsity.triplet(nrow, ncol, R[order].tolist(), C[order].tolist()), order
