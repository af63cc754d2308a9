"""An optimal-control problem stated on a :class:`phocp.Model`, in the model's own names.

    ocp = Problem(model, controls=["elbow_L", "wrist_L", "shoulder_L.rz"], horizon=0.4)
    ocp.bounds("elbow_L", q=(-0.6, 0.2))                 # joint ranges and rate limits
    ocp.periodic()                                       # the wing shape returns (q and qdot)
    ocp.final(yaw=np.radians(10))                        # the parent's turn at the end
    ocp.minimize(PositiveWork(), 1e-9 * Smoothness())    # a weighted sum of terms
    sol = ocp.solve(DirectCollocation(N=40, degree=3))   # -> Solution (.result, .stats, .verify())

What each piece means:

- *controls*: joints (or single DOFs ``"joint.dof"`` of a multi-DOF joint) handed to the
  optimiser; their q and qdot become states and their acceleration the control. A
  control's spring-damper (or effort) drive is kept in parallel with the actuator (the
  effort and the objective read the actuator's part); its prescribed (Velocity) motion is
  replaced by the optimiser's; a control naming a motor (by default named after the joint
  it drives) hands its voltage over (see :mod:`phocp.ocp.handover`;
  ``result.meta["handover"]`` says it per control). Every
  other joint keeps its drive (prescribed motions stay exact functions of time), and the
  test bed is the model's.
- *start*: the model's initial state: joint coordinates 0, handed-over joints at rest, the
  parent at its pose with its twist (at rest unless the model gives one).
- *horizon*: seconds, or :class:`FreeTime` for a minimum-time problem.
- *limits*: the model's joint limits (``model.limits``, :class:`phocp.urdf.JointLimits`,
  read from a URDF) are stated by default: each limited joint's range and rate limit as
  *bounds* (not for a joint its drive prescribes and the optimiser does not control: its
  profile decides its motion) and its effort limit as a *path* constraint labelled
  ``"effort limit JOINT"``. ``Problem(..., limits=False)`` leaves them out;
  :meth:`Problem.limits` then states those of chosen joints.
- *bounds*: simple bounds on a coordinate's q, qdot (rate limit) and, for a control, qddot,
  at every grid and collocation point. They must contain the start. Bounds on one
  coordinate intersect: the user's bounds on a limited joint narrow its limits and never
  widen them (to widen one, make the problem with ``limits=False``). Here and in *path*,
  *mean* and :class:`FreeTime`, ``-inf`` below or ``+inf`` above is no bound on that side;
  NaN, a lower bound of ``+inf``, an upper one of ``-inf`` or a lower above the upper is
  refused, as is a target (*final*, *orbit*) that is not finite.
- *periodic*: q and qdot of the named coordinates equal at both ends (default every
  handed-over and passive coordinate). The parent's pose is never made periodic, and
  prescribed coordinates are refused: their profile already decides their periodicity.
- *final*: the parent's turn since the start about a free axis (``yaw``, ``roll``,
  ``pitch``), its world ``position`` (a dict ``{"x": ...}``), its ``rotation`` (3x3), or
  joint ``q``/``qdot`` values at the end.
- *path*: ``fn(signals) -> expression`` bounded at every collocation point, where
  ``signals`` reads the result's quantities by name (``signals.effort("elbow_L")``).
- *mean*: ``fn(signals)`` averaged over the horizon between bounds (a mean lift or thrust).
- *orbit*: a periodic flight with a free start (a trim): every state returns but the
  position along the flight direction (at a target mean speed, or free).
- *minimize*: :class:`PositiveWork`, :class:`EffortSquared`, :class:`Smoothness`,
  :class:`FinalTime`, :class:`Custom` (any signal's integral), each with a weight
  (``2.0 * EffortSquared()``); the objective is their sum.

Nothing is checked while the problem is written; :meth:`Problem.transcribe` reports every
problem at once as a :class:`ProblemError`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Sequence

import math

import numpy as np

from ..model.tree import Model
from .collocation import DirectCollocation

__all__ = ["Problem", "ProblemError", "FreeTime", "Term", "PositiveWork", "EffortSquared",
           "Smoothness", "FinalTime", "Custom", "Statement", "Bound", "PathConstraint", "Orbit"]


class ProblemError(ValueError):
    """A problem that cannot be transcribed; ``problems`` lists every reason."""

    def __init__(self, name: str, problems: list[str]):
        self.problems = list(problems)
        super().__init__(f"optimal-control problem on {name!r} has {len(problems)} problem(s):\n  - "
                         + "\n  - ".join(self.problems))


@dataclass(frozen=True)
class FreeTime:
    """A free horizon (minimum-time problems): initial ``guess`` and bounds, in seconds."""
    guess: float
    lower: float = 1e-3
    upper: float = float("inf")


# -- objective terms ---------------------------------------------------------------------
@dataclass(frozen=True)
class Term:
    """One weighted term of the objective; ``k * term`` scales its weight."""
    weight: float = 1.0

    def __mul__(self, k: float) -> "Term":
        return replace(self, weight=self.weight * float(k))

    __rmul__ = __mul__


@dataclass(frozen=True)
class PositiveWork(Term):
    """Positive actuator work ``int sum_i max(0, tau_i qdot_i) dt`` over the actuated
    coordinates (``joints``: labels, default every coordinate with a prescribed, handed-over
    or effort drive). The max is exact, through slack variables: ``s_i >= 0`` and
    ``s_i >= tau_i qdot_i`` at every collocation point, and ``int sum_i s_i`` is minimised,
    so ``s_i = max(0, P_i)`` at the optimum while the NLP stays smooth. With ``smoothing``
    (W) the max is replaced by ``(P + sqrt(P^2 + smoothing^2)) / 2`` instead (no slacks; it
    over-counts by at most ``smoothing / 2`` per coordinate)."""
    joints: tuple | None = None
    smoothing: float | None = None


@dataclass(frozen=True)
class EffortSquared(Term):
    """``int sum_i tau_i^2 dt`` over the actuated coordinates (``joints``, as PositiveWork)."""
    joints: tuple | None = None


@dataclass(frozen=True)
class Smoothness(Term):
    """``int sum_i qddot_i^2 dt`` (``order=2``) or ``int sum_i (d qddot_i / dt)^2 dt``
    (``order=3``, jerk: the derivative of the acceleration polynomials inside the intervals
    plus their jumps between intervals, ``jump^2 / h``; a fixed horizon only) over the
    controls (``joints``, default all of them)."""
    joints: tuple | None = None
    order: int = 2


@dataclass(frozen=True)
class FinalTime(Term):
    """The horizon itself (with :class:`FreeTime`)."""


@dataclass(frozen=True, init=False)
class Custom(Term):
    """``int fn(signals) dt``: any scalar of the result's quantities at an instant, read by
    name from ``signals`` (:class:`phocp.ocp.Signals`: ``signals.effort("elbow_L")``,
    ``signals.aero_power("wing_L")``, ``signals["kinetic"]``, ...), e.g. the power the air
    takes, ``Custom(lambda s: -sum(s.aero_power(b) for b in wings))``."""
    fn: Callable | None = None
    label: str = "custom"

    def __init__(self, fn: Callable, label: str = "custom", weight: float = 1.0):
        object.__setattr__(self, "fn", fn)
        object.__setattr__(self, "label", label)
        object.__setattr__(self, "weight", weight)


# -- the recorded statement ----------------------------------------------------------------
@dataclass(frozen=True)
class Bound:
    name: str
    q: tuple | None = None
    qdot: tuple | None = None
    qddot: tuple | None = None
    source: str = "bounds"  # what stated it, as the problems found with it are prefixed


LIMITS = "model.limits (Problem(..., limits=False) leaves them out)"  # Bound.source of a joint limit


@dataclass(frozen=True)
class PathConstraint:
    fn: Callable
    lower: float | np.ndarray
    upper: float | np.ndarray
    label: str


@dataclass(frozen=True)
class Orbit:
    """A flight orbit (:meth:`Problem.orbit`): every state periodic but the parent's position
    along ``direction`` (advancing by ``speed * T``, or freely with ``speed=None``), along the
    axes in ``free`` (a glide's ``("z",)``: it sinks) and the states in ``advance``
    (``{state: amount}``, e.g. a rotor angle's ``2 pi gear`` a beat, its start fixed: the
    phase); the start is free but for the parent's position. ``symmetric``: the model and its motion are mirror-symmetric
    about the parent's x-z plane, so the flight stays in that plane: the lateral states
    (roll, yaw, their rates, the sideways speed and position) start at zero and need no
    periodicity."""
    direction: str = "x"
    speed: float | None = None
    symmetric: bool = True
    free: tuple = ()
    advance: tuple = ()

    @property
    def advance_names(self) -> set:
        """The states that advance over one period of the orbit (not made periodic)."""
        return {name for name, _ in self.advance}


@dataclass(frozen=True)
class Statement:
    """Everything a :class:`Problem` records, frozen (what a transcription is made from)."""
    model: Model
    controls: tuple
    horizon: float | FreeTime
    bounds: tuple = ()
    periodic: tuple | None = None
    final: tuple = ()
    paths: tuple = ()
    objective: tuple = ()
    means: tuple = ()
    orbit: Orbit | None = None
    refused: tuple = ()  # what was wrong as the problem was written (final conditions given twice)


_FINAL_KEYS = ("yaw", "roll", "pitch", "position", "rotation", "q", "qdot")


class Problem:
    """An optimal-control problem on ``model`` (see the module docstring). The methods
    record and return the problem, so calls chain; :meth:`statement` freezes what is
    recorded, :meth:`transcribe` and :meth:`solve` never change it. ``limits``: state the
    joint limits ``model.limits`` holds now (True, the default) or none (False)."""

    def __init__(self, model: Model, controls: Sequence[str], horizon: float | FreeTime,
                 limits: bool = True):
        self.model = model
        self.controls = tuple([controls] if isinstance(controls, str) else controls)
        self.horizon = horizon
        self._limited: tuple = tuple(model.limits) if limits is True else ()
        self._bounds: list[Bound] = []
        self._periodic: tuple | None = None
        self._final: dict = {}
        self._twice: list[str] = []  # refused by transcribe: conditions given twice, a limits not bool
        if not isinstance(limits, bool):
            self._twice.append(f"limits must be True or False, got {limits!r} (Problem.limits(*joints) "
                               f"states those of chosen joints)")
        self._paths: list[PathConstraint] = []
        self._means: list[PathConstraint] = []
        self._orbit: Orbit | None = None
        self._objective: tuple = ()

    # -- statement -----------------------------------------------------------------------
    def bounds(self, name: str, q=None, qdot=None, qddot=None) -> "Problem":
        """Bounds ``(lower, upper)`` on the coordinate(s) of joint or DOF ``name``: angle (or
        displacement) ``q``, rate ``qdot``, and for a control its acceleration ``qddot``."""
        self._bounds.append(Bound(name, q, qdot, qddot))
        return self

    def limits(self, *joints: str) -> "Problem":
        """State the limits ``model.limits`` gives ``joints`` (default: every limited joint;
        each joint once, however often named) as the module docstring's *limits* says."""
        self._limited = tuple(dict.fromkeys(self._limited + (joints or tuple(self.model.limits))))
        return self

    def periodic(self, *names: str) -> "Problem":
        """q and qdot of the named coordinates (default: every handed-over and passive one)
        equal at both ends of the horizon."""
        self._periodic = tuple(names)
        return self

    def final(self, yaw: float | None = None, roll: float | None = None, pitch: float | None = None,
              position: dict | None = None, rotation=None, q: dict | None = None,
              qdot: dict | None = None) -> "Problem":
        """Conditions at the end: the parent's turn since the start (rad) about a free axis,
        its world position (``{"x": 0.1}``), its rotation matrix, or joint values
        (``q={"elbow_L": 0.0}``)."""
        given = {"yaw": yaw, "roll": roll, "pitch": pitch, "position": position,
                 "rotation": rotation, "q": q, "qdot": qdot}
        for k, v in given.items():
            if v is None:
                continue
            old = self._final.get(k)
            if isinstance(old, dict) and isinstance(v, dict) and not set(old) & set(v):
                v = {**old, **v}  # conditions on other joints (or axes): both hold
            elif old is not None:
                again = sorted(set(old) & set(v)) if isinstance(old, dict) and isinstance(v, dict) else ""
                self._twice.append(f"final({k}=...) given twice{f' for {again}' if again else ''} "
                                   f"({old!r}, then {v!r}); give each condition once")
            self._final[k] = v
        return self

    def path(self, fn: Callable, lower=-np.inf, upper=np.inf, label: str | None = None) -> "Problem":
        """``lower <= fn(signals) <= upper`` at every collocation point; ``signals`` gives the
        result's quantities by name (``signals.effort("elbow_L")``, ``signals.pose("body")``)."""
        self._paths.append(PathConstraint(fn, lower, upper, label or f"path[{len(self._paths)}]"))
        return self

    def mean(self, fn: Callable, lower=-np.inf, upper=np.inf, label: str | None = None) -> "Problem":
        """``lower <= (1/T) int fn(signals) dt <= upper``: the mean over the horizon of a
        scalar of the result's quantities (a mean lift, thrust or power)."""
        self._means.append(PathConstraint(fn, lower, upper, label or f"mean[{len(self._means)}]"))
        return self

    def orbit(self, direction: str = "x", speed: float | None = None, symmetric: bool = True,
              free=(), advance: dict | None = None) -> "Problem":
        """A periodic flight (:class:`Orbit`): the start is free (the trim is found), every
        state returns at the end but the parent's position along ``direction`` (world x, y
        or z), which advances by ``speed * T`` (``None``: free), along the axes ``free``, and
        the states named in ``advance`` (``{"theta:motor": 2 * pi * gear}``)."""
        self._orbit = Orbit(direction, speed, bool(symmetric), tuple(free),
                            tuple(sorted((advance or {}).items())))
        return self

    def minimize(self, *terms: Term) -> "Problem":
        """The objective: the sum of the weighted ``terms`` (replaces an earlier one)."""
        self._objective = tuple(terms)
        return self

    def statement(self) -> Statement:
        """What has been recorded, frozen (the joint limits first)."""
        bounds, paths, unknown = _limit_terms(self.model, self._limited, self.controls)
        return Statement(self.model, self.controls, self.horizon, tuple(bounds + self._bounds),
                         self._periodic, tuple(sorted(self._final.items(), key=lambda kv: _FINAL_KEYS.index(kv[0]))),
                         tuple(paths + self._paths), self._objective, tuple(self._means), self._orbit,
                         tuple(self._twice + unknown))

    # -- verbs ---------------------------------------------------------------------------
    def transcribe(self, method: DirectCollocation | None = None, solver=None):
        """A new :class:`phocp.ocp.Transcription` (the NLP, ready to solve) with ``method``
        (default ``DirectCollocation()``: Legendre, N = 40, degree 3) and IPOPT settings
        ``solver`` (default ``Ipopt()``); raises :class:`ProblemError` listing every problem
        of the statement."""
        from .transcription import Ipopt, Transcription
        return Transcription.build(self.statement(), method or DirectCollocation(), solver or Ipopt())

    def solve(self, method: DirectCollocation | None = None, guess=None, solver=None):
        """Transcribe and solve: a :class:`phocp.ocp.Solution`, or
        :class:`phocp.ocp.OptimizationError` (carrying the last iterate) when IPOPT fails.

        Args:
            method: the transcription (default ``DirectCollocation()``: Legendre, N = 40,
                degree 3).
            guess: the initial guess: None (the handed-over joints held at rest), a dict
                ``{control: motion}`` whose motions are angle profiles
                (``profiles.sine(..., quantity="angle")``) or functions of a CasADi time
                symbol giving the angle, or an earlier :class:`phocp.ocp.Solution` (a warm
                start, its multipliers too when the NLP is the same). The guess is
                simulated, so it satisfies the dynamics (:func:`phocp.ocp.initial_guess`).
            solver: IPOPT's settings, :class:`phocp.ocp.Ipopt` (tolerance, iteration limit,
                ``compiled=True`` for C-compiled derivatives, further IPOPT options).
        """
        return self.transcribe(method, solver).solve(guess)

    def __repr__(self):
        return (f"Problem({self.model.name!r}, controls={list(self.controls)}, horizon={self.horizon}, "
                f"final={self._final}, objective={list(self._objective)})")


def _limit_terms(model: Model, joints: tuple, controls: tuple) -> tuple[list, list, list]:
    """The bounds and path constraints stating the limits ``model.limits`` gives ``joints``
    (the module docstring's *limits*), and the joints it gives none."""
    bounds, paths = [], []
    drives = {b.name: b.drive for b in model.bodies}
    for n in joints:
        lim, drive = model.limits.get(n), drives.get(n)
        if lim is None:
            continue
        if n in controls or not (drive is not None and drive.prescribed):
            q = (lim.lower, lim.upper) if math.isfinite(lim.lower) or math.isfinite(lim.upper) else None
            qdot = (-lim.velocity, lim.velocity) if math.isfinite(lim.velocity) else None
            if q is not None or qdot is not None:
                bounds.append(Bound(n, q=q, qdot=qdot, source=LIMITS))
        if math.isfinite(lim.effort):
            paths.append(PathConstraint(lambda s, n=n: s.effort(n), -lim.effort, lim.effort, f"effort limit {n}"))
    unknown = [f"limits: {n!r} has none in model.limits; limited joints: {sorted(model.limits)}"
               for n in joints if n not in model.limits]
    return bounds, paths, unknown
