"""Re-solving a transcription with changed bounds (Transcription.rebound) and receding-horizon
control by real-time iteration (phocp.ocp.mpc): exact on a linear-quadratic problem, the
shift keeping the dynamics, a plant with a mass error recovered, bad input refused by name."""
import re

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import phocp as ph
from phocp import inertia, ocp, profiles
from phocp.ocp.handover import hand_over
from phocp.ocp.mpc import Rti, RtiQp, mpc, pinned, shift, shrinking

HOLD = ph.Velocity(profiles.constant(0.0))


def arm(base_mass=1.0, drives=None, free=("rz",)) -> ph.Model:
    """A base on a yaw turntable with a two-link arm in the horizontal plane: a shape loop of
    the arm turns the base (a planar falling cat); ``base_mass`` scales the base's inertia."""
    drives = drives or {}
    m = ph.Model("arm", gravity=0.0)
    m.parent("base", inertia=inertia.cylinder(base_mass, 0.1, 0.1, axis="z"))
    m.child("upper", parent="base", joint=ph.Revolute((0, 0, 1), (0.1, 0, 0)),
            inertia=inertia.shift(inertia.rod(0.3, 0.2, "x"), (-0.1, 0, 0)),
            pose=ph.pose((0.1, 0, 0)), drive=drives.get("upper", HOLD))
    m.child("fore", parent="upper", joint=ph.Revolute((0, 0, 1), (0.2, 0, 0)),
            inertia=inertia.shift(inertia.rod(0.2, 0.2, "x"), (-0.1, 0, 0)),
            pose=ph.pose((0.2, 0, 0)), drive=drives.get("fore", HOLD))
    m.testbed(free=free)
    return m


def turn(target=0.05, upper=(-1.5, 1.5), model=None):
    p = ocp.Problem(model or arm(), controls=["upper", "fore"], horizon=2.0)
    p.bounds("upper", q=upper).bounds("fore", q=(-2.0, 2.0)).periodic().final(yaw=target)
    return p.minimize(ocp.Smoothness())


def guess():
    return {"upper": profiles.Profile(lambda t: 0.5 * (1 - ca.cos(np.pi * t)), "angle"),
            "fore": profiles.Profile(lambda t: 0.8 * ca.sin(np.pi * t) ** 2 * ca.sin(np.pi * t / 2), "angle")}


# -- re-solving with changed bounds ----------------------------------------------------------
def test_rebound_equals_a_fresh_transcription_and_warm_starts():
    """A new yaw target (a turntable's yaw is a bound of x_N) and a narrower elbow range,
    re-solved on the old NLP from the old optimum, equal the changed problem transcribed and
    solved afresh (both to IPOPT's tolerance 1e-8 on scaled variables), in fewer iterations."""
    method = ocp.DirectCollocation(N=10, degree=3)
    tr = turn(0.05).transcribe(method)
    sol = tr.solve(guess())
    changed = turn(0.08, upper=(-1.2, 1.2))
    warm = tr.rebound(changed).solve(sol)
    fresh = changed.solve(method, guess())
    assert warm.stats.success and fresh.stats.success
    assert np.abs((warm.w - fresh.w) / tr.scale).max() < 1e-6
    assert abs(warm.objective - fresh.objective) < 1e-8 * abs(fresh.objective)
    assert np.isclose(ocp.turn(warm.result), 0.08, atol=1e-9)
    assert sol.result.q("upper").max() > 1.2   # the narrower range binds
    assert warm.result.q("upper").max() <= 1.2 * (1 + 1e-8)   # IPOPT's bound_relax_factor
    print(f"iterations: warm re-solve {warm.stats.iterations}, fresh {fresh.stats.iterations}")
    assert warm.stats.iterations < fresh.stats.iterations
    assert tr.lbg[-1] == 0.05 and warm.transcription.lbg[-1] == 0.08   # a new one; the old is unchanged


def test_rebound_refuses_what_is_not_a_bound():
    tr = turn(0.05).transcribe(ocp.DirectCollocation(N=6, degree=2))
    other = turn(0.05).minimize(ocp.EffortSquared())
    longer = ocp.Problem(arm(), controls=["upper", "fore"], horizon=3.0).periodic().final(yaw=0.05)
    longer.minimize(ocp.Smoothness())
    for p, word in ((other, "objective"), (longer, "horizon"), (turn(0.05, model=arm(2.0)), "model")):
        with pytest.raises(ocp.ProblemError, match=word):
            tr.rebound(p)
    with pytest.raises(ocp.ProblemError, match="start: 2 values for the 7 states"):
        tr.rebound(start=[0.0, 1.0])
    flying = arm(free=("rx", "ry", "rz", "x", "y", "z"))   # its yaw target sits inside atan2
    fp = lambda y: ocp.Problem(flying, ["upper", "fore"], 2.0).periodic().final(yaw=y).minimize(ocp.Smoothness())
    trf = fp(0.05).transcribe(ocp.DirectCollocation(N=4, degree=2))
    trf.rebound(fp(0.05))   # the same target: accepted
    with pytest.raises(ocp.ProblemError, match="enters the NLP's expressions"):
        trf.rebound(fp(0.06))


# -- real-time iteration on a linear-quadratic problem ---------------------------------------
Q, R = np.diag([1.0, 0.1]), 0.01


def cart(free=()) -> ph.Model:
    """A double integrator: a cart on a slider, its acceleration the control."""
    m = ph.Model("cart", gravity=0.0)
    m.parent("base", inertia=inertia.cylinder(1.0, 0.1, 0.1, axis="z"))
    m.child("cart", parent="base", joint=ph.Prismatic((1, 0, 0)),
            inertia=inertia.cylinder(1.0, 0.05, 0.05, axis="z"), drive=HOLD)
    m.testbed(free=free)
    return m


def lq_problem(window=1.0, target=0.0):
    p = ocp.Problem(cart(), controls=["cart"], horizon=window)
    return p.minimize(ocp.Custom(lambda s: Q[0, 0] * (s.q("cart") - target) ** 2 + Q[1, 1] * s.qdot("cart") ** 2,
                                 "state"), R * ocp.Smoothness())


def riccati_transition(window, h):
    """The optimal open-loop motion over the first ``h`` of a ``window`` of the continuous LQ
    problem: x(h) = Phi x(0), from the Riccati equation -P' = A'P + PA - P B B'P / R + Q,
    P(window) = 0, integrated backwards, then x' = (A - B B'P / R) x forwards."""
    A, B = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])

    def riccati(t, p):
        P = p.reshape(2, 2)
        return -(A.T @ P + P @ A - P @ B @ B.T @ P / R + Q).ravel()
    back = solve_ivp(riccati, (window, 0.0), np.zeros(4), rtol=1e-12, atol=1e-14, dense_output=True)
    Phi = np.zeros((2, 2))
    for i in range(2):
        fwd = solve_ivp(lambda t, x: (A - B @ B.T @ back.sol(t).reshape(2, 2) / R) @ x, (0.0, h), np.eye(2)[i],
                        rtol=1e-12, atol=1e-14)
        Phi[:, i] = fwd.y[:, -1]
    return Phi


def test_a_cost_reads_the_states_by_name():
    """``Signals.state`` (what a tracking cost reads: a rotor's angle has no other signal) is
    the state of ``system.x_names``: a tracking cost written on the states "q:cart" and
    "qdot:cart" is the cost on the joint's q and qdot, the same optimum to round-off; an
    unknown name is refused naming the states."""
    method = ocp.DirectCollocation(N=5, degree=3)
    start = {"start": np.array([0.3, 0.0, 0.0])}

    def solved(q, qdot):   # the cost toward q = 0.1 (odd in q: a sign would show)
        p = ocp.Problem(cart(), controls=["cart"], horizon=1.0)
        p.minimize(ocp.Custom(lambda s: Q[0, 0] * (q(s) - 0.1) ** 2 + Q[1, 1] * qdot(s) ** 2, "state"),
                   R * ocp.Smoothness())
        return p.transcribe(method).rebound(**start).solve()
    a = solved(lambda s: s.q("cart"), lambda s: s.qdot("cart"))
    b = solved(lambda s: s.state("q:cart"), lambda s: s.state("qdot:cart"))
    assert b.objective == pytest.approx(a.objective, rel=1e-12) and a.objective > 1e-3
    assert np.allclose(b.controls(), a.controls(), rtol=1e-9, atol=1e-12)
    bad = ocp.Problem(cart(), controls=["cart"], horizon=1.0).minimize(ocp.Custom(lambda s: s.state("q:wing")))
    with pytest.raises(ocp.ProblemError, match=r"no state 'q:wing'; the states are \['q:cart'"):
        bad.transcribe(method)


@pytest.mark.parametrize("qp", ["qrqp", "proxqp"])
def test_rti_on_a_linear_quadratic_problem_is_exact_lq_mpc(qp):
    """Collocation of a double integrator with a quadratic cost is a QP, so one SQP step
    solves each window exactly: the RTI loop applies, at every sample, the controls IPOPT
    finds for the window from the measured state; its samples follow Phi^k x0 of the
    continuous LQ problem (Riccati) to the collocation's error, which falls with h at the
    Gauss order (2d = 6: at least 2^5 from N = 5 to N = 10)."""
    x0 = np.array([0.3, 0.0, 0.0])   # q, qdot, work
    errors = []
    for N in (5, 10):
        tr = lq_problem().transcribe(ocp.DirectCollocation(N=N, degree=3))
        loop = mpc(tr, 1.0, x0=x0, rti=Rti(qp=qp))
        assert loop.qp_success.all()
        for k in (1, N // 2, N - 1):
            exact = tr.rebound(start=loop.x[k]).solve()
            assert np.abs(loop.u[k] - exact.controls()[0]).max() < 1e-7 * np.abs(exact.controls()).max()
        Phi = riccati_transition(1.0, 1.0 / N)
        ref = np.array([np.linalg.matrix_power(Phi, k) @ x0[:2] for k in range(N + 1)])
        errors.append(np.abs(loop.x[:, :2] - ref).max())
    assert errors[1] < 1e-6 and errors[0] / errors[1] > 2 ** 5, errors


def test_mpc_recovers_a_displaced_double_integrator():
    """From 0.3 m off, the loop brings the cart to rest at the origin (the closed loop is
    stable: LQ with a horizon of ten samples), and the result is the plant's motion."""
    tr = lq_problem().transcribe(ocp.DirectCollocation(N=10, degree=3))
    loop = mpc(tr, 4.0, x0=[0.3, 0.0, 0.0])
    q = loop.result.q("cart")
    assert abs(q[0] - 0.3) < 1e-12 and np.abs(loop.x[-1, :2]).max() < 1e-3 * 0.3
    assert len(loop.t) == 41 and loop.result.t[-1] == pytest.approx(4.0)


def value_hessian(tr: "ocp.Transcription") -> np.ndarray:
    """The Hessian in the start state of the optimal value of ``tr``'s window (a QP: the
    double integrator, a quadratic cost toward 0), V(x) = 1/2 x' P x, from QP solutions
    (qrqp, exact) for unit start states: P_ii = 2 V(e_i), P_ij = V(e_i + e_j) - V(e_i) - V(e_j),
    V the NLP's objective at the QP's solution in the model's units; zero on the work."""
    q = RtiQp(tr, Rti("qrqp"))
    q.prepare(np.zeros(tr.layout.n_w), np.zeros(len(tr.lbg)))   # the QP is the NLP: any point
    nlp = tr.functions["nlp_p"]
    f = ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]])
    s = tr.layout.X[0]

    def V(x):
        lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
        lbx[s] = ubx[s] = x[tr.xc] / tr.scale[s]
        w, _, _, stats = q.feedback(lbx, ubx)
        assert stats["success"]
        return float(f(w, [0.0])) * tr.objective_scale
    n = len(tr.system.x_names)
    E, P = np.eye(n), np.zeros((n, n))
    for i in tr.xc:
        for j in tr.xc:
            P[i, j] = 2 * V(E[i]) if i == j else V(E[i] + E[j]) - V(E[i]) - V(E[j])
    return P


def test_an_end_cost_of_the_tail_s_value_is_bellman_s_principle():
    """Bellman's principle on the double integrator's LQ window (h = 0.1 s): a window of 2
    intervals whose end cost is the optimal value of the 4 intervals that follow,
    1/2 x' P x (P from QP solutions, :func:`value_hessian`), is the 6-interval window: the RTI
    loops (one exact QP a step) apply the same controls at every sample, to the QP solver's
    tolerance (qrqp, active set: round-off; proxqp: eps_abs 1e-9; hpipm on the stage-wise
    QP, where the end cost is the last stage's: interior point, 1e-7), where without the end cost
    the short window's differ at the size of the controls. Toward the target q = 0.1 (the
    double integrator is translation-invariant: the same P about x_ref = (0.1, 0)) the same
    holds. With P = 0 the loop is the loop without an end cost, to the QP solver's
    tolerance (the QP's pattern holds the end block's structural zeros, which may move an
    interior point's path; measured: 1e-13). P itself is the continuous Riccati
    solution 2 P_c(0) over 0.4 s (-P_c' = A'P_c + P_c A - P_c B B'P_c / R + Q, P_c(0.4) = 0:
    the cost integral x'Qx + R u^2 is twice V's 1/2), to the collocation's error."""
    h, x0 = 0.1, np.array([0.3, -0.2, 0.0])
    tr = {n: lq_problem(window=n * h).transcribe(ocp.DirectCollocation(N=n, degree=3)) for n in (2, 4, 6)}
    P = value_hessian(tr[4])
    A, B = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    riccati = solve_ivp(lambda t, p: -(A.T @ p.reshape(2, 2) + p.reshape(2, 2) @ A - p.reshape(2, 2) @ B @ B.T
                                       @ p.reshape(2, 2) / R + Q).ravel(), (4 * h, 0.0), np.zeros(4),
                        rtol=1e-12, atol=1e-14)
    assert np.abs(P[:2, :2] - 2 * riccati.y[:, -1].reshape(2, 2)).max() < 1e-6 * np.abs(P).max()
    short, tols = {}, {"proxqp": 1e-7, "hpipm": 1e-7, "qrqp": 1e-12}
    for qp, tol in tols.items():
        long = mpc(tr[6], 5 * h, x0=x0, rti=Rti(qp))
        bellman = mpc(tr[2], 5 * h, x0=x0, rti=Rti(qp), terminal=lambda k, t: (np.zeros(3), P))
        short[qp] = mpc(tr[2], 5 * h, x0=x0, rti=Rti(qp))
        scale = np.abs(long.u).max()
        print(f"{qp}: Bellman window off the long one by {np.abs(bellman.u - long.u).max() / scale:.1e}, "
              f"the short one without end cost by {np.abs(short[qp].u - long.u).max() / scale:.1e}")
        assert np.abs(bellman.u - long.u).max() < tol * scale, qp
        assert np.abs(short[qp].u - long.u).max() > 0.1 * scale
    for qp in short:
        zero = mpc(tr[2], 5 * h, x0=x0, rti=Rti(qp), terminal=lambda k, t: (np.zeros(3), np.zeros((3, 3))))
        assert np.abs(zero.u - short[qp].u).max() < tols[qp] * scale, qp
        assert np.abs(zero.x - short[qp].x).max() < tols[qp] * np.abs(x0).max(), qp
    moved = {n: lq_problem(n * h, target=0.1).transcribe(ocp.DirectCollocation(N=n, degree=3)) for n in (2, 6)}
    long = mpc(moved[6], 5 * h, x0=x0, rti=Rti("qrqp"))
    bellman = mpc(moved[2], 5 * h, x0=x0, rti=Rti("qrqp"), terminal=lambda k, t: (np.array([0.1, 0.0, 7.0]), P))
    assert np.abs(bellman.u - long.u).max() < 1e-12 * np.abs(long.u).max()


def test_an_end_cost_is_refused_by_name():
    tr = lq_problem(0.2).transcribe(ocp.DirectCollocation(N=2, degree=3))
    good = np.diag([1.0, 1.0, 0.0])
    for x_ref, P, part in ((np.zeros(2), good, "terminal x_ref: 3 finite values for the states ['q:cart'"),
                           (np.zeros(3), np.eye(2), "terminal P: a finite 3x3 matrix"),
                           (np.zeros(3), np.triu(np.ones((3, 3))) - np.diag([0, 0, 1.0]), "not symmetric"),
                           (np.zeros(3), np.diag([1.0, -1e-3, 0.0]),
                            "not positive semidefinite (least eigenvalue -0.001)"),
                           (np.zeros(3), np.eye(3), "weighs ['work:total'], which the window does not collocate")):
        with pytest.raises(ocp.ProblemError, match=re.escape(part)):
            mpc(tr, 0.1, x0=[0.3, 0.0, 0.0], terminal=lambda k, t: (x_ref, P))
    with pytest.raises(ocp.ProblemError) as e:
        mpc(tr, 0.1, terminal=np.eye(3), settle=-1)
    assert "terminal: a function (k, t) -> (x_ref, P)" in str(e.value) and "settle: a whole number" in str(e.value)


# -- the shift, a nonlinear plant with a mass error ------------------------------------------
def track(model, target=0.2, window=1.0, N=10):
    p = ocp.Problem(model, controls=["upper", "fore"], horizon=window)
    p.bounds("upper", q=(-1.5, 1.5)).bounds("fore", q=(-2.0, 2.0))
    return p.minimize(ocp.Custom(lambda s: 100 * (s.q("testbed.rz") - target) ** 2 + s.q("upper") ** 2
                                 + s.q("fore") ** 2, "track"), 0.01 * ocp.Smoothness())


def test_shift_keeps_the_warm_start_feasible():
    """The shifted optimum satisfies every collocation, algebraic and continuity row (the
    new last interval by Newton on its own equations) to round-off, starts where the old
    prediction was one sample on, and keeps the controls of the old intervals 1..N-1."""
    tr = track(arm()).transcribe(ocp.DirectCollocation(N=10, degree=3))
    sol = tr.solve()
    w, lx, lg = shift(tr, sol.w / tr.scale, sol.lam_x, sol.lam_g)
    g = np.array(tr.functions["derivatives"]["jac_g"](w, [])[0]).ravel()
    dyn = np.concatenate([np.arange(a, b) for n, a, b in tr.groups if n in ("collocation", "algebraic", "continuity")])
    assert np.abs(g[dyn]).max() < 1e-11
    L = tr.layout
    assert np.allclose(w[L.X[0]], (sol.w / tr.scale)[L.X[1]]) and np.allclose(w[L.Uc[:-1]], (sol.w / tr.scale)[L.Uc[1:]])
    assert np.allclose(w[L.Uc[-1]], (sol.w / tr.scale)[L.Uc[-1]])


def test_mpc_holds_a_heavier_plant_on_target():
    """The model's base is 10 % lighter than the plant's, so a planned shape loop turns the
    plant's base less (angular momentum: the base's share of the inertia grows). Played open
    loop, the first window's plan leaves the heavy plant's yaw off the model's prediction;
    under MPC the loop settles at the yaw the model's own loop settles at, the plant at rest."""
    method = ocp.DirectCollocation(N=10, degree=3)
    tr = track(arm()).transcribe(method)
    nominal = mpc(tr, 6.0)
    heavy = mpc(tr, 6.0, plant=arm(1.1))
    i = tr.system.x_names.index("q:testbed.rz")
    assert nominal.qp_success.all() and heavy.qp_success.all()
    plan = nominal.first
    sim = ph.simulate(hand_over(arm(1.1), ["upper", "fore"])[0].system, 1.0, dt=0.1,
                      inputs=plan.acceleration_inputs(), rtol=1e-10, progress=False)
    open_loop_miss = abs(np.asarray(sim["x"])[-1, i] - plan.w[tr.layout.X[-1, i]])
    closed_miss = abs(heavy.x[-1, i] - nominal.x[-1, i])
    print(f"yaw: open-loop miss {open_loop_miss:.2e} rad after 1 s, closed-loop {closed_miss:.2e} rad after 6 s")
    assert closed_miss < 0.1 * open_loop_miss
    assert np.abs(heavy.x[-1, [1, 3, 5]]).max() < 1e-4   # at rest (rad/s)


# -- refusals --------------------------------------------------------------------------------
def test_mpc_refuses_by_name():
    tr = lq_problem().transcribe(ocp.DirectCollocation(N=10, degree=3))
    with pytest.raises(ocp.ProblemError) as e:
        mpc(tr, 0.25, plant=cart(free=("x",)), x0=[0.0], rti=Rti(qp="nonesuch"))
    text = str(e.value)
    for part in ("horizon: 0.25 s is not a multiple of the sampling T/N = 0.1 s", "plant: its x_names differ",
                 "x0: 1 values for the 3 states", "Rti qp: 'nonesuch'"):
        assert part in text
    free = ocp.Problem(cart(), controls=["cart"], horizon=ocp.FreeTime(1.0)).minimize(ocp.FinalTime())
    with pytest.raises(ocp.ProblemError, match="free horizon"):
        mpc(free, 1.0, method=ocp.DirectCollocation(N=4, degree=2))


def test_a_window_runs_at_the_drives_phase():
    """With the forearm flapping by a prescribed 0.5 Hz sine and the upper arm controlled, each
    window starts at the model's time k h (the NLP's time offset): the plant (the model
    itself, integrated by IDAS at its own time) lands where each step predicted, to the
    collocation's error; a window a whole period on is the same NLP as the first."""
    flap = arm(drives={"fore": ph.Velocity(profiles.sine(1.0, 0.5))})
    p = ocp.Problem(flap, controls=["upper"], horizon=1.0).bounds("upper", q=(-1.5, 1.5))
    p.minimize(ocp.Custom(lambda s: 100 * (s.q("testbed.rz") - 0.1) ** 2 + s.q("upper") ** 2, "track"),
               0.01 * ocp.Smoothness())
    tr = p.transcribe(ocp.DirectCollocation(N=20, degree=3))
    loop = mpc(tr, 1.5)
    miss = np.abs(loop.x[1:, tr.xc] - loop.predicted).max()
    assert loop.qp_success.all() and miss < 1e-6, miss
    sol = tr.solve()
    again = tr.rebound(time_offset=2.0).solve(sol)     # the sine's period later
    half = tr.rebound(time_offset=1.0).solve(sol)
    assert np.abs(again.w - sol.w).max() < 1e-6 * np.abs(sol.w).max() < np.abs(half.w - sol.w).max()


# -- the shrinking horizon -------------------------------------------------------------------
def test_a_pinned_tail_of_the_optimum_is_the_optimum():
    """Bellman's principle: the tail of an optimal motion is optimal for the tail problem. The
    optimum re-solved with its intervals before k fixed and its own state at grid point k as
    the start (ocp.mpc.pinned) returns the same variables (IPOPT's tolerance, scaled) for
    every k, without the elapsed rows' dynamics being imposed again."""
    tr = turn().transcribe(ocp.DirectCollocation(N=10, degree=3))
    sol = tr.solve(guess())
    for k in (1, 5, 9):
        x = np.zeros(len(tr.system.x_names))
        x[tr.xc] = sol.w[tr.layout.X[k]]
        again = pinned(tr, k, sol.w / tr.scale, x).solve(sol)
        assert again.stats.success
        assert np.abs((again.w - sol.w) / tr.scale).max() < 1e-6, k


def test_shrinking_horizon_on_the_model_itself_replays_the_plan():
    """On the model itself (integrated by IDAS, not collocated) every re-plan starts where the
    last plan predicted, up to the collocation's error (~1e-6), so the closed loop applies the
    plan's controls again (to 1e-3 of their largest) and ends on the target yaw to the open
    loop's own collocation error (1e-5 rad at N = 10). Not in the last interval: the yaw is a
    geometric phase of the shape's loop, quadratic in a small loop's size, so the last
    interval, which must also close the shape, corrects a yaw error e by a loop ~sqrt(e):
    its controls change by ~3 % of their largest for e ~ 1e-6."""
    tr = turn().transcribe(ocp.DirectCollocation(N=10, degree=3))
    i = tr.system.x_names.index("q:testbed.rz")
    loop = shrinking(tr, guess=guess())
    plan = loop.first
    sim = ph.simulate(tr.system, 2.0, dt=0.05, inputs=plan.acceleration_inputs(), rtol=1e-10, progress=False)
    open_miss, closed_miss = abs(np.asarray(sim["x"])[-1, i] - 0.05), abs(loop.x[-1, i] - 0.05)
    U0 = np.stack([plan.w[tr.layout.Uc[k]] for k in range(10)])
    change = np.abs(loop.u - U0)[:-1].max() / np.abs(U0).max()
    print(f"yaw miss open {open_miss:.2e}, closed {closed_miss:.2e} rad; control change {change:.1e}")
    assert loop.qp_success.all() and change < 1e-3
    assert open_miss < 1e-5 and closed_miss < 1e-5
    assert np.abs(loop.x[1:, tr.xc] - loop.predicted).max() < 1e-5   # each sample lands where planned


def test_shrinking_horizon_by_real_time_iteration_replays_the_plan_on_the_model():
    """Re-planned by one RTI step per sample (proxqp, projected Hessian) instead of IPOPT,
    the shrinking horizon on the model itself starts every step where the last plan
    predicted (to the collocation's error), so each step is nearly zero and the loop ends
    on the target yaw to the open loop's collocation error (1e-5 rad at N = 10)."""
    tr = turn().transcribe(ocp.DirectCollocation(N=10, degree=3))
    i = tr.system.x_names.index("q:testbed.rz")
    loop = shrinking(tr, guess=guess(), rti=Rti("proxqp", "project"))
    U0 = np.stack([loop.first.w[tr.layout.Uc[k]] for k in range(10)])
    assert loop.qp_success.all() and abs(loop.x[-1, i] - 0.05) < 1e-5
    assert np.abs(loop.u - U0)[:-1].max() < 1e-3 * np.abs(U0).max()
    assert "real-time iteration (proxqp, project Hessian)" in loop.result.meta["method"]


def test_shrinking_refuses_by_name():
    free = ocp.Problem(cart(), controls=["cart"], horizon=ocp.FreeTime(1.0)).minimize(ocp.FinalTime())
    with pytest.raises(ocp.ProblemError, match="free horizon"):
        shrinking(free, method=ocp.DirectCollocation(N=4, degree=2))
    tr = lq_problem().transcribe(ocp.DirectCollocation(N=10, degree=3))
    with pytest.raises(ocp.ProblemError) as e:
        shrinking(tr, plant=cart(free=("x",)), x0=[0.0], rti=Rti(hessian="newton"))
    for part in ("plant: its x_names differ", "x0: 1 values for the 3 states", "Rti hessian: one of 'project'"):
        assert part in str(e.value)
    with pytest.raises(ocp.ProblemError, match="pinned k: an interval 0..9"):
        pinned(tr, 10, tr.lbx, np.zeros(3))


# -- the convex Hessian of a step -------------------------------------------------------------
def test_convexify_is_the_nearest_psd_matrix_block_by_block():
    """Each block (connected component) of a symmetric matrix is projected on its own: a
    2x2 block [[1, 3], [3, 1]] (eigenvalues 4 and -2 along (1, 1) and (1, -1)) becomes
    2 [[1, 1], [1, 1]] (the -2 dropped) or [[3, 1], [1, 3]] (mirrored to 2); a PD block
    is returned exactly; an indefinite random block goes to its Frobenius-nearest PSD
    matrix (Higham 1988: the distance is the norm of the negative eigenvalues, and every
    other PSD matrix is farther); the zeros between blocks stay zero."""
    from phocp.ocp.mpc import blocks, convexify
    rng = np.random.default_rng(3)
    G = rng.normal(size=(4, 4))
    pd = G @ G.T + 0.1 * np.eye(4)
    S = rng.normal(size=(3, 3))
    ind = S + S.T
    H = np.zeros((9, 9))
    H[:2, :2] = [[1.0, 3.0], [3.0, 1.0]]
    H[2:6, 2:6], H[6:, 6:] = pd, ind
    perm = rng.permutation(9)                       # blocks found by the sparsity, not by position
    Hp, back = H[np.ix_(perm, perm)], np.argsort(perm)
    assert sorted(map(len, blocks(Hp))) == [2, 3, 4]
    P, M = convexify(Hp, "project")[np.ix_(back, back)], convexify(Hp, "mirror")[np.ix_(back, back)]
    assert np.allclose(P[:2, :2], [[2.0, 2.0], [2.0, 2.0]], atol=1e-14)
    assert np.allclose(M[:2, :2], [[3.0, 1.0], [1.0, 3.0]], atol=1e-14)
    assert np.array_equal(P[2:6, 2:6], pd) and np.array_equal(M[2:6, 2:6], pd)
    assert np.count_nonzero(P[np.ix_(range(2), range(2, 9))]) == 0 and np.count_nonzero(P[2:6, 6:]) == 0
    lam = np.linalg.eigvalsh(ind)
    assert lam.min() < 0 < lam.max()
    Pi = P[6:, 6:]
    assert np.linalg.eigvalsh(Pi).min() > -1e-14 and np.linalg.eigvalsh(M[6:, 6:]).min() > 0
    d = np.linalg.norm(ind - Pi)
    assert np.isclose(d, np.linalg.norm(lam[lam < 0]), rtol=1e-13)
    for _ in range(20):
        Y = rng.normal(size=(3, 3))
        assert np.linalg.norm(ind - (Pi + 1e-2 * Y @ Y.T)) > d


@pytest.fixture(scope="module")
def bat10():
    """bat_turn's NLP at N = 10 (1237 variables) and its optimum from the hand profiles."""
    return _bat_turn(10)


def _bat_turn(N):
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "problems"))
    import _bat
    import bat_turn
    _, problem = bat_turn.build()
    tr = problem.transcribe(ocp.DirectCollocation(N=N, degree=3, scheme="legendre"), bat_turn.SOLVER)
    return tr, tr.solve(_bat.hand_guess())


def _dense(M) -> np.ndarray:
    return np.array(ca.DM(M).full())


def test_the_projected_hessian_of_bat_turn_is_psd_and_exact_where_the_exact_one_is(bat10):
    """At bat_turn's optimum (N = 10) the Hessian of the Lagrangian is indefinite (the
    dynamics' curvature times their multipliers); projected per collocation point it is
    PSD, and it is the exact one plus a PSD matrix (eigenvalues only raised). On the
    double integrator with a quadratic cost (linear dynamics: no constraint curvature, a
    convex objective) the projected Hessian is the exact one, entry for entry."""
    from phocp.ocp.mpc import RtiQp
    tr, sol = bat10
    w = sol.w / tr.scale
    H = {}
    for how in ("exact", "project"):
        q = RtiQp(tr, Rti("qrqp", how))
        q.prepare(w, sol.lam_g)
        H[how] = _dense(q.point[3])
    exact = _dense(ca.triu2symm(tr.functions["derivatives"]["hess_lag"](w, [0.0], 1.0, sol.lam_g)))
    assert np.array_equal(H["exact"], exact)
    scale = np.abs(exact).max()
    assert np.linalg.eigvalsh(exact).min() < -0.1 * scale
    assert np.linalg.eigvalsh(H["project"]).min() > -1e-13 * scale
    assert np.linalg.eigvalsh(H["project"] - exact).min() > -1e-13 * scale
    lq = lq_problem().transcribe(ocp.DirectCollocation(N=5, degree=3))
    sol = lq.solve()
    for how in ("exact", "project", "mirror"):
        q = RtiQp(lq, Rti("qrqp", how))
        q.prepare(sol.w / lq.scale, sol.lam_g)
        H[how] = _dense(q.point[3])
    assert np.abs(H["exact"]).max() > 0
    assert np.array_equal(H["project"], H["exact"]) and np.array_equal(H["mirror"], H["exact"])


def test_rti_with_the_projected_hessian_converges_to_the_moved_optimum():
    """SQP with a convexified Hessian keeps the KKT point as its fixed point: on the arm's
    tracking window, from the optimum with the start moved by 1e-2 (scaled), repeated RTI
    steps at that fixed state (proxqp, projected Hessian) reach IPOPT's optimum of the moved
    window to within IPOPT's tolerance (1e-8, scaled) in a few steps (the objective's own
    curvature dominates; the exact Hessian is slightly indefinite here)."""
    from phocp.ocp.mpc import RtiQp
    tr = track(arm()).transcribe(ocp.DirectCollocation(N=10, degree=3))
    sol = tr.solve()
    s = tr.layout.X[0]
    x = np.zeros(len(tr.system.x_names))
    x[tr.xc] = sol.w[s] + 1e-2 * tr.scale[s]
    target = tr.rebound(start=x).solve(sol).w / tr.scale
    lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
    lbx[s] = ubx[s] = x[tr.xc] / tr.scale[s]
    q = RtiQp(tr, Rti("proxqp", "project"))
    w, lam_g, lam_x, dist = sol.w / tr.scale, sol.lam_g, sol.lam_x, []
    for _ in range(5):
        q.prepare(w, lam_g)
        w, lam_g, lam_x, stats = q.feedback(lbx, ubx, lam_x)
        assert stats["success"]
        dist.append(np.abs(w - target).max())
    print("distance to the moved optimum:", " ".join(f"{d:.1e}" for d in dist))
    assert dist[0] > 1e-5 and dist[-1] < 1e-8


def test_the_optimum_of_bat_turn_is_a_fixed_point_of_the_projected_step(bat10):
    """At bat_turn's optimum (its own start) the convex QP of the projected Hessian
    returns no step: the KKT point is the iteration's fixed point, to the QP's tolerance
    (IPOPT on the QP, tol 1e-10), though the Hessian differs from the exact one there.
    The optimum itself is IPOPT's to a KKT residual of 1e-8, which a step with the
    projected curvature (its smallest on the active constraints' null space 6.5e-3,
    benchmarks/mpc.py) turns into at most ~1.5e-6."""
    from phocp.ocp.mpc import RtiQp
    tr, sol = bat10
    q = RtiQp(tr, Rti("nlpsol", "project"))
    w = sol.w / tr.scale
    q.prepare(w, sol.lam_g)
    w2, lam_g, _, stats = q.feedback(tr.lbx, tr.ubx, sol.lam_x)
    print(f"step at the optimum {np.abs(w2 - w).max():.1e} (scaled)")
    assert stats["success"] and np.abs(w2 - w).max() < 1.5e-6
