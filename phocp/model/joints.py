"""Joints: the kinematic pair between a body and its parent (thesis 4.4).

A joint is described in the parent's frame at the start (joint coordinate 0, where the
child sits at the ``pose`` it was given). Axes are normalised; a zero axis is refused.

- ``Revolute(axis, point)``: rotation about ``axis`` through ``point``, ``S = (w, point x w)``.
- ``Prismatic(axis)``: translation along ``axis``, ``S = (0, v)``.
- ``Screw(axis, point, pitch)``: rotation with ``pitch`` metres along the axis per radian,
  ``S = (w, point x w + pitch w)``.
- ``Fixed()``: no relative motion.
- ``MultiDof(point, dofs)``: up to six DOFs at one point, of ``rx, ry, rz`` (rotations about
  the parent's x, y, z through ``point``) and ``x, y, z`` (translations along them), with
  shorthands ``Universal``, ``Spherical``, ``Cylindrical``, ``Planar``, ``Free6``.

A joint of k DOFs has coordinates ``q = (q_1..q_k)`` and unit twists ``S_1..S_k`` given in the
parent frame at q = 0; its pose is the product of exponentials
``H_p_c(q) = exp(S_1 q_1) exp(S_2 q_2) ... exp(S_k q_k) H_p_c(0)``: the first DOF is the
outermost (its axis fixed in the parent), each later one is carried by those before it (a
gimbal in the listed order). The drive's components are the rates of these coordinates,
and the child's twist is the exact time derivative of this pose,
``T_c = Ad(H_p_c^-1) (T_p + sum_j Ad(P_{j-1}) S_j qdot_j)`` with
``P_{j-1} = exp(S_1 q_1) ... exp(S_{j-1} q_{j-1})`` (not the thesis's constant 6 x k matrix,
which is exact only while at most one rotation moves). Euler-type coordinates have a
gimbal lock where two rotation axes line up (``Spherical``: at ry = +-90 deg).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Joint", "Revolute", "Prismatic", "Screw", "Fixed", "MultiDof", "Universal",
           "Spherical", "Cylindrical", "Planar", "Free6", "DOF_NAMES"]

DOF_NAMES = ("rx", "ry", "rz", "x", "y", "z")


def _unit(axis, name: str, problems: list[str]) -> np.ndarray:
    a = np.asarray(axis, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        problems.append(f"joint of {name!r}: axis must be 3 finite numbers, got {axis!r}")
        return np.zeros(3)
    n = np.linalg.norm(a)
    if n < 1e-12:
        problems.append(f"joint of {name!r}: axis {axis!r} is zero; give a direction")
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
        """The unit twists ``S`` (6, dof) of the joint in the child's frame, and the problems of its description (each naming ``name``)."""
        raise NotImplementedError

    def dof_names(self) -> tuple[str, ...]:
        """Labels of the coordinates (empty for a one-DOF joint: it is named by its body)."""
        return ()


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


def _elementary(d: str, r: np.ndarray) -> np.ndarray:
    k = DOF_NAMES.index(d)
    e = np.eye(3)[k % 3]
    return np.concatenate([e, np.cross(r, e)]) if k < 3 else np.concatenate([np.zeros(3), e])


@dataclass(frozen=True)
class MultiDof(Joint):
    """Several DOFs at one point, in the listed order (outermost first); see the module."""
    point: tuple = (0.0, 0.0, 0.0)
    dofs: tuple = ("rx",)

    @property
    def dof(self) -> int:
        return len(self.dofs)

    def dof_names(self):
        return tuple(self.dofs)

    def twists(self, name):
        problems: list[str] = []
        r = _point(self.point, name, problems)
        dofs = tuple(self.dofs)
        bad = [d for d in dofs if d not in DOF_NAMES]
        if bad or not dofs:
            problems.append(f"joint of {name!r}: dofs must be a non-empty selection of "
                            f"{DOF_NAMES}, got {dofs!r}")
            return np.zeros((6, 0)), problems
        if len(set(dofs)) != len(dofs):
            problems.append(f"joint of {name!r}: a DOF is listed twice in {dofs}")
        return np.stack([_elementary(d, r) for d in dofs], axis=1), problems


def Universal(point=(0.0, 0.0, 0.0), axes=("x", "z")) -> MultiDof:
    """Two rotations through ``point``: about the parent's ``axes[0]``, then the carried ``axes[1]``."""
    return MultiDof(point, tuple("r" + a for a in axes))


def Spherical(point=(0.0, 0.0, 0.0), order=("z", "y", "x")) -> MultiDof:
    """Three rotations through ``point`` in ``order`` (default yaw, pitch, roll; gimbal lock
    when the middle angle reaches +-90 deg)."""
    return MultiDof(point, tuple("r" + a for a in order))


def Cylindrical(axis: str = "x", point=(0.0, 0.0, 0.0)) -> MultiDof:
    """Translation along the parent's ``axis`` and rotation about it through ``point``."""
    return MultiDof(point, (axis, "r" + axis))


def Planar(normal: str = "z", point=(0.0, 0.0, 0.0)) -> MultiDof:
    """Translations in the plane normal to ``normal``, then rotation about it through ``point``."""
    inplane = tuple(a for a in "xyz" if a != normal)
    return MultiDof(point, (*inplane, "r" + normal))


def Free6(point=(0.0, 0.0, 0.0)) -> MultiDof:
    """All six DOFs: translations x, y, z, then rotations z, y, x through ``point``."""
    return MultiDof(point, ("x", "y", "z", "rz", "ry", "rx"))
