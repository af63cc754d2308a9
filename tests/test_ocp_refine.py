"""An optimum moved onto a finer grid (phocp.ocp.refine): onto its own grid it is itself;
onto a grid twice as fine its states, controls and multipliers are the fine optimum's to
the coarse grid's error, and IPOPT starts from there."""
import numpy as np
import pytest

from phocp import ocp
from phocp.ocp.collocation import lagrange_basis
from phocp.ocp.refine import refine

from test_ocp import GUESS, turn_problem


def _rows(tr):
    """``{group: its constraint rows}`` of a transcription."""
    out: dict = {}
    for name, start, stop in tr.groups:
        out.setdefault(name, []).extend(range(start, stop))
    return {k: np.array(v) for k, v in out.items()}


def test_refined_onto_its_own_grid_is_the_optimum_itself():
    """Slacks, a rate limit, Radau's shared end states: every index of both layouts."""
    p = turn_problem(objective=[ocp.PositiveWork(), 1e-3 * ocp.Smoothness()]).bounds("upper", qdot=(-1.0, 1.0))
    sol = p.solve(ocp.DirectCollocation(N=8, degree=3, scheme="radau"), guess=GUESS)
    ws = refine(sol, sol.transcription)
    # the algebraic unknowns are solved afresh: the same to the solve's tolerance
    assert np.allclose(ws.w, sol.w, rtol=0.0, atol=1e-8 * np.abs(sol.w).max())
    np.testing.assert_allclose(ws.lam_g, sol.lam_g, rtol=1e-12, atol=1e-12 * np.abs(sol.lam_g).max())
    np.testing.assert_allclose(ws.lam_x, sol.lam_x, rtol=1e-12, atol=1e-12 * np.abs(sol.lam_x).max())


@pytest.mark.parametrize("scheme", ["legendre", "radau"])
def test_refined_optimum_is_the_coarse_polynomials_and_starts_the_finer_grid(scheme):
    """N = 10 moved onto N = 20 of a problem with slacks (positive work, smoothed enough to
    have one optimum on both grids; its objective's scale halves from one grid to the
    other). The fine polynomials are the coarse ones: read back at the coarse roots they
    give the coarse optimum's states and controls to round-off. Every group of multipliers
    is within 5 % of the fine optimum's (measured 0.3 to 4 %; one weighted by the wrong
    interval length, or not converted between the objectives' scales, is off by 50 to
    100 %), the slacks' within 25 % (19 %: where the power changes sign inside an interval
    the linear interpolation blurs the switch), and IPOPT needs fewer iterations than from
    the simulated guess (7 against 27 with Legendre, 13 against 20 with Radau)."""
    p = turn_problem(objective=[ocp.PositiveWork(), 1e-2 * ocp.Smoothness()])
    coarse = p.solve(ocp.DirectCollocation(N=10, degree=3, scheme=scheme), guess=GUESS)
    tr = p.transcribe(ocp.DirectCollocation(N=20, degree=3, scheme=scheme))
    ws = refine(coarse, tr)
    Lc, Lf, tab = coarse.transcription.layout, tr.layout, tr.method.tableau
    for j, tau in enumerate(tab.roots):   # coarse root j lies in fine interval 2k or 2k + 1
        half = min(int(2 * tau), 1)          # (Radau's last root ends the second)
        s, k = 2 * tau - half, 2 * np.arange(10) + half
        states = np.concatenate([ws.w[Lf.X[k]][:, None], ws.w[Lf.Xc[k]]], axis=1)
        np.testing.assert_allclose(np.einsum("r,krn->kn", lagrange_basis(tab.tau, s)[:, 0], states),
                                   coarse.w[Lc.Xc[:, j]], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.einsum("r,krn->kn", lagrange_basis(tab.roots, s)[:, 0], ws.w[Lf.Uc[k]]),
                                   coarse.w[Lc.Uc[:, j]], rtol=1e-12, atol=1e-12)
    warm, cold = tr.solve(ws), tr.solve(GUESS)
    assert np.isclose(warm.objective, cold.objective, rtol=1e-7)
    assert warm.stats.iterations < cold.stats.iterations
    for name, rows in _rows(tr).items():
        bound = 0.25 if name == "positive power slack" else 0.05
        assert np.linalg.norm(ws.lam_g[rows] - cold.lam_g[rows]) < bound * np.linalg.norm(cold.lam_g[rows]), name


def test_refine_refuses_another_degree_or_model():
    p = turn_problem()
    sol = p.solve(ocp.DirectCollocation(N=6, degree=2), guess=GUESS)
    with pytest.raises(ValueError, match="same degree and scheme"):
        refine(sol, p.transcribe(ocp.DirectCollocation(N=12, degree=3)))
    with pytest.raises(ValueError, match="different models"):
        refine(sol, turn_problem().transcribe(ocp.DirectCollocation(N=12, degree=2)))
