"""Statement -> NLP: direct collocation of the model's implicit DAE, solved with IPOPT.

The NLP, in labelled sections (see :mod:`phocp.ocp.collocation` for the polynomials):

- *variables*: the states ``x_k`` at the N + 1 grid points; at every collocation point the
  states ``x_kj``, the algebraic unknowns ``z_kj`` (the parent's or the test bed's
  accelerations and the passive joints'), the controls ``u_kj`` (accelerations of the
  handed-over coordinates) and the slacks ``s_kj`` of :class:`PositiveWork`; the horizon T
  when it is free. States nothing else depends on (the work of the model's energy
  bookkeeping, a test bed's carriage position) are pure quadratures: they are left out of
  the NLP and integrated afterwards by the same quadrature (:meth:`Context.find_quadratures`).
  Every variable is scaled to about one (:mod:`phocp.ocp.scaling`).
- *dynamics*: at each collocation point ``sum_r C[r, j] x_kr - h ode = 0`` and ``alg = 0``,
  from one SX function of the point's variables (ode, alg, slack and path rows, the
  integrand), applied to every point by ``Function.map``; continuity
  ``x_{k+1} = sum_r D[r] x_kr`` (Radau: ``x_{k+1}`` is the last root's state itself).
- *boundary conditions*: ``x_0`` is the model's start (fixed by bounds, so IPOPT removes it);
  periodicity rows ``x_N[i] - x_0[i] = 0`` for the shape coordinates; the final conditions
  from one SX function of ``x_N`` (and T).
- *objective*: the quadrature ``sum_kj h B_j L_kj`` of the terms' integrand, plus T, plus
  the jerk terms as a constant quadratic form. ``functions["objective_terms"]`` keeps the
  same pieces term by term (:func:`phocp.ocp.solution.objective_terms` reads a solution's).

Nothing is stated twice: a prescribed joint's motion is an exact function of time inside
the DAE (never pinned at points), its periodicity is the profile's, and the start is fixed
by variable bounds. With IPOPT's ``mumps_scaling = 0`` the linear solver then factorises
once per iteration. The derivatives IPOPT needs come from :mod:`phocp.ocp.nlp`.
"""
from __future__ import annotations

import time
from types import SimpleNamespace
from dataclasses import dataclass, field, fields, replace

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..system.assemble import System
from .collocation import DirectCollocation
from .context import Context
from .handover import Coordinate, Handover, hand_over
from .nlp import Block, BlockNLP
from .problem import Custom, EffortSquared, FinalTime, PositiveWork, ProblemError, Smoothness, Statement
from .scaling import probe_scales
from .signals import Signals

__all__ = ["Ipopt", "Transcription", "Layout", "assemble_nlp"]


@dataclass(frozen=True)
class Ipopt:
    """IPOPT's settings.

    - ``structured``: hand IPOPT the exact Jacobian and Hessian assembled from the
      collocation blocks (:mod:`phocp.ocp.nlp`); False lets CasADi differentiate the NLP
      graph itself (slower; kept to check one against the other).
    - ``compiled``: the per-point Jacobian and Hessian compiled to C (once per machine, in a
      cache keyed by their source: :func:`phocp.ocp.nlp.compiled`).
    - ``mumps_scaling = 0``: MUMPS's own scaling of these KKT matrices makes it refactorise
      many times per iteration (DESIGN_NOTES); ``mu_strategy = "adaptive"``: the adaptive
      barrier update takes about half the iterations of the monotone one on the
      positive-work problems. ``mumps_pivot_order``: MUMPS's fill-reducing ordering; by
      default (None) AMD (0) for a fixed horizon, which factorises these KKT matrices in
      about 3/4 of the time of MUMPS's automatic choice, and METIS (5) for a free one,
      whose horizon variable couples every interval (AMD then takes 3 times as long).
    - ``options``: further IPOPT options as ``(("name", value), ...)``.
    """
    tol: float = 1e-8
    max_iter: int = 500
    print_level: int = 0
    mu_strategy: str = "adaptive"
    mumps_scaling: int = 0
    mumps_pivot_order: int | None = None
    structured: bool = True
    compiled: bool = False
    options: tuple = ()

    def casadi_options(self) -> dict:
        """These settings as the options of CasADi's ``nlpsol('ipopt')``."""
        ipopt = {"tol": self.tol, "max_iter": int(self.max_iter), "print_level": int(self.print_level),
                 "mu_strategy": self.mu_strategy, "mumps_scaling": int(self.mumps_scaling),
                 "sb": "yes"}
        if self.mumps_pivot_order is not None:
            ipopt["mumps_pivot_order"] = int(self.mumps_pivot_order)
        ipopt.update(dict(self.options))
        return {"ipopt": ipopt, "print_time": False}


@dataclass(frozen=True)
class Layout:
    """Where each quantity sits in the NLP's variable vector: ``X[k]`` grid states,
    ``Xc[k, j]``, ``Zc``, ``Uc``, ``Sc`` at collocation point j of interval k, ``T`` the free
    horizon."""
    X: np.ndarray
    Xc: np.ndarray
    Zc: np.ndarray
    Uc: np.ndarray
    Sc: np.ndarray
    T: int | None
    n_w: int

    @classmethod
    def of(cls, N: int, d: int, nx: int, nz: int, nu: int, ns: int, free_time: bool,
           ends_on_root: bool = False) -> "Layout":
        """The layout, interval by interval. When the last root is the interval's end
        (Radau), the grid state ``X[k + 1]`` *is* that root's state: one variable, and no
        continuity row."""
        count = iter(range(10 ** 9))

        def take(n):
            return np.array([next(count) for _ in range(n)], dtype=int)
        X = np.zeros((N + 1, nx), int)
        Xc, Zc = np.zeros((N, d, nx), int), np.zeros((N, d, nz), int)
        Uc, Sc = np.zeros((N, d, nu), int), np.zeros((N, d, ns), int)
        X[0] = take(nx)
        for k in range(N):
            if k and not ends_on_root:
                X[k] = take(nx)
            for j in range(d):
                Xc[k, j], Zc[k, j], Uc[k, j], Sc[k, j] = take(nx), take(nz), take(nu), take(ns)
            if ends_on_root:
                X[k + 1] = Xc[k, d - 1]
        if not ends_on_root:
            X[N] = take(nx)
        T = int(take(1)[0]) if free_time else None
        return cls(X, Xc, Zc, Uc, Sc, T, next(count))


@dataclass
class _Rows:
    """Constraint rows under construction: ``g = A w + B Phi`` with bounds and group names."""
    A: list = field(default_factory=list)      # (row, col, value)
    B: list = field(default_factory=list)      # (row, phi, value)
    lb: list = field(default_factory=list)
    ub: list = field(default_factory=list)
    groups: list = field(default_factory=list)  # (name, start, stop)
    n: int = 0

    def add(self, name: str, count: int, lb, ub) -> np.ndarray:
        rows = np.arange(self.n, self.n + count)
        self.lb += np.broadcast_to(np.asarray(lb, float), (count,)).tolist()
        self.ub += np.broadcast_to(np.asarray(ub, float), (count,)).tolist()
        if self.groups and self.groups[-1][0] == name and self.groups[-1][2] == self.n:
            self.groups[-1] = (name, self.groups[-1][1], self.n + count)
        else:
            self.groups.append((name, self.n, self.n + count))
        self.n += count
        return rows


@dataclass(frozen=True)
class Transcription:
    """A problem transcribed: the NLP, its bounds, and how to read a solution. Made by
    :meth:`phocp.ocp.Problem.transcribe`; :meth:`solve` returns a new Solution each time."""
    statement: Statement
    method: DirectCollocation
    settings: Ipopt
    handover: Handover
    layout: Layout
    xc: np.ndarray            # system states that are NLP states
    quadratures: np.ndarray   # system states integrated afterwards (work)
    actuated: tuple           # coordinates with a slack (PositiveWork)
    actuated_joints: tuple    # every joint with an actuator (prescribed, handed over, effort)
    horizon_guess: float
    nlp: BlockNLP
    solver: ca.Function
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    groups: tuple
    functions: dict
    scale: np.ndarray         # w = scale * (what IPOPT sees)
    objective_scale: float    # objective = objective_scale * (what IPOPT sees)
    scales: dict
    build_time_s: float
    time_offset: float = 0.0  # the NLP's parameter: the model's time at the horizon's start (a window of MPC)

    @property
    def system(self) -> System:
        """The assembled system the problem is transcribed on (with the controls handed over)."""
        return self.handover.system

    @property
    def row_kinds(self) -> np.ndarray:
        """Each constraint row's group name ("collocation", "continuity", "periodic", ...)."""
        kind = np.empty(len(self.lbg), object)
        for name, a, b in self.groups:
            kind[a:b] = name
        return kind

    @property
    def interval_rows(self) -> int:
        """How many constraint rows each interval has (they come first, interval by interval)."""
        per = {"collocation", "algebraic", "positive power slack", "path", "continuity"}
        return sum(b - a for name, a, b in self.groups if name in per) // self.method.N

    @property
    def free_time(self) -> bool:
        """Whether the horizon is a decision variable (:class:`FreeTime`)."""
        return self.layout.T is not None

    # -- building ------------------------------------------------------------------------
    @classmethod
    def build(cls, st: Statement, method: DirectCollocation, settings: Ipopt) -> "Transcription":
        """The transcription of statement ``st`` with ``method`` and IPOPT ``settings`` (what :meth:`Problem.transcribe` calls)."""
        start = time.perf_counter()
        problems = list(method.problems())
        h, more = hand_over(st.model, st.controls)
        problems += more
        if h is None:
            raise ProblemError(st.model.name, problems)
        ctx = Context(st, method, h, problems)
        ctx.check()
        if problems:
            raise ProblemError(st.model.name, problems)
        tr = assemble_nlp(ctx, settings, start)
        return tr

    # -- solving -------------------------------------------------------------------------
    def solve(self, guess=None):
        """Solve from ``guess`` (see :func:`phocp.ocp.initial_guess`); a Solution, or raise
        :class:`phocp.ocp.OptimizationError` with the last iterate when IPOPT fails."""
        from .solution import solve
        return solve(self, guess)

    def rebound(self, problem=None, start=None, time_offset: float | None = None) -> "Transcription":
        """This NLP with the bounds of ``problem`` and the start ``start``, without transcribing
        again: a new Transcription sharing the solver, the derivatives and the scales (solve it
        with the old Solution as guess for a warm start). ``problem`` (a :class:`Problem` or
        :class:`Statement`, default this one's) may change what enters the NLP only as bounds:
        the variable bounds (``bounds``, joint limits), the targets of ``final`` where they are
        bounds of a state (a turntable's yaw, a position, joint values), the bounds of ``mean``.
        Anything else (the model, controls, horizon, objective, periodicity, orbit, paths, a
        target inside an expression such as a flying parent's yaw) is refused by name as a
        :class:`ProblemError`. ``start``: the start state in the order of ``system.x_names``
        (default the model's), refused for an orbit (its start is free). ``time_offset``: the
        model's time at the horizon's start (the drives' phase: a receding window), default
        unchanged; the solution's result keeps the horizon's own times (from 0)."""
        st = self.statement if problem is None else \
            (problem if isinstance(problem, Statement) else problem.statement())
        problems = _structure_changes(self.statement, st)
        if problems:
            raise ProblemError(st.model.name, problems)
        ctx = Context(st, self.method, self.handover, problems)
        ctx.xc, ctx.quad = self.xc, self.quadratures   # the states this NLP collocates
        ctx.pos = {int(i): k for k, i in enumerate(self.xc)}
        ctx.check()
        L = self.layout
        var = _Variables(L, L.X.shape[1], L.Zc.shape[2], L.Uc.shape[2], L.Sc.shape[2], self.actuated,
                         self.horizon_guess)
        lbx, ubx = _variable_bounds(ctx, var)
        x0 = _start(ctx, start, problems)
        xs = ca.SX.sym("x", var.nx)   # named as _collocation_point names them: the same final function
        pt = SimpleNamespace(xs=xs, x_full=ctx.full_state(xs), Tsym=ca.SX.sym("T") if ctx.free_time else ca.SX(1.0))
        final, fin_lb, fin_ub = _final_conditions(ctx, var, pt, self.scales)
        old = self.functions["final"]
        if (final is None) != (old is None) or (final is not None and final.serialize() != old.serialize()):
            problems.append("final: a target that enters the NLP's expressions changed (only targets "
                            "that bound a state can change without transcribing again)")
        if problems:
            raise ProblemError(st.model.name, problems)
        lbg, ubg = self.lbg.copy(), self.ubg.copy()
        for name, values in (("mean", [(m.lower, m.upper) for m in st.means]), ("final", zip(fin_lb, fin_ub))):
            rows = np.concatenate([np.arange(a, b) for n, a, b in self.groups if n == name] or [np.zeros(0, int)])
            for r, (lo, hi) in zip(rows, values):
                lbg[r], ubg[r] = lo, hi
        if st.orbit is None:
            lbx[L.X[0]] = ubx[L.X[0]] = x0[self.xc]
        else:
            lbx[L.X[0]], ubx[L.X[0]] = self.lbx[L.X[0]] * self.scale[L.X[0]], self.ubx[L.X[0]] * self.scale[L.X[0]]
        if time_offset is not None and not np.isfinite(time_offset):
            raise ProblemError(st.model.name, [f"time_offset: a finite number of seconds, got {time_offset!r}"])
        return replace(self, statement=st, lbx=lbx / self.scale, ubx=ubx / self.scale, lbg=lbg, ubg=ubg,
                       time_offset=self.time_offset if time_offset is None else float(time_offset))

    def times(self, T: float) -> np.ndarray:
        """(N, d) times of the collocation points for horizon T."""
        N, tau = self.method.N, self.method.tableau.roots
        return (np.arange(N)[:, None] + tau[None, :]) * T / N


def assemble_nlp(ctx: Context, settings: Ipopt, start: float) -> Transcription:
    """The NLP of the checked statement ``ctx``, section by section as the module's docstring lays it out."""
    N, d = ctx.method.N, ctx.method.degree
    var = _variables(ctx)
    pt = _collocation_point(ctx, var)
    sc, physical, point = _dynamics(ctx, var, pt)
    final, fin_lb, fin_ub = _final_conditions(ctx, var, pt, sc)
    n_out = point.size1_out(0)
    phi_final = N * d * n_out
    n_phi = phi_final + len(fin_lb)
    R = _Rows()
    for k in range(N):   # interval by interval: the dynamics at its points, then its continuity
        _dynamics_rows(R, ctx, var, pt, n_out, k)
        _continuity_rows(R, ctx, var, k)
    _mean_rows(R, ctx, var, pt, n_out)
    lbx, ubx = _variable_bounds(ctx, var)
    _boundary_conditions(R, ctx, var, sc, lbx, ubx)
    _final_rows(R, fin_lb, fin_ub, phi_final)
    Sw = _variable_scales(ctx, var, sc)
    c, a, Q, objective_terms = _objective(ctx, var, pt, sc, Sw, n_out, n_phi)
    nlp = BlockNLP(var.L.n_w, _blocks(ctx, var, point, final), _sparse(R.A, R.n, var.L.n_w),
                   _sparse(R.B, R.n, n_phi), c, a, Q, n_p=1)
    nlp_dict, derivs, opts, solver = _solver(ctx, settings, nlp)
    at_zero = dict(zip(("f", "g"), ca.substitute([nlp_dict["f"], nlp_dict["g"]], [nlp_dict["p"]], [ca.MX.zeros(nlp_dict["p"].numel())])))
    functions = {"point": point, "final": final, "nlp": {"x": nlp_dict["x"], **at_zero}, "nlp_p": nlp_dict,
                 "derivatives": derivs,
                 "options": opts, "physical": physical, "objective_terms": objective_terms}
    return Transcription(ctx.st, ctx.method, settings, ctx.h, var.L, ctx.xc, ctx.quad, var.actuated,
                         tuple(sorted({c.joint for c in ctx.actuated(None)})),
                         var.T0, nlp, solver, lbx / Sw, ubx / Sw, np.array(R.lb), np.array(R.ub),
                         tuple(R.groups), functions, Sw, float(sc["J"]), sc,
                         time.perf_counter() - start)


@dataclass(frozen=True)
class _Variables:
    """The NLP's variables: their layout, their counts per point, the coordinates with a
    slack (PositiveWork without smoothing, in slack order) and the horizon's guess."""
    L: Layout
    nx: int
    nz: int
    nu: int
    ns: int
    actuated: tuple
    T0: float


@dataclass(frozen=True)
class _Point:
    """One collocation point in physical units: its parameters ``par`` (t = par0 T,
    h = par1 T) and variables ``v`` = (T, x, z, u, s), and the expressions the NLP reads
    off it: the DAE's residuals, the positive power its slacks bound, the path and mean
    constraints and each objective term's weighted integrand (``parts``)."""
    par: ca.SX
    v: ca.SX
    Tsym: ca.SX
    xs: ca.SX
    x_full: ca.SX
    hstep: ca.SX
    ode: ca.SX
    alg: ca.SX
    ss: ca.SX
    power: ca.SX
    path: ca.SX
    path_lb: np.ndarray
    path_ub: np.ndarray
    means: ca.SX
    parts: list
    integrand: ca.SX
    has_L: bool


# -- what a rebound may change ------------------------------------------------------------
_BOUNDS_ONLY = ("bounds", "final", "means", "refused")   # Statement fields that enter as bounds


def _structure_changes(old: Statement, new: Statement) -> list[str]:
    """What differs between ``old`` and ``new`` beyond the bounds (:meth:`Transcription.rebound`)."""
    out = []
    for f in fields(Statement):
        a, b = getattr(old, f.name), getattr(new, f.name)
        if f.name == "model":
            same = a is b or a.describe() == b.describe()
        elif f.name in _BOUNDS_ONLY:
            continue
        elif f.name == "paths":
            same = len(a) == len(b) and all(p.fn is q.fn and np.array_equal(p.lower, q.lower)
                                            and np.array_equal(p.upper, q.upper) for p, q in zip(a, b))
        else:
            same = a == b
        if not same:
            out.append(f"{f.name}: changed ({'another model' if f.name == 'model' else f'{a!r} -> {b!r}'}); "
                       f"a rebound changes bounds only: transcribe the problem again")
    if [m.fn for m in old.means] != [m.fn for m in new.means]:
        out.append("means: other mean constraints (only their bounds may change): transcribe again")
    if [k for k, _ in old.final] != [k for k, _ in new.final]:
        out.append(f"final: other conditions ({[k for k, _ in old.final]} -> {[k for k, _ in new.final]}); "
                   f"only their targets may change: transcribe again")
    return out


def _start(ctx: Context, start, problems: list) -> np.ndarray:
    """The start state (the model's, or ``start`` checked against ``system.x_names``)."""
    x0 = np.asarray(ctx.sys.x0, float)
    if start is None:
        return x0
    start = np.asarray(start, float).reshape(-1)
    if ctx.st.orbit is not None:
        problems.append("start: an orbit's start is free (found by the trim); give none")
    elif start.shape != x0.shape:
        problems.append(f"start: {start.size} values for the {x0.size} states {ctx.sys.x_names}")
    elif not np.all(np.isfinite(start)):
        problems.append(f"start: not finite at {[ctx.sys.x_names[i] for i in np.flatnonzero(~np.isfinite(start))]}")
    else:
        return start
    return x0


# -- variables ---------------------------------------------------------------------------
def _variables(ctx: Context) -> _Variables:
    """The variables: the states collocated (the rest left to quadrature), the slacks, the layout."""
    ctx.find_quadratures()
    dae = ctx.sys.dae
    nx, nz, nu = len(ctx.xc), dae["z"].numel(), dae["u"].numel()
    actuated: list[Coordinate] = []
    for term in ctx.st.objective:
        if isinstance(term, PositiveWork) and term.smoothing is None:
            for c in ctx.actuated(term.joints):
                if all((c.internal, c.internal_index) != (a.internal, a.internal_index) for a in actuated):
                    actuated.append(c)
    ns = len(actuated)
    L = Layout.of(ctx.method.N, ctx.method.degree, nx, nz, nu, ns, ctx.free_time, ctx.method.tableau.ends_on_root)
    T0 = ctx.st.horizon.guess if ctx.free_time else float(ctx.st.horizon)
    return _Variables(L, nx, nz, nu, ns, tuple(actuated), T0)


def _variable_bounds(ctx: Context, var: _Variables) -> tuple[np.ndarray, np.ndarray]:
    """``(lbx, ubx)`` in physical units: the slacks' sign, the free horizon's range, the statement's bounds."""
    st, L = ctx.st, var.L
    lbx, ubx = np.full(L.n_w, -np.inf), np.full(L.n_w, np.inf)
    lbx[L.Sc.ravel()] = 0.0
    if ctx.free_time:
        lbx[L.T], ubx[L.T] = st.horizon.lower, st.horizon.upper
    states = np.concatenate([L.X[1:].reshape(-1, var.nx), L.Xc.reshape(-1, var.nx)])
    for bnd in st.bounds:
        for crd in ctx.coordinates(bnd.name):
            for what in ("q", "qdot"):
                iv = getattr(bnd, what)
                i = ctx.x_index(crd, what)
                if iv is not None and i is not None:
                    lbx[states[:, i]] = np.maximum(lbx[states[:, i]], iv[0])
                    ubx[states[:, i]] = np.minimum(ubx[states[:, i]], iv[1])
            if bnd.qddot is not None and ctx.kind(crd) == "control":
                ui = L.Uc[:, :, ctx.u_index(crd)].ravel()
                lbx[ui] = np.maximum(lbx[ui], bnd.qddot[0])
                ubx[ui] = np.minimum(ubx[ui], bnd.qddot[1])
    return lbx, ubx


def _variable_scales(ctx: Context, var: _Variables, sc: dict) -> np.ndarray:
    """Every variable's scale ``Sw``: ``w = Sw * (what IPOPT sees)`` (:mod:`phocp.ocp.scaling`)."""
    L = var.L
    Sw = np.ones(L.n_w)
    Sw[L.X] = sc["x"]
    Sw[L.Xc] = sc["x"]
    Sw[L.Zc] = sc["z"]
    Sw[L.Uc] = sc["u"]
    Sw[L.Sc] = sc["s"]
    if ctx.free_time:
        Sw[L.T] = sc["T"]
    return Sw


# -- dynamics at the collocation points --------------------------------------------------
def _collocation_point(ctx: Context, var: _Variables) -> _Point:
    """One collocation point's symbols and the expressions of them, in physical units."""
    sys, dae = ctx.sys, ctx.sys.dae
    Tsym = ca.SX.sym("T") if ctx.free_time else ca.SX(1.0)
    par = ca.SX.sym("par", 3)          # t = par0 T + par2 (the time offset), h = par1 T
    xs, zs, us, ss = (ca.SX.sym(n, k) for n, k in (("x", var.nx), ("z", var.nz), ("u", var.nu), ("s", var.ns)))
    x_full = ctx.full_state(xs)
    t, hstep = par[0] * Tsym + par[2], par[1] * Tsym
    y_sys = sys.outputs(dae["t"], dae["x"], dae["z"], dae["u"])
    ode, alg, y = ca.substitute([dae["ode"], dae["alg"], y_sys], [dae["t"], dae["x"], dae["z"], dae["u"]],
                                [t, x_full, zs, us])
    sig = Signals(ctx.h, y, t, x_full)
    power = ca.vertcat(*[sig.raw(f"effort/{c.internal}")[c.internal_index] * sig.raw(f"qdot/{c.internal}")[c.internal_index]
                         for c in var.actuated]) if var.ns else ca.SX(0, 1)
    path, path_lb, path_ub, means = _path_and_mean_expressions(ctx.st, sig)
    parts = _objective_integrand(ctx, var, sig, us, ss)
    integrand = sum(parts, ca.SX(0))
    has_L = not (integrand.is_constant() and float(integrand) == 0.0)
    v = ca.vertcat(*([Tsym] if ctx.free_time else []), xs, zs, us, ss)
    return _Point(par, v, Tsym, xs, x_full, hstep, ode, alg, ss, power, path, path_lb, path_ub, means,
                  parts, integrand, has_L)


def _dynamics(ctx: Context, var: _Variables, pt: _Point) -> tuple[dict, ca.Function, ca.Function]:
    """``(scales, physical, point)``: the probed scales and the point's function, scaled to about one."""
    physical = ca.Function("point_physical", [pt.par, pt.v], [pt.power, pt.integrand])
    sc = probe_scales(ctx, var.T0, physical, var.ns)
    Sv = np.concatenate([[sc["T"]] if ctx.free_time else [], sc["x"], sc["z"], sc["u"], sc["s"]])
    v_tilde = ca.SX.sym("v", pt.v.numel())
    outs = [-pt.hstep * pt.ode[ctx.xc] / sc["x"], pt.alg / sc["alg"], (pt.ss - pt.power) / sc["s"], pt.path,
            pt.means] + ([pt.hstep * pt.integrand / sc["J"]] if pt.has_L else [])
    scaled = ca.substitute(ca.vertcat(*outs), pt.v, ca.DM(Sv) * v_tilde)
    point = ca.Function("collocation_point", [pt.par, v_tilde], [ca.cse(scaled)])
    return sc, physical, point


def _dynamics_rows(R: _Rows, ctx: Context, var: _Variables, pt: _Point, n_out: int, k: int) -> None:
    """Interval k's rows at its points: ``sum_r C[r, j] x_kr - h ode = 0``, ``alg = 0``, ``s >= power``, paths."""
    tab, d, L = ctx.method.tableau, ctx.method.degree, var.L
    nx, nz, ns, n_path = var.nx, var.nz, var.ns, pt.path.numel()
    for j in range(d):
        base = (k * d + j) * n_out
        rows = R.add("collocation", nx, 0.0, 0.0)
        for i, r in enumerate(rows):
            R.A.append((r, L.X[k, i], tab.C[0, j]))
            for m in range(d):
                R.A.append((r, L.Xc[k, m, i], tab.C[m + 1, j]))
            R.B.append((r, base + i, 1.0))
        for name, count, lb, ub, off in (("algebraic", nz, 0.0, 0.0, nx),
                                         ("positive power slack", ns, 0.0, np.inf, nx + nz),
                                         ("path", n_path, pt.path_lb, pt.path_ub, nx + nz + ns)):
            if count:
                rows = R.add(name, count, lb, ub)
                R.B += [(r, base + off + i, 1.0) for i, r in enumerate(rows)]


def _blocks(ctx: Context, var: _Variables, point: ca.Function, final: ca.Function | None) -> list[Block]:
    """The block functions and the variables their instances read: every collocation point; x_N if final."""
    tab, N, d, L = ctx.method.tableau, ctx.method.N, ctx.method.degree, var.L
    times = (np.arange(N)[:, None] + tab.roots[None, :]) / N
    params = np.vstack([times.ravel(), np.full(N * d, 1.0 / N), np.zeros(N * d)])
    if not ctx.free_time:
        params = params * var.T0
    index = np.array([np.concatenate([[L.T] if ctx.free_time else [], L.Xc[k, j], L.Zc[k, j],
                                      L.Uc[k, j], L.Sc[k, j]])
                      for k in range(N) for j in range(d)], int).T
    blocks = [Block("collocation_point", point, params, index, np.array([[0.0], [0.0], [1.0]]))]   # P: the time offset
    if final is not None:
        blocks.append(Block("final", final, np.zeros((0, 1)),
                            np.concatenate([[L.T] if ctx.free_time else [], L.X[N]]).astype(int)[:, None]))
    return blocks


# -- continuity ----------------------------------------------------------------------------
def _continuity_rows(R: _Rows, ctx: Context, var: _Variables, k: int) -> None:
    """Interval k's continuity ``x_{k+1} = sum_r D[r] x_kr``; none when ``x_{k+1}`` is the last root's state (Radau)."""
    tab, d, L = ctx.method.tableau, ctx.method.degree, var.L
    if tab.ends_on_root:   # X[k + 1] is the last root's state (Layout.of)
        return
    rows = R.add("continuity", var.nx, 0.0, 0.0)
    for i, r in enumerate(rows):
        R.A.append((r, L.X[k + 1, i], 1.0))
        R.A.append((r, L.X[k, i], -tab.D[0]))
        for m in range(d):
            if tab.D[m + 1] != 0.0:
                R.A.append((r, L.Xc[k, m, i], -tab.D[m + 1]))


# -- boundary conditions, periodicity, final conditions ------------------------------------
def _boundary_conditions(R: _Rows, ctx: Context, var: _Variables, sc: dict, lbx: np.ndarray, ubx: np.ndarray) -> None:
    """The start fixed by ``lbx``, ``ubx`` (an orbit's only in its gauge), the orbit's rows and the periodicity rows."""
    st, N, L = ctx.st, ctx.method.N, var.L
    if st.orbit is None:
        lbx[L.X[0]] = ubx[L.X[0]] = ctx.sys.x0[ctx.xc]
    else:   # a free start, but for the gauge the orbit fixes (Context.orbit_rows)
        orbit_rows, orbit_fixed = ctx.orbit_rows()
        for i, value in orbit_fixed.items():
            lbx[L.X[0, i]] = ubx[L.X[0, i]] = value
        for i, amount in orbit_rows:   # on the scaled states, like every linear row
            r = R.add("orbit", 1, amount / sc["x"][i], amount / sc["x"][i])[0]
            R.A += [(r, L.X[N, i], 1.0), (r, L.X[0, i], -1.0)]
    for c in ctx.periodic_coordinates():
        for what in ("q", "qdot"):
            i = ctx.x_index(c, what)
            if i is None:
                continue
            r = R.add("periodic", 1, 0.0, 0.0)[0]
            R.A += [(r, L.X[N, i], 1.0), (r, L.X[0, i], -1.0)]


def _final_conditions(ctx: Context, var: _Variables, pt: _Point,
                      sc: dict) -> tuple[ca.Function | None, np.ndarray, np.ndarray]:
    """``(final, lb, ub)``: the final conditions as a function of the scaled (T, x_N) (or None), their bounds."""
    fin, fin_lb, fin_ub = ctx.final_conditions(pt.x_full, pt.Tsym)
    if ctx.problems:
        raise ProblemError(ctx.st.model.name, ctx.problems)
    vN = ca.vertcat(*([pt.Tsym] if ctx.free_time else []), pt.xs)
    SvN = np.concatenate([[sc["T"]] if ctx.free_time else [], sc["x"]])
    vN_tilde = ca.SX.sym("v", vN.numel())
    final = ca.Function("final", [ca.SX.sym("p", 0), vN_tilde],
                        [ca.cse(ca.substitute(fin, vN, ca.DM(SvN) * vN_tilde))]) if fin.numel() else None
    return final, fin_lb, fin_ub


def _final_rows(R: _Rows, fin_lb: np.ndarray, fin_ub: np.ndarray, phi_final: int) -> None:
    """The final conditions' rows, reading the final block's outputs (from ``phi_final`` in Phi)."""
    if len(fin_lb):
        rows = R.add("final", len(fin_lb), fin_lb, fin_ub)
        R.B += [(r, phi_final + i, 1.0) for i, r in enumerate(rows)]


# -- path and mean constraints ---------------------------------------------------------------
def _path_and_mean_expressions(st: Statement, sig: Signals) -> tuple[ca.SX, np.ndarray, np.ndarray, ca.SX]:
    """``(path, lb, ub, means)``: the path constraints at a point with their bounds, and the means' integrands."""
    paths, path_lb, path_ub = [], [], []
    for pc in st.paths:
        e = ca.vec(ca.SX(pc.fn(sig)))
        paths.append(e)
        path_lb.append(np.broadcast_to(np.asarray(pc.lower, float), (e.numel(),)))
        path_ub.append(np.broadcast_to(np.asarray(pc.upper, float), (e.numel(),)))
    path = ca.vertcat(*paths) if paths else ca.SX(0, 1)
    means = ca.vertcat(*[ca.SX(m.fn(sig)) for m in st.means]) if st.means else ca.SX(0, 1)
    return (path, np.concatenate(path_lb) if paths else np.zeros(0),
            np.concatenate(path_ub) if paths else np.zeros(0), means)


def _mean_rows(R: _Rows, ctx: Context, var: _Variables, pt: _Point, n_out: int) -> None:
    """The means' rows: ``(1/T) int = sum over the points of B_j / N`` of the integrand."""
    tab, N, d = ctx.method.tableau, ctx.method.N, ctx.method.degree
    first = var.nx + var.nz + var.ns + pt.path.numel()   # the means' place in a point's outputs
    for m, mc in enumerate(ctx.st.means):
        r = R.add("mean", 1, mc.lower, mc.upper)[0]
        R.B += [(r, (k * d + j) * n_out + first + m, tab.B[j] / N)
                for k in range(N) for j in range(d)]


# -- objective -------------------------------------------------------------------------------
def _objective_integrand(ctx: Context, var: _Variables, sig: Signals, us: ca.SX, ss: ca.SX) -> list:
    """Each term's weighted integrand at a point (0 for FinalTime and jerk); their sum is the integrand."""
    parts = []
    slack_of = {(c.internal, c.internal_index): k for k, c in enumerate(var.actuated)}
    for term in ctx.st.objective:
        part = ca.SX(0)
        if isinstance(term, PositiveWork) and term.smoothing is None:
            part += term.weight * sum(ss[slack_of[(c.internal, c.internal_index)]]
                                      for c in ctx.actuated(term.joints))
        elif isinstance(term, PositiveWork):
            for c in ctx.actuated(term.joints):
                P_c = sig.raw(f"effort/{c.internal}")[c.internal_index] * sig.raw(f"qdot/{c.internal}")[c.internal_index]
                part += term.weight * 0.5 * (P_c + ca.sqrt(P_c ** 2 + term.smoothing ** 2))
        elif isinstance(term, EffortSquared):
            part += term.weight * sum(sig.raw(f"effort/{c.internal}")[c.internal_index] ** 2
                                      for c in ctx.actuated(term.joints))
        elif isinstance(term, Custom):
            part += term.weight * ca.SX(term.fn(sig))
        elif isinstance(term, Smoothness) and term.order == 2:
            cs = ctx.h.controls if term.joints is None else \
                [c for n in term.joints for c in ctx.coordinates(n)]
            part += term.weight * sum(us[ctx.u_index(c)] ** 2 for c in cs)
        parts.append(part)
    return parts


def _objective(ctx: Context, var: _Variables, pt: _Point, sc: dict, Sw: np.ndarray, n_out: int, n_phi: int):
    """``(c, a, Q, (per_term, forms))``: the quadrature weights, T, the jerk form (scaled), and the terms one by one."""
    tab, N, d, L = ctx.method.tableau, ctx.method.N, ctx.method.degree, var.L
    c = np.zeros(n_phi)
    if pt.has_L:
        for k in range(N):
            for j in range(d):
                c[(k * d + j) * n_out + n_out - 1] = tab.B[j]
    a = np.zeros(L.n_w)
    forms = []   # per term, in physical units: value = sum_kj B_j per_term_kj + lin.w + w.Q.w / 2
    for term in ctx.st.objective:
        lin = np.zeros(L.n_w)
        if isinstance(term, FinalTime):
            a[L.T] += term.weight * sc["T"] / sc["J"]
            lin[L.T] = term.weight
        forms.append((lin, ctx.jerk_form(L, var.T0, [term])))
    Q = ctx.jerk_form(L, var.T0)
    if Q is not None:
        Q = sp.diags(Sw) @ Q @ sp.diags(Sw) / sc["J"]
    per_term = ca.Function("objective_terms", [pt.par, pt.v], [pt.hstep * ca.vertcat(*pt.parts)])
    return c, a, Q, (per_term, forms)


# -- the NLP ---------------------------------------------------------------------------------
def _solver(ctx: Context, settings: Ipopt, nlp: BlockNLP) -> tuple[dict, dict, dict, ca.Function]:
    """``(nlp, derivatives, options, solver)``: the NLP for ``nlpsol``, IPOPT's derivatives and options, the solver."""
    nlp_dict, derivs = nlp.functions(settings.structured, settings.compiled and settings.structured)
    opts = dict(settings.casadi_options(), **derivs)
    if settings.mumps_pivot_order is None:
        opts["ipopt"]["mumps_pivot_order"] = 5 if ctx.free_time else 0
    solver = ca.nlpsol("phocp_ocp", "ipopt", nlp_dict, opts)
    return nlp_dict, derivs, opts, solver


def _sparse(entries, nrow, ncol):
    if not entries:
        return sp.csr_matrix((nrow, ncol))
    r, c, v = (np.array(a) for a in zip(*entries))
    return sp.csr_matrix((v.astype(float), (r.astype(int), c.astype(int))), shape=(nrow, ncol))
