"""Bounds and targets of an optimal-control statement that no value can satisfy (lower above
upper, NaN, a lower bound of +inf, an upper of -inf, a target that is not finite) are refused
by ``transcribe`` with every other problem, before the NLP is built, each naming its term and
both numbers; -inf and +inf as "no bound on this side" pass."""
import casadi as ca
import numpy as np
import pytest

import phocp as ph
from phocp import inertia, ocp

INF, NAN = np.inf, np.nan


def arm() -> ph.Model:
    """A base on a yaw turntable with one passive arm: the smallest model a Problem takes."""
    m = ph.Model("m", gravity=0.0)
    m.parent("base", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=("rz",))
    m.child("arm", "base", ph.Revolute((0, 0, 1)), inertia.shift(inertia.rod(0.1, 0.2, "x"), (0.1, 0, 0)))
    return m


def problem(horizon=1.0) -> ocp.Problem:
    return ocp.Problem(arm(), ["arm"], horizon).minimize(ocp.Smoothness())


def effort(s):
    return s.effort("arm")


def effort_and_rate(s):
    return ca.vertcat(s.effort("arm"), s.qdot("arm"))


@pytest.fixture
def no_nlp(monkeypatch):
    """The NLP is never built: a refused statement stops before it, a good one stops here."""
    def assemble_nlp(*args):
        raise AssertionError("the statement reached the NLP's assembly")
    monkeypatch.setattr("phocp.ocp.transcription.assemble_nlp", assemble_nlp)


@pytest.mark.parametrize("state, words", [
    (lambda p: p.mean(effort, 2.0, 1.0, label="lift"), ["mean 'lift'", "2.0", "1.0", "above the upper"]),
    (lambda p: p.mean(effort, NAN, 1.0), ["mean 'mean[0]'", "nan", "1.0", "NaN"]),
    (lambda p: p.mean(effort, INF, INF, label="lift"), ["mean 'lift'", "inf", "lower bound of +inf"]),
    (lambda p: p.bounds("arm", q=(0.5, -0.5)), ["bounds 'arm' q", "0.5", "-0.5", "above the upper"]),
    (lambda p: p.bounds("arm", q=(NAN, 1.0)), ["bounds 'arm' q", "nan", "1.0", "NaN"]),
    (lambda p: p.bounds("arm", qdot=(1.0, -1.0)), ["bounds 'arm' qdot", "1.0", "-1.0", "above the upper"]),
    (lambda p: p.bounds("arm", qdot=(-1.0, -INF)), ["bounds 'arm' qdot", "-1.0", "-inf", "upper bound of -inf"]),
    (lambda p: p.bounds("arm", qddot=(3.0, -3.0)), ["bounds 'arm' qddot", "3.0", "-3.0", "above the upper"]),
    (lambda p: p.bounds("arm", qddot=(-3.0, NAN)), ["bounds 'arm' qddot", "-3.0", "nan", "NaN"]),
    (lambda p: p.path(effort, 1.0, 0.25, label="torque"), ["path 'torque'", "1.0", "0.25", "above the upper"]),
    (lambda p: p.path(effort, -INF, NAN), ["path 'path[0]'", "-inf", "nan", "NaN"]),
    (lambda p: p.path(effort_and_rate, [0.0, 2.0], [1.0, 1.0]),
     ["path 'path[0]'", "[0.0, 2.0]", "[1.0, 1.0]", "above the upper"]),
], ids=["mean", "mean-nan", "mean-inf-lower", "q", "q-nan", "qdot", "qdot-minus-inf-upper", "control-qddot",
        "control-qddot-nan", "path", "path-nan", "path-elementwise"])
def test_bounds_no_value_satisfies_are_refused_naming_the_term(state, words, no_nlp):
    p = problem()
    state(p)
    with pytest.raises(ocp.ProblemError) as err:
        p.transcribe()
    assert any(all(w in line for w in words) for line in err.value.problems), err.value.problems


@pytest.mark.parametrize("horizon, words", [
    (ocp.FreeTime(1.0, lower=2.0, upper=0.5), ["horizon FreeTime", "2.0", "0.5", "above the upper"]),
    (ocp.FreeTime(1.0, lower=0.1, upper=NAN), ["horizon FreeTime", "0.1", "nan", "NaN"]),
    (ocp.FreeTime(INF), ["FreeTime needs", "finite guess", "guess=inf"]),
], ids=["free-time", "free-time-nan", "free-time-infinite-guess"])
def test_free_horizon_bounds_are_refused_naming_both(horizon, words, no_nlp):
    with pytest.raises(ocp.ProblemError) as err:
        problem(horizon).transcribe()
    assert any(all(w in line for w in words) for line in err.value.problems), err.value.problems


@pytest.mark.parametrize("state, words", [
    (lambda p: p.final(yaw=NAN), ["final yaw", "nan", "finite"]),
    (lambda p: p.final(q={"arm": INF}), ["final q 'arm'", "inf", "finite"]),
    (lambda p: p.final(qdot={"arm": -INF}), ["final qdot 'arm'", "-inf", "finite"]),
    (lambda p: p.final(rotation=np.full((3, 3), NAN)), ["final(rotation=...)", "not a rotation"]),
    (lambda p: p.orbit(direction="x", speed=NAN), ["orbit speed", "nan", "finite"]),
], ids=["final-yaw-nan", "final-q-inf", "final-qdot-minus-inf", "final-rotation-nan", "orbit-speed-nan"])
def test_targets_that_are_not_finite_are_refused(state, words, no_nlp):
    p = problem()
    state(p)
    with pytest.raises(ocp.ProblemError) as err:
        p.transcribe()
    assert any(all(w in line for w in words) for line in err.value.problems), err.value.problems


def test_one_sided_infinite_bounds_mean_no_bound(no_nlp):
    p = problem(ocp.FreeTime(1.0, lower=0.1))   # upper = +inf
    p.bounds("arm", q=(-INF, 1.0), qdot=(-2.0, INF), qddot=(-INF, INF))
    p.path(effort, upper=0.5).path(effort_and_rate, [-INF, -1.0], [1.0, INF]).mean(effort, lower=-0.1)
    p.final(q={"arm": 0.2})
    with pytest.raises(AssertionError, match="reached the NLP's assembly"):
        p.transcribe()
