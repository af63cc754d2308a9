"""The QP of a real-time iteration step in stage-wise form, for a Riccati solver (hpipm).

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
- a Hessian entry between stages (the jerk's jump between intervals) has its earlier
  variable *carried* as a copy to the later stage.

The continuity rows ``X[k+1] = D_0 X[k] + sum D_r Xc[k, r]`` are the gaps. The transformed
QP has the solution of the original one, and its multipliers give the original's: a gap's
(sign turned), an accumulated row's at its last stage, a condensed row's from the
stationarity of the unknowns it eliminated (``lam_E = -C^-T (H dw + g + J_R^T lam_R +
lam_x)_V``). Every map is fixed by the patterns at construction: a step reads values.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["StageQp"]

INF = {"inf": 1e6}   # what hpipm takes for an infinite bound: scaled variables are O(1); 1e8 (CasADi's default) stalled it
_ROLES = {"state": 0, "control": 1, "eliminated": 2, "global": 3}


class StageQp:
    """The stage-wise form of the QPs of ``tr``'s real-time iteration (Hessian pattern
    ``h_pattern``, constraint Jacobian pattern ``a_pattern``, scaled variables), solved by
    hpipm (``options``: its CasADi options). :meth:`solve` takes the QP as
    :class:`phocp.ocp.mpc.RtiQp` forms it and returns its step and multipliers. Leading
    intervals whose variables are all fixed (a shrinking horizon's elapsed ones,
    :func:`phocp.ocp.mpc.pinned`) are constants: their rows drop out, and the QP of the
    remaining stages (made once per such start) starts at the first free interval's state."""

    def __init__(self, tr, h_pattern: ca.Sparsity, a_pattern: ca.Sparsity, options: dict | None = None):
        L, N = tr.layout, tr.method.N
        if tr.method.tableau.ends_on_root:
            raise ValueError("hpipm's stage-wise QP needs roots inside the interval (Legendre): with Radau "
                             "the last root's state is the next grid state")
        n, m = L.n_w, len(tr.lbg)
        stage, role = np.full(n, -1), np.full(n, _ROLES["global"])
        for k in range(N + 1):
            stage[L.X[k]], role[L.X[k]] = k, _ROLES["state"]
        for A, r in ((L.Xc, "eliminated"), (L.Zc, "eliminated"), (L.Uc, "control"), (L.Sc, "control")):
            for k in range(N):
                stage[A[k].ravel()], role[A[k].ravel()] = k, _ROLES[r]
        kind = np.empty(m, object)
        for name, a, b in tr.groups:
            kind[a:b] = name
        per = _interval_rows(tr)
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
        self.forms = {0: _Form(self, 0)}

    def __getattr__(self, name):   # the whole horizon's form: nx, nu, ng, n_y, condense, ...
        if name == "forms":
            raise AttributeError(name)
        return getattr(self.forms[0], name)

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
        if first not in self.forms:
            self.forms[first] = _Form(self, first)
        return self.forms[first].solve(h, a, g, lba, uba, lbx, ubx)


class _Form:
    """The stage-wise QP from interval ``first`` on: condensing, lifting, hpipm."""

    def __init__(self, qp: StageQp, first: int):
        N, n, m = qp.N, qp.n, qp.m
        E, V = qp.E[first:], qp.V[first:]
        self.F = np.flatnonzero((qp.stage >= 0) & (qp.stage < first))
        self.E, self.V = np.concatenate(E), np.concatenate(V)
        self.K = np.flatnonzero((qp.role != _ROLES["eliminated"]) & ~np.isin(np.arange(n), self.F))
        touched = np.unique(qp.a_rows[~np.isin(qp.a_cols, self.F)])      # rows with a free variable
        self.R = np.setdiff1d(touched, self.E)
        self.Vb = self.V[qp.bounded[self.V]]
        self._condensing(n, m, *qp.patterns, E, V)
        self._lift(qp.stage[self.K] - first, qp.role[self.K], N - first)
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
    def _lift(self, zs, zr, N):
        nz, Az = len(zs), self.az_sp
        ar, ac = Az.get_triplet()
        ar, ac = np.array(ar, int), np.array(ac, int)
        nrow = Az.size1()
        glob = zr == _ROLES["global"]
        row_stages = [sorted(set(zs[ac[(ar == r) & ~glob[ac]]])) for r in range(nrow)]
        claimed, gap_of = {}, {}                                   # state var -> its gap row
        for r, S in enumerate(row_stages):
            if len(S) == 2 and S[1] == S[0] + 1:
                nxt = ac[(ar == r) & (zs[ac] == S[1]) & ~glob[ac]]
                if len(nxt) == 1 and zr[nxt[0]] == _ROLES["state"] and nxt[0] not in claimed:
                    claimed[int(nxt[0])], gap_of[r] = r, int(nxt[0])
        zr = zr.copy()
        for i in np.flatnonzero((zr == _ROLES["state"]) & (zs > 0)):
            if int(i) not in claimed:
                zr[i] = _ROLES["control"]       # a grid state no gap reaches: a control of its stage
        accumulated = {r: (S[0], S[-1]) for r, S in enumerate(row_stages) if len(S) > 1 and r not in gap_of}
        hr, hc = (np.array(a, int) for a in self.hz_sp.get_triplet())
        carry = {}
        for i, j in zip(hr, hc):
            if not (glob[i] or glob[j]) and zs[i] < zs[j]:
                carry[int(i)] = max(carry.get(int(i), 0), int(zs[j]))
        G = np.flatnonzero(glob)
        # the lifted variables, stage by stage: x_k = [grid states, globals, carries, partial sums], u_k
        pos, names, nx, nu, start = {}, [], [], [], []
        for k in range(N + 1):
            start.append(len(names))
            xs = [("z", int(i)) for i in np.flatnonzero((zs == k) & (zr == _ROLES["state"]))]
            xs += [("g", int(i), k) for i in G]
            xs += [("c", i, k) for i, last in sorted(carry.items()) if zs[i] < k <= last]
            xs += [("s", r, k) for r, (a, b) in sorted(accumulated.items()) if a < k <= b]
            us = [("z", int(i)) for i in np.flatnonzero((zs == k) & (zr == _ROLES["control"]))] if k < N else []
            if k == N and np.any((zs == N) & (zr == _ROLES["control"])):
                raise ValueError("hpipm's stage-wise QP: the last grid state has variables no gap reaches")
            for v in xs + us:
                pos[v] = len(names)
                names.append(v)
            nx.append(len(xs)), nu.append(len(us))
        home = np.array([pos[("g", int(i), 0)] if glob[i] else pos[("z", int(i))] for i in range(nz)])

        def at(i, k):       # where condensed variable i is read in stage k
            i = int(i)
            if glob[i]:
                return pos[("g", i, k)]
            return pos[("z", i)] if zs[i] == k else pos[("c", i, k)]
        entries, bounds, origin = [], [], []   # (row, col, source nonzero or -1, factor); (lo, hi, row, sign)
        nzs = {r: np.flatnonzero(ar == r) for r in range(nrow)}
        row = 0
        ng = []
        for k in range(N + 1):
            if k < N:      # gaps into x_{k+1}, in its order
                for v in names[start[k + 1]:start[k + 1] + nx[k + 1]]:
                    if v[0] == "z":
                        r = claimed[v[1]]
                        for q in nzs[r]:
                            col = pos[("z", v[1])] if ac[q] == v[1] else at(ac[q], k)
                            entries.append((row, col, int(q), -1.0))
                        bounds.append((r, -1.0)), origin.append((r, -1.0))
                    elif v[0] == "g":
                        entries += [(row, pos[("g", v[1], k)], -1, 1.0), (row, pos[v], -1, -1.0)]
                        bounds.append((None, 0.0)), origin.append((None, 0.0))
                    elif v[0] == "c":
                        entries += [(row, at(v[1], k), -1, 1.0), (row, pos[v], -1, -1.0)]
                        bounds.append((None, 0.0)), origin.append((None, 0.0))
                    else:
                        r, (a, b) = v[1], accumulated[v[1]]
                        if k > a:
                            entries.append((row, pos[("s", r, k)], -1, 1.0))
                        entries += [(row, at(ac[q], k), int(q), 1.0) for q in nzs[r] if not glob[ac[q]] and zs[ac[q]] == k]
                        entries.append((row, pos[v], -1, -1.0))
                        bounds.append((None, 0.0)), origin.append((None, 0.0))
                    row += 1
            first = row
            for r, S in enumerate(row_stages):
                local = (len(S) <= 1 and (S[0] if S else 0) == k)
                ends = r in accumulated and accumulated[r][1] == k
                if not (local or ends):
                    continue
                for q in nzs[r]:
                    if ends and not glob[ac[q]] and zs[ac[q]] != k:
                        continue
                    entries.append((row, at(ac[q], k), int(q), 1.0))
                if ends:
                    entries.append((row, pos[("s", r, k)], -1, 1.0))
                bounds.append((r, 1.0)), origin.append((r, 1.0))
                row += 1
            ng.append(row - first)
        self.nx, self.nu, self.ng, self.n_y, self.home = nx, nu, ng, len(names), home
        e = np.array(entries, dtype=object)
        R_, C_ = e[:, 0].astype(int), e[:, 1].astype(int)
        self.a_sp, order = _pattern(row, len(names), R_, C_)
        self.a_src, self.a_fac = e[order, 2].astype(int), e[order, 3].astype(float)
        self.row_of = np.array([-1 if r is None else r for r, _ in bounds]), np.array([s for _, s in bounds])
        Hr = np.array([at(i, max(zs[i] if not glob[i] else 0, zs[j] if not glob[j] else 0)) for i, j in zip(hr, hc)])
        Hc = np.array([at(j, max(zs[i] if not glob[i] else 0, zs[j] if not glob[j] else 0)) for i, j in zip(hr, hc)])
        self.h_sp, horder = _pattern(len(names), len(names), Hr, Hc)
        self.h_src = horder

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
        r = self.solver(h=ca.DM(self.h_sp, np.array(Hz.nonzeros())[self.h_src]), a=ca.DM(self.a_sp, A),
                        g=gy, lba=lbA, uba=ubA, lbx=lby, ubx=uby)
        y, lam_y, lam_g = (np.array(r[k]).ravel() for k in ("x", "lam_x", "lam_a"))
        lam_r = np.zeros(len(lo))
        lam_r[rows[rows >= 0]] = (lam_g * sign)[rows >= 0]
        dw, lam_a, lam_x = self.recover(H, J, grad, lba, lbx, y[self.home], lam_r, lam_y[self.home])
        st = self.solver.stats()
        return (np.array(dw).ravel(), np.array(lam_a).ravel(), np.array(lam_x).ravel(),
                {"success": bool(st.get("success", False)), "iterations": int(st.get("iter_count", -1)),
                 "status": str(st.get("return_status", ""))})


def _pattern(nrow, ncol, R, C):
    """A CasADi sparsity from triplets, and the triplets' order in it (column-major)."""
    key = C.astype(np.int64) * nrow + R
    order = np.argsort(key, kind="stable")
    if len(np.unique(key)) != len(key):
        raise ValueError("hpipm's stage-wise QP: two entries fell on one place")
    return ca.Sparsity.triplet(nrow, ncol, R[order].tolist(), C[order].tolist()), order


def _interval_rows(tr) -> int:
    per = {"collocation", "algebraic", "positive power slack", "path", "continuity"}
    return sum(b - a for name, a, b in tr.groups if name in per) // tr.method.N
