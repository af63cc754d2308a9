"""Drives: what acts on a joint's actuator port (thesis 4.5, 5.2).

The port carries an effort ``tau`` (torque or force along the joint) and a flow ``qdot``;
its power ``tau * qdot`` enters the joint, which passes it on to parent and child without
loss. A drive is one of two causalities:

- a *flow source* (``prescribed = True``): it imposes ``qdot(t)`` and the joint returns the
  effort it takes, ``tau = S_c.T W_c`` (``rate(t)`` gives ``qdot``);
- an *effort source* (``prescribed = False``): it imposes ``tau = effort(t, q, qdot)`` and the
  joint's acceleration follows from the dynamics; ``potential(q)`` is the energy it stores
  (a spring's), so that only its non-conservative power is booked as work.

A joint with no drive is free: ``tau = 0``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca

from .profiles import Profile

__all__ = ["Drive", "Velocity", "Effort", "SpringDamper"]


class Drive:
    """Base class of the actuator-port protocol described in the module docstring."""
    prescribed = False

    def effort(self, t, q, qd):
        return 0 * q

    def potential(self, q):
        return 0 * q

    def problems(self, name: str) -> list[str]:
        return []


def _check_time_function(fn, what: str) -> list[str]:
    t = ca.SX.sym("t")
    try:
        e = ca.SX(fn(t))
    except Exception as exc:  # a user function that cannot take a CasADi symbol
        return [f"{what}: cannot be evaluated on a CasADi time symbol ({exc})"]
    if e.numel() != 1:
        return [f"{what}: must return a scalar, got shape {e.shape}"]
    extra = [s.name() for s in ca.symvar(e) if not ca.is_equal(s, t)]
    if extra:
        return [f"{what}: must be a function of time alone, depends on {extra}"]
    v = float(ca.Function("f", [t], [e])(0.0))
    if not (v == v and abs(v) != float("inf")):
        return [f"{what}: evaluates to {v} at t = 0"]
    return []


@dataclass(frozen=True)
class Velocity(Drive):
    """Prescribed joint velocity (a flow source). ``profile`` is a :class:`Profile` or any
    ``fn(t)`` of a CasADi symbol; an angle profile is differentiated exactly."""
    profile: Callable
    prescribed = True

    def rate(self, t):
        p = self.profile
        if isinstance(p, Profile) and p.quantity == "angle":
            return p.derivative()(t)
        return p(t)

    def angle(self, t):
        """The joint's displacement since t = 0 in closed form, or None (then it is integrated)."""
        p = self.profile
        if isinstance(p, Profile) and p.quantity == "angle":
            return p(t) - p(0 * t)
        if isinstance(p, Profile) and p.integral is not None:
            return p.integral(t) - p.integral(0 * t)
        return None

    def problems(self, name):
        p = self.profile
        if isinstance(p, Profile) and p.quantity == "effort":
            return [f"drive of {name!r}: Velocity needs a rate or angle profile, got an effort profile"]
        if not callable(p):
            return [f"drive of {name!r}: Velocity needs a profile or function of t, got {p!r}"]
        return _check_time_function(self.rate, f"drive of {name!r}")


@dataclass(frozen=True)
class Effort(Drive):
    """Prescribed joint torque or force: a :class:`Profile` of t, or ``fn(t, q, qdot)``."""
    fn: Callable

    def effort(self, t, q, qd):
        if isinstance(self.fn, Profile):
            return self.fn(t)
        return self.fn(t, q, qd)

    def problems(self, name):
        if not callable(self.fn):
            return [f"drive of {name!r}: Effort needs a profile or fn(t, q, qdot), got {self.fn!r}"]
        return []


@dataclass(frozen=True)
class SpringDamper(Drive):
    """Passive joint: ``tau = -k (q - rest) - c qdot`` (the thesis's flexible-wing joint)."""
    k: float
    c: float = 0.0
    rest: float = 0.0

    def effort(self, t, q, qd):
        return -self.k * (q - self.rest) - self.c * qd

    def potential(self, q):
        return 0.5 * self.k * (q - self.rest) ** 2

    def problems(self, name):
        if not (self.k >= 0 and self.c >= 0):
            return [f"drive of {name!r}: SpringDamper needs k >= 0 and c >= 0, got k={self.k}, c={self.c}"]
        return []
