"""Inertia or air? A body's momentum change, and the parent's motion, split by cause.

Everything here is read from what a :class:`phocp.Result` records (``pose``, ``twist``,
``momentum_world``, ``aero_wrench``, ``reaction``) and from the model description (masses,
centres of mass, ``g``, gravity compensation); the external wrenches of ``Model.wrench``
are evaluated from the model's own functions. Momenta are world-frame, ``(angular,
linear)``, the angular part about a stated point ``c``: the world origin, or the whole
robot's centre of mass at each instant (``about="com"``).

**The momentum split** (:func:`momentum_split`). For a set B of bodies (say the parent) and
the rest R of the tree, Newton-Euler for each, with ``J`` the wrench the joints between B
and R pass from R to B:

    dL_B/dt =  J + F_air(B) + F_grav(B) + F_ext(B) + F_stand(B) - c' x p_B
    dL_R/dt = -J + F_air(R) + F_grav(R) + F_ext(R) + F_stand(R) - c' x p_R

(moments about ``c``; the last terms add up to ``-c' x (p_B + p_R)``, which vanishes for
both points allowed: the origin does not move, and the centre of mass moves along the
total momentum).
Eliminating the joint wrench,

    dL_B/dt = -dL_R/dt + F_air(all) + F_grav(all) + F_ext(all) + F_stand

and over ``[t0, t]``: ``change = inertial + air + gravity + external + stand``, where

- ``inertial = -(L_R(t) - L_R(t0))``: the momentum the rest of the tree gives up to B through
  the joints beyond what the air and gravity hand it: the part of B's moment due to the
  wings' inertia (zero when B is the whole robot);
- ``air``: the time integral of the air's wrench (``aero_wrench``) on *every* body, moved to
  the world about ``c``: the air on the wings reaches the parent through the joints, and is
  booked here as air, not as inertia;
- ``gravity``: of every body not compensated (and the lumped compensation's lift);
- ``external``: ``Model.wrench`` terms; ``stand``: the test bed's reaction on the parent.

``residual = change - (sum of the parts)`` is the whole robot's momentum balance: the
change comes from the recorded momenta, the parts from recorded wrenches integrated by
Simpson's rule on the samples (error O(dt^4)), so it closes to the integrator's tolerance
only when the sampling is fine enough for the wrenches.

**The motion split** (:func:`motion_split`). The whole robot's momentum is its locked
(composite rigid-body) inertia times the parent's world twist plus the momentum of the
joint motion relative to the parent, ``P = I_lock T_p + h``. Projected on the directions
``S`` the test bed leaves free (which the stand's ideal reaction does no work along),
``S^T P = (S^T I_lock S) nu + S^T h`` with ``T_p = S nu``, so the parent's free rates are

    nu = K^-1 S^T (P(t0) + air + gravity + external + stand) - K^-1 S^T h,   K = S^T I_lock S

``inertial = -K^-1 S^T h``: what the joint motion alone turns the parent by, zero for a rigid
robot whatever the air does (the falling cat's part); ``air``: what the air's momentum does
to the locked robot. Integrated in time, the rates give the angle from each cause: exactly
the attitude change for a single free rotation (about a fixed world axis); for a free
flyer the integral of its world angular velocity, the attitude change only while it turns
about one axis.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.integrate import cumulative_simpson

from ..maths import inertia as _inertia
from ..system.assemble import _STAND

__all__ = ["MomentumSplit", "MotionSplit", "momentum_split", "motion_split", "world_wrenches", "air_work", "integral"]

PARTS = ("air", "gravity", "external", "stand")


@dataclass(frozen=True)
class MomentumSplit:
    """``change = inertial + air + gravity + external + stand + residual``, each ``(N, 6)``
    (angular about ``about``, linear; world frame), from ``t[0]``; ``rate`` holds the
    instantaneous wrenches of the external parts and the inertial part's rate (the
    derivative of ``-L_R`` by second-order differences)."""
    t: np.ndarray
    bodies: tuple
    about: str
    change: np.ndarray
    inertial: np.ndarray
    air: np.ndarray
    gravity: np.ndarray
    external: np.ndarray
    stand: np.ndarray
    residual: np.ndarray
    rate: dict

    def relative_residual(self) -> float:
        """The largest residual over the largest change or part, per component kind."""
        scale = max(np.abs(getattr(self, k)).max() for k in ("change", "inertial") + PARTS)
        return float(np.abs(self.residual).max() / scale) if scale > 0 else 0.0


@dataclass(frozen=True)
class MotionSplit:
    """The parent's free rates ``nu`` (the test bed's free DOFs ``dofs``, world axes through
    the parent's start position; six for a free flyer: its world twist) split as
    ``nu = initial + inertial + air + gravity + external + stand + residual``, each ``(N, k)``;
    ``angle(part)`` integrates a part in time from ``t[0]``."""
    t: np.ndarray
    dofs: tuple
    nu: np.ndarray
    initial: np.ndarray
    inertial: np.ndarray
    air: np.ndarray
    gravity: np.ndarray
    external: np.ndarray
    stand: np.ndarray
    residual: np.ndarray

    def angle(self, part: str) -> np.ndarray:
        """``int_{t0}^t part dt`` by Simpson's rule (``part`` "nu" or a part's name)."""
        return integral(self.t, getattr(self, part))


def integral(t, y) -> np.ndarray:
    """``int_{t0}^t y dt`` along the first axis by Simpson's rule (the trapezoid for 2 samples)."""
    return cumulative_simpson(y, x=t, axis=0, initial=0.0) if len(t) > 2 else \
        np.concatenate([np.zeros_like(y[:1]), np.cumsum(0.5 * np.diff(t)[:, None] * (y[1:] + y[:-1]), 0)])


def air_work(res) -> np.ndarray:
    """(N,) the work the air has done on the robot since ``t[0]`` (its booked power, with
    added mass the fluid's stored energy taken out), by Simpson's rule."""
    P = sum((res[k] for k in res.data if k.startswith("power_air/")), np.zeros_like(res.t))
    return integral(res.t, P[:, None])[:, 0]


def _to_world(H, W):
    """Body-frame wrenches ``(tau, f)`` about the body origin (N, 6) to the world, about
    the world origin."""
    R, p = H[:, :3, :3], H[:, :3, 3]
    f = np.einsum("nij,nj->ni", R, W[:, 3:])
    tau = np.einsum("nij,nj->ni", R, W[:, :3]) + np.cross(p, f)
    return np.concatenate([tau, f], axis=1)


def _about(W, c):
    """Wrenches or momenta about the world origin to about the points c (N, 3)."""
    return np.concatenate([W[:, :3] - np.cross(c, W[:, 3:]), W[:, 3:]], axis=1)


def _description(res, model):
    if model is not None:
        return model.describe(), model
    desc = res.meta.get("model_description")
    if desc is None:
        raise ValueError("split: the result carries no model description; pass model=")
    if desc["wrenches"]:
        raise ValueError(f"split: the model has external wrenches on {[w['body'] for w in desc['wrenches']]}; "
                         "pass model= to evaluate them")
    return desc, None


def world_wrenches(res, model=None) -> dict:
    """The world wrenches (about the world origin, ``(N, 6)`` each) acting on the robot from
    outside the tree, by cause and body: ``{"air": {body: W}, "gravity": {...},
    "external": {...}, "stand": {parent: W}}``."""
    desc, model = _description(res, model)
    g = float(desc["gravity"] or 0.0)
    bodies = {b["name"]: np.asarray(b["inertia"], float) for b in desc["bodies"]}
    root = desc["bodies"][0]["name"]
    out = {k: {} for k in PARTS}
    for b in bodies:
        key = f"aero_wrench/{b}"
        if key in res.data:
            out["air"][b] = _to_world(res.pose(b), res[key])
    total = sum(_inertia.mass(G) for G in bodies.values())
    for b, G in bodies.items():
        H = res.pose(b)
        com = (H @ np.append(_inertia.com(G), 1.0))[:, :3]
        W = np.zeros((len(res.t), 6))
        if g and b not in desc["compensated"]:
            f = np.array([0.0, 0.0, -_inertia.mass(G) * g])
            W += np.concatenate([np.cross(com, f), np.broadcast_to(f, com.shape)], axis=1)
        if g and desc["lumped_compensation"] and b == root:
            f = np.array([0.0, 0.0, total * g])
            W += np.concatenate([np.cross(com, f), np.broadcast_to(f, com.shape)], axis=1)
        if np.any(W):
            out["gravity"][b] = W
    for w in (model.wrenches if model is not None else ()):
        H, T = res.pose(w.body), res.twist(w.body)
        We = np.array([_numbers(w.fn(t, ca.DM(H[k]), ca.DM(T[k]))) for k, t in enumerate(res.t)])
        We = _to_world(H, We) if w.frame == "body" else We
        out["external"][w.body] = out["external"].get(w.body, 0.0) + We
    if "reaction" in res.data:
        out["stand"][root] = _to_world(res.pose(root), res.reaction())
    return out


def _numbers(w) -> np.ndarray:
    """A wrench function's value (a 6-vector, or a list of parts as Model.wrench takes it)."""
    w = ca.vertcat(*w) if isinstance(w, (list, tuple)) else w
    return np.asarray(ca.DM(w), float).ravel()


def _point(res, model, about):
    if about == "com":
        return res.centre_of_mass(model)
    if about == "origin":
        return np.zeros((len(res.t), 3))
    raise ValueError(f"split: about must be 'com' or 'origin', got {about!r}")


def momentum_split(res, model=None, bodies=None, about: str = "com") -> MomentumSplit:
    """Split the world momentum change of ``bodies`` (a name or a list; default: the whole
    robot) since ``res.t[0]`` into inertial, air, gravity, external and stand parts (module
    docstring), angular part about ``about`` ("com": the robot's centre of mass; "origin")."""
    names = list(res.bodies)
    chosen = names if bodies is None else ([bodies] if isinstance(bodies, str) else list(bodies))
    unknown = [b for b in chosen if b not in names]
    if unknown:
        raise ValueError(f"momentum_split: no body {unknown} in the result; its bodies are {names}")
    c = _point(res, model, about)
    L = {b: _about(res.momentum(b, "world"), c) for b in names}
    own = sum(L[b] for b in chosen)
    rest = sum((L[b] for b in names if b not in chosen), np.zeros_like(own))
    ext = world_wrenches(res, model)
    rate = {k: _about(sum(ext[k].values(), np.zeros_like(own)), c) for k in PARTS}
    parts = {k: integral(res.t, rate[k]) for k in PARTS}
    inertial = -(rest - rest[0])
    rate["inertial"] = -np.gradient(rest, res.t, axis=0)
    change = own - own[0]
    residual = change - inertial - sum(parts.values())
    return MomentumSplit(res.t, tuple(chosen), about, change, inertial, residual=residual,
                         rate=rate, **parts)


def free_directions(model) -> tuple[tuple, np.ndarray]:
    """The test bed's free DOFs and their world twists ``S`` (6, k), constant in time: every
    DOF of a free flyer, or at most one rotation (about a world axis through the parent's
    start position) with all three translations free or none."""
    free = tuple(model.free)
    if len(free) == 6:
        return free, np.eye(6)
    rotations = [d for d in free if d.startswith("r")]
    translations = [d for d in free if not d.startswith("r")]
    if len(rotations) > 1 or len(translations) not in (0, 3):
        raise ValueError(f"motion_split: the test bed's free DOFs {free} do not span constant world "
                         "directions; it needs a free flyer, or one free rotation with all three "
                         "translations free or none")
    p0 = np.asarray(model.root.pose, float)[:3, 3]
    cols = []
    for d in free:
        s = np.array(_STAND[d], float)
        if d.startswith("r"):
            s[3:] = np.cross(p0, s[:3])
        cols.append(s)
    return free, np.stack(cols, axis=1)


def motion_split(res, model) -> MotionSplit:
    """Split the parent's free rates into the parts due to the joint motion (inertial), the
    start momentum, the air, gravity, external wrenches and the stand (module docstring)."""
    dofs, S = free_directions(model)
    names = list(res.bodies)
    G = {b.name: np.asarray(b.inertia, float) for b in model.bodies}
    root = model.root.name
    P = sum(res.momentum(b, "world") for b in names)
    I_lock = 0.0
    for b in names:
        A = _inv_adjoint(res.pose(b))
        I_lock = I_lock + np.einsum("nji,jk,nkl->nil", A, G[b], A)
    H = res.pose(root)
    T_p = _adjoint(H) @ res.twist(root)[:, :, None]
    h = P - (I_lock @ T_p)[:, :, 0]
    K = np.einsum("ji,njk,kl->nil", S, I_lock, S)

    def solve(W):
        return np.linalg.solve(K, (W @ S)[:, :, None])[:, :, 0]

    ext = world_wrenches(res, model)
    parts = {k: solve(integral(res.t, sum(ext[k].values(), np.zeros_like(P)))) for k in PARTS}
    nu = np.linalg.lstsq(S, T_p[:, :, 0].T, rcond=None)[0].T
    initial = solve(np.broadcast_to(P[0], P.shape))
    inertial = -solve(h)
    residual = nu - initial - inertial - sum(parts.values())
    return MotionSplit(res.t, dofs, nu, initial, inertial, residual=residual, **parts)


def _adjoint(H):
    """Batched ``Ad_H`` (N, 6, 6)."""
    R, p = H[:, :3, :3], H[:, :3, 3]
    px = np.zeros_like(R)
    px[:, 0, 1], px[:, 0, 2], px[:, 1, 2] = -p[:, 2], p[:, 1], -p[:, 0]
    px = px - np.swapaxes(px, 1, 2)
    A = np.zeros((len(H), 6, 6))
    A[:, :3, :3], A[:, 3:, 3:], A[:, 3:, :3] = R, R, px @ R
    return A


def _inv_adjoint(H):
    """Batched ``Ad_{H^-1}`` (N, 6, 6): world twists to body twists."""
    R, p = H[:, :3, :3], H[:, :3, 3]
    Rt = np.swapaxes(R, 1, 2)
    Hi = np.zeros_like(H)
    Hi[:, :3, :3], Hi[:, :3, 3], Hi[:, 3, 3] = Rt, -np.einsum("nij,nj->ni", Rt, p), 1.0
    return _adjoint(Hi)
