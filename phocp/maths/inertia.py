"""Generalised inertia G (6x6, thesis 3.10-3.13) of common shapes, and moving it between frames.

``G = [[J_o, m r~], [-m r~, m I]]`` for a body of mass m whose centre of mass sits at r in
the body frame and whose rotational inertia about the frame's origin is ``J_o``; the
momentum of a body moving with twist T is ``G @ T``. Every shape below is centred on its
centre of mass with its axes along the body frame's; :func:`shift`, :func:`rotate` and
:func:`transform` move it. ``axis`` arguments are one of ``"x"``, ``"y"``, ``"z"``.

A shape's G is an :class:`Inertia`: a plain 6x6 ndarray in every computation that also
remembers the :class:`Solid` it was built from, so that a body is drawn as its cylinder or
plate without saying so twice. ``shift``, ``rotate``, ``transform`` and :func:`combine` move
the solids along with G; any other arithmetic (``G1 + G2``, ``2 * G``, ``np.copy``) returns a
plain array, which is drawn as the box of the same inertia. ``solids(G)`` reads them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import lie

__all__ = ["massless", "point", "sphere", "cylinder", "box", "rod", "plate", "ellipsoid", "from_parts",
           "combine", "shift", "rotate", "transform", "mass", "com", "rotational", "check",
           "Solid", "Inertia", "solids", "SOLID_KINDS"]

SOLID_KINDS = ("box", "plate", "ellipsoid", "cylinder", "rod", "point")

_AXES = {"x": 0, "y": 1, "z": 2}


def _sizes(builder: str, **values) -> None:
    """Refuse a mass or size that is not a finite number >= 0 (mass > 0), naming it."""
    for arg, v in values.items():
        try:
            x = float(v) if np.ndim(v) == 0 and not isinstance(v, (bool, str)) else np.nan
        except (TypeError, ValueError):
            x = np.nan
        if not (np.isfinite(x) and (x > 0 if arg == "m" else x >= 0)):
            need = "a finite mass > 0" if arg == "m" else "a finite length >= 0"
            raise ValueError(f"inertia.{builder}: {arg} must be {need}, got {v!r}")


def _axis(name: str, arg: str) -> int:
    if name not in _AXES:
        raise ValueError(f"{arg}={name!r}: expected one of 'x', 'y', 'z'")
    return _AXES[name]


@dataclass(frozen=True, eq=False)
class Solid:
    """A shape to draw a body as: ``kind`` one of :data:`SOLID_KINDS`, ``size`` its full
    extents along its own x, y, z (a cylinder's or rod's axis is its z; a plate has size 0
    along its normal), ``pose`` ``H_b_s``, the pose of its centre and axes in the body frame."""
    kind: str
    size: tuple[float, float, float]
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))

    def seen_from(self, H_a_b) -> "Solid":
        """The same solid described in frame b, given ``H_a_b`` (pose of b in the current frame a)."""
        return Solid(self.kind, self.size, lie.H_inv(np.asarray(H_a_b, dtype=float)) @ self.pose)

    def to_dict(self) -> dict:
        """The solid as plain numbers (saved with a model description)."""
        return {"kind": self.kind, "size": [float(v) for v in self.size],
                "pose": np.asarray(self.pose, float).tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> "Solid":
        """The solid saved by :meth:`to_dict`."""
        return cls(d["kind"], tuple(d["size"]), np.asarray(d["pose"], dtype=float))


class Inertia(np.ndarray):
    """A 6x6 G that carries the solids it was built from (``G.solids``). Copies keep them;
    indexing, ufuncs, ``@`` and numpy functions return plain arrays; writing into it drops them."""

    def __new__(cls, G, solids=()):
        obj = np.array(G, dtype=float).view(cls)
        obj.solids = tuple(solids)
        return obj

    def __array_finalize__(self, obj):
        self.solids = getattr(obj, "solids", ()) if self.shape == (6, 6) else ()

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if "out" in kwargs:
            kwargs["out"] = _plain(kwargs["out"])
        return getattr(ufunc, method)(*_plain(inputs), **kwargs)

    def __array_function__(self, func, types, args, kwargs):
        return func(*_plain(args), **_plain(kwargs))

    def __getitem__(self, key):
        return self.view(np.ndarray)[key]

    def __setitem__(self, key, value):
        self.solids = ()
        super().__setitem__(key, value)

    def __reduce__(self):
        return (Inertia, (np.asarray(self), self.solids))


def _plain(x):
    """x with every Inertia in it (also inside tuples, lists, dicts) seen as a plain ndarray."""
    if isinstance(x, Inertia):
        return x.view(np.ndarray)
    if isinstance(x, (tuple, list)):
        return type(x)(_plain(v) for v in x)
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    return x


def solids(G) -> tuple[Solid, ...]:
    """The solids G was built from, in its frame (empty for a raw matrix)."""
    return getattr(G, "solids", ())


def _carry(G, solids_: list) -> np.ndarray:
    return Inertia(G, solids_) if solids_ else np.asarray(G, dtype=float)


def _along(axis: int) -> np.ndarray:
    """Pose whose z axis is the body's ``axis`` (a cyclic permutation, so a proper rotation)."""
    H = np.eye(4)
    H[:3, :3] = np.roll(np.eye(3), axis - 2, axis=0)
    return H


def from_parts(m: float, J_c=None, r=(0.0, 0.0, 0.0)) -> np.ndarray:
    """G of mass m with rotational inertia ``J_c`` (default none) about its centre of mass at r."""
    r = np.asarray(r, dtype=float)
    J_c = np.zeros((3, 3)) if J_c is None else J_c
    Rx = lie.skew(r)
    G = np.zeros((6, 6))
    G[:3, :3] = np.asarray(J_c, dtype=float) - m * Rx @ Rx
    G[:3, 3:] = m * Rx
    G[3:, :3] = -m * Rx
    G[3:, 3:] = m * np.eye(3)
    return G


def _principal(m: float, moments) -> np.ndarray:
    return from_parts(m, np.diag(moments))


def massless() -> np.ndarray:
    """No inertia at all: a massless link, e.g. between the joints of a chain. The model
    refuses it where a free or effort-driven DOF would then move no mass."""
    return np.zeros((6, 6))


def point(m: float) -> np.ndarray:
    """A point mass at the frame origin: no rotational inertia."""
    _sizes("point", m=m)
    return Inertia(_principal(m, (0, 0, 0)), [Solid("point", (0.0, 0.0, 0.0))])


def sphere(m: float, radius: float) -> np.ndarray:
    """Solid sphere: ``2/5 m r^2`` about every axis."""
    _sizes("sphere", m=m, radius=radius)
    return Inertia(_principal(m, [0.4 * m * radius ** 2] * 3), [Solid("ellipsoid", (2.0 * radius,) * 3)])


def ellipsoid(m: float, a: float, b: float, c: float) -> np.ndarray:
    """Solid ellipsoid with semi-axes a, b, c along x, y, z: ``Ix = m (b^2 + c^2) / 5``..."""
    _sizes("ellipsoid", m=m, a=a, b=b, c=c)
    G = _principal(m, (m * (b * b + c * c) / 5, m * (a * a + c * c) / 5, m * (a * a + b * b) / 5))
    return Inertia(G, [Solid("ellipsoid", (2.0 * a, 2.0 * b, 2.0 * c))])


def box(m: float, size) -> np.ndarray:
    """Solid box with edge lengths ``size = (lx, ly, lz)``: ``Ix = m (ly^2 + lz^2) / 12``..."""
    lx, ly, lz = size
    _sizes("box", m=m, lx=lx, ly=ly, lz=lz)
    G = _principal(m, (m * (ly ** 2 + lz ** 2) / 12, m * (lx ** 2 + lz ** 2) / 12, m * (lx ** 2 + ly ** 2) / 12))
    return Inertia(G, [Solid("box", (float(lx), float(ly), float(lz)))])


def cylinder(m: float, radius: float, length: float, axis: str = "z") -> np.ndarray:
    """Solid cylinder along ``axis``: ``m r^2 / 2`` about it, ``m (3 r^2 + L^2) / 12`` across."""
    _sizes("cylinder", m=m, radius=radius, length=length)
    k = _axis(axis, "axis")
    moments = [m * (3 * radius ** 2 + length ** 2) / 12] * 3
    moments[k] = m * radius ** 2 / 2
    return Inertia(_principal(m, moments), [Solid("cylinder", (2.0 * radius, 2.0 * radius, length), _along(k))])


def rod(m: float, length: float, axis: str = "x") -> np.ndarray:
    """Thin rod along ``axis``: ``m L^2 / 12`` across, nothing about its own axis."""
    _sizes("rod", m=m, length=length)
    k = _axis(axis, "axis")
    moments = [m * length ** 2 / 12] * 3
    moments[k] = 0.0
    return Inertia(_principal(m, moments), [Solid("rod", (0.0, 0.0, length), _along(k))])


def plate(m: float, span: float, chord: float, span_axis: str = "y",
          chord_axis: str | None = None) -> np.ndarray:
    """Thin plate of ``span`` along ``span_axis`` and ``chord`` along ``chord_axis``
    (default: x, or y when the span is along x); its normal is the third axis."""
    _sizes("plate", m=m, span=span, chord=chord)
    s = _axis(span_axis, "span_axis")
    c = _axis(chord_axis if chord_axis is not None else ("y" if s == 0 else "x"), "chord_axis")
    if c == s:
        raise ValueError(f"plate: span_axis and chord_axis are both {span_axis!r}")
    n = 3 - s - c
    moments = np.zeros(3)
    moments[s] = m * chord ** 2 / 12
    moments[c] = m * span ** 2 / 12
    moments[n] = m * (span ** 2 + chord ** 2) / 12
    size = np.zeros(3)
    size[s], size[c] = span, chord
    return Inertia(_principal(m, moments), [Solid("plate", tuple(size))])


def combine(*parts) -> np.ndarray:
    """G of one rigid body made of ``parts``, each a G about the same frame: their sum, drawn
    as every part's solids (as the box of the sum when some part carries none)."""
    every = [solids(G) for G in parts]
    return _carry(sum(np.asarray(G, dtype=float) for G in parts),
                  [s for ss in every for s in ss] if all(every) else [])


def transform(G_a: np.ndarray, H_a_b: np.ndarray) -> np.ndarray:
    """The same body's G about frame b, given G about frame a and ``H_a_b`` (pose of b in a):
    ``G_b = Ad(H_a_b).T G_a Ad(H_a_b)`` (kinetic energy is frame-independent)."""
    A = lie.Ad(np.asarray(H_a_b, dtype=float))
    return _carry(A.T @ np.asarray(G_a, dtype=float) @ A, [s.seen_from(H_a_b) for s in solids(G_a)])


def shift(G: np.ndarray, offset) -> np.ndarray:
    """G about a frame whose origin sits at ``offset`` (same axes): the parallel-axis theorem.
    ``shift(sphere(m, r), (0, -0.2, 0))`` is a sphere centred 0.2 m along +y of the frame."""
    return transform(G, lie.homogeneous(np.eye(3), offset))


def rotate(G: np.ndarray, R) -> np.ndarray:
    """G about a frame with the same origin whose axes are ``R`` (columns) in the old one."""
    return transform(G, lie.homogeneous(np.asarray(R, dtype=float), np.zeros(3)))


def mass(G: np.ndarray) -> float:
    """The mass of a generalised inertia."""
    return float(G[3, 3])


def com(G: np.ndarray) -> np.ndarray:
    """Centre of mass in the body frame (zero for a massless G)."""
    m = mass(G)
    return lie.unskew(G[:3, 3:]) / m if m > 0 else np.zeros(3)


def rotational(G: np.ndarray) -> np.ndarray:
    """Rotational inertia about the centre of mass, ``J_c = J_o + m r~ r~``."""
    Rx = lie.skew(com(G))
    return G[:3, :3] + mass(G) * Rx @ Rx


def check(G, name: str = "inertia", massless_ok: bool = True) -> list[str]:
    """Every problem with G as a list of messages (empty when G is a valid rigid-body inertia;
    all zeros, :func:`massless`, is valid unless ``massless_ok`` is False)."""
    G = np.asarray(G, dtype=float)
    if G.shape != (6, 6):
        return [f"{name}: inertia must be 6x6, got shape {G.shape}"]
    if not np.all(np.isfinite(G)):
        return [f"{name}: inertia has non-finite entries"]
    scale = max(np.abs(G).max(), 1e-300)
    tol = 1e-9 * scale
    if np.abs(G - G.T).max() > tol:
        return [f"{name}: inertia is not symmetric (largest |G - G.T| = {np.abs(G - G.T).max():.3g})"]
    m = G[3, 3]
    problems = []
    if np.abs(G).max() == 0 and massless_ok:
        return []
    if m <= 0:
        return [f"{name}: mass must be positive, got {m:g} (a massless link is all zeros: "
                f"inertia.massless())"]
    if np.abs(G[3:, 3:] - m * np.eye(3)).max() > tol:
        problems.append(f"{name}: lower-right block must be m*I (m = {m:g})")
    C = G[:3, 3:]
    if np.abs(C + C.T).max() > tol:
        problems.append(f"{name}: off-diagonal block must be m*skew(r) (centre of mass r)")
    if problems:
        return problems
    J = rotational(G)
    ev = np.linalg.eigvalsh(0.5 * (J + J.T))
    jtol = 1e-9 * max(ev.max(), 1e-300)
    if ev[0] < -jtol:
        return [f"{name}: rotational inertia about the centre of mass is not positive "
                f"semi-definite (principal moments {ev})"]
    if ev[2] > ev[0] + ev[1] + jtol:
        return [f"{name}: principal moments {ev} break the triangle inequality "
                f"I3 <= I1 + I2 (no rigid body has them)"]
    return []
