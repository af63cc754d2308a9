"""The stage-wise form of a real-time iteration's QP (phocp.ocp.stagewise, hpipm): the same
step and multipliers as the QP itself solved by IPOPT, on windows that need
each of its transformations (condensed roots, a periodicity and a mean accumulated, the
jerk's jump carried, a free horizon carried)."""
import casadi as ca
import numpy as np
import pytest

from phocp import ocp
from phocp.ocp.mpc import Rti, RtiQp, pinned
from test_ocp_mpc import arm, guess


def window(kind):
    if kind == "free time":
        p = ocp.Problem(arm(), controls=["upper", "fore"], horizon=ocp.FreeTime(2.0, 0.5, 5.0))
        p.bounds("upper", q=(-1.5, 1.5)).bounds("fore", q=(-2.0, 2.0)).periodic().final(yaw=0.05)
        return p.minimize(ocp.FinalTime(), 0.01 * ocp.Smoothness())
    p = ocp.Problem(arm(), controls=["upper", "fore"], horizon=2.0)
    p.bounds("upper", q=(-1.5, 1.5)).bounds("fore", q=(-2.0, 2.0)).periodic().final(yaw=0.05)
    p.mean(lambda s: s.q("upper"), lower=0.2, label="mean elbow")
    return p.minimize(ocp.Smoothness(), 1e-3 * ocp.Smoothness(order=3))


@pytest.mark.parametrize("kind, elapsed", [("periodic, mean, jerk", 0), ("periodic, mean, jerk", 2), ("free time", 0)])
def test_the_stage_wise_qp_is_the_qp(kind, elapsed):
    """From the optimum with its start (or, ``elapsed`` intervals in, the state where a
    shrinking horizon pins it: ocp.pinned) moved by 1e-2 (scaled), one step: hpipm on the
    stage-wise QP and IPOPT on the QP as it is (tol 1e-10) give the same step and the same
    multipliers of every row (a collocation row's from the stationarity of the roots it
    eliminated, a continuity row's with its gap's sign turned, an accumulated row's at its
    last stage) and of every bound, to 5e-7 of their size (measured: at most 1e-7; hpipm
    stops at residuals of 1e-8, which the QP's conditioning turns into that)."""
    tr = window(kind).transcribe(ocp.DirectCollocation(N=6, degree=3))
    sol = tr.solve(guess())
    assert sol.stats.success
    w = sol.w / tr.scale
    x = np.zeros(len(tr.system.x_names))
    x[tr.xc] = (w[tr.layout.X[elapsed]] + 1e-2) * tr.scale[tr.layout.X[elapsed]]
    moved = pinned(tr, elapsed, w, x) if elapsed else tr.rebound(start=x)
    out = {}
    for qp in ("nlpsol", "hpipm"):
        q = RtiQp(tr, Rti(qp, "project"))
        q.prepare(w, sol.lam_g)
        out[qp] = q.feedback(moved.lbx, moved.ubx, sol.lam_x, moved.lbg, moved.ubg)
        assert out[qp][3]["success"], (qp, out[qp][3])
    st = q.solver.last
    assert q.solver.forms[(elapsed, True)] is st       # the remaining stages' own form, its start fixed
    print(kind, "stage states", st.nx, "controls", st.nu, "rows", st.ng)
    for i, what in enumerate(("step", "lam_g", "lam_x")):
        ref, got = out["nlpsol"][i], out["hpipm"][i]
        size = np.abs(ref - (sol.w / tr.scale if i == 0 else 0)).max()
        assert size > 1e-4, what
        print(what, f"{np.abs(got - ref).max():.1e} of {max(size, np.abs(ref).max()):.1e}")
        assert np.abs(got - ref).max() < 5e-7 * max(size, np.abs(ref).max()), (what, np.abs(got - ref).max(), size)


def test_hpipm_refuses_radau_by_name():
    """Radau's last root is the next grid state: no gap row to make a stage of; refused."""
    tr = window("free time").transcribe(ocp.DirectCollocation(N=4, degree=3, scheme="radau"))
    with pytest.raises(ocp.ProblemError, match="Rti qp 'hpipm': .*Legendre"):
        RtiQp(tr, Rti("hpipm"))


@pytest.mark.parametrize("kind", ["periodic, mean, jerk", "free time"])
def test_the_stage_wise_nlp_has_the_nlps_optimum(kind):
    """The NLP itself made stage-wise (StageNlp: the roots' unknowns controls of their
    stage): the original optimum, lifted, satisfies every new row to round-off and has the
    same objective; it is a KKT point there (IPOPT started on it stays, to 1e-6), and fatrop
    (the stages given), started 1e-3 off it (scaled, the free variables), returns to it (to
    1e-5 in the variables: its tolerance). A local check: from the cold guess the solvers'
    paths decide which local optimum they find (IPOPT's cold stage-wise minimum-time loop
    measured 4.6e-5 above; fatrop found this one), and those paths are not the same on
    every machine."""
    from phocp.ocp.stagewise import StageNlp
    tr = window(kind).transcribe(ocp.DirectCollocation(N=6, degree=3))
    sol = tr.solve(guess())
    st = StageNlp(tr)
    w = sol.w / tr.scale
    y = st.lift(w)
    W, P = ca.MX.sym("w", st.nlp.n_w), ca.MX.sym("p", st.nlp.n_p)
    f, g = ca.Function("fg", [W, P], list(st.nlp.expressions(W, P)))(y, [0.0])
    g = np.array(g).ravel()
    assert np.abs(np.maximum(st.lbg - g, 0) + np.maximum(g - st.ubg, 0)).max() < 1e-9
    nlp = tr.functions["nlp_p"]
    assert float(f) == pytest.approx(float(ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]])(w, [0.0])), rel=1e-12)
    free = tr.lbx != tr.ubx
    off = st.lift(w + 1e-3 * free * np.random.default_rng(4).normal(size=w.size))
    for name, y0, tol in (("ipopt", y, 1e-6), ("fatrop", off, 1e-5)):
        S = st.solver(name, {"print_time": False, "fatrop": {"print_level": 0}} if name == "fatrop"
                      else {"ipopt.print_level": 0, "print_time": False})
        r = S(x0=y0, lbx=st.lbx, ubx=st.ubx, lbg=st.lbg, ubg=st.ubg, p=[0.0])
        assert S.stats()["success"], name
        assert np.abs(st.unlift(np.array(r["x"]).ravel()) - w).max() < tol, name


def test_the_committed_benchmark_is_what_the_code_gives():
    """results/benchmarks/stagewise.json's N = 10 row, re-run with fewer steps (its times are
    the machine's and not compared): the same stages, every QP solved, the same first step
    (its distance to IPOPT's moved optimum, to 1e-5: the solvers' tolerances), and IPOPT on
    the stage-wise NLP back at the original's optimum from the cold guess."""
    import json
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "benchmarks"))
    import stagewise as bench
    saved = next(r for r in json.loads((root / "results" / "benchmarks" / "stagewise.json").read_text())["bat"]
                 if r["N"] == 10)
    row = bench.bat_row(10, saved["start_moved_by"], steps=2, repeats=1, fatrop_iterations=3)
    assert row["stages"] == saved["stages"] and row["qp_success"] == "2/2"
    assert row["distance_to_ipopt"][0] == pytest.approx(saved["distance_to_ipopt"][0], rel=1e-5)
    nlp = row["stagewise_nlp"]["ipopt"]
    assert nlp["success"] and nlp["objective_over_original"] == pytest.approx(1.0, abs=1e-8)
