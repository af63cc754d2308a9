"""The strip-theory port: a surface on a body with its coefficient set and options (:class:`Part`),
the wrench of its strips and their added mass (:mod:`phocp.aero`)."""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .atmosphere import Air
from .coefficients import Angle, _Set
from .surface import Surface

WAGNER = ((0.165, 0.0455), (0.335, 0.3))   # R. T. Jones' (A_i, b_i) of Wagner's function


@dataclass(frozen=True)
class Part:
    """A surface on a body, with its coefficient set and options (see the module docstring)."""
    body: str
    surface: Surface
    coefficients: _Set
    added_mass: bool = False
    rotational: bool = False
    unsteady: bool = False
    # what is not the plate: the set (and what describe() reads off it) and the switches
    options = ("coefficients", "static_stall_deg", "periodic_deg", "added_mass", "rotational", "unsteady")

    def problems(self) -> list[str]:
        what = f"aero surface on {self.body!r}"
        out = [f"{what}: {p}" for p in self.surface.problems()] if isinstance(self.surface, Surface) \
            else [f"{what}: surface must be a phocp.aero.Surface, got {self.surface!r}"]
        if not isinstance(self.coefficients, _Set):
            out.append(f"{what}: coefficients must be a phocp.aero coefficient set (Dickinson(), "
                       f"Wang(), ThinAirfoil(...), Coefficients(cl=, cd=)), got {self.coefficients!r}")
        else:
            out += [f"{what}: {p}" for p in self.coefficients.problems()]
        return out

    def _stall(self) -> float | None:
        """The set's static stall angle, where the set is a valid one (described before it is checked)."""
        c = self.coefficients
        return c.static_stall_deg() if isinstance(c, _Set) and not c.problems() else None

    def describe(self) -> dict:
        s = self.surface
        return {"body": self.body, "span": s.span, "chord": s.chord, "span_axis": s.span_axis,
                "normal_axis": s.normal_axis, "root": list(s.root), "strips": s.strips,
                "chord_axis": s.chord_axis, "coefficients": type(self.coefficients).__name__,
                "static_stall_deg": self._stall(), "periodic_deg": getattr(self.coefficients, "periodic_deg", None),
                "added_mass": self.added_mass, "rotational": self.rotational, "unsteady": self.unsteady}


# -- the port --------------------------------------------------------------------------------
def strip_wrench(air: Air, part: Part, t, R_0_c, T_c, lag=None) -> dict:
    """The air's wrench on the body (body frame, about its origin) from ``part`` at time t,
    orientation ``R_0_c`` and body twist ``T_c = (omega, v)``; ``lag`` the (2 strips) lag
    states of the unsteady option. Returns ``{"wrench", "circulation" (quasi-steady, per
    strip), "lag_rate" (or None), "angle" (the full angle of attack per strip, rad)}``.

    The quarter-chord points lie on a line, ``r_k = P_0 + s_k P_1`` (``s_k`` the strip's
    distance from the root; a linear taper moves the quarter chord linearly too). With
    ``a = R^T w_air - v`` the air's velocity relative to the body origin, strip k's is
    ``a - omega x r_k``, so its chordwise and normal parts are affine in ``s_k``:
    ``u_c = e_c . a - omega . (P_0 x e_c) - s_k omega . (P_1 x e_c)`` (likewise ``u_n``).
    Forces ``f_n e_n + f_c e_c`` at ``r_k`` sum to the wrench ``(P_0 x F_0 + P_1 x F_1, F_0)``
    with ``F_j = e_n sum s_k^j f_n + e_c sum s_k^j f_c``: a strip costs a few dozen
    operations, and the geometry is numbers."""
    s = part.surface
    (e_s, e_c, e_n), _ = s.frame()
    rho, n = float(air.density), s.strips
    chord, ds = s.chords(), s.span / s.strips
    sk = (np.arange(n) + 0.5) * ds
    c0, c1 = (chord[0], 0.0) if n == 1 else np.polyfit(sk, chord, 1)[::-1]
    P0 = np.asarray(s.root, float) + 0.25 * c0 * e_c       # r_k = P0 + s_k P1
    P1 = e_s + 0.25 * c1 * e_c
    w, v = T_c[0:3], T_c[3:6]
    a = R_0_c.T @ air.velocity(t) - v
    S = ca.DM(sk)

    def along_strips(e):          # the air's speed along e at every strip (n x 1)
        return (ca.dot(ca.DM(e), a) - ca.dot(ca.DM(np.cross(P0, e)), w)
                - S * ca.dot(ca.DM(np.cross(P1, e)), w))

    u_c, u_n = along_strips(e_c), along_strips(e_n)
    eps2 = float(air.eps) ** 2
    omega_s = ca.dot(w, ca.DM(np.cross(e_c, e_n)))
    q, q2 = _angle(u_c, u_n, eps2)[1:]
    # unsteady: the circulation follows the air at the three-quarter chord, the pitch rate's
    # share in it (Theodorsen's circulatory lift), and all of it lags (Wagner)
    angle, q_seen, _ = _angle(u_c, u_n + ca.DM(0.5 * chord) * omega_s if part.unsteady else u_n, eps2)
    cl, cd, *cm = part.coefficients(angle)
    circulation = 0.5 * cl * q_seen * ca.DM(chord)           # Gamma_qs per strip (m^2/s)
    out = {"circulation": circulation, "lag_rate": None, "angle": angle.full}
    if part.unsteady:
        y = ca.reshape(lag, n, 2)                            # column i: lag state i of every strip
        gamma = (1 - sum(A for A, _ in WAGNER)) * circulation
        rates = []
        for i, (A, b) in enumerate(WAGNER):
            gamma = gamma + A * y[:, i]
            rates.append((2 * q / ca.DM(chord)) * b * (circulation - y[:, i]))
        out["lag_rate"] = ca.vertcat(*rates)
        lift = rho * ds * gamma                              # times (u_n e_c - u_c e_n)
    else:
        lift = cl * q * ca.DM(0.5 * rho * ds * chord)
    drag = cd * q * ca.DM(0.5 * rho * ds * chord)           # times (u_c e_c + u_n e_n)
    normal = drag * u_n - lift * u_c
    along = drag * u_c + lift * u_n
    if part.rotational and not part.unsteady:   # unsteady: it is in the lagged circulation
        normal = normal - ca.DM(0.5 * np.pi * rho * ds * chord ** 2) * u_c * omega_s
    F0 = ca.DM(e_n) * ca.sum1(normal) + ca.DM(e_c) * ca.sum1(along)
    F1 = ca.DM(e_n) * ca.dot(S, normal) + ca.DM(e_c) * ca.dot(S, along)
    M = ca.cross(ca.DM(P0), F0) + ca.cross(ca.DM(P1), F1)
    if cm:   # a couple per strip, about the span: turning the leading edge toward the normal
        M = M + ca.DM(np.cross(e_c, e_n)) * ca.dot(ca.DM(0.5 * rho * ds * chord ** 2), cm[0] * q2)
    out["wrench"] = ca.vertcat(M, F0)
    return out


def _angle(u_c, u_n, eps2: float) -> tuple:
    """``(Angle, q, q^2)`` of the relative air ``(u_c, u_n)``: ``a = atan2(u_n, -u_c)``; the
    shift ``eps^2 / q`` keeps its derivative finite at rest and moves a by a relative
    ``(eps / |u|)^2``, like q (no shift when eps = 0)."""
    uc2, un2 = u_c * u_c, u_n * u_n
    q2 = uc2 + un2 + eps2
    q, inv = ca.sqrt(q2), 1 / q2
    return Angle(-2 * u_c * u_n * inv, (uc2 - un2) * inv, ca.atan2(u_n, (eps2 / q if eps2 else 0) - u_c)), q, q2


def added_mass(air: Air, part: Part) -> np.ndarray:
    """The 6x6 added inertia of the surface (body frame, twists (omega, v)): per strip the
    mass ``pi/4 rho c^2 ds`` moving with the strip's mid-chord normal velocity
    ``n . T``, ``n = (r x e_n, e_n)``: ``M_a = sum_k m_k n_k n_k^T``."""
    s = part.surface
    (_, _, e_n), _ = s.frame()
    m = 0.25 * np.pi * float(air.density) * s.chords() ** 2 * s.span / s.strips
    N = np.vstack([np.cross(s.points(0.5).T, e_n).T, np.repeat(e_n[:, None], s.strips, 1)])
    return (N * m) @ N.T
