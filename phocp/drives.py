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

__all__ = ["Drive", "Velocity", "Effort", "SpringDamper", "Input"]


class Drive:
    """Base class of the actuator-port protocol described in the module docstring."""
    prescribed = False
    input = None

    def effort(self, t, q, qd):
        return 0 * q

    def potential(self, q):
        return ca.sum1(0 * q)

    def size(self) -> int | None:
        """Components the drive has (None: as many as its joint)."""
        return None

    def problems(self, name: str, dof: int) -> list[str]:
        n = self.size()
        if n is not None and n != dof:
            return [f"drive of {name!r}: has {n} component(s) but its joint has {dof} DOF(s)"]
        return []


def _components(p) -> tuple:
    return tuple(p) if isinstance(p, (list, tuple)) else (p,)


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
    if not np.isfinite(v):
        return [f"{what}: evaluates to {v} at t = 0"]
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
        return ca.vertcat(*[p.derivative()(t) if isinstance(p, Profile) and p.quantity == "angle"
                            else p(t) for p in _components(self.profile)])

    def angle(self, t):
        """The joint's displacement since t = 0 in closed form, or None (then it is integrated)."""
        parts = []
        for p in _components(self.profile):
            if isinstance(p, Profile) and p.quantity == "angle":
                parts.append(p(t) - p(0 * t))
            elif isinstance(p, Profile) and p.integral is not None:
                parts.append(p.integral(t) - p.integral(0 * t))
            else:
                return None
        return ca.vertcat(*parts)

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
                out += _check_time_function(fn, what)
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
        return super().problems(name, dof)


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
    the optimal-control transcription makes them decision variables."""
    kind: str = "acceleration"

    @property
    def input(self):
        return self.kind

    def problems(self, name, dof):
        if self.kind not in ("acceleration", "effort"):
            return [f"drive of {name!r}: Input kind must be 'acceleration' or 'effort', got {self.kind!r}"]
        return []
