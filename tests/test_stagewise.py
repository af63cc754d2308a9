"""The stage-wise form of a real-time iteration's QP (phocp.ocp.stagewise, hpipm): the same
step and multipliers as the QP itself solved by IPOPT, on windows that need
each of its transformations (condensed roots, a periodicity and a mean accumulated, the
jerk's jump carried, a free horizon carried)."""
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
    if elapsed:
        assert sorted(q.solver.forms) == [0, elapsed]   # the remaining stages' own form
    st = q.solver
    print(kind, "stage states", st.nx, "controls", st.nu, "rows", st.ng)
    carried = len(tr.xc) + (tr.layout.T is not None) + (len(tr.xc) if kind == "free time" else 0)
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
