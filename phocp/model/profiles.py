"""Time profiles for drives: functions of a CasADi time symbol, with exact derivatives.

A :class:`Profile` wraps ``fn(t)`` and says what its value is: ``quantity="rate"`` (a joint
velocity, rad/s or m/s: what :class:`phocp.Velocity` prescribes), ``quantity="angle"`` (the
joint coordinate itself from t = 0, rad or m, 0 at the pose given: ``Velocity`` starts the
joint at its value at t = 0 and prescribes its time derivative) or ``quantity="effort"`` (for :class:`phocp.Effort`). Where it is known in
closed form a profile also carries its antiderivative ``integral``, so that a prescribed
joint's angle is exact rather than integrated (sine, cosine, harmonics, constant, smooth
step). Every profile here is smooth where the thesis's wave generators were, so the joint
accelerations the dynamics need are exact symbolic derivatives, never differences.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

__all__ = ["Profile", "sine", "cosine", "harmonics", "smooth_step", "burst", "samples", "constant"]

_QUANTITIES = ("rate", "angle", "effort")


@dataclass(frozen=True)
class Profile:
    """A scalar function of time ``fn(t)``; ``quantity`` is "rate", "angle" or "effort"."""
    fn: Callable
    quantity: str = "rate"
    label: str = "profile"
    integral: Callable | None = None

    def __post_init__(self):
        if self.quantity not in _QUANTITIES:
            raise ValueError(f"profile {self.label!r}: quantity must be one of {_QUANTITIES}, "
                             f"got {self.quantity!r}")

    def __call__(self, t):
        return self.fn(t)

    def derivative(self) -> "Profile":
        """The exact time derivative (an angle profile's derivative is a rate)."""
        t = ca.SX.sym("t")
        d = ca.Function("profile_rate", [t], [ca.jacobian(self.fn(t), t)])
        quantity = "rate" if self.quantity == "angle" else self.quantity
        return Profile(lambda s: d(s), quantity, f"d/dt {self.label}", self.fn)

    def numeric(self, t) -> np.ndarray:
        """Values at numeric times (for plots and checks)."""
        s = ca.SX.sym("t")
        f = ca.Function("f", [s], [self.fn(s)])
        return np.array([float(f(ti)) for ti in np.atleast_1d(t)])


def constant(value: float, quantity: str = "rate") -> Profile:
    """A constant value."""
    return Profile(lambda t: value + 0 * t, quantity, f"constant({value})", lambda t: value * t)


def sine(amplitude: float, frequency: float, phase: float = 0.0, offset: float = 0.0,
         quantity: str = "rate") -> Profile:
    """``offset + amplitude sin(2 pi frequency t + phase)``; frequency in Hz."""
    w = 2 * np.pi * frequency
    return Profile(lambda t: offset + amplitude * ca.sin(w * t + phase), quantity,
                   f"sine(A={amplitude}, f={frequency})",
                   lambda t: offset * t - amplitude / w * ca.cos(w * t + phase))


def cosine(amplitude: float, frequency: float, phase: float = 0.0, offset: float = 0.0,
           quantity: str = "rate") -> Profile:
    """``offset + amplitude cos(2 pi frequency t + phase)``; frequency in Hz."""
    return sine(amplitude, frequency, phase + np.pi / 2, offset, quantity)


def harmonics(amplitudes, frequency: float, phases=None, offset: float = 0.0,
              quantity: str = "rate") -> Profile:
    """``offset + sum_k a_k sin(2 pi k frequency t + phi_k)``, k = 1, 2, ...: a Fourier series."""
    a = np.asarray(amplitudes, dtype=float)
    ph = np.zeros_like(a) if phases is None else np.asarray(phases, dtype=float)
    w = 2 * np.pi * frequency
    terms = list(enumerate(zip(a, ph), start=1))
    return Profile(lambda t: offset + sum(ak * ca.sin(k * w * t + pk) for k, (ak, pk) in terms),
                   quantity, f"harmonics(f={frequency}, n={len(a)})",
                   lambda t: offset * t - sum(ak / (k * w) * ca.cos(k * w * t + pk)
                                              for k, (ak, pk) in terms))


def smooth_step(t0: float, t1: float, value0: float = 0.0, value1: float = 1.0,
                quantity: str = "rate") -> Profile:
    """From value0 before t0 to value1 after t1 along a quintic with zero first and second
    derivatives at both ends (C2, so a rate profile gives a continuous acceleration)."""
    if not t1 > t0:
        raise ValueError(f"smooth_step: need t1 > t0, got t0={t0}, t1={t1}")

    def s_of(t):
        return ca.fmin(ca.fmax((t - t0) / (t1 - t0), 0), 1)

    def fn(t):
        s = s_of(t)
        return value0 + (value1 - value0) * s ** 3 * (10 - 15 * s + 6 * s * s)

    def integral(t):
        s = s_of(t)
        area = (t1 - t0) * s ** 4 * (2.5 - 3 * s + s * s) + ca.fmax(t - t1, 0)
        return value0 * t + (value1 - value0) * area
    return Profile(fn, quantity, f"smooth_step({t0}->{t1})", integral)


def burst(profile: Profile, period: float, start_on: bool = True) -> Profile:
    """``profile`` during every other period (on, off, on, ...), zero in between: the
    thesis's one-wing-per-stroke tuck. Use a profile that vanishes with its derivative at
    period boundaries (e.g. ``1 - cos``) so the switch is smooth."""
    on = 0 if start_on else 1

    def fn(t):
        active = ca.fmod(ca.floor(t / period), 2) == on
        return ca.if_else(active, profile(t), 0 * t)
    return Profile(fn, profile.quantity, f"burst({profile.label}, T={period})")


def samples(times, values, quantity: str = "rate") -> Profile:
    """Cubic B-spline through sampled values (held smooth between samples)."""
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if times.ndim != 1 or times.shape != values.shape or len(times) < 4:
        raise ValueError("samples: times and values must be 1-D, of equal length, at least 4")
    if np.any(np.diff(times) <= 0):
        raise ValueError("samples: times must increase strictly")
    spline = ca.interpolant("samples", "bspline", [times], values)
    return Profile(lambda t: spline(t), quantity, f"samples(n={len(times)})")
