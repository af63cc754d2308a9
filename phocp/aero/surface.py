"""A surface's geometry: a flat plate fixed in a body, cut into strips along its span."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

_AXES = {"x": 0, "y": 1, "z": 2}


def _axis(spec, what: str):
    """A unit 3-vector from ``"x"``, ``"-y"``, ... or three numbers; or an error message."""
    if isinstance(spec, str):
        name = spec.strip().lower()
        sign = -1.0 if name.startswith("-") else 1.0
        name = name.lstrip("+-")
        if name not in _AXES:
            return None, f"{what}: axis must be 'x', 'y', 'z' (optionally signed) or 3 numbers, got {spec!r}"
        return sign * np.eye(3)[_AXES[name]], None
    try:
        v = np.asarray(spec, float).reshape(3)
    except (TypeError, ValueError):
        return None, f"{what}: axis must be 'x', 'y', 'z' (optionally signed) or 3 numbers, got {spec!r}"
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n == 0:
        return None, f"{what}: axis must be a non-zero finite vector, got {spec!r}"
    return v / n, None


def _along_span(spec, strips: int) -> np.ndarray:
    """A chord or twist at every strip's middle: a number, ``(root, tip)`` (linear) or
    ``fn(eta)`` of the span fraction."""
    eta = (np.arange(strips) + 0.5) / strips
    if callable(spec):
        return np.array([float(spec(e)) for e in eta])
    v = np.atleast_1d(np.asarray(spec, float))
    return np.full(strips, v[0]) if v.size == 1 else v[0] + (v[1] - v[0]) * eta


@dataclass(frozen=True)
class Surface:
    """A flat plate fixed in a body (body frame): strips from ``root`` (the middle of the
    root chord) along ``span_axis`` over ``span`` (m), normal ``normal_axis``, chord
    ``chord`` (m; ``(root, tip)`` for a linear taper, or ``fn(eta)`` of the span fraction: an
    elliptic planform, say) along the axis perpendicular to
    both. ``chord_axis`` points from the trailing to the leading edge (default: the
    perpendicular's direction closest to a positive coordinate axis, e.g. +x for a wing with
    span along y and normal along z); it places the quarter chord and signs the rotational
    circulation. ``strips`` equal strips, each at its middle (the midpoint rule).

    ``twist`` (rad): each strip's chord turned about the quarter-chord line, positive where it
    raises the leading edge toward the normal (so a positive twist raises that strip's angle
    of attack): a number (the whole plate), ``(root, tip)`` (linear along the span) or
    ``fn(eta)`` of the strip's span fraction ``eta`` in (0, 1) (numbers in, a number out)."""
    span: float
    chord: float | tuple
    span_axis: str | tuple = "y"
    normal_axis: str | tuple = "z"
    root: tuple = (0.0, 0.0, 0.0)
    strips: int = 8
    chord_axis: str | tuple | None = None
    twist: float | tuple | Callable = 0.0

    def frame(self):
        """``(e_s, e_c, e_n)`` unit vectors and the problems found."""
        problems = []
        e_s, p1 = _axis(self.span_axis, "span_axis")
        e_n, p2 = _axis(self.normal_axis, "normal_axis")
        problems += [p for p in (p1, p2) if p]
        if problems:
            return None, problems
        if abs(e_s @ e_n) > 1e-9:
            return None, [f"span_axis and normal_axis must be perpendicular, got {self.span_axis!r} "
                          f"and {self.normal_axis!r}"]
        if self.chord_axis is None:
            e_c = np.cross(e_s, e_n)
            e_c = e_c * np.sign(e_c[np.argmax(np.abs(e_c))])
        else:
            e_c, p = _axis(self.chord_axis, "chord_axis")
            if p:
                return None, [p]
            if abs(e_c @ e_s) > 1e-9 or abs(e_c @ e_n) > 1e-9:
                return None, ["chord_axis must be perpendicular to span_axis and normal_axis"]
        return (e_s, e_c, e_n), []

    def chords(self) -> np.ndarray:
        """The chord at every strip's middle."""
        return _along_span(self.chord, self.strips)

    def twists(self) -> np.ndarray:
        """The twist of every strip (rad), at its middle."""
        return _along_span(self.twist, self.strips)

    def strip_axes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(E_c, E_n)``, (strips, 3): every strip's chord (leading edge) and normal directions,
        the surface's turned by its twist about ``e_c x e_n``."""
        (_, e_c, e_n), _ = self.frame()
        th = self.twists()[:, None]
        return np.cos(th) * e_c + np.sin(th) * e_n, np.cos(th) * e_n - np.sin(th) * e_c

    def points(self, at: float = 0.25) -> np.ndarray:
        """(3, strips) the points ``at`` of the chord behind the leading edge (0.25: quarter
        chord, 0.5: mid-chord) at every strip's middle, body frame: on the quarter-chord line,
        which the twist turns the chord about."""
        (e_s, e_c, _), _ = self.frame()
        s = (np.arange(self.strips) + 0.5) * self.span / self.strips
        c = self.chords()
        return (np.asarray(self.root, float)[:, None] + np.outer(e_s, s) + np.outer(e_c, 0.25 * c)
                + (self.strip_axes()[0] * ((0.25 - at) * c)[:, None]).T)

    @property
    def area(self) -> float:
        return float(self.chords().sum() * self.span / self.strips)

    def problems(self) -> list[str]:
        out = []
        if not (isinstance(self.strips, (int, np.integer)) and self.strips >= 1):
            out.append(f"strips must be a positive integer, got {self.strips!r}")
        if not (np.isfinite(self.span) and self.span > 0):
            out.append(f"span must be a positive length (m), got {self.span!r}")
        try:
            c = self.chords() if callable(self.chord) and not out else np.atleast_1d(np.asarray(self.chord, float))
        except Exception:   # a chord function that cannot take a number, or text
            c = np.array([np.nan])
        if (c.size not in (1, 2) and not callable(self.chord)) or not np.all(np.isfinite(c)) or np.any(c <= 0):
            out.append(f"chord must be a positive length, (root, tip) or fn(eta) positive at every strip, "
                       f"got {self.chord!r}")
        if np.shape(self.root) != (3,) or not np.all(np.isfinite(np.asarray(self.root, float))):
            out.append(f"root must be 3 finite numbers (body frame), got {self.root!r}")
        try:
            size = None if callable(self.twist) else np.asarray(self.twist, float).size
        except (TypeError, ValueError):
            size = 0
        if size not in (None, 1, 2):
            out.append(f"twist must be an angle (rad), (root, tip) or fn(eta), got {self.twist!r}")
        elif not out:
            try:
                ok, why = bool(np.all(np.isfinite(self.twists()))), "not finite"
            except Exception as exc:   # a twist function that cannot take a number
                ok, why = False, str(exc)
            if not ok:
                out.append(f"twist must give a finite angle (rad) at every strip, got {self.twist!r} ({why})")
        return out + self.frame()[1]
