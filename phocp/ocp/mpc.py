"""Receding-horizon control by real-time iteration on a problem's own transcription.

    loop = ocp.mpc(problem, horizon=2.0, plant=heavier_model, x0=start)
    loop.result                 # the plant's closed-loop motion, a phocp.Result
    loop.step_time_s            # wall time of each real-time iteration

The problem states the control task over one *window*: its horizon is the prediction
horizon, its grid (``method.N`` intervals) the sampling, ``h = T / N``; ``horizon`` is how
long the loop runs, a whole number of samples. The window is transcribed once
(:mod:`phocp.ocp.transcription`); the first window is solved by IPOPT, then every sample
makes one step of real-time iteration (Diehl, Bock & Schloeder 2005, SIAM J Control Optim
43(5)):

- *preparation*, before the plant's state is known: the last iterate is shifted by one
  interval (interval k takes interval k + 1's variables and multipliers; the new last
  interval holds the last controls and its states solve its collocation equations by
  Newton's method, so the shifted point satisfies every dynamics row); the NLP is
  linearised there (constraint Jacobian, objective gradient and the Hessian of the
  Lagrangian from the structured blocks of :mod:`phocp.ocp.nlp`);
- *feedback*: the measured state enters as the bounds of the window's start (the initial
  value embedding), one QP is solved (CasADi's ``conic``, the solver of :class:`Rti`),
  and the first interval's control polynomial drives the plant for one sample.

On a linear-quadratic problem one such step is the exact solution of the window's QP, so
the loop is then exactly linear-quadratic MPC. The window may end in a cost on its end
state, ``mpc(..., terminal=fn)``, ``fn(k, t) -> (x_ref, P)`` at sample k (the window
starting at the model's time t): ``1/2 (x_N - x_ref)' P (x_N - x_ref)``, x_ref and P on
all the states of ``system.x_names`` (P zero on those the window does not collocate),
refused by name when P is not symmetric positive semidefinite (:func:`terminal_problems`),
the value of what lies beyond the window (an LQR's Riccati solution). It is exact in the
SQP: in IPOPT's scaled variables (x = s w) its Hessian ``diag(s) P diag(s) /
objective_scale`` joins the QP's on the block of ``X[N]`` and its gradient ``diag(s) P (x_N
- x_ref) / objective_scale`` the QP's, so RTI is SQP on the NLP plus the end cost. On the
linear-quadratic problem a window of 2 intervals whose end cost is the optimal value of
the 4 that follow applies the 6-interval window's controls to round-off (Bellman's
principle, tests/test_ocp_mpc.py). IPOPT solves the first window without its end cost;
the first sample's QP is the first SQP step with it, and ``settle`` RTI steps at the start
state before it converge the first window further (``benchmarks/robird_rti.py`` takes
three).

The plant is another model with the same
states (a mass error), integrated under the applied control polynomial (CVODES on the
explicit form where the system has few unknowns, as :func:`phocp.simulate` chooses; IDAS
on the DAE otherwise).

The QP's Hessian is by default the Hessian of the Lagrangian made convex block by block
(:class:`Rti` ``hessian="project"``): every collocation point's block has its negative
eigenvalues dropped, so any convex QP solver takes the QP, and the iteration still stops
only at the NLP's KKT points. How fast it gets there depends on where the problem's
curvature lives. On a tracking window (the objective's own curvature) the steps converge
as with the exact Hessian. On bat_turn most of the curvature comes from the constraints:
the objective is linear positive work plus a small jerk term. Near that optimum SQP with
the projected Hessian shrinks its error by only about 0.4 % a step (``benchmarks/mpc.py``,
``bat_contraction``), and the exact Hessian (smallest eigenvalue -131 at N = 10) is
refused by every convex QP solver.

What a step costs (``benchmarks/mpc.py``, results/benchmarks/mpc.json, medians of one
run): on the falling cat of the tests (336 variables) 2.1 ms with proxqp (1.8 ms with the
exact Hessian) against 6.5 ms for IPOPT re-solving the window warm; on bat_turn's NLP
(N = 10, 1237 variables) the linearisation and projection take 3-9 ms, but the convex QP
takes proxqp 1.4 s and IPOPT on the QP 0.10-0.11 s, against 56-63 ms for IPOPT re-solving
the moved problem warm. Made stage-wise for hpipm (``Rti("hpipm")``,
``benchmarks/stagewise.py``, results/benchmarks/stagewise.json) the step takes 16 ms at
N = 10 (its QP 13 ms: 13-15 interior-point iterations on stages of 23 states and 42
controls) and 87 ms at bat_turn's N = 40 (4897 variables; 18-20 iterations), a quarter of
IPOPT's warm re-solve in the same run (54 ms and 337 ms): the 20 ms goal holds at N = 10,
not at N = 40, each iteration being a Riccati sweep over the stages. The exact Hessian
does not help: hpipm fails on it (its reduced Hessian is indefinite off the optimum).

Window k starts at the model's time k h: the NLP's one parameter, its time offset
(:meth:`Transcription.rebound`), moves the prescribed drives (a flap) and any signal of
time with it, so a wingbeat-resolved model is controlled at its own phase.

A task that must be done by a fixed time (a turn by the end of the wingbeat) wants a
*shrinking* horizon instead: :func:`shrinking` flies the problem's horizon once, and at the
start of every interval re-solves the remaining intervals from the measured state by IPOPT,
warm from the last plan, on the same transcription (:func:`pinned`: the elapsed intervals'
variables fixed, their rows free, the measured state the bound of the next grid state).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from ..results.result import Result
from ..simulation.simulate import SPARSE_UNKNOWNS
from .collocation import DirectCollocation, lagrange_basis
from .handover import hand_over
from .nlp import BlockNLP, block_derivatives
from .problem import FreeTime, Problem, ProblemError
from .solution import OptimizationError, Solution
from .stagewise import StageQp
from .transcription import Ipopt, Transcription

__all__ = ["Rti", "ClosedLoop", "mpc", "shrinking", "pinned", "RtiQp", "shift", "blocks", "convexify",
           "terminal_problems"]

QUIET = {"qrqp": {"print_iter": False, "print_header": False, "print_info": False},
         "ipqp": {"print_iter": False, "print_header": False, "print_info": False},
         "qpoases": {"printLevel": "none", "sparse": True},
         "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "polish": True}},
         "proxqp": {"proxqp": {"eps_abs": 1e-9}},
         "highs": {"highs": {"output_flag": False}},
         "daqp": {}, "hpipm": {},
         "nlpsol": {"nlpsol": "ipopt", "nlpsol_options": {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                                                          "ipopt.mumps_scaling": 0, "ipopt.tol": 1e-10}}}


HESSIANS = ("project", "mirror", "exact", "objective")


@dataclass(frozen=True)
class Rti:
    """Settings of a real-time iteration: the QP solver ``qp`` (a CasADi conic: "proxqp",
    which solved every QP of ``benchmarks/mpc.py``'s arm loop and bat_turn's projected QP;
    "hpipm", the Riccati interior-point solver on the QP made stage-wise
    (:mod:`phocp.ocp.stagewise`; Legendre roots), which a long window wants: bat_turn's QP
    at N = 10 in 13 ms against proxqp's 1.4 s; "qrqp", "qpoases", "osqp", "ipqp", "highs",
    "daqp", or "nlpsol": IPOPT on the QP), the
    ``hessian`` of the QP, a ``regularization`` added to its diagonal, and further solver
    ``options`` as ``((name, value), ...)``. The NLP's Hessian of the Lagrangian is a sum of
    parts (:mod:`phocp.ocp.nlp`): the objective's constant quadratic form and one Hessian per
    block instance (in a collocation NLP, per collocation point: its dynamics, slacks and
    objective terms, weighted by their multipliers). ``hessian`` is

    - "project" (the default): each part, split into the connected components of its
      pattern (:func:`blocks`), projected onto the positive semidefinite cone, its
      negative eigenvalues set to zero (:func:`convexify`): a convex QP, the exact one
      wherever every part already is PSD;
    - "mirror": the same with the negative eigenvalues replaced by their magnitudes;
    - "exact": the Hessian of the Lagrangian as it is, indefinite away from (and often at)
      the optimum, which a convex QP solver refuses;
    - "objective": the objective's Hessian alone (Gauss-Newton-like, convex where the
      objective is).

    Each of them leaves the NLP's KKT points as the iteration's fixed points: the Hessian
    changes the step, not where the step is zero. A variable that many instances read (a
    free horizon) sits in each of their blocks; the sum of PSD parts is PSD, so the blocks
    stay one point's size however long the horizon (means are linear rows: no coupling)."""
    qp: str = "proxqp"
    hessian: str = "project"
    regularization: float = 0.0
    options: tuple = ()

    def problems(self) -> list[str]:
        """What is wrong with these settings, one line each (empty when nothing is)."""
        out = []
        if not (isinstance(self.qp, str) and ca.has_conic(self.qp)):
            out.append(f"Rti qp: {self.qp!r} is not a QP solver CasADi has; e.g. 'qrqp', 'qpoases', 'osqp'")
        if self.hessian not in HESSIANS:
            out.append(f"Rti hessian: one of {', '.join(map(repr, HESSIANS))}, got {self.hessian!r}")
        if not (np.isfinite(self.regularization) and self.regularization >= 0):
            out.append(f"Rti regularization: a number >= 0, got {self.regularization!r}")
        return out


@dataclass(frozen=True)
class ClosedLoop:
    """A closed-loop run: ``result`` the plant's motion (a :class:`phocp.Result`, a few
    samples per interval), ``x`` (K + 1, nx) the plant's state at the samples ``t``,
    ``u`` (K, d, nu) the applied controls at the collocation roots, ``predicted`` (K, nxc)
    the collocated states each step predicted one sample on (``transcription.xc``), ``first`` the IPOPT
    solution of the first window, and per step the wall times of the preparation
    (shift and linearisation), of the QP, of both (``step_time_s``), the QP's iterations
    and whether it succeeded."""
    result: Result
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    predicted: np.ndarray
    first: Solution
    prepare_time_s: np.ndarray
    qp_time_s: np.ndarray
    qp_iterations: np.ndarray
    qp_success: np.ndarray

    @property
    def step_time_s(self) -> np.ndarray:
        """Each sample's wall time: the preparation (shift, linearisation) and the QP."""
        return self.prepare_time_s + self.qp_time_s


# -- the convex Hessian -----------------------------------------------------------------------
def blocks(pattern) -> list[np.ndarray]:
    """The diagonal blocks of a symmetric matrix's sparsity ``pattern`` (a scipy sparse or
    dense array; only its upper triangle may be given): the connected components of its
    graph, each the sorted variable indices, those without a nonzero left out."""
    M = sp.csr_matrix(pattern) != 0
    _, label = connected_components(M + M.T, directed=False)
    used = np.zeros(M.shape[0], bool)
    used[M.nonzero()[0]] = True
    return [i for i in (np.flatnonzero(label == c) for c in np.unique(label[used]))]


def _project(B: np.ndarray, how: str) -> np.ndarray:
    """Symmetric blocks ``B`` (n, m, m) made positive semidefinite: "project" sets the
    negative eigenvalues to zero (the nearest PSD matrix in the Frobenius norm, Higham
    1988), "mirror" replaces them by their magnitudes. A block with no negative
    eigenvalue is returned exactly as it is."""
    lam, V = np.linalg.eigh(B)
    out = B.copy()
    bad = lam.min(axis=1) < 0
    if bad.any():
        new = np.maximum(lam[bad], 0.0) if how == "project" else np.abs(lam[bad])
        R = (V[bad] * new[:, None, :]) @ V[bad].transpose(0, 2, 1)
        out[bad] = 0.5 * (R + R.transpose(0, 2, 1))
    return out


def convexify(H: np.ndarray, how: str = "project") -> np.ndarray:
    """The dense symmetric ``H`` with every block (:func:`blocks`) made positive
    semidefinite by :func:`_project` ("project" or "mirror")."""
    H = np.array(H, float)
    out = np.zeros_like(H)
    for i in blocks(H):
        out[np.ix_(i, i)] = _project(H[np.ix_(i, i)][None], how)[0]
    return out


class _Projected:
    """The Hessian of the Lagrangian of a :class:`BlockNLP` (lam_f = 1) with every part
    made positive semidefinite (:func:`_project`, ``how``): the objective's constant
    quadratic form ``Q`` (once, where it is not PSD: a jerk form is, and keeps its own
    sparsity, which couples only neighbouring intervals) and, at each point, the Hessian of every block instance
    (``omega_m . fn(p, v_m)``: in a collocation NLP the dynamics, slacks and objective
    terms at one collocation point), split into the connected components of its local
    pattern; instances of a block are projected together. Their sum is the QP's Hessian,
    each component dense in ``sparsity``."""

    def __init__(self, nlp: BlockNLP, compile: bool, how: str):
        W, P, lam = ca.MX.sym("w", nlp.n_w), ca.MX.sym("p", nlp.n_p), ca.MX.sym("lam_g", nlp.ng)
        omega = ca.DM(nlp.c) + ca.mtimes(ca.DM(sp.csc_matrix(nlp.B.T)), lam)
        fhs, omegas, self.parts, rows, cols, at = [], [], [], [], [], 0
        for k, b in enumerate(nlp.blocks):
            _, _, fh, (hr, hc) = block_derivatives(b.name, b.fn, compile)
            hr, hc = np.asarray(hr, int), np.asarray(hc, int)
            fhs.append(fh)
            omegas.append(ca.reshape(omega[int(nlp.offsets[k]):int(nlp.offsets[k + 1])], b.n_out, b.M))
            local = sp.coo_matrix((np.ones(len(hr)), (hr, hc)), shape=(b.n_in, b.n_in))
            for comp in blocks(local):
                where = np.full(b.n_in, -1)
                where[comp] = np.arange(len(comp))
                mine = np.flatnonzero(where[hr] >= 0)
                idx = b.index[comp, :].T                                   # (M, m) the instances' variables
                self.parts.append((at, len(hr), b.M, len(comp), mine, where[hr[mine]], where[hc[mine]]))
                rows.append(np.repeat(idx, len(comp), axis=1).ravel())
                cols.append(np.tile(idx, (1, len(comp))).ravel())
            at += len(hr) * b.M
        Q, self.q_values = sp.csr_matrix(nlp.Q), []
        for i in blocks(Q):                     # the constant part, projected once where it is not PSD
            Qi = Q[i][:, i].toarray()
            eig = np.linalg.eigvalsh(Qi)
            if eig.min() >= -1e-12 * np.abs(eig).max():   # PSD (a jerk form): kept, its own sparsity
                Bs = sp.coo_matrix(Q[i][:, i])
                self.q_values.append(Bs.data), rows.append(i[Bs.row]), cols.append(i[Bs.col])
                continue
            self.q_values.append(_project(Qi[None], how)[0].ravel())
            rows.append(np.repeat(i, len(i))), cols.append(np.tile(i, len(i)))
        self.q_values = np.concatenate(self.q_values) if self.q_values else np.zeros(0)
        self.values = ca.Function("block_hessians", [W, P, lam], nlp._mapped(fhs, W, omegas, P) or [ca.MX(0, 1)])
        R, C = np.concatenate(rows).astype(int), np.concatenate(cols).astype(int)
        key = C * nlp.n_w + R                                              # CasADi's column-major order
        uniq, self.position = np.unique(key, return_inverse=True)
        self.sparsity = ca.Sparsity.triplet(nlp.n_w, nlp.n_w, (uniq % nlp.n_w).tolist(), (uniq // nlp.n_w).tolist())
        self.how = how

    def __call__(self, w, p, lam_g) -> np.ndarray:
        """The nonzeros (in ``sparsity``) of the projected Hessian at ``w``, ``p``, ``lam_g``."""
        v = np.array(self.values(w, p, lam_g)).ravel()
        out = []
        for at, nnz, M, m, mine, li, lj in self.parts:
            vals = v[at:at + nnz * M].reshape(M, nnz)[:, mine]            # instance by instance
            B = np.zeros((M, m, m))
            B[:, li, lj] = vals
            B[:, lj, li] = vals                                           # the upper triangle mirrored
            out.append(_project(B, self.how).ravel())
        out.append(self.q_values)
        return np.bincount(self.position, np.concatenate(out), minlength=self.sparsity.nnz())


# -- the QP of one step ---------------------------------------------------------------------
class RtiQp:
    """The linearisation of ``tr``'s NLP and the QP solver of ``settings`` (:class:`Rti`),
    made once: :meth:`prepare` linearises at a point (and convexifies the Hessian),
    :meth:`feedback` solves the QP for given variable (and constraint) bounds. Everything
    is in IPOPT's scaled variables. With ``terminal`` the QP's Hessian has room for a cost
    on the window's end state (the dense block of ``X[N]``), which :meth:`prepare` adds."""

    def __init__(self, tr: Transcription, settings: Rti = Rti(), terminal: bool = False):
        d, nlp = tr.functions["derivatives"], tr.functions["nlp_p"]
        w, lam = ca.MX.sym("w", tr.layout.n_w), ca.MX.sym("lam_g", len(tr.lbg))
        p = ca.MX.sym("p", tr.nlp.n_p)
        convex = settings.hessian in ("project", "mirror")
        lam_h = 0 * lam if settings.hessian == "objective" else lam
        if convex and "jac_g" not in d:
            raise ProblemError(tr.statement.model.name, [f"Rti hessian {settings.hessian!r}: needs the structured "
                                                         "derivatives of the NLP's blocks (Ipopt(structured=True))"])
        if "jac_g" in d:
            g, J = d["jac_g"](w, p)
            H = ca.MX(tr.layout.n_w, tr.layout.n_w) if convex else ca.triu2symm(d["hess_lag"](w, p, 1.0, lam_h))
        else:   # CasADi's own derivatives of the NLP graph (Ipopt(structured=False))
            f_, g_ = ca.Function("fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])(w, p)
            g, J = g_, ca.jacobian(g_, w)
            H = ca.hessian(f_ + ca.dot(lam_h, g_), w)[0]
        f = ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]])(w, p)
        self.linearise = ca.Function("rti_linearise", [w, lam, p], [g, J, ca.gradient(f, w), H])
        self.tr, self.settings, n = tr, settings, tr.layout.n_w
        self.projected = _Projected(tr.nlp, tr.settings.compiled, settings.hessian) if convex else None
        part = self.projected.sparsity if convex else self.linearise.sparsity_out(3)
        self.pattern = part + ca.Sparsity.diag(n) if settings.regularization > 0 else part
        self.end = _End(tr) if terminal else None
        self.pattern = self.pattern + self.end.sparsity if terminal else self.pattern
        self._into = self._positions(part)
        self._diag = self._positions(ca.Sparsity.diag(n)) if settings.regularization > 0 else None
        self._end = self._positions(self.end.sparsity) if terminal else None
        sp_a = self.linearise.sparsity_out(1)
        if settings.qp == "hpipm":   # the QP made stage-wise for the Riccati solver
            try:
                self.solver = StageQp(tr, self.pattern, sp_a, dict(settings.options))
            except ValueError as e:
                raise ProblemError(tr.statement.model.name, [f"Rti qp 'hpipm': {e}"]) from None
        else:
            opts = dict(QUIET.get(settings.qp, {}), error_on_fail=False, **dict(settings.options))
            self.solver = ca.conic("rti_qp", settings.qp, {"h": self.pattern, "a": sp_a}, opts)
        self.point = None

    def _positions(self, part: ca.Sparsity) -> np.ndarray:
        """Where ``part``'s nonzeros sit among the QP Hessian's."""
        r, c = self.pattern.get_triplet()
        at = {(i, j): k for k, (i, j) in enumerate(zip(r, c))}
        return np.array([at[ij] for ij in zip(*part.get_triplet())], int)

    def hessian(self, w, lam_g, p, H: ca.DM) -> ca.DM:
        """The QP's Hessian at ``w``, ``lam_g``, ``p`` (:class:`Rti` ``hessian``; ``H`` the
        linearisation's: exact or the objective's), the ``regularization`` on its diagonal."""
        out = np.zeros(self.pattern.nnz())
        out[self._into] = self.projected(w, p, lam_g) if self.projected else np.array(H.nonzeros())
        if self._diag is not None:
            out[self._diag] += self.settings.regularization
        return ca.DM(self.pattern, out)

    def prepare(self, w: np.ndarray, lam_g: np.ndarray, time_offset: float = 0.0, terminal=None) -> None:
        """Linearise at the scaled point ``w`` with constraint multipliers ``lam_g``, the
        window starting at the model's time ``time_offset``; ``terminal`` ``(x_ref, P)``
        adds the end cost ``1/2 (x_N - x_ref)' P (x_N - x_ref)`` (:func:`terminal_problems`'
        conventions; the QP made with ``terminal=True``): its Hessian and gradient, exact."""
        self.w, self.lam_g = w, lam_g
        p = [time_offset] * self.tr.nlp.n_p
        g, J, grad, H = self.linearise(w, lam_g, p)
        H = self.hessian(w, lam_g, p, H)
        if terminal is not None:
            if self.end is None:
                raise ProblemError(self.tr.statement.model.name, ["RtiQp: an end cost needs the QP made with "
                                                                  "terminal=True"])
            grad, H = self.end.add(w, *terminal, grad, H, self._end)
        self.point = g, J, grad, H

    def feedback(self, lbx: np.ndarray, ubx: np.ndarray, lam_x: np.ndarray | None = None, lbg=None, ubg=None):
        """One QP with variable bounds ``lbx``, ``ubx`` (scaled; constraint bounds ``lbg``,
        ``ubg``, default the transcription's): ``(w, lam_g, lam_x, stats)`` after the full
        step; where the QP returns no finite step, the prepared point itself (the shifted
        plan), with ``stats["success"]`` False."""
        tr, (g, J, grad, H) = self.tr, self.point
        g = np.array(g).ravel()
        lbg, ubg = tr.lbg if lbg is None else lbg, tr.ubg if ubg is None else ubg
        args = dict(h=H, a=J, g=grad, lba=lbg - g, uba=ubg - g, lbx=lbx - self.w, ubx=ubx - self.w,
                    lam_a0=self.lam_g)
        if lam_x is not None:
            args["lam_x0"] = lam_x
        if isinstance(self.solver, StageQp):
            dw, lam_a, lam_x, stats = self.solver.solve(**args)
        else:
            r = self.solver(**args)
            st = self.solver.stats()
            dw, lam_a, lam_x = (np.array(r[k]).ravel() for k in ("x", "lam_a", "lam_x"))
            stats = {"success": bool(st.get("success", False)), "iterations": int(st.get("iter_count", -1)),
                     "status": str(st.get("return_status", ""))}
        if not (np.all(np.isfinite(dw)) and np.all(np.isfinite(lam_a)) and np.all(np.isfinite(lam_x))):
            stats["success"] = False   # no step: the prepared (shifted) plan is kept
            return self.w, self.lam_g, args.get("lam_x0", np.zeros_like(self.w)), stats
        return self.w + dw, lam_a, lam_x, stats


# -- the end cost ---------------------------------------------------------------------------
def terminal_problems(tr: Transcription, x_ref, P, where: str = "terminal") -> list[str]:
    """What is wrong with an end cost ``1/2 (x_N - x_ref)' P (x_N - x_ref)`` of ``tr``'s
    window, one line each: ``x_ref`` the reference end state in the order of
    ``tr.system.x_names`` (all of them, as ``x0``), ``P`` a symmetric positive semidefinite
    (nx, nx) matrix on the same states, zero on the rows of the states the window does not
    collocate (not in ``tr.xc``: the work, integrated afterwards), whose ``x_ref`` is read
    by nothing."""
    names, out = list(tr.system.x_names), []
    n = len(names)
    x_ref, P = np.asarray(x_ref, float), np.asarray(P, float)
    if x_ref.shape != (n,) or not np.all(np.isfinite(x_ref)):
        out.append(f"{where} x_ref: {n} finite values for the states {names}, got shape {x_ref.shape}")
    if P.shape != (n, n) or not np.all(np.isfinite(P)):
        out.append(f"{where} P: a finite {n}x{n} matrix on the states {names}, got shape {P.shape}")
        return out
    size = max(np.abs(P).max(), np.finfo(float).tiny)
    if np.abs(P - P.T).max() > 1e-12 * size:
        out.append(f"{where} P: not symmetric (|P - P'| up to {np.abs(P - P.T).max():.3g})")
    elif (low := float(np.linalg.eigvalsh(P).min())) < -1e-12 * size:
        out.append(f"{where} P: not positive semidefinite (least eigenvalue {low:.3g})")
    free = [names[i] for i in sorted(set(range(n)) - set(map(int, tr.xc))) if np.any(P[i] != 0)]
    if free:
        out.append(f"{where} P: weighs {free}, which the window does not collocate (integrated afterwards)")
    return out


class _End:
    """The end cost in the QP of :class:`RtiQp`: in IPOPT's scaled variables (``x = s w`` on
    ``X[N]``, the objective ``1 / objective_scale`` of the model's) its Hessian
    ``diag(s) P diag(s) / objective_scale`` on the dense block of ``X[N]`` (``sparsity``) and
    its gradient ``diag(s) P (s w_N - x_ref) / objective_scale``, both exact."""

    def __init__(self, tr: Transcription):
        self.tr, self.idx = tr, np.asarray(tr.layout.X[-1], int)
        n, m = tr.layout.n_w, len(self.idx)
        self.sparsity = ca.Sparsity.triplet(n, n, np.repeat(self.idx, m).tolist(), np.tile(self.idx, m).tolist())
        local = {int(i): k for k, i in enumerate(self.idx)}
        r, c = self.sparsity.get_triplet()
        self.r, self.c = np.array([local[i] for i in r]), np.array([local[j] for j in c])

    def add(self, w, x_ref, P, grad, H: ca.DM, positions: np.ndarray):
        """``(grad, H)`` of the QP with the end cost at ``w`` added (``positions``: where the
        block's nonzeros sit among ``H``'s)."""
        problems = terminal_problems(self.tr, x_ref, P)
        if problems:
            raise ProblemError(self.tr.statement.model.name, problems)
        tr, xc = self.tr, np.asarray(self.tr.xc, int)
        s, os_ = tr.scale[self.idx], tr.objective_scale
        Pc = 0.5 * (np.asarray(P, float) + np.asarray(P, float).T)[np.ix_(xc, xc)]
        g = np.array(grad, float).ravel()
        g[self.idx] += s * (Pc @ (s * w[self.idx] - np.asarray(x_ref, float)[xc])) / os_
        v = np.array(H.nonzeros())
        v[positions] += (s[:, None] * Pc * s[None, :] / os_)[self.r, self.c]
        return ca.DM(g), ca.DM(H.sparsity(), v)


# -- the shift ------------------------------------------------------------------------------
def shift(tr: Transcription, w: np.ndarray, lam_x: np.ndarray, lam_g: np.ndarray, time_offset: float = 0.0,
          newton: int = 8):
    """The scaled iterate ``(w, lam_x, lam_g)`` moved one interval on (to the window starting
    at the model's time ``time_offset``): interval k takes
    interval k + 1's variables and multipliers, the last keeps its controls and multipliers
    and its states and algebraic unknowns solve its collocation (and continuity) equations
    from the new ``x_{N-1}`` by Newton's method; a slack below its power is raised to it."""
    L, N = tr.layout, tr.method.N
    P = np.arange(L.n_w)
    for A in (L.X, L.Xc, L.Zc, L.Uc, L.Sc):
        P[A[:-1]] = A[1:]
    w2, lx2 = w[P], lam_x[P]
    n = tr.interval_rows
    Pg = np.arange(len(lam_g))
    Pg[:(N - 1) * n] = np.arange(n, N * n)
    lg2 = lam_g[Pg]
    last = np.concatenate([L.Xc[-1].ravel(), L.Zc[-1].ravel(), [] if tr.method.tableau.ends_on_root else L.X[-1]])
    last = np.unique(last.astype(int))
    rows = np.arange((N - 1) * n, N * n)
    jac = tr.functions["derivatives"]["jac_g"]
    kind = tr.row_kinds
    eq = rows[np.isin(kind[rows], ["collocation", "algebraic", "continuity"])]
    for _ in range(newton):
        g, J = jac(w2, [time_offset] * tr.nlp.n_p)
        r = np.array(g).ravel()[eq]
        if np.abs(r).max() < 1e-13:
            break
        Js = _csc(J)[eq][:, last]
        w2[last] -= spla.spsolve(Js.tocsc(), r)
    slack = rows[kind[rows] == "positive power slack"]
    if len(slack):
        g, J = jac(w2, [time_offset] * tr.nlp.n_p)
        below = np.minimum(np.array(g).ravel()[slack], 0.0)
        cols = _csc(J)[slack][:, L.Sc[-1].ravel()]   # each slack row has its slack with coefficient 1
        w2[L.Sc[-1].ravel()] -= cols.T @ below
    return w2, lx2, lg2


def _csc(M) -> sp.csc_matrix:
    M = ca.DM(M)
    r, c = M.sparsity().get_triplet()
    return sp.csc_matrix((np.array(M.nonzeros()), (r, c)), shape=M.shape)


# -- the plant ------------------------------------------------------------------------------
def _plant_step(system, roots: np.ndarray, h: float, substeps: int, rtol: float):
    """The plant over one sample of ``system`` under the control polynomial through the roots'
    values: ``step(x, t0, U) -> (substeps, nx)`` states at the sample's substeps, from the
    state ``x`` at the model's time ``t0``, ``U`` the (d, nu) root values. CVODES (BDF) on
    the explicit form where the system solves its unknowns in closed form or has few
    (as :func:`phocp.simulate` chooses; IDAS on the index-1 DAE failed its consistent start on
    robird_hold's flapping flight), IDAS on the DAE otherwise."""
    dae = system.dae
    d, nu = len(roots), dae["u"].numel()
    U = ca.SX.sym("U", d * nu)
    s = dae["t"] / h
    basis = [ca.SX(1) for _ in range(d)]
    for j in range(d):
        for m in range(d):
            if m != j:
                basis[j] = basis[j] * (s - roots[m]) / (roots[j] - roots[m])
    u = sum((basis[j] * U[j * nu:(j + 1) * nu] for j in range(d)), ca.SX.zeros(nu))
    t0 = ca.SX.sym("t0")   # the model's time at the sample's start
    grid = np.linspace(0.0, h, substeps + 1)[1:]
    opts = {"abstol": rtol * 1e-2, "reltol": rtol}
    if system.z_explicit is not None or len(system.z_names) <= SPARSE_UNKNOWNS:
        e = system.explicit()
        ode = ca.substitute(e["ode"], ca.vertcat(e["u"], e["t"]), ca.vertcat(u, e["t"] + t0))
        f = ca.integrator("plant", "cvodes", {"t": e["t"], "x": e["x"], "p": ca.vertcat(t0, U), "ode": ode},
                          0.0, grid, opts)
        return lambda x, t, Uk: np.array(f(x0=x, p=np.concatenate([[t], Uk.reshape(-1)]))["xf"]).T
    ode, alg = ca.substitute([dae["ode"], dae["alg"]], [dae["u"], dae["t"]], [u, dae["t"] + t0])
    f = ca.integrator("plant", "idas", {"t": dae["t"], "x": dae["x"], "z": dae["z"], "p": ca.vertcat(t0, U),
                                         "ode": ode, "alg": alg}, 0.0, grid, opts)

    def step(x, t, Uk):
        z0 = system.solve_z([t], x[None], (lagrange_basis(roots, [0.0])[:, 0] @ Uk)[None])[0]
        return np.array(f(x0=x, z0=z0, p=np.concatenate([[t], Uk.reshape(-1)]))["xf"]).T
    return step


# -- the loop -------------------------------------------------------------------------------
def _checks(tr: Transcription, horizon, plant_system, x0) -> list[str]:
    """Every reason the loop cannot run, each by name."""
    out, st, sys = [], tr.statement, tr.system
    h = float(st.horizon) / tr.method.N if not isinstance(st.horizon, FreeTime) else None
    if isinstance(st.horizon, FreeTime):
        out.append("problem horizon: a free horizon (FreeTime) has no fixed sampling; give seconds")
    if st.orbit is not None:
        out.append("problem orbit: an orbit's start is free; MPC starts every window at the measured state")
    if not isinstance(horizon, (int, float, np.floating)) or not np.isfinite(horizon) or horizon <= 0:
        out.append(f"horizon: the loop's duration must be a positive number of seconds, got {horizon!r}")
    elif h is not None and abs(horizon / h - round(horizon / h)) > 1e-9 * max(1.0, horizon / h):
        out.append(f"horizon: {horizon} s is not a multiple of the sampling T/N = {h:g} s "
                   f"({st.horizon} s over N = {tr.method.N} intervals)")
    if plant_system is not None:
        for what in ("x_names", "z_names", "u_names"):
            a, b = getattr(sys, what), getattr(plant_system, what)
            if list(a) != list(b):
                out.append(f"plant: its {what} differ from the model's ({sorted(set(a) ^ set(b))[:6]}...): "
                           f"the plant must be the same tree with other numbers")
    if x0 is not None and np.asarray(x0).size != len(sys.x_names):
        out.append(f"x0: {np.asarray(x0).size} values for the {len(sys.x_names)} states {sys.x_names}")
    return out


def mpc(problem: Problem | Transcription, horizon: float, method: DirectCollocation | None = None,
        plant=None, x0=None, rti: Rti = Rti(), solver: Ipopt | None = None, guess=None,
        substeps: int = 4, rtol: float = 1e-10, terminal=None, settle: int = 0) -> ClosedLoop:
    """Run the plant for ``horizon`` seconds under receding-horizon control of ``problem``
    (module docstring); ``method`` and ``solver`` transcribe it (a Transcription is used as
    it is). ``plant``: the model the loop controls (default the problem's own model), with
    the same states; ``x0``: its start (default the model's); ``rti``: the QP (:class:`Rti`);
    ``guess``: the first window's initial guess for IPOPT. ``terminal``: the window's end
    cost, ``fn(k, t) -> (x_ref, P)`` at sample k (the window starting at the model's time
    t): ``1/2 (x_N - x_ref)' P (x_N - x_ref)`` in the model's units, x_ref and P on all the
    states of ``system.x_names`` (:func:`terminal_problems`); IPOPT's first window has no
    end cost, and ``settle`` RTI steps at the start state, before the first sample, bring
    its solution toward the window's with it. Raises :class:`ProblemError` naming every
    reason the loop cannot run."""
    tr = problem if isinstance(problem, Transcription) else problem.transcribe(method, solver)
    problems = list(rti.problems())
    plant_h = tr.handover
    if plant is not None:
        plant_h, more = hand_over(plant, tr.statement.controls)
        problems += more
    problems += _checks(tr, horizon, plant_h.system if plant_h is not None else None, x0)
    if terminal is not None and not callable(terminal):
        problems.append(f"terminal: a function (k, t) -> (x_ref, P), got {terminal!r}")
    if not (isinstance(settle, (int, np.integer)) and settle >= 0) or (settle and terminal is None):
        problems.append(f"settle: a whole number of RTI steps >= 0 for an end cost (terminal), got {settle!r}")
    if problems:
        raise ProblemError(tr.statement.model.name, problems)
    N, tab = tr.method.N, tr.method.tableau
    h = float(tr.statement.horizon) / N
    K = int(round(horizon / h))
    psys = plant_h.system
    x = np.asarray(psys.x0 if x0 is None else x0, float).reshape(-1)
    first = tr.rebound(start=x).solve(guess)
    qp = RtiQp(tr, rti, terminal=terminal is not None)
    end = (lambda k: terminal(k, k * h)) if terminal is not None else (lambda k: None)
    step = _plant_step(psys, tab.roots, h, substeps, rtol)
    w, lam_x, lam_g = first.w / tr.scale, first.lam_x, first.lam_g
    L, lbx, ubx = tr.layout, tr.lbx.copy(), tr.ubx.copy()
    lbx[L.X[0]] = ubx[L.X[0]] = x[tr.xc] / tr.scale[L.X[0]]
    for _ in range(settle):   # the first window with its end cost, at the start state
        qp.prepare(w, lam_g, 0.0, end(0))
        w, lam_g, lam_x, _ = qp.feedback(lbx, ubx, lam_x)
    xs, us, times, samples, predicted = [x], [], [[], []], [], []
    for k in range(K):
        t0 = time.perf_counter()
        if k:
            w, lam_x, lam_g = shift(tr, w, lam_x, lam_g, k * h)
        qp.prepare(w, lam_g, k * h, end(k))
        t1 = time.perf_counter()
        lbx[L.X[0]] = ubx[L.X[0]] = x[tr.xc] / tr.scale[L.X[0]]
        w, lam_g, lam_x, stats = qp.feedback(lbx, ubx, lam_x)
        t2 = time.perf_counter()
        times[0].append(t1 - t0), times[1].append(t2 - t1), samples.append(stats)
        U = (w * tr.scale)[L.Uc[0]]                   # (d, nu): the first interval's control
        Xk = step(x, k * h, U)   # (substeps, nx)
        xs.append(Xk), us.append(U), predicted.append((w * tr.scale)[L.X[1]])
        x = Xk[-1]
    name = (plant or tr.statement.model).name
    return _closed_loop(name, plant_h, tr, h, xs, np.array(us), np.array(predicted), first, times, samples,
                        f"MPC by real-time iteration, window {float(tr.statement.horizon)} s, N = {tr.method.N}"
                        + (", an end cost on x_N" if terminal is not None else ""))


# -- the shrinking horizon ------------------------------------------------------------------
def pinned(tr: Transcription, k: int, w: np.ndarray, x: np.ndarray) -> Transcription:
    """``tr`` re-bounded to its intervals k..N-1 from the system state ``x`` (in the order of
    ``system.x_names``) at the grid point k: the variables of the intervals before k fixed at
    the scaled point ``w`` (their objective terms become constants), their rows (dynamics,
    slacks, paths, continuity) unbounded, and ``X[k]`` fixed at ``x``. The final conditions
    and a periodicity (``X[N]`` against ``X[0]``, fixed) still hold at the horizon's end."""
    L, N = tr.layout, tr.method.N
    if not (isinstance(k, (int, np.integer)) and 0 <= k < N):
        raise ProblemError(tr.statement.model.name, [f"pinned k: an interval 0..{N - 1}, got {k!r}"])
    lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
    past = np.concatenate([A[:k].ravel() for A in (L.X, L.Xc, L.Zc, L.Uc, L.Sc)]).astype(int)
    lbx[past] = ubx[past] = w[past]
    lbx[L.X[k]] = ubx[L.X[k]] = np.asarray(x, float)[tr.xc] / tr.scale[L.X[k]]
    lbg, ubg = tr.lbg.copy(), tr.ubg.copy()
    n = tr.interval_rows
    lbg[:k * n], ubg[:k * n] = -np.inf, np.inf
    return replace(tr, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)


def shrinking(problem: Problem | Transcription, method: DirectCollocation | None = None, plant=None, x0=None,
              solver: Ipopt | None = None, guess=None, substeps: int = 4, rtol: float = 1e-10,
              rti: Rti | None = None) -> ClosedLoop:
    """Fly the plant over ``problem``'s horizon once, re-planning at every interval's start
    (sample ``h = T / N``): sample 0 solves the whole horizon from ``guess`` (cold), sample k
    the intervals k..N-1 from the plant's measured state (:func:`pinned`), warm from the plan
    of sample k - 1; the plan's interval k drives the plant (as :func:`mpc`'s) for one sample. A re-plan
    IPOPT does not solve keeps the last plan (``qp_success`` False). ``plant``, ``x0``,
    ``substeps``, ``rtol`` as for :func:`mpc`; in the record ``qp_time_s`` and
    ``qp_iterations`` are IPOPT's per re-plan and ``prepare_time_s`` the re-bounding.
    With ``rti`` (:class:`Rti`) a re-plan is one real-time iteration instead: the last plan
    linearised (``prepare_time_s``) and one QP on the pinned bounds (``qp_time_s``).

    The model's error is corrected only through the measured state, and what the last
    sample does is not corrected at all. A turn by a geometric phase (a yaw quadratic in a
    small loop of the shape) corrects a late yaw error e only by a loop ~sqrt(e), large
    controls over which the model's error grows again: on the arm of tests/test_ocp_mpc.py
    with a 10 % heavier base the loop ends 6.6e-3 rad off where the plan played open loop
    is 9e-4 rad off (by a cancellation over the loop); on bat_turn (problems/bat_turn_mpc.py)
    the loop's miss is 0.5 % of the open loop's."""
    tr = problem if isinstance(problem, Transcription) else problem.transcribe(method, solver)
    problems, plant_h = list(rti.problems()) if rti is not None else [], tr.handover
    if plant is not None:
        plant_h, more = hand_over(plant, tr.statement.controls)
        problems += more
    horizon = tr.statement.horizon
    problems += _checks(tr, 1.0 if isinstance(horizon, FreeTime) else float(horizon),
                        plant_h.system if plant_h is not None else None, x0)
    if problems:
        raise ProblemError(tr.statement.model.name, problems)
    N, tab, L = tr.method.N, tr.method.tableau, tr.layout
    h, psys = float(horizon) / N, plant_h.system
    x = np.asarray(psys.x0 if x0 is None else x0, float).reshape(-1)
    plan = first = tr.rebound(start=x).solve(guess)
    step = _plant_step(psys, tab.roots, h, substeps, rtol)
    xs, us, times, samples, predicted = [x], [], [[], []], [], []
    qp = RtiQp(tr, rti) if rti is not None else None
    w, lam_x, lam_g = first.w / tr.scale, first.lam_x, first.lam_g
    wp = first.w                  # the plan in the model's units
    for k in range(N):
        stats = {"success": True, "iterations": first.stats.iterations}
        t0 = t1 = time.perf_counter()
        if k and qp is not None:   # one real-time iteration on the pinned bounds
            sub = pinned(tr, k, w, x)
            qp.prepare(w, lam_g)
            t1 = time.perf_counter()
            w, lam_g, lam_x, stats = qp.feedback(sub.lbx, sub.ubx, lam_x, sub.lbg, sub.ubg)
            wp = w * tr.scale
        elif k:
            sub = pinned(tr, k, plan.w / tr.scale, x)
            t1 = time.perf_counter()
            try:
                plan = sub.solve(plan)
                stats = {"success": True, "iterations": plan.stats.iterations}
            except OptimizationError as e:
                stats = {"success": False, "iterations": e.solution.stats.iterations}
            wp = plan.w
        t2 = time.perf_counter()
        times[0].append(t1 - t0), times[1].append(t2 - t1 if k else first.stats.solve_time_s), samples.append(stats)
        U = wp[L.Uc[k]]
        Xk = step(x, k * h, U)   # (substeps, nx)
        xs.append(Xk), us.append(U), predicted.append(wp[L.X[k + 1]])
        x = Xk[-1]
    name = (plant or tr.statement.model).name
    how = f"one real-time iteration ({rti.qp}, {rti.hessian} Hessian)" if rti is not None else "IPOPT"
    return _closed_loop(name, plant_h, tr, h, xs, np.array(us), np.array(predicted), first, times, samples,
                        f"shrinking-horizon re-planning by {how}, horizon {float(horizon)} s, N = {N}")


def _closed_loop(name, plant_h, tr, h, xs, U, predicted, first, times, samples, method) -> ClosedLoop:
    """The loop's record; the plant's motion at the substeps of every sample."""
    psys, tab, K = plant_h.system, tr.method.tableau, len(U)
    sub = xs[1].shape[0] if K else 1
    tau = np.linspace(0.0, 1.0, sub + 1)
    t = np.concatenate([[0.0]] + [(k + tau[1:]) * h for k in range(K)])
    Xf = np.vstack([xs[0][None]] + xs[1:])
    Uf = np.vstack([(lagrange_basis(tab.roots, [0.0]).T @ U[0]) if K else np.zeros((1, len(psys.u_names)))]
                   + [lagrange_basis(tab.roots, tau[1:]).T @ U[k] for k in range(K)])
    data = psys.sample(t, Xf, Uf)
    meta = {"model": name, "x_names": psys.x_names, "z_names": psys.z_names, "u_names": psys.u_names,
            "controls": [c.label for c in plant_h.controls], "handover": dict(plant_h.notes),
            "method": method, "model_description": psys.model.describe()}
    X = np.vstack([xs[0][None]] + [x[-1:] for x in xs[1:]])
    return ClosedLoop(Result(t, plant_h.merge(data), meta), h * np.arange(K + 1), X, U, predicted, first,
                      np.array(times[0]), np.array(times[1]),
                      np.array([s["iterations"] for s in samples]), np.array([s["success"] for s in samples]))
