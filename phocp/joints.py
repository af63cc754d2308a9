"""Joints: the kinematic pair between a body and its parent (thesis 4.4).

A joint is described in the parent's frame at the start (joint coordinate 0, where the
child sits at the ``pose`` it was given). Axes are normalised; a zero axis is refused.

- ``Revolute(axis, point)``: rotation about ``axis`` through ``point``, ``S = (w, point x w)``.
- ``Prismatic(axis)``: translation along ``axis``, ``S = (0, v)``.
- ``Screw(axis, point, pitch)``: rotation with ``pitch`` metres along the axis per radian,
  ``S = (w, point x w + pitch w)``.
- ``Fixed()``: no relative motion.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Joint", "Revolute", "Prismatic", "Screw", "Fixed"]


def _unit(axis, name: str, problems: list[str]) -> np.ndarray:
    a = np.asarray(axis, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        problems.append(f"joint of {name!r}: axis must be 3 finite numbers, got {axis!r}")
        return np.zeros(3)
    n = np.linalg.norm(a)
    if n < 1e-12:
        problems.append(f"joint of {name!r}: axis {tuple(a)} is zero; give a direction")
        return np.zeros(3)
    return a / n


def _point(point, name: str, problems: list[str]) -> np.ndarray:
    p = np.asarray(point, dtype=float).reshape(-1)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        problems.append(f"joint of {name!r}: point must be 3 finite numbers, got {point!r}")
        return np.zeros(3)
    return p


class Joint:
    """Base class: ``twists(name)`` returns the 6 x dof unit twists in the parent frame and
    the problems found (the owning body's name goes into every message)."""
    dof = 1

    def twists(self, name: str) -> tuple[np.ndarray, list[str]]:
        raise NotImplementedError


@dataclass(frozen=True)
class Revolute(Joint):
    axis: tuple = (1.0, 0.0, 0.0)
    point: tuple = (0.0, 0.0, 0.0)

    def twists(self, name):
        problems: list[str] = []
        w, r = _unit(self.axis, name, problems), _point(self.point, name, problems)
        return np.concatenate([w, np.cross(r, w)]).reshape(6, 1), problems


@dataclass(frozen=True)
class Prismatic(Joint):
    axis: tuple = (1.0, 0.0, 0.0)

    def twists(self, name):
        problems: list[str] = []
        v = _unit(self.axis, name, problems)
        return np.concatenate([np.zeros(3), v]).reshape(6, 1), problems


@dataclass(frozen=True)
class Screw(Joint):
    axis: tuple = (1.0, 0.0, 0.0)
    point: tuple = (0.0, 0.0, 0.0)
    pitch: float = 0.0

    def twists(self, name):
        problems: list[str] = []
        w, r = _unit(self.axis, name, problems), _point(self.point, name, problems)
        if not np.isfinite(self.pitch):
            problems.append(f"joint of {name!r}: pitch must be finite, got {self.pitch!r}")
        return np.concatenate([w, np.cross(r, w) + self.pitch * w]).reshape(6, 1), problems


@dataclass(frozen=True)
class Fixed(Joint):
    dof = 0

    def twists(self, name):
        return np.zeros((6, 0)), []
