"""Model: the description of a tree of rigid bodies (numbers and names only; no CasADi).

One *parent* (the main body) and any number of *children*, each hanging from the parent or
from another child through a joint, with a drive on the joint's actuator port. World z
points up; gravity acts along -z. Nothing is checked while a model is being written:
:meth:`Model.validate` (called by :func:`phocp.assemble`) reports every problem at once.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from .. import aero as _aero
from ..maths import inertia as _inertia
from ..maths import lie
from .drives import Drive
from .joints import Fixed, Joint

__all__ = ["Model", "Body", "ModelError", "pose", "TESTBED_DOFS"]

TESTBED_DOFS = ("rx", "ry", "rz", "x", "y", "z")


class ModelError(ValueError):
    """A model that cannot be assembled; ``problems`` lists every reason."""

    def __init__(self, model: str, problems: list[str]):
        self.problems = list(problems)
        super().__init__(f"model {model!r} has {len(problems)} problem(s):\n  - "
                         + "\n  - ".join(problems))


def pose(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4x4 pose from a position and roll-pitch-yaw angles (rad): ``R = Rz(yaw) Ry(pitch) Rx(roll)``,
    i.e. roll about x, then pitch about the fixed y, then yaw about the fixed z."""
    vals = {}
    for arg, v in (("xyz", xyz), ("rpy", rpy)):
        try:
            vals[arg] = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"pose: {arg} must be 3 numbers, got {v!r}") from None
        if vals[arg].shape != (3,) or not np.all(np.isfinite(vals[arg])):
            raise ValueError(f"pose: {arg} must be 3 finite numbers "
                             f"{'(x, y, z)' if arg == 'xyz' else '(roll, pitch, yaw)'}, got {v!r}")
    return lie.homogeneous(lie.rpy_to_R(vals["rpy"]), vals["xyz"])


def _pose_problems(H, what: str) -> list[str]:
    try:
        H = np.asarray(H, dtype=float)
    except (TypeError, ValueError):
        return [f"{what}: pose must be a 4x4 array, got {H!r}"]
    if H.shape != (4, 4) or not np.all(np.isfinite(H)):
        return [f"{what}: pose must be a finite 4x4 array, got shape {H.shape}"]
    problems = []
    if np.abs(H[3] - [0, 0, 0, 1]).max() > 1e-12:
        problems.append(f"{what}: last row of the pose must be (0, 0, 0, 1), got {tuple(H[3])}")
    R = H[:3, :3]
    err = np.abs(R.T @ R - np.eye(3)).max()
    if err > 1e-9 or np.linalg.det(R) < 0:
        problems.append(f"{what}: rotation part is not a rotation (|R.T R - I| = {err:.2g}, "
                        f"det = {np.linalg.det(R):.6g}); build it with phocp.pose(xyz, rpy)")
    return problems


@dataclass
class Body:
    """One rigid body: its inertia about its own frame, its pose at the start (``H_0_p`` for
    the parent, ``H_p_c`` in its parent's frame for a child), joint and drive; ``shape``
    the solids to draw it as instead of those its inertia carries (none: the inertia's)."""
    name: str
    inertia: np.ndarray
    pose: np.ndarray
    parent: str | None = None
    joint: Joint | None = None
    drive: Drive | None = None
    twist: np.ndarray | None = None
    shape: tuple = ()

    @property
    def solids(self) -> tuple:
        """What the body is drawn as: ``shape`` if given, else the solids its inertia carries."""
        return tuple(self.shape) if self.shape else _inertia.solids(self.inertia)


@dataclass
class Wrench:
    body: str
    fn: Callable
    frame: str


class Model:
    """A tree of bodies. ``gravity`` (m/s^2) acts along world -z; ``0`` switches it off.
    ``limits``: joint limits by body name (:class:`phocp.urdf.JointLimits`, read from a URDF
    by :func:`phocp.from_urdf`, written by :meth:`to_urdf`); the dynamics does not use them:
    :func:`phocp.simulate` reports where a run crosses them and an ``ocp.Problem`` states
    them as bounds (unless made with ``limits=False``)."""

    def __init__(self, name: str, gravity: float = 9.80665):
        self.name = name
        self.gravity = gravity
        self.bodies: list[Body] = []
        self.wrenches: list[Wrench] = []
        self.free: tuple[str, ...] = TESTBED_DOFS
        self.compliant: dict = {}
        self.limits: dict = {}  # body name -> phocp.urdf.JointLimits of the joint above it
        self._compensate = ()
        self._problems: list[str] = []
        self._named: dict = {}  # id(unnamed motor or its drive) -> (it, its named copy)
        self.atmosphere: _aero.Air | None = None
        self.air_stated = False  # whether air(...) was called: surfaces need an air or None said
        self.surfaces: list[_aero.Part] = []

    # -- description -------------------------------------------------------------------
    def parent(self, name: str, inertia, pose=None, twist=None, shape=None) -> "Model":
        """The main body: ``pose`` is ``H_0_p(0)``, ``twist`` its initial body twist (default rest).
        ``shape`` (a :class:`~phocp.inertia.Solid` or a list) is only needed to draw a body whose
        inertia is a raw matrix: one built by :mod:`phocp.maths.inertia` carries its own."""
        if any(b.parent is None for b in self.bodies):
            self._problems.append(f"parent {name!r}: the model already has a parent "
                                  f"({self.root.name!r}); a tree has one")
        self._add(Body(name, inertia, np.eye(4) if pose is None else pose, None, None, None,
                       None if twist is None else np.asarray(twist, dtype=float), _shape(shape)))
        return self

    def child(self, name: str, parent: str, joint: Joint, inertia, pose=None,
              drive: Drive | None = None, shape=None) -> "Model":
        """A body hanging from ``parent`` through ``joint``; ``pose`` is ``H_p_c(0)`` in the
        parent's frame. A moving joint without a drive is free (zero effort). ``shape`` as
        for :meth:`parent`. A motor given no name is named after this joint (the first one
        it drives, if it drives several)."""
        self._add(Body(name, inertia, np.eye(4) if pose is None else pose, parent, joint,
                       self._name_motor(drive, name), None, _shape(shape)))
        return self

    def _name_motor(self, drive, joint: str):
        """``drive`` with its unnamed motor named ``joint``; the same copy for every joint
        that shares the drive or the motor (one motor stays one object: one rotor)."""
        motor = getattr(drive, "motor", None)
        if not getattr(drive, "coupled", False) or motor is None or motor.name is not None:
            return drive
        seen = self._named.get(id(drive))
        if seen is not None and seen[0] is drive:
            return seen[1]
        seen = self._named.get(id(motor))
        named = seen[1] if seen is not None and seen[0] is motor else replace(motor, name=joint)
        copy = named if drive is motor else replace(drive, motor=named)
        self._named[id(motor)] = (motor, named)
        self._named[id(drive)] = (drive, copy)
        return copy

    def testbed(self, free=TESTBED_DOFS, compliant=None) -> "Model":
        """Which of the parent's DOFs the test bed leaves free, of ``rx, ry, rz, x, y, z``;
        ``compliant={dof: (k, c)}`` holds others by a spring k and damper c instead of rigidly
        (the thesis's R-C world attachment, A.4.4), about the parent's start.

        All six free: the parent flies free. Otherwise the parent sits on a stand: a
        carriage that translates along the world's x, y, z from the parent's start (only the
        free and compliant ones), carrying a gimbal centred on the parent's origin whose outer
        axis is world z, then y, then x (likewise, so e.g. ``("rx", "rz")`` is a yaw turntable
        carrying a roll axis). The rigid part of the stand is an ideal constraint: it does no
        work, and its reaction on the parent is reported (``Result.reaction``); the compliant
        part stores and dissipates energy like any spring-damper joint.
        """
        if isinstance(free, str):
            self._problems.append(f"testbed: free must be a list of DOF names, e.g. ({free!r},), "
                                  f"got the string {free!r}")
            free = ()
        free, compliant = tuple(free), dict(compliant or {})
        for d in list(free) + list(compliant):
            if d not in TESTBED_DOFS:
                self._problems.append(f"testbed: unknown DOF {d!r}; the DOFs are {TESTBED_DOFS}")
        if len(set(free)) != len(free):
            self._problems.append(f"testbed: DOF listed twice in {free}")
        for d, kc in compliant.items():
            if d in free:
                self._problems.append(f"testbed: {d!r} is both free and compliant")
            if np.shape(kc) != (2,) or not (np.isfinite(kc).all() and kc[0] > 0 and kc[1] >= 0):
                self._problems.append(f"testbed: compliant {d!r} needs (k > 0, c >= 0), got {kc!r}")
        self.free = tuple(d for d in TESTBED_DOFS if d in free)
        self.compliant = {d: tuple(map(float, compliant[d])) for d in TESTBED_DOFS if d in compliant
                          if np.shape(compliant[d]) == (2,)}
        return self

    def air(self, air: "_aero.Air | None") -> "Model":
        """The air the model flies in (:class:`phocp.aero.Air`); ``None`` takes it away (the
        surfaces stay and feel nothing: the same model in vacuum)."""
        if air is not None and not isinstance(air, _aero.Air):
            self._problems.append(f"air: expected a phocp.aero.Air or None, got {air!r}")
        self.atmosphere, self.air_stated = air, True
        return self

    def aero(self, body: str, surface: "_aero.Surface", coefficients, added_mass: bool = False,
             rotational: bool = False, unsteady: bool = False, inflow=None) -> "Model":
        """A lifting surface on ``body`` (the thesis's air-flow port): strip theory with the
        coefficient set ``coefficients`` and the options of :mod:`phocp.aero` (added mass,
        rotational circulation, Wagner lag); ``inflow=aero.LiftingLine()`` joins it to the
        model's lifting line (:mod:`phocp.aero.inflow`). A body may carry several surfaces."""
        self.surfaces.append(_aero.Part(body, surface, coefficients, bool(added_mass),
                                        bool(rotational), bool(unsteady), inflow))
        return self

    def without_air(self) -> "Model":
        """A copy of this model in vacuum: the same bodies, joints and drives, no air."""
        import copy
        other = copy.copy(self)
        other.bodies, other.wrenches, other.surfaces = list(self.bodies), list(self.wrenches), list(self.surfaces)
        other.atmosphere, other.air_stated = None, True
        return other

    def wrench(self, body: str, fn: Callable, frame: str = "body") -> "Model":
        """External wrench ``fn(t, H_0_c, T_c) -> (tau, f)`` on ``body`` (for the air, see
        :meth:`aero`). ``frame="body"``: expressed in the body frame, moment about its origin;
        ``frame="world"``: in world coordinates, moment about the world origin."""
        if frame not in ("body", "world"):
            self._problems.append(f"wrench on {body!r}: frame must be 'body' or 'world', got {frame!r}")
        self.wrenches.append(Wrench(body, fn, frame))
        return self

    def compensate_gravity(self, bodies=None, lumped: bool = False) -> "Model":
        """Counteract gravity (thesis appendix A.2.3).

        Default: the exact opposite of gravity's wrench on every body (or those named, a
        list). The two cancel exactly, so a compensated body is weightless: neither gravity's
        potential nor the compensation's work enters its energy balance.
        ``lumped=True`` (thesis 5.11, first experiment): one vertical force equal to the whole
        model's weight on the parent's centre of mass, upward in the world whatever the
        parent's orientation; gravity still acts on every body, so the wings' weight still
        pitches and rolls the parent, and the force's work is booked.
        """
        if lumped and bodies is not None:
            self._problems.append("compensate_gravity: lumped compensation acts on the parent; "
                                  "give no bodies with it")
        self._compensate = "lumped" if lumped else ("all" if bodies is None else tuple(bodies))
        return self

    @property
    def compensated(self) -> tuple[str, ...]:
        """The bodies made weightless by :meth:`compensate_gravity` (none when lumped)."""
        c = self._compensate
        return tuple(b.name for b in self.bodies) if c == "all" else (() if c == "lumped" else c)

    @property
    def lumped_compensation(self) -> bool:
        """Whether gravity is compensated by one lumped force on the parent."""
        return self._compensate == "lumped"

    # -- queries -----------------------------------------------------------------------
    def _add(self, body: Body):
        self.bodies.append(body)

    @property
    def root(self) -> Body:
        """The parent body (the tree's root)."""
        return next(b for b in self.bodies if b.parent is None)

    def body(self, name: str) -> Body:
        """The body named ``name`` (a KeyError listing the bodies if there is none)."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(f"model {self.name!r} has no body {name!r}; bodies: {self.names}")

    @property
    def names(self) -> list[str]:
        """The bodies' names, in the order they were added."""
        return [b.name for b in self.bodies]

    def ordered(self) -> list[Body]:
        """Bodies with every parent before its children (the parent first)."""
        order, seen = [], set()
        frontier = [b for b in self.bodies if b.parent is None]
        while frontier:
            b = frontier.pop(0)
            order.append(b)
            seen.add(b.name)
            frontier += [c for c in self.bodies if c.parent == b.name and c.name not in seen]
        return order

    def validate(self) -> None:
        """Raise :class:`ModelError` listing every problem of the model, if there is any."""
        problems = list(self._problems)
        names = self.names
        for n in sorted({n for n in names if names.count(n) > 1}):
            problems.append(f"body {n!r}: name used {names.count(n)} times; names must be unique")
        problems += self._motor_name_problems()
        if not any(b.parent is None for b in self.bodies):
            problems.append("the model has no parent body: call Model.parent(...) first")
        if not isinstance(self.gravity, (int, float)) or not np.isfinite(self.gravity):
            problems.append(f"gravity must be a finite number, got {self.gravity!r}")
        for b in self.bodies:
            problems += self._body_problems(b, names)
        reached = {b.name for b in self.ordered()}
        for b in self.bodies:
            if b.name not in reached and b.parent in names:
                problems.append(f"body {b.name!r}: not connected to the parent (its ancestors form a loop)")
        for w in self.wrenches:
            if w.body not in names:
                problems.append(f"wrench: unknown body {w.body!r}; bodies: {names}")
            if not callable(w.fn):
                problems.append(f"wrench on {w.body!r}: fn must be callable fn(t, H_0_c, T_c)")
        one_dof = [b.name for b in self.bodies if b.joint is not None and b.joint.dof == 1]
        for n in self.limits:
            if n not in one_dof:
                problems.append(f"limits of {n!r}: only one-DOF joints carry limits, each named after "
                                f"the body it carries: {one_dof}")
        for n in self.compensated:
            if n not in names:
                problems.append(f"compensate_gravity: unknown body {n!r}; bodies: {names}")
        for part in self.surfaces:
            if part.body not in names:
                problems.append(f"aero: unknown body {part.body!r}; bodies: {names}")
            problems += part.problems()
        problems += self._surface_problems()
        if isinstance(self.atmosphere, _aero.Air):
            problems += self.atmosphere.problems()
        if problems:
            raise ModelError(self.name, problems)

    def _surface_problems(self) -> list[str]:
        """A surface placed twice on one body would feel the air twice; surfaces with no
        ``air(...)`` stated would fly in vacuum without a word."""
        out, seen = [], set()
        for part in self.surfaces:
            where = {k: v for k, v in part.describe().items() if k not in _aero.Part.options}
            if repr(where) in seen:
                out.append(f"aero: body {part.body!r} carries the same surface twice ({part.surface}): "
                           f"the air would act on it twice; add it once")
            seen.add(repr(where))
        if self.surfaces and not self.air_stated:
            bodies = sorted({p.body for p in self.surfaces})
            out.append(f"aero: surfaces on {bodies} but no air: state it with "
                       f"m.air(aero.Air()) (sea level, 1.225 kg/m^3) or m.air(None) (vacuum)")
        return out

    def _motor_name_problems(self) -> list[str]:
        """Two different motors under one name would share outputs and states."""
        joints: dict = {}  # motor name -> {id(motor): the joints it drives}
        for b in self.bodies:
            motor = getattr(b.drive, "motor", None) if getattr(b.drive, "coupled", False) else None
            if motor is not None:
                joints.setdefault(motor.name, {}).setdefault(id(motor), []).append(b.name)
        return [f"motor {n!r}: {len(by)} different motors share the name (driving "
                f"{'; '.join(', '.join(j) for j in by.values())}); give each its own name="
                for n, by in joints.items() if len(by) > 1]

    def _body_problems(self, b: Body, names: list[str]) -> list[str]:
        what = f"body {b.name!r}"
        problems = _pose_problems(b.pose, what)
        G = b.inertia
        problems += _inertia.check(G, what) if np.shape(G) == (6, 6) else \
            [f"{what}: inertia must be a 6x6 generalised inertia (see phocp.inertia), got {type(G).__name__}"]
        if not all(isinstance(s, _inertia.Solid) and s.kind in _inertia.SOLID_KINDS for s in b.shape):
            problems.append(f"{what}: shape must be phocp.inertia.Solid(s) of a kind in "
                            f"{_inertia.SOLID_KINDS}, got {b.shape!r}")
        if b.parent is None:
            if b.twist is not None and (b.twist.shape != (6,) or not np.all(np.isfinite(b.twist))):
                problems.append(f"{what}: initial twist must be 6 finite numbers (omega, v)")
            return problems
        if b.parent not in names:
            problems.append(f"{what}: unknown parent {b.parent!r}; bodies: {names}")
        if b.parent == b.name:
            problems.append(f"{what}: cannot be its own parent")
        if not isinstance(b.joint, Joint):
            problems.append(f"{what}: joint must be a phocp joint (Revolute, Prismatic, Screw, "
                            f"Fixed), got {b.joint!r}")
            return problems
        problems += b.joint.twists(b.name)[1]
        if b.drive is not None:
            if not isinstance(b.drive, Drive):
                problems.append(f"drive of {b.name!r}: must be a phocp drive, got {b.drive!r}")
            elif isinstance(b.joint, Fixed):
                problems.append(f"drive of {b.name!r}: a Fixed joint takes no drive")
            else:
                problems += b.drive.problems(b.name, b.joint.dof)
        return problems

    def describe(self) -> dict:
        """The model as plain numbers and names (saved with every result)."""
        def plain(v):             # a function by its label or name, never its address
            if isinstance(v, (list, tuple)):
                return [plain(x) for x in v]
            if hasattr(v, "label") or inspect.isroutine(v):
                return getattr(v, "label", getattr(v, "__name__", "fn"))
            return part(v) if hasattr(v, "__dict__") else v   # a part of a part (a motor's source)

        def part(obj):
            if obj is None:
                return None
            return {"type": type(obj).__name__, **{k: plain(v) for k, v in getattr(obj, "__dict__", {}).items()}}
        return {"name": self.name, "gravity": self.gravity, "free": list(self.free),
                "compliant": self.compliant, "compensated": list(self.compensated),
                "lumped_compensation": self.lumped_compensation,
                "wrenches": [{"body": w.body, "frame": w.frame} for w in self.wrenches],
                "air": None if self.atmosphere is None else {
                    "density": self.atmosphere.density, "eps": self.atmosphere.eps,
                    "wind": getattr(self.atmosphere.wind, "__name__", "fn(t)") if callable(self.atmosphere.wind)
                    else list(map(float, self.atmosphere.wind))},
                "surfaces": [p.describe() for p in self.surfaces],
                "bodies": [{"name": b.name, "parent": b.parent,
                            "inertia": np.asarray(b.inertia, float).tolist(),
                            "pose": np.asarray(b.pose, float).tolist(),
                            "joint": part(b.joint), "drive": part(b.drive),
                            "twist": None if b.twist is None else b.twist.tolist(),
                            "shape": [s.to_dict() for s in b.solids] or None}
                           for b in self.bodies]}

    def to_urdf(self, path):
        """Write the model as a URDF file at ``path`` (see :mod:`phocp.outputs.urdf`); returns the path."""
        from ..outputs.urdf import to_urdf
        return to_urdf(self, path)

    def __repr__(self):
        return f"Model({self.name!r}, bodies={self.names}, free={self.free})"


def _shape(shape) -> tuple:
    """``shape=`` as a tuple (of solids, which :meth:`Model.validate` checks)."""
    if shape is None:
        return ()
    return tuple(shape) if isinstance(shape, (list, tuple)) else (shape,)
