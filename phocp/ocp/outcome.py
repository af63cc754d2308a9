"""What every optimal-control problem script records and plots of its optimum.

    sol = problem.solve(method, guess=...)
    m, ver = ocp.outcome(sol, axis="roll")   # the summary keys of issue 5, verification included
    viz.time_plots(ver.result.t, [("effort [N m]", {j: ocp.by_interval(sol, ver.result, ver.result.effort(j))})])
"""
from __future__ import annotations

import numpy as np

from ..results.result import Result
from .solution import Solution, Verification, turn

__all__ = ["outcome", "by_interval"]


def outcome(sol: Solution, axis: str = "yaw") -> tuple[dict, Verification]:
    """The summary keys every problem records (``ipopt_status``, ``ipopt_iterations``,
    ``solve_time_s``, ``build_time_s``, ``objective`` and ``objective_terms`` (each term's
    label, weight, value and share), ``achieved`` (the parent's turn about
    ``axis``, deg, collocated) and ``achieved_verified_deg`` (re-simulated),
    ``verify_max_abs``, ``verify_worst``, ``intervals``, ``degree``), and the verification."""
    v = sol.verify()
    m = sol.transcription.method
    return {"ipopt_status": sol.stats.status, "ipopt_iterations": sol.stats.iterations,
            "solve_time_s": sol.stats.solve_time_s, "build_time_s": sol.stats.build_time_s,
            "objective": sol.objective, "objective_terms": sol.result.meta["objective_terms"],
            "achieved": float(np.degrees(turn(sol.result, axis))),
            "achieved_verified_deg": float(np.degrees(turn(v.result, axis))),
            "verify_max_abs": v.max_abs, "verify_worst": list(v.worst),
            "intervals": m.N, "degree": m.degree}, v


def by_interval(sol: Solution, result: Result, values) -> np.ndarray:
    """``values`` sampled on ``result.t`` (the verification's samples), NaN at the grid
    points between intervals, so that a plot draws one piece per interval. Collocation puts
    no continuity on the accelerations across intervals (the polynomials of the controls
    are the intervals' own), so efforts and powers may jump there; a line drawn through
    the jump would show a motion that is not the optimum's."""
    out = np.array(values, dtype=float, copy=True)
    h = sol.horizon / sol.transcription.method.N
    k = result.t / h
    inner = (np.abs(k - np.round(k)) < 1e-9) & (k > 0.5) & (k < sol.transcription.method.N - 0.5)
    out[inner] = np.nan
    return out
