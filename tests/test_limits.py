"""Joint limits of ``model.limits`` (:class:`phocp.urdf.JointLimits`) beyond the optimiser:
a simulation reports every crossing (first time, value, limit, samples outside) in its meta
and summary and warns once; an ``ocp.Problem`` states them as bounds by default, intersected
with the user's own, and not with ``limits=False``."""
import math
import warnings

import numpy as np
import pytest

import phocp as ph
from phocp import inertia, ocp, profiles
from phocp.outputs.urdf import JointLimits


ROD = inertia.shift(inertia.rod(0.1, 0.2, "x"), (0.1, 0, 0))   # 0.1 kg, 0.2 m, from its joint


def flapper(limits: JointLimits) -> ph.Model:
    """A bolted-down base with one arm whose angle is prescribed, 0.5 sin(2 pi t) rad."""
    m = ph.Model("flapper", gravity=0.0)
    m.parent("base", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    m.child("arm", "base", ph.Revolute((0, 0, 1)), ROD,
            drive=ph.Velocity(profiles.sine(0.5, 1.0, quantity="angle")))
    m.limits = {"arm": limits}
    return m


def test_a_run_across_a_limit_reports_each_crossing(tmp_path):
    """q = 0.5 sin(2 pi t) passes +0.3 at asin(0.3 / 0.5) / (2 pi) and -0.3 half a period
    later; qdot = pi cos(2 pi t) starts beyond 2 and passes -2 at acos(-2 / pi) / (2 pi); the
    effort I qddot = -E sin(2 pi t) passes -0.02 at asin(0.02 / E) / (2 pi): each is reported
    at its first sample outside (within one sample spacing of the analytic time), with the
    value there, the limit and the count of samples outside; one warning lists them all."""
    dt = 0.01
    with pytest.warns(ph.LimitWarning, match="arm") as caught:
        res = ph.simulate(flapper(JointLimits(-0.3, 0.3, velocity=2.0, effort=0.02)), 1.0, dt=dt)
    (warned,) = [w for w in caught if issubclass(w.category, ph.LimitWarning)]
    E = ROD[2, 2] * 0.5 * (2 * np.pi) ** 2   # I_zz about the joint times the peak acceleration
    t_up, t_down = math.asin(0.3 / 0.5) / (2 * math.pi), math.acos(-2 / np.pi) / (2 * np.pi)
    t_effort = math.asin(0.02 / E) / (2 * math.pi)
    w = 2 * np.pi * res.t
    q, qdot, effort = 0.5 * np.sin(w), np.pi * np.cos(w), -E * np.sin(w)
    expected = {("q", 0.3): (t_up, q > 0.3), ("q", -0.3): (0.5 + t_up, q < -0.3),
                ("qdot", 2.0): (0.0, qdot > 2.0), ("qdot", -2.0): (t_down, qdot < -2.0),
                ("effort", 0.02): (0.5 + t_effort, effort > 0.02), ("effort", -0.02): (t_effort, effort < -0.02)}
    analytic = {"q": q, "qdot": qdot, "effort": effort}
    got = res.meta["limit_crossings"]
    assert sorted((c["quantity"], c["limit"]) for c in got) == sorted(expected)
    assert [c["time_s"] for c in got] == sorted(c["time_s"] for c in got)   # in order of time
    for c in got:
        t_cross, outside = expected[c["quantity"], c["limit"]]
        assert c["joint"] == "arm"
        assert t_cross <= c["time_s"] < t_cross + dt + 1e-12, c
        k = int(np.argmin(np.abs(res.t - c["time_s"])))
        assert c["value"] == pytest.approx(res[f"{c['quantity']}/arm"][k], abs=1e-12)
        assert c["value"] == pytest.approx(analytic[c["quantity"]][k], abs=1e-6)
        assert c["samples"] == int(outside.sum()) > 0
        assert f"{c['quantity']} passes its limit {c['limit']:g} at t = {c['time_s']:g} s" in str(warned.message)
    back = ph.load_result(res.save(tmp_path / "run"))
    assert back.meta["limit_crossings"] == got
    for text in (res.summary(), back.summary()):
        lines = [line for line in text.splitlines() if "limit" in line and "arm" in line]
        assert len(lines) == len(got), text


def test_a_run_inside_its_limits_reports_nothing():
    m = flapper(JointLimits(-0.6, 0.6, velocity=4.0, effort=1e3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = ph.simulate(m, 1.0, dt=0.01)
    assert res.meta["limit_crossings"] == []
    assert "limit" not in res.summary()


def test_a_limited_joint_that_is_no_one_dof_joint_is_refused_before_the_run():
    m = flapper(JointLimits(-0.3, 0.3))
    m.limits["elbow"] = JointLimits(-1.0, 1.0)
    m.limits["base"] = JointLimits(-1.0, 1.0)
    with pytest.raises(ph.ModelError, match="elbow") as err:
        ph.simulate(m, 0.1)
    assert any(p.startswith("limits of 'base': only one-DOF joints") for p in err.value.problems), \
        err.value.problems


# ---------------------------------------------------------------------------------------
# optimal control: the limits are bounds by default
# ---------------------------------------------------------------------------------------
def arm(limits: dict) -> ph.Model:
    """A base on a yaw turntable with one passive arm (the control), and a prescribed one."""
    m = ph.Model("m", gravity=0.0)
    m.parent("base", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=("rz",))
    rod = inertia.shift(inertia.rod(0.1, 0.2, "x"), (0.1, 0, 0))
    m.child("arm", "base", ph.Revolute((0, 0, 1)), rod)
    m.child("flap", "base", ph.Revolute((1, 0, 0)), rod,
            drive=ph.Velocity(profiles.sine(0.2, 1.0, quantity="angle")))
    m.limits = limits
    return m


LIMITS = {"arm": JointLimits(-0.3, 0.3, velocity=2.0, effort=1.5), "flap": JointLimits(-0.5, 0.5, effort=4.0)}


def test_problem_states_the_models_limits_by_default():
    """The control's range and rate as bounds, every effort limit as a path constraint; the
    prescribed joint's range is left to its profile. ``limits=False``: none of them."""
    st = ocp.Problem(arm(LIMITS), ["arm"], 1.0).statement()
    assert [(b.name, b.q, b.qdot) for b in st.bounds] == [("arm", (-0.3, 0.3), (-2.0, 2.0))]
    assert {p.label: (p.lower, p.upper) for p in st.paths} == \
        {"effort limit arm": (-1.5, 1.5), "effort limit flap": (-4.0, 4.0)}
    off = ocp.Problem(arm(LIMITS), ["arm"], 1.0, limits=False).statement()
    assert off.bounds == () and off.paths == ()


def test_a_prescribed_joint_handed_to_the_optimiser_gets_its_range():
    """Its profile is replaced by the optimiser's motion, so the limits bound it."""
    st = ocp.Problem(arm(LIMITS), ["arm", "flap"], 1.0).statement()
    assert [(b.name, b.q, b.qdot) for b in st.bounds] == [("arm", (-0.3, 0.3), (-2.0, 2.0)),
                                                          ("flap", (-0.5, 0.5), None)]


def test_apply_limits_after_the_default_adds_nothing_twice():
    st = ph.urdf.apply_limits(ocp.Problem(arm(LIMITS), ["arm"], 1.0)).statement()
    assert len(st.bounds) == 1 and len(st.paths) == 2
    st = ph.urdf.apply_limits(ocp.Problem(arm(LIMITS), ["arm"], 1.0, limits=False), ["arm"]).statement()
    assert [b.name for b in st.bounds] == ["arm"] and [p.label for p in st.paths] == ["effort limit arm"]


def q_bounds(tr, joint: str) -> tuple:
    """The lower and upper bounds of ``joint``'s angle on every NLP state but the start (none
    when the angle is no NLP state: unbounded and unused, it is integrated afterwards)."""
    where = np.flatnonzero(tr.xc == tr.system.x_names.index(f"q:{joint}"))
    if where.size == 0:
        return np.array([-np.inf]), np.array([np.inf])
    i, L = int(where[0]), tr.layout
    idx = np.concatenate([L.X[1:, i].ravel(), L.Xc[:, :, i].ravel()])
    return np.unique(tr.lbx[idx] * tr.scale[idx]), np.unique(tr.ubx[idx] * tr.scale[idx])


@pytest.mark.parametrize("limits, user, expected", [
    (True, None, (-0.3, 0.3)),
    (True, (-1.0, 0.2), (-0.3, 0.2)),     # the user's bounds narrow the limit ...
    (True, (-0.1, 1.0), (-0.1, 0.3)),     # ... and never widen it
    (False, None, (-np.inf, np.inf)),
    (False, (-1.0, 0.2), (-1.0, 0.2)),
], ids=["limit", "user-narrows-above", "user-narrows-below", "off", "off-user"])
def test_the_transcribed_angle_bounds_intersect_limit_and_user(limits, user, expected):
    p = ocp.Problem(arm(LIMITS), ["arm"], 1.0, limits=limits).minimize(ocp.Smoothness())
    if user is not None:
        p.bounds("arm", q=user)
    lo, hi = q_bounds(p.transcribe(ocp.DirectCollocation(N=2, degree=2)), "arm")
    np.testing.assert_allclose([lo, hi], [[expected[0]], [expected[1]]], rtol=1e-12)


def test_a_limit_that_excludes_the_start_says_where_it_came_from():
    limits = {"arm": JointLimits(0.1, 0.3)}
    with pytest.raises(ocp.ProblemError, match="model.limits") as err:
        ocp.Problem(arm(limits), ["arm"], 1.0).minimize(ocp.Smoothness()).transcribe()
    assert any("limits=False" in p and "excludes its start" in p for p in err.value.problems), err.value.problems


def test_limits_take_true_or_false():
    with pytest.raises(ocp.ProblemError, match="limits must be True or False, got"):
        ocp.Problem(arm(LIMITS), ["arm"], 1.0, limits=["arm"]).minimize(ocp.Smoothness()).transcribe()
