"""Drives: what acts on a joint's actuator port (thesis 4.5, 5.2).

The port carries an effort ``tau`` (torque or force along each joint coordinate) and a flow
``qdot``; its power ``tau . qdot`` enters the joint, which passes it on to parent and child
without loss. A drive is one of three kinds (for a joint of k DOFs every quantity is a
k-vector, one component per coordinate, in the joint's order):

- a *flow source* (``prescribed = True``): it imposes ``qdot(t)`` and the joint returns the
  effort it takes, ``tau = S_c.T W_c`` (``rate(t)``; ``angle(t)`` the displacement in closed
  form where the profile has one);
- an *effort source*: it imposes ``tau = effort(t, q, qdot)`` and the joint's acceleration
  follows from the dynamics; ``potential(q)`` is the energy it stores (a spring's), so that
  only its non-conservative power is booked as work;
- an *input* (:class:`Input`): a signal ``u`` supplied from outside, the joint's acceleration
  or its effort; this is how optimal control hands joints to the optimiser.

A joint with no drive is free: ``tau = 0``. A new drive subclasses :class:`Drive` and
overrides ``effort``/``potential`` (effort source) or sets ``prescribed`` and ``rate``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from .profiles import Profile

__all__ = ["Drive", "Velocity", "Effort", "SpringDamper", "Input", "VoltageSource", "DCMotor",
           "CrankRod"]


class Drive:
    """Base class of the actuator-port protocol described in the module docstring."""
    prescribed = False
    input = None
    coupled = False  # a motor or transmission: its own states, maybe several joints

    def effort(self, t, q, qd):
        """The effort the drive imposes at time t, coordinates q and rates qd (CasADi expressions)."""
        return 0 * q

    def potential(self, q):
        """The energy the drive stores at coordinates q (a spring's); zero for most drives."""
        return ca.sum1(0 * q)

    def size(self) -> int | None:
        """Components the drive has (None: as many as its joint)."""
        return None

    def problems(self, name: str, dof: int) -> list[str]:
        """What is wrong with this drive on joint ``name`` of ``dof`` DOFs (empty: nothing)."""
        n = self.size()
        if n is not None and n != dof:
            return [f"drive of {name!r}: has {n} component(s) but its joint has {dof} DOF(s)"]
        return []


def _components(p) -> tuple:
    return tuple(p) if isinstance(p, (list, tuple)) else (p,)


def _check_function(fn, what: str, dof: int = 0) -> list[str]:
    """Problems of a user function: ``fn(t)`` of time alone returning a scalar (``dof = 0``),
    or an effort ``fn(t, q, qdot)`` returning ``dof`` values; finite at t = 0 (and rest)."""
    t, q, qd = ca.SX.sym("t"), ca.SX.sym("q", dof), ca.SX.sym("qdot", dof)
    args, call, size = ([t], "", 1) if dof == 0 else ([t, q, qd], " fn(t, q, qdot)", dof)
    try:
        value = fn(*args)
    except Exception as exc:  # a user function that cannot take CasADi symbols
        return [f"{what}:{call} cannot be evaluated on CasADi symbols ({exc})"]
    parts = value if isinstance(value, (list, tuple)) else [value]
    bad = [v for v in parts if isinstance(v, bool) or not isinstance(
        v, (int, float, np.number, np.ndarray, ca.SX, ca.DM, ca.MX))]
    if bad:
        return [f"{what}:{call} must return a number or CasADi expression (write it with ca.sin, "
                f"ca.if_else, ...), got {type(bad[0]).__name__} {bad[0]!r}"]
    try:
        e = ca.SX(ca.vertcat(*parts))
    except Exception as exc:
        return [f"{what}:{call} must return numbers or CasADi expressions, got {value!r} ({exc})"]
    if e.numel() != size:
        return [f"{what}:{call} must return {size} value(s), got shape {e.shape}"]
    extra = [s.name() for s in ca.symvar(e) if not any(ca.depends_on(a, s) for a in args)]
    if extra:
        return [f"{what}: must be a function of {'time alone' if dof == 0 else 't, q and qdot'}, "
                f"depends on {extra}"]
    v = np.array(ca.Function("f", args, [e])(*[0.0 * np.ones(a.numel()) for a in args])).ravel()
    if not np.all(np.isfinite(v)):
        at = "t = 0" if dof == 0 else "t = 0 (q = qdot = 0)"
        return [f"{what}: evaluates to {v[~np.isfinite(v)][0]} at {at}"]
    return []


@dataclass(frozen=True)
class Velocity(Drive):
    """Prescribed joint velocity (a flow source). ``profile``: a :class:`Profile` or any
    ``fn(t)`` of a CasADi symbol, or a list of them for a multi-DOF joint; an angle profile
    is differentiated exactly."""
    profile: Callable | tuple
    prescribed = True

    def size(self):
        return len(_components(self.profile))

    def rate(self, t):
        """The prescribed joint rate ``qdot(t)`` (one component per coordinate)."""
        return ca.vertcat(*[p.derivative()(t) if isinstance(p, Profile) and p.quantity == "angle"
                            else p(t) for p in _components(self.profile)])

    def angle(self, t):
        """The joint coordinate in closed form, or None (then it is integrated from
        :meth:`start`): an angle profile's own value, a rate profile's integral since t = 0."""
        parts = []
        for p in _components(self.profile):
            if isinstance(p, Profile) and p.quantity == "angle":
                parts.append(p(t))
            elif isinstance(p, Profile) and p.integral is not None:
                parts.append(p.integral(t) - p.integral(0 * t))
            else:
                return None
        return ca.vertcat(*parts)

    def start(self) -> list[float]:
        """The joint coordinate at t = 0: an angle profile's value there, else 0 (the pose given)."""
        return [float(ca.evalf(p(ca.DM(0)))) if isinstance(p, Profile) and p.quantity == "angle" else 0.0
                for p in _components(self.profile)]

    def problems(self, name, dof):
        out = super().problems(name, dof)
        for k, p in enumerate(_components(self.profile)):
            what = f"drive of {name!r}" + (f" (component {k})" if dof > 1 else "")
            if isinstance(p, Profile) and p.quantity == "effort":
                out.append(f"{what}: Velocity needs a rate or angle profile, got an effort profile")
            elif not callable(p):
                out.append(f"{what}: Velocity needs a profile or function of t, got {p!r}")
            else:
                fn = p.derivative() if isinstance(p, Profile) and p.quantity == "angle" else p
                out += _check_function(fn, what)
        return out


@dataclass(frozen=True)
class Effort(Drive):
    """Prescribed joint torque or force: a :class:`Profile` of t (or a list of them), or
    ``fn(t, q, qdot)`` returning one value per joint coordinate."""
    fn: Callable | tuple

    def size(self):
        return len(self.fn) if isinstance(self.fn, (list, tuple)) else (
            1 if isinstance(self.fn, Profile) else None)

    def effort(self, t, q, qd):
        if isinstance(self.fn, (list, tuple, Profile)):
            return ca.vertcat(*[p(t) for p in _components(self.fn)])
        return ca.vertcat(self.fn(t, q, qd))

    def problems(self, name, dof):
        parts = _components(self.fn)
        if not all(callable(p) for p in parts):
            return [f"drive of {name!r}: Effort needs a profile or fn(t, q, qdot), got {self.fn!r}"]
        out, what = super().problems(name, dof), f"drive of {name!r}"
        rates = [k for k, p in enumerate(parts) if isinstance(p, Profile) and p.quantity != "effort"]
        if rates:
            p = parts[rates[0]]
            out.append(f"{what}: Effort takes effort profiles (quantity='effort'), got the "
                       f"{p.quantity} profile {p.label!r}; a motion is Velocity(profile)")
        if out:
            return out
        if not isinstance(self.fn, (list, tuple, Profile)):
            return _check_function(self.fn, what, dof)
        return [m for k, p in enumerate(parts)
                for m in _check_function(p, what + (f" (component {k})" if dof > 1 else ""))]


@dataclass(frozen=True)
class SpringDamper(Drive):
    """Passive joint: ``tau = -k (q - rest) - c qdot`` (the thesis's flexible-wing joint).
    Scalars apply to every coordinate of a multi-DOF joint; sequences give one per coordinate."""
    k: float | tuple
    c: float | tuple = 0.0
    rest: float | tuple = 0.0

    def _params(self):
        return tuple(ca.DM(np.atleast_1d(np.asarray(v, dtype=float))) for v in (self.k, self.c, self.rest))

    def size(self):
        lens = {np.size(v) for v in (self.k, self.c, self.rest) if np.ndim(v) > 0}
        return lens.pop() if len(lens) == 1 else None

    def effort(self, t, q, qd):
        k, c, rest = self._params()
        return -k * (q - rest) - c * qd

    def potential(self, q):
        k, _, rest = self._params()
        return 0.5 * ca.sum1(k * (q - rest) ** 2)

    def problems(self, name, dof):
        vals = [np.asarray(v, dtype=float) for v in (self.k, self.c, self.rest)]
        lens = {v.size for v in vals if v.ndim > 0}
        if len(lens) > 1:
            return [f"drive of {name!r}: SpringDamper k, c, rest have different lengths {sorted(lens)}"]
        if not all(np.all(np.isfinite(v)) for v in vals) or np.any(vals[0] < 0) or np.any(vals[1] < 0):
            return [f"drive of {name!r}: SpringDamper needs finite k >= 0 and c >= 0, "
                    f"got k={self.k}, c={self.c}"]
        return super().problems(name, dof)


@dataclass(frozen=True)
class Input(Drive):
    """The joint is driven by an outside signal ``u``: ``kind="acceleration"`` makes
    ``qddot = u`` (q and qdot are states; the effort it takes is computed), ``kind="effort"``
    makes ``tau = u``. :func:`phocp.simulate` takes the signals as ``inputs={joint: fn(t)}``;
    the optimal-control transcription makes them decision variables.

    ``passive``: an effort source acting in parallel with the actuator (a
    :class:`SpringDamper`, or an :class:`Effort`), with ``kind="acceleration"``: the joint
    takes ``tau_actuator + passive.effort(t, q, qdot)``, ``Result.effort`` is the
    actuator's part alone, and the passive part's potential is stored as a spring's is.
    This is how a spring-damper joint handed to the optimiser keeps its spring."""
    kind: str = "acceleration"
    passive: Drive | None = None

    @property
    def input(self):
        """The kind of outside signal: ``acceleration`` or ``effort``."""
        return self.kind

    def effort(self, t, q, qd):
        return self.passive.effort(t, q, qd) if self.passive is not None else 0 * q

    def potential(self, q):
        return self.passive.potential(q) if self.passive is not None else ca.sum1(0 * q)

    def problems(self, name, dof):
        if self.kind == "voltage":
            return [f"drive of {name!r}: Input('voltage') is a motor's source "
                    f"(DCMotor(source=Input('voltage'))), not a joint's drive"]
        if self.kind not in ("acceleration", "effort"):
            return [f"drive of {name!r}: Input kind must be 'acceleration' or 'effort', got {self.kind!r}"]
        if self.passive is None:
            return []
        p = self.passive
        if self.kind != "acceleration" or not isinstance(p, Drive) or p.prescribed or p.coupled \
                or p.input is not None:
            return [f"drive of {name!r}: Input(passive=...) takes an effort source (SpringDamper, "
                    f"Effort) beside an acceleration input, got kind {self.kind!r} with {p!r}"]
        return p.problems(name, dof)


# -- motors and transmissions: drives with states of their own -----------------------------

@dataclass(frozen=True)
class VoltageSource:
    """A regulated voltage ``V(t)`` (volts): a :class:`Profile` or any fn of t."""
    profile: Callable

    def __call__(self, t):
        return self.profile(t)


@dataclass(frozen=True, eq=False)
class DCMotor(Drive):
    """A DC motor fed by a :class:`VoltageSource` (thesis 5.9), as a drive with states.

    Electrical: ``L di/dt = V - R i - Ke w``; mechanical, on the rotor angle theta with
    ``w = dtheta/dt``: ``J_rotor dw/dt = Kt i - b w - sum_j tau_j dq_j/dtheta``, where tau_j is
    the effort each joint it drives takes. Used directly as a joint's drive it turns the joint
    through a gear, ``q = theta / gear``; wrapped in :class:`CrankRod` it flaps one or two
    joints. ``L = 0`` makes the current algebraic, ``i = (V - Ke w) / R``. Its stored energy
    (``J w^2 / 2 + L i^2 / 2``) is part of the model's, and the work booked for it is what
    the source delivers less the resistive and friction losses, so the energy balance of the
    whole model still closes; ``Result["motor/<name>/..."]`` holds current, speed, and the
    electrical work, losses and stored energy (power continuity). ``name`` defaults to the
    (first) joint the motor drives; two motors of one model must have different names.
    """
    R: float
    L: float
    Kt: float
    Ke: float
    J_rotor: float
    b: float = 0.0
    gear: float = 1.0
    source: VoltageSource | None = None
    name: str | None = None
    speed: float = 0.0
    coupled = True

    @property
    def motor(self) -> "DCMotor":
        """The motor itself (a :class:`CrankRod` has its motor as a field)."""
        return self

    def transmission(self, theta):
        """The joint angle as a function of the rotor angle."""
        return theta / self.gear

    def problems(self, name, dof):
        out = super().problems(name, 1) if dof == 1 else [
            f"drive of {name!r}: a motor drives a one-DOF joint, its joint has {dof}"]
        vals = (self.R, self.L, self.Kt, self.Ke, self.J_rotor, self.b)
        if not all(np.isfinite(v) for v in vals) or self.R <= 0 or min(self.L, self.J_rotor, self.b) < 0:
            out.append(f"motor {self.name!r} (drive of {name!r}): needs R > 0 and L, J_rotor, b >= 0")
        if not self.gear or not np.isfinite(self.gear):
            out.append(f"motor {self.name!r}: gear must be a finite non-zero ratio, got {self.gear}")
        if not np.isfinite(self.speed):
            out.append(f"motor {self.name!r}: speed (the rotor's at the start, rad/s) must be finite")
        if isinstance(self.source, Input) and self.source.kind == "voltage":
            pass   # the voltage is a signal from outside (simulate's inputs, or the optimiser)
        elif self.source is None or not callable(self.source):
            out.append(f"motor {self.name!r}: needs a source=VoltageSource(profile) or Input('voltage')")
        else:
            out += _check_function(self.source, f"voltage of motor {self.name!r}")
        return out


@dataclass(frozen=True, eq=False)
class CrankRod(Drive):
    """A crank on the motor's output shaft (angle ``phi = theta / gear``) pushing, through a
    rod, a lever on the joint (thesis 5.9, fig 5.32c). In the plane of the joint's rotation,
    with the hinge at the origin: the crank turns about ``offset`` with radius ``crank``, the
    rod of length ``rod`` joins the crank pin to the lever's end at ``lever`` from the hinge;
    the joint angle follows from closing the loop (q = 0 at phi = 0):
    ``q(phi) = beta(phi) + branch * acos((lever^2 + d^2 - rod^2) / (2 lever d)) - q0``, d and
    beta the crank pin's distance and direction from the hinge. One CrankRod may drive
    several joints (the same angle each: mirror their axes for a left and right wing)."""
    motor: DCMotor
    crank: float
    rod: float
    lever: float
    offset: tuple = (0.0, -0.05)
    branch: float = 1.0
    coupled = True

    def _absolute(self, phi):
        cu, cw = self.offset
        pu, pw = cu + self.crank * ca.cos(phi), cw + self.crank * ca.sin(phi)
        d = ca.sqrt(pu * pu + pw * pw)
        cosg = (self.lever ** 2 + d * d - self.rod ** 2) / (2 * self.lever * d)
        return ca.atan2(pw, pu) + self.branch * ca.acos(cosg), cosg

    def transmission(self, theta):
        """The joint angle as a function of the rotor angle ``theta`` (through the crank and rod)."""
        return self._absolute(theta / self.motor.gear)[0] - self._absolute(0.0)[0]

    def problems(self, name, dof):
        out = self.motor.problems(name, dof)
        phi = np.linspace(0, 2 * np.pi, 721)
        cosg = np.array([float(self._absolute(p)[1]) for p in phi])
        if np.any(np.abs(cosg) >= 1 - 1e-9):
            out.append(f"crank-rod of {name!r}: the loop does not close over a whole crank turn "
                       f"(check crank, rod, lever and offset)")
        return out
