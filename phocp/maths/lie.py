"""Lie-group helpers on SO(3) and SE(3) (thesis chapter 3).

Conventions, used everywhere in phocp:

- A twist is ``T = (omega, v)`` and a wrench ``W = (tau, f)``: angular part first.
- ``H_a_b`` is the pose of frame b in frame a (the thesis's ``H_b^a``); a twist expressed
  in b maps to a by ``Ad(H_a_b)``, a wrench expressed in a maps to b by ``Ad(H_a_b).T``.
- ``T_c`` is the twist of body c relative to the world, in c's own frame
  (``T_c^{c,0}``), so that ``H_0_c^-1 dH_0_c/dt = hat(T_c)``.

Every function accepts floats / numpy arrays or CasADi ``SX``/``MX``/``DM`` and returns the
same family: numpy in, numpy out; symbols in, symbols out. None branches on values.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = [
    "skew", "unskew", "hat", "homogeneous", "H_inv", "Ad", "ad",
    "exp_rot", "exp_twist", "rot_x", "rot_y", "rot_z", "rpy_to_R", "R_to_rpy",
    "quat_to_R", "R_to_quat", "quat_rate",
]


def _symbolic(*args) -> bool:
    return any(isinstance(a, (ca.SX, ca.MX, ca.DM)) for a in args)


def _lib(*args):
    return ca if _symbolic(*args) else np


def _matrix(rows, *args):
    """Stack a nested list of scalars or blocks into one matrix of the inputs' family."""
    if _symbolic(*args) or any(_symbolic(*r) for r in rows):
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])
    return np.array(rows, dtype=float)


def skew(w):
    """Skew-symmetric matrix ``w~`` with ``skew(w) @ x == cross(w, x)`` (thesis 3.1)."""
    if not _symbolic(w):
        w = np.asarray(w, dtype=float).reshape(3)
    return _matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]], w)


def unskew(S):
    """The vector of a skew-symmetric 3x3 matrix (inverse of :func:`skew`)."""
    return _column([S[2, 1], S[0, 2], S[1, 0]], S)


def _column(items, *like):
    if _symbolic(*like, *items):
        return ca.vertcat(*items)
    return np.array([float(i) for i in items])


def _split(T):
    if _symbolic(T):
        return T[0:3], T[3:6]
    T = np.asarray(T, dtype=float).reshape(6)
    return T[:3], T[3:]


def hat(T):
    """4x4 matrix ``T~ = [[w~, v], [0, 0]]`` of a twist (thesis 3.1)."""
    w, v = _split(T)
    if _symbolic(T):
        return ca.vertcat(ca.horzcat(skew(w), v), ca.DM.zeros(1, 4))
    out = np.zeros((4, 4))
    out[:3, :3], out[:3, 3] = skew(w), v
    return out


def homogeneous(R, o):
    """Homogeneous matrix ``[[R, o], [0, 1]]``."""
    if _symbolic(R, o):
        return ca.vertcat(ca.horzcat(R, ca.reshape(o, 3, 1)), ca.horzcat(0, 0, 0, 1))
    H = np.eye(4)
    H[:3, :3], H[:3, 3] = R, np.asarray(o, dtype=float).reshape(3)
    return H


def H_inv(H):
    """Inverse of a homogeneous matrix, ``[[R.T, -R.T o], [0, 1]]``."""
    R, o = H[0:3, 0:3], H[0:3, 3]
    return homogeneous(R.T, -(R.T @ o))


def Ad(H):
    """Adjoint ``Ad_H = [[R, 0], [o~ R, R]]``: twists in b to twists in a for ``H = H_a_b`` (3.1.2)."""
    R, o = H[0:3, 0:3], H[0:3, 3]
    Z = ca.DM.zeros(3, 3) if _symbolic(H) else np.zeros((3, 3))
    return _blocks([[R, Z], [skew(o) @ R, R]], H)


def _blocks(rows, *like):
    if _symbolic(*like):
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])
    return np.block(rows)


def ad(T):
    """adjoint ``ad_T = [[w~, 0], [v~, w~]]`` of a twist (thesis 3.1.2)."""
    w, v = _split(T)
    Z = ca.DM.zeros(3, 3) if _symbolic(T) else np.zeros((3, 3))
    return _blocks([[skew(w), Z], [skew(v), skew(w)]], T)


def exp_rot(w, theta):
    """Rodrigues' formula ``exp(w~ theta)`` for a unit (or zero) axis w (thesis 3.5)."""
    lib = _lib(w, theta)
    W = skew(w)
    I = ca.DM.eye(3) if lib is ca else np.eye(3)
    return I + W * lib.sin(theta) + (W @ W) * (1 - lib.cos(theta))


def exp_twist(S, q):
    """Brockett's exponential ``exp(S~ q)`` of a unit twist S (thesis 3.6-3.9).

    S = (w, v) with ``|w| = 1`` (revolute, screw) or w = 0 (prismatic, ``|v| = 1``); one formula
    serves both: ``o = (I - R)(w x v) + w w.T v q + (1 - |w|^2) v q``.
    """
    w, v = _split(S)
    R = exp_rot(w, q)
    lib = _lib(S, q)
    I = ca.DM.eye(3) if lib is ca else np.eye(3)
    wv = lib.dot(w, v) if lib is np else ca.dot(w, v)
    ww = lib.dot(w, w) if lib is np else ca.dot(w, w)
    o = (I - R) @ (skew(w) @ v) + w * (wv * q) + v * ((1 - ww) * q)
    return homogeneous(R, o)


def rot_x(a):
    """Rotation about x by angle a."""
    return exp_rot(np.array([1.0, 0, 0]), a)


def rot_y(a):
    """Rotation about y by angle a."""
    return exp_rot(np.array([0, 1.0, 0]), a)


def rot_z(a):
    """Rotation about z by angle a."""
    return exp_rot(np.array([0, 0, 1.0]), a)


def rpy_to_R(rpy):
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` for ``rpy = (roll, pitch, yaw)``: fixed axes x, y, z."""
    return rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0])


def R_to_rpy(R):
    """(roll, pitch, yaw) of :func:`rpy_to_R`; pitch in [-pi/2, pi/2]."""
    lib = _lib(R)
    atan2 = ca.atan2 if lib is ca else np.arctan2
    roll = atan2(R[2, 1], R[2, 2])
    pitch = atan2(-R[2, 0], lib.sqrt(R[2, 1] ** 2 + R[2, 2] ** 2))
    yaw = atan2(R[1, 0], R[0, 0])
    return _column([roll, pitch, yaw], R)


def quat_to_R(quat):
    """Rotation of a quaternion (w, x, y, z) of any non-zero norm: it is normalised here,
    so the result is orthonormal to round-off whatever the quaternion's norm."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    n = w * w + x * x + y * y + z * z
    s = 2 / n
    return _matrix([
        [1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)],
        [s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x)],
        [s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y)],
    ], quat)


def R_to_quat(R):
    """Unit quaternion (w, x, y, z), w >= 0, of a numeric rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    K = np.array([
        [R[0, 0] + R[1, 1] + R[2, 2], R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]],
        [R[2, 1] - R[1, 2], R[0, 0] - R[1, 1] - R[2, 2], R[0, 1] + R[1, 0], R[0, 2] + R[2, 0]],
        [R[0, 2] - R[2, 0], R[0, 1] + R[1, 0], R[1, 1] - R[0, 0] - R[2, 2], R[1, 2] + R[2, 1]],
        [R[1, 0] - R[0, 1], R[0, 2] + R[2, 0], R[1, 2] + R[2, 1], R[2, 2] - R[0, 0] - R[1, 1]],
    ]) / 3.0
    vals, vecs = np.linalg.eigh(K)
    q = vecs[:, np.argmax(vals)]
    return q if q[0] >= 0 else -q


def quat_rate(quat, w):
    """``dq/dt = 1/2 q (x) (0, w)`` for the body angular velocity w (linear in q, so the flow
    keeps ``|q|`` constant and :func:`quat_to_R` stays exact whatever ``|q|`` is)."""
    qw, qx, qy, qz = quat[0], quat[1], quat[2], quat[3]
    wx, wy, wz = w[0], w[1], w[2]
    return _column([
        0.5 * (-qx * wx - qy * wy - qz * wz),
        0.5 * (qw * wx + qy * wz - qz * wy),
        0.5 * (qw * wy - qx * wz + qz * wx),
        0.5 * (qw * wz + qx * wy - qy * wx),
    ], quat, w)
