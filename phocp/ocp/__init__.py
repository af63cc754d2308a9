"""Optimal control on the model's own equations: direct collocation of the implicit DAE that
:func:`phocp.assemble` builds, solved with IPOPT through CasADi.

    import phocp as ph
    from phocp import ocp

    prob = ocp.Problem(model, controls=["shoulder_L.rz", "elbow_L", "wrist_L"], horizon=0.4)
    prob.bounds("elbow_L", q=(-0.6, 0.2)).periodic().final(yaw=np.radians(10))
    prob.minimize(ocp.PositiveWork(), 1e-9 * ocp.Smoothness())
    sol = prob.solve(ocp.DirectCollocation(N=40, degree=3, scheme="legendre"))
    sol.result                  # a phocp.Result, as simulate returns
    sol.stats                   # IPOPT's status, iterations, times
    sol.verify().max_abs        # re-simulated with phocp.simulate: the collocation error

Modules: :mod:`~phocp.ocp.problem` (the statement), :mod:`~phocp.ocp.handover` (joints to
the optimiser), :mod:`~phocp.ocp.context` (the statement read against the system, every
problem reported at once), :mod:`~phocp.ocp.signals` (quantities by name for path and final
conditions), :mod:`~phocp.ocp.collocation` (the polynomials), :mod:`~phocp.ocp.scaling`
(typical magnitudes from a probe), :mod:`~phocp.ocp.transcription` (the NLP),
:mod:`~phocp.ocp.nlp` (its exact derivatives from blocks), :mod:`~phocp.ocp.solution`
(results, guesses, verification), :mod:`~phocp.ocp.refine` (an optimum moved onto a finer
grid, primal and dual), :mod:`~phocp.ocp.mpc` (receding-horizon control by real-time
iteration on the same transcription), :mod:`~phocp.ocp.stagewise` (its QP, and the NLP
itself, made stage-wise for hpipm and fatrop), :mod:`~phocp.ocp.outcome` (the summary keys every problem
records, plots by interval).
"""
from .collocation import DirectCollocation
from .outcome import by_interval, outcome
from .problem import (Custom, EffortSquared, FinalTime, FreeTime, Orbit, PositiveWork, Problem,
                      ProblemError, Smoothness, Term)
from .solution import (OptimizationError, OptimizationInterrupted, Solution, SolveStats,
                       Verification, WarmStart, initial_guess, positive_work, turn)
from .refine import refine
from .mpc import ClosedLoop, Rti, mpc, shrinking
from .signals import Signals
from .transcription import Ipopt, Transcription

__all__ = ["Problem", "ProblemError", "FreeTime", "DirectCollocation", "Ipopt", "Transcription",
           "Signals", "Term", "PositiveWork", "EffortSquared", "Smoothness", "FinalTime", "Custom", "Orbit",
           "Solution", "WarmStart", "SolveStats", "Verification", "OptimizationError", "OptimizationInterrupted",
           "initial_guess", "positive_work", "turn", "outcome", "by_interval", "refine", "mpc", "shrinking", "Rti", "ClosedLoop"]
