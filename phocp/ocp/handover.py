"""Handing joints to the optimiser: a copy of the model whose chosen joints are driven by
:class:`phocp.Input` ("acceleration"), and the way back to the user's names.

What a control means depends on the joint's drive (``Handover.notes`` says it per joint,
and every result of the problem carries it as ``meta["handover"]``):

- no drive, or an :class:`phocp.Input`: the optimiser's actuator drives the joint;
- an effort source (:class:`phocp.SpringDamper`, :class:`phocp.Effort`): it is *kept*, in
  parallel with the optimiser's actuator (a spring beside a motor, common in flapping
  robots): the joint takes ``tau_actuator + tau_passive``, ``Result.effort`` and the
  objective terms read the actuator's part, and the spring's energy is stored as before;
- a prescribed motion (:class:`phocp.Velocity`): the optimiser's motion *replaces* it (a
  prescribed motion leaves an actuator nothing to choose); the effort is the one it takes;
- a motor (:class:`phocp.DCMotor`, :class:`phocp.CrankRod`): the motor is the joint's
  actuator; a control naming the motor (by default named after the joint it drives) hands
  its voltage to the optimiser; a joint driven by a motor of another name is refused.

A control is named ``"joint"`` (every coordinate of the joint) or ``"joint.dof"`` (one
coordinate of a :class:`phocp.MultiDof` joint, e.g. ``"shoulder_L.rz"``). A multi-DOF joint
handed over in part must have a prescribed (:class:`phocp.Velocity`) drive with one profile
per coordinate; the copy then splits it into a chain of joints at the same point with
massless links between them, each run of consecutive coordinates prescribed or handed
over together: ``exp(S1 q1) exp(S2 q2) H(0)`` either way (``test_multidof`` checks the
equivalence). The link nearest the child keeps the joint's name and carries the body; the
others are named ``"joint.dof"`` after their coordinates. :meth:`Handover.merge` folds the
split joint's quantities back into the user's joint, so results read as the model's.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace

import numpy as np

from ..maths import inertia, lie
from ..system.assemble import System, assemble
from ..model.drives import DCMotor, Input, Velocity
from ..model.joints import Fixed, MultiDof
from ..model.tree import Model

__all__ = ["Coordinate", "Handover", "hand_over", "JOINT_KEYS", "BODY_KEYS"]

JOINT_KEYS = ("q", "qdot", "qddot", "effort")
SUMMED_KEYS = ("power_residual", "power")
BODY_KEYS = ("pose", "twist", "twist_rate", "momentum", "momentum_world", "wrench", "kinetic", "potential")


@dataclass(frozen=True)
class Coordinate:
    """One joint coordinate: ``label`` as the user names it, component ``index`` of the user's
    ``joint``, found as component ``internal_index`` of joint ``internal`` in the system."""
    label: str
    joint: str
    index: int
    internal: str
    internal_index: int
    dof: int  # DOFs of the internal joint (for state names)

    def state(self, kind: str) -> str:
        """Its entry in ``System.x_names`` (``kind`` "q" or "qdot") or ``u_names`` ("u")."""
        base = f"{kind}:{self.internal}"
        return base if self.dof == 1 else f"{base}[{self.internal_index}]"


@dataclass(frozen=True)
class Handover:
    """The user's model, the copy that is assembled, and the coordinates handed over."""
    model: Model
    internal: Model
    system: System
    controls: tuple
    segments: dict
    links: tuple
    motors: dict = field(default_factory=dict)   # handed-over motor -> its own voltage source
    notes: dict = field(default_factory=dict)  # control -> what handing it over did (module docstring)

    def coordinates(self, name: str) -> list[Coordinate]:
        """The coordinates of a joint or of one DOF label (``"joint.dof"``), in order; a
        handed-over motor is one coordinate, its voltage."""
        if name in self.motors:
            return [Coordinate(name, name, 0, name, 0, 1)]
        joint, _, dof = name.partition(".")
        if joint not in self.segments:
            return []
        out = []
        body = self.model.body(joint)
        labels = body.joint.dof_names() or ("",)
        for internal, idx in self.segments[joint]:
            for k, i in enumerate(idx):
                if dof and labels[i] != dof:
                    continue
                lab = joint if body.joint.dof == 1 else f"{joint}.{labels[i]}"
                out.append(Coordinate(lab, joint, i, internal, k, len(idx)))
        return sorted(out, key=lambda c: c.index)

    def merge(self, data: dict) -> dict:
        """Result data of the internal system under the user's joint and body names."""
        out = dict(data)
        for joint, segs in self.segments.items():
            if len(segs) == 1:
                continue
            n = len(next(iter(data.values())))
            k = self.model.body(joint).joint.dof
            for key in JOINT_KEYS:
                merged = np.zeros((n, k))
                for internal, idx in segs:
                    merged[:, list(idx)] = np.asarray(data[f"{key}/{internal}"]).reshape(n, -1)
                    if internal != joint:
                        out.pop(f"{key}/{internal}")
                out[f"{key}/{joint}"] = merged
            for key in SUMMED_KEYS:
                parts = [np.asarray(data[f"{key}/{i}"]) for i, _ in segs if f"{key}/{i}" in data]
                for i, _ in segs:
                    if i != joint:
                        out.pop(f"{key}/{i}", None)
                if parts:
                    out[f"{key}/{joint}"] = sum(parts)
        for link in self.links:
            for key in BODY_KEYS:
                out.pop(f"{key}/{link}", None)
        return out


def motors_of(model: Model) -> dict:
    """``{name: DCMotor}`` of the model's motors (each once, however many joints it drives)."""
    return {b.drive.motor.name: b.drive.motor for b in model.bodies
            if b.drive is not None and getattr(b.drive, "coupled", False)}


def _parse(model: Model, labels, problems: list[str]) -> dict:
    """``{joint: sorted DOF indices handed over}`` from control labels (motors aside)."""
    names = [b.name for b in model.bodies if b.parent is not None]
    motors = motors_of(model)
    wanted: dict = {}
    for label in labels:
        if not isinstance(label, str):
            problems.append(f"controls: a control is a joint name, 'joint.dof' or a motor's name, got {label!r}")
            continue
        if label in motors and (label not in names or getattr(model.body(label).drive, "coupled", False)):
            continue  # a motor (named after the joint it drives, by default): its voltage
        joint, _, dof = label.partition(".")
        if joint not in names:
            problems.append(f"controls: unknown joint {joint!r}; joints: {names}, motors: {list(motors)}")
            continue
        j = model.body(joint).joint
        if isinstance(j, Fixed) or j is None or j.dof == 0:
            problems.append(f"controls: joint {joint!r} is Fixed; it has no coordinate to hand over")
            continue
        if dof:
            dofs = j.dof_names()
            if dof not in dofs:
                problems.append(f"controls: joint {joint!r} has no DOF {dof!r}"
                                + (f"; its DOFs are {dofs}" if dofs else " (it has one DOF: name the joint)"))
                continue
            idx = [dofs.index(dof)]
        else:
            idx = list(range(j.dof))
        have = wanted.setdefault(joint, [])
        if set(idx) & set(have):
            problems.append(f"controls: {label!r} is handed over twice")
        have += [i for i in idx if i not in have]
    return {j: sorted(i) for j, i in wanted.items()}


def _runs(flags: list[bool]) -> list[list[int]]:
    runs: list[list[int]] = []
    for i, f in enumerate(flags):
        if runs and flags[runs[-1][-1]] == f:
            runs[-1].append(i)
        else:
            runs.append([i])
    return runs


def _split(body, controlled: list[int], problems: list[str]):
    """The chain of bodies replacing a multi-DOF joint handed over in part."""
    j, drive = body.joint, body.drive
    parts = drive.profile if isinstance(drive, Velocity) and isinstance(drive.profile, (list, tuple)) else None
    if not isinstance(j, MultiDof) or parts is None or len(parts) != j.dof:
        problems.append(f"controls: joint {body.name!r} is handed over in part; that needs a "
                        f"MultiDof joint with a Velocity drive giving one profile per DOF "
                        f"(got {type(j).__name__} with {type(drive).__name__})")
        return [], ()
    runs = _runs([i in controlled for i in range(j.dof)])
    P = lie.homogeneous(np.eye(3), np.asarray(j.point, float))
    chain, segs, parent = [], [], body.parent
    for r, idx in enumerate(runs):
        last = r == len(runs) - 1
        dofs = tuple(j.dofs[i] for i in idx)
        name = body.name if last else f"{body.name}." + ".".join(dofs)
        drv = Input("acceleration") if idx[0] in controlled else Velocity(tuple(parts[i] for i in idx))
        joint = MultiDof(tuple(j.point) if r == 0 else (0.0, 0.0, 0.0), dofs)
        if last:
            chain.append(replace(body, parent=parent, joint=joint, drive=drv,
                                 pose=lie.H_inv(P) @ np.asarray(body.pose, float)))
        else:
            chain.append(replace(body, name=name, parent=parent, joint=joint, drive=drv,
                                 inertia=inertia.massless(), pose=P if r == 0 else np.eye(4), shape={}))
        segs.append((name, tuple(idx)))
        parent = name
    return chain, tuple(segs)


def _is_passive(drive) -> bool:
    """An effort source the actuator can act beside (a spring-damper, an effort function)."""
    return drive is not None and not (drive.prescribed or drive.coupled or drive.input is not None)


def _actuator(drive) -> Input:
    """The drive of a joint handed over whole: the optimiser's acceleration input, with the
    joint's passive drive kept in parallel."""
    return Input("acceleration", passive=drive if _is_passive(drive) else None)


def _note(body, in_part: bool, problems: list[str]) -> str:
    """What handing ``body``'s joint over does to its drive (module docstring)."""
    d, what = body.drive, type(body.drive).__name__
    if d is None:
        return "free joint: driven by the optimiser's actuator"
    if d.coupled:
        problems.append(f"controls: joint {body.name!r} is driven by a motor ({what}); the motor is "
                        f"its actuator: hand over its voltage, controls=[{d.motor.name!r}]")
        return ""
    if d.prescribed:
        part = "the handed-over DOFs' " if in_part else ""
        return f"{what}: {part}prescribed motion replaced by the optimiser's"
    if d.input is not None:
        return f"Input({d.kind!r}): driven by the optimiser's actuator"
    if in_part:
        return ""  # _split refuses it
    return f"{what} kept, in parallel with the optimiser's actuator (effort = the actuator's part)"


def hand_over(model: Model, controls) -> tuple[Handover | None, list[str]]:
    """The assembled copy of ``model`` with ``controls`` handed to the optimiser, and the
    problems found (the handover is None when there are any)."""
    problems: list[str] = []
    try:
        model.validate()
    except ValueError as exc:
        return None, [str(exc)]
    wanted = _parse(model, list(controls), problems)
    for b in model.bodies:
        if b.parent is not None and b.drive is not None and b.drive.input is not None and b.name not in wanted:
            problems.append(f"joint {b.name!r} has an Input drive but is not among the controls; "
                            f"hand it over or give it a drive")
    motors = {n: mo for n, mo in motors_of(model).items() if n in controls}
    for n, mo in motors_of(model).items():
        if isinstance(mo.source, Input) and n not in motors:
            problems.append(f"motor {n!r} takes its voltage as an Input but is not among the controls")
    voltage = {n: replace(mo, source=Input("voltage")) for n, mo in motors.items()}
    bodies, segments, links = [], {}, []
    notes = {n: "motor: its voltage handed to the optimiser (its own source the first guess)"
             for n in motors}
    for b in model.bodies:
        if b.drive is not None and getattr(b.drive, "coupled", False) and b.drive.motor.name in voltage:
            new = voltage[b.drive.motor.name]   # the motor's voltage handed over: one motor for all its joints
            b = replace(b, drive=new if isinstance(b.drive, DCMotor) else replace(b.drive, motor=new))
        if b.parent is None or b.joint is None or b.joint.dof == 0:
            bodies.append(b)
            continue
        if b.name in wanted:
            notes[b.name] = _note(b, len(wanted[b.name]) < b.joint.dof, problems)
        if b.name not in wanted:
            bodies.append(b)
        elif len(wanted[b.name]) == b.joint.dof:
            bodies.append(replace(b, drive=_actuator(b.drive)))
        else:
            chain, segs = _split(b, wanted[b.name], problems)
            bodies += chain
            links += [name for name, _ in segs[:-1]]
            segments[b.name] = segs
            continue
        segments[b.name] = ((b.name, tuple(range(b.joint.dof))),)
    if problems:
        return None, problems
    internal = copy.copy(model)
    internal.bodies = bodies
    internal.wrenches = list(model.wrenches)
    system = assemble(internal)
    h = Handover(model, internal, system, (), segments, tuple(links),
                 {n: mo.source for n, mo in motors.items()}, notes)
    controls_c = tuple(c for joint in wanted for c in h.coordinates(joint)
                       if c.index in wanted[joint]) + tuple(c for n in motors for c in h.coordinates(n))
    return replace(h, controls=controls_c), []
