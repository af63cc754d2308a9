"""Each objective term's value and share (``result.meta["objective_terms"]``): the terms of
a solved problem sum to IPOPT's objective, and every kind of term is the NLP's own.

The values are the NLP's objective split by term (the same expressions at the same point,
see :func:`phocp.ocp.solution.objective_terms`), so their sum differs from IPOPT's ``f``
only by round-off: a few units of 1e-16 of each of the few hundred point values summed,
and of the scaling IPOPT sees. rtol 1e-9 leaves that room a millionfold, and is still ten
times tighter than IPOPT's tolerance (1e-8), which a term evaluated a different way (at
another point, without a quadrature weight, by another quadrature) would not meet."""
import casadi as ca
import numpy as np

import phocp as ph
from phocp import ocp
from phocp.ocp.solution import initial_guess, objective_terms
from test_ocp import GUESS, arm, turn_problem

RTOL = 1e-9


def test_a_solved_problem_reports_its_terms(tmp_path):
    """Two terms (an integral and the jerk's quadratic form): labels, weights, values that sum
    to IPOPT's objective, shares that sum to 1, in the summary and kept by save and load."""
    sol = turn_problem(objective=[ocp.EffortSquared(), 1e-3 * ocp.Smoothness(order=3)]).solve(
        ocp.DirectCollocation(N=6, degree=2), guess=GUESS)
    terms = sol.result.meta["objective_terms"]
    assert [t["term"] for t in terms] == ["EffortSquared", "0.001 x Smoothness(order=3)"]
    assert [t["weight"] for t in terms] == [1.0, 1e-3]
    values = np.array([t["value"] for t in terms])
    assert np.all(values > 0)
    assert np.isclose(values.sum(), sol.stats.objective, rtol=RTOL, atol=0)
    assert np.allclose([t["share"] for t in terms], values / values.sum(), rtol=1e-12)
    assert np.isclose(sum(t["share"] for t in terms), 1.0, rtol=1e-12)
    text = sol.result.summary()
    for t in terms:
        assert f"{t['term']}  " in text and f"{100 * t['share']:6.2f} %" in text
    back = ph.load_result(sol.result.save(tmp_path / "opt"))
    assert back.meta["objective_terms"] == terms and back.summary() == text


def _nlp_objective(tr, w):
    """The NLP's own ``f`` at the physical point ``w``, in the objective's units."""
    nlp = tr.functions["nlp"]
    return float(ca.Function("f", [nlp["x"]], [nlp["f"]])(w / tr.scale)) * tr.objective_scale


def test_every_kind_of_term_is_the_nlps_own():
    """At the (unsolved) initial guess of two transcriptions, every kind of term (positive
    work by slacks and smoothed, effort squared on one joint, a custom integral that is
    negative, the free horizon, the acceleration's integral) sums to the NLP's ``f``; the
    shares of terms of both signs are value / sum(|value|)."""
    fixed = turn_problem(objective=[ocp.PositiveWork(), ocp.PositiveWork(joints=("fore",), smoothing=0.01),
                                    2.0 * ocp.EffortSquared(joints=("upper",)),
                                    ocp.Custom(lambda s: -s.effort("fore") ** 2, "minus fore effort^2")])
    free = ocp.Problem(arm(), controls=["upper", "fore"], horizon=ocp.FreeTime(guess=2.0, lower=0.1, upper=10))
    free.periodic().final(yaw=0.05).minimize(ocp.FinalTime(), 1e-4 * ocp.Smoothness())
    labels = {"fixed": ["PositiveWork", "PositiveWork(joints=('fore',), smoothing=0.01)",
                        "2 x EffortSquared(joints=('upper',))", "minus fore effort^2"],
              "free": ["FinalTime", "0.0001 x Smoothness"]}
    for name, problem in (("fixed", fixed), ("free", free)):
        tr = problem.transcribe(ocp.DirectCollocation(N=4, degree=2))
        terms = objective_terms(tr, initial_guess(tr, GUESS)[0])
        assert [t["term"] for t in terms] == labels[name]
        values = np.array([t["value"] for t in terms])
        assert np.all(values != 0)
        assert np.isclose(values.sum(), _nlp_objective(tr, initial_guess(tr, GUESS)[0]), rtol=RTOL, atol=0)
        assert np.allclose([t["share"] for t in terms], values / np.abs(values).sum(), rtol=1e-12)
    assert values[0] == 2.0   # FinalTime: the horizon (the guess's)
