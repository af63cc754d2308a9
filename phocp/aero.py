"""Air: a quasi-steady strip-theory port on any body (the thesis's "air_flow" port, 6.2).

    from phocp import aero
    m.air(aero.Air(density=1.225, wind=(0.0, 0.0, 0.0)))     # world frame; wind may be fn(t)
    m.aero("wing_L", aero.Surface(span=0.5, chord=0.12, span_axis="y", normal_axis="z",
                                  root=(0.0, -0.25, 0.0), strips=8),
           coefficients=aero.Dickinson())

A :class:`Surface` is a flat plate fixed in a body, cut into ``strips`` equal strips along
its span. Per strip k, at its quarter-chord point ``r_k`` (body frame):

- the air's velocity relative to the strip, ``u = R^T w_air(t) - (v + omega x r_k)``, its
  spanwise part dropped, split into chordwise and normal components ``u_c``, ``u_n``;
- ``q^2 = u_c^2 + u_n^2 + eps^2`` (``eps``: :attr:`Air.eps`, the stated regularisation),
  ``sin 2a = 2 u_c u_n / q^2``, ``cos 2a = (u_c^2 - u_n^2) / q^2``: the angle of attack a of
  the chord line enters only through these rational forms, so the forces are smooth in the
  state everywhere (no atan2, abs or sign; at zero relative speed they vanish smoothly);
- lift ``1/2 rho c ds C_L(a) q (u_c e_n - u_n e_c)``, perpendicular to u in the chord-normal
  plane, and drag ``1/2 rho c ds C_D(a) q (u_c e_c + u_n e_n)``, along u, both of magnitude
  ``1/2 rho c ds C q |u|``, applied at the quarter chord; their wrench about the body origin
  ``(r_k x F, F)`` summed over the strips.

Written this way the forces do not depend on the signs chosen for the chord and normal
axes. Lift does no work on the strip it acts on (it is perpendicular to u) and drag only
takes energy out, ``-1/2 rho c ds C_D q |u|^2 <= 0`` per strip in still air: the port is
resistive. Its power ``T . W_air`` is booked as work, so ``Result.energy_balance`` closes
with the air.

Options of :meth:`phocp.Model.aero`, each a switch:

- ``added_mass``: the fluid a plate moving normal to itself carries along, ``pi/4 rho c^2``
  per unit span at mid-chord, as inertia: a constant 6x6 added to the body's, acting on the
  twist relative to the air (Kirchhoff's equations: the fluid's momentum is
  ``M_a (T - T_air)``, ``T_air = (0, R^T w_air)``), so a body drifting with a steady wind
  feels no air. Its kinetic energy ``1/2 (T - T_air) M_a (T - T_air)`` is stored energy
  (``Result["stored"]``); gravity acts on the body's own mass only.
- ``rotational``: rotational circulation (Sane & Dickinson 2002): the normal velocity at the
  three-quarter chord instead of the quarter chord, ``dF = pi rho (-u_c) (c^2/2) omega_s ds``
  normal to the chord, ``omega_s = omega . (e_c x e_n)``; that is ``C_rot = pi (0.75 - x0)``
  with the angle taken at ``x0 = 1/4`` (``C_rot = pi/2``). It changes sign with the flow
  direction (the leading edge is the one the air meets), so it needs the surface's leading
  edge (``Surface.chord_axis``).
- ``unsteady``: the circulation lags its quasi-steady value ``Gamma_qs = C_L q c / 2`` as
  Wagner's indicial response in R. T. Jones' form
  ``Phi(s) = 1 - 0.165 e^(-0.0455 s) - 0.335 e^(-0.3 s)``, ``s = 2 U t / c``: two lag states
  per strip, ``dy_i/dt = (2 q / c) b_i (Gamma_qs - y_i)``, ``Gamma = 0.5 Gamma_qs + 0.165 y_1
  + 0.335 y_2``; lift ``rho ds Gamma (u_c e_n - u_n e_c)``. The states are ordinary DAE
  states (``lag:<body>.<k>``), starting at the quasi-steady value of the start state (a
  steady start; set them to 0 in ``simulate(x0=...)`` for an impulsive one).

Coefficient sets, functions of (sin 2a, cos 2a): :class:`Dickinson` (revolving insect wing,
Dickinson, Lehmann & Sane 1999, made odd and periodic in a by a least-squares fit),
:class:`Wang` (2D flat plate, Wang, Birch & Dickinson 2004), :class:`ThinAirfoil` (attached
flow with the finite-wing slope ``2 pi AR/(AR + 2)`` and a parabolic polar, blended smoothly
into flat-plate normal force after stall) and :class:`Coefficients` (user functions of a).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np

__all__ = ["Air", "Surface", "Coefficients", "Dickinson", "Wang", "ThinAirfoil", "Part",
           "WAGNER", "strip_wrench", "added_mass", "still_air_drag"]

WAGNER = ((0.165, 0.0455), (0.335, 0.3))   # R. T. Jones' (A_i, b_i) of Wagner's function
_AXES = {"x": 0, "y": 1, "z": 2}


# -- the air ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Air:
    """Air of ``density`` (kg/m^3) moving with ``wind`` (world frame, m/s): three numbers or
    ``fn(t)`` returning three (of a CasADi symbol, like a profile). ``eps`` (m/s) is the
    regularisation speed under the norm, ``q^2 = u_c^2 + u_n^2 + eps^2``: the forces are off
    by a relative ``(eps / |u|)^2`` from the unregularised ones and smooth at rest (0 is
    allowed where the relative speed never vanishes)."""
    density: float = 1.225
    wind: tuple | Callable = (0.0, 0.0, 0.0)
    eps: float = 1e-3

    def _wind(self, t):
        w = self.wind(t) if callable(self.wind) else self.wind
        return ca.SX(ca.vertcat(*w)) if isinstance(w, (list, tuple)) else ca.SX(w)

    def velocity(self, t):
        """The wind at time t as a 3x1 CasADi expression (world frame)."""
        return ca.reshape(self._wind(t), 3, 1)

    def problems(self) -> list[str]:
        out = []
        if not np.isfinite(self.density) or self.density < 0:
            out.append(f"air: density must be a finite number >= 0, got {self.density!r}")
        if not np.isfinite(self.eps) or self.eps < 0:
            out.append(f"air: eps must be a finite number >= 0 (m/s), got {self.eps!r}")
        t = ca.SX.sym("t")
        try:
            w = self._wind(t)
        except Exception as exc:  # a wind that cannot be evaluated on a CasADi symbol
            return out + [f"air: wind must be 3 numbers or fn(t) returning 3, got {self.wind!r} ({exc})"]
        if w.numel() != 3:
            out.append(f"air: wind must have 3 components (world x, y, z), got {w.numel()}")
        elif [s.name() for s in ca.symvar(w) if s.name() != "t"]:
            out.append("air: wind must be a function of time alone")
        elif not np.all(np.isfinite(np.array(ca.Function("w", [t], [w])(0.0), float))):
            out.append("air: wind is not finite at t = 0")
        return out


# -- coefficient sets ------------------------------------------------------------------------
class _Set:
    """A coefficient set: ``(C_L, C_D)`` from ``(sin 2a, cos 2a)`` (CasADi or numpy)."""
    label = "coefficients"

    def __call__(self, s2, c2):
        raise NotImplementedError

    def evaluate(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """``(C_L, C_D)`` at numeric angles of attack (rad), for plots and checks."""
        a = np.asarray(alpha, float)
        s, c = ca.SX.sym("s"), ca.SX.sym("c")
        f = ca.Function("cl_cd", [s, c], list(self(s, c)))
        cl, cd = f(ca.DM(np.sin(2 * a).reshape(1, -1)), ca.DM(np.cos(2 * a).reshape(1, -1)))
        return np.array(cl, float).reshape(a.shape), np.array(cd, float).reshape(a.shape)

    def problems(self) -> list[str]:
        return []


@dataclass(frozen=True)
class Wang(_Set):
    """2D flat plate (Wang, Birch & Dickinson 2004): ``C_L = 1.2 sin 2a``, ``C_D = 1.4 - cos 2a``."""
    label = "Wang 2004"

    def __call__(self, s2, c2):
        return 1.2 * s2, 1.4 - c2


def _dickinson_fit(degree: int = 6):
    """Least-squares fits ``C_L = sin 2a g(cos 2a)``, ``C_D = h(cos 2a)`` (polynomials of
    ``degree``) to Dickinson, Lehmann & Sane's formulas over 0-90 deg: odd and 180-deg
    periodic in a, which their fit is not (C_L(0) = 0.027, C_L(90) = 0.101)."""
    deg = np.linspace(0.0, 90.0, 361)
    a = np.radians(deg)
    cl = 0.225 + 1.58 * np.sin(np.radians(2.13 * deg - 7.20))
    cd = 1.92 - 1.55 * np.cos(np.radians(2.04 * deg - 9.82))
    powers = np.cos(2 * a)[:, None] ** np.arange(degree + 1)[None, :]
    g = np.linalg.lstsq(np.sin(2 * a)[:, None] * powers, cl, rcond=None)[0]
    h = np.linalg.lstsq(powers, cd, rcond=None)[0]
    return tuple(g), tuple(h)


@dataclass(frozen=True)
class Dickinson(_Set):
    """Revolving-wing fit of Dickinson, Lehmann & Sane 1999 (Science 284:1954), a in degrees
    0-90: ``C_L = 0.225 + 1.58 sin(2.13 a - 7.20)``, ``C_D = 1.92 - 1.55 cos(2.04 a - 9.82)``,
    made odd and 180-degree periodic in a, smoothly, by the polynomial fits of
    :func:`_dickinson_fit` in cos 2a (within 0.023 of C_L and 0.0092 of C_D over 5-85 deg;
    the original is not zero at 0 and 90 deg, where a symmetric C_L must be)."""
    label = "Dickinson 1999"
    g: tuple = field(default=_dickinson_fit()[0], repr=False)  # a fit: its last digits follow the
    h: tuple = field(default=_dickinson_fit()[1], repr=False)  # machine's BLAS, so not shown

    def __call__(self, s2, c2):
        def poly(coef):  # Horner's rule
            out = coef[-1]
            for k in coef[-2::-1]:
                out = out * c2 + k
            return out
        return s2 * poly(self.g), poly(self.h)


@dataclass(frozen=True)
class ThinAirfoil(_Set):
    """Attached flow on a thin wing of ``aspect_ratio`` (None: 2D): lift slope
    ``2 pi AR / (AR + 2)`` (``C_L = slope sin 2a / 2``, a to first order), parabolic polar
    ``C_D = cd0 + C_L^2 / (pi e AR)``; blended into the flat plate's normal force
    ``C_N = 1.98 sin a`` (``C_L = 0.99 sin 2a``, ``C_D = cd0 + 0.99 (1 - cos 2a)``) by
    ``w = (1 + tanh((sin^2 a / sin^2 a_stall - 1) / width)) / 2``, smooth and below 1e-8
    at small angles (so the slope there is the attached one)."""
    aspect_ratio: float | None = None
    cd0: float = 0.02
    efficiency: float = 0.9
    stall_deg: float = 15.0
    width: float = 0.1
    label = "thin airfoil"

    @property
    def slope(self) -> float:
        AR = self.aspect_ratio
        return 2 * np.pi if AR is None else 2 * np.pi * AR / (AR + 2)

    def __call__(self, s2, c2):
        k = 0.5 * self.slope                                 # C_L attached = k s2
        induced = 0 if self.aspect_ratio is None else k * k / (np.pi * self.efficiency * self.aspect_ratio)
        # w in terms of c2 (sin^2 a = (1 - c2) / 2), as the logistic 1 / (1 + e^(-2x)) that
        # (1 + tanh x) / 2 is, with the constants folded: exp is cheaper than tanh in C
        b = 1 / (np.sin(np.radians(self.stall_deg)) ** 2 * self.width)
        w = 1 / (1 + ca.exp(b * c2 - (b - 2 / self.width)))
        di = induced * s2 * s2                               # induced drag, attached
        return s2 * (k + w * (0.99 - k)), self.cd0 + di + w * (0.99 * (1 - c2) - di)

    def problems(self):
        AR, ok = self.aspect_ratio, True
        ok &= AR is None or (np.isfinite(AR) and AR > 0)
        ok &= self.cd0 >= 0 and 0 < self.efficiency <= 1 and 0 < self.stall_deg < 90 and self.width > 0
        return [] if ok else [f"ThinAirfoil: needs aspect_ratio > 0 (or None for 2D), cd0 >= 0, "
                              f"0 < efficiency <= 1, 0 < stall_deg < 90, width > 0; got {self}"]


@dataclass(frozen=True)
class Coefficients(_Set):
    """User functions ``cl(a)``, ``cd(a)`` of the angle of attack a in (-pi/2, pi/2] (rad, a
    CasADi symbol): the angle between the chord line and the relative air, positive when the
    air meets the plate's lower side. For smooth forces ``cl`` should be odd with
    ``cl(+-pi/2) = 0`` and ``cd`` even (a plate has no front or back)."""
    cl: Callable = None
    cd: Callable = None
    label: str = "user coefficients"

    def __call__(self, s2, c2):
        a = 0.5 * ca.atan2(s2, c2)
        return self.cl(a), self.cd(a)

    def problems(self):
        if not (callable(self.cl) and callable(self.cd)):
            return ["Coefficients: cl and cd must be functions of the angle of attack (rad)"]
        a = ca.SX.sym("a")
        try:
            vals = ca.Function("c", [a], [ca.SX(self.cl(a)), ca.SX(self.cd(a))])(0.3)
        except Exception as exc:  # a function that cannot take a CasADi symbol
            return [f"Coefficients: cl(a) and cd(a) must take a CasADi symbol and return one "
                    f"number each ({exc})"]
        if not all(np.isfinite(float(v)) for v in vals):
            return ["Coefficients: cl or cd is not finite at a = 0.3 rad"]
        return []


# -- the geometry --------------------------------------------------------------------------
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


@dataclass(frozen=True)
class Surface:
    """A flat plate fixed in a body (body frame): strips from ``root`` (the middle of the
    root chord) along ``span_axis`` over ``span`` (m), normal ``normal_axis``, chord
    ``chord`` (m; or ``(root, tip)`` for a linear taper) along the axis perpendicular to
    both. ``chord_axis`` points from the trailing to the leading edge (default: the
    perpendicular's direction closest to a positive coordinate axis, e.g. +x for a wing with
    span along y and normal along z); it places the quarter chord and signs the rotational
    circulation. ``strips`` equal strips, each at its middle (the midpoint rule)."""
    span: float
    chord: float | tuple
    span_axis: str | tuple = "y"
    normal_axis: str | tuple = "z"
    root: tuple = (0.0, 0.0, 0.0)
    strips: int = 8
    chord_axis: str | tuple | None = None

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
        c = np.atleast_1d(np.asarray(self.chord, float))
        s = (np.arange(self.strips) + 0.5) / self.strips
        return np.full(self.strips, c[0]) if c.size == 1 else c[0] + (c[1] - c[0]) * s

    def points(self, at: float = 0.25) -> np.ndarray:
        """(3, strips) the points ``at`` of the chord behind the leading edge (0.25: quarter
        chord, 0.5: mid-chord) at every strip's middle, body frame."""
        (e_s, e_c, _), _ = self.frame()
        s = (np.arange(self.strips) + 0.5) * self.span / self.strips
        return (np.asarray(self.root, float)[:, None] + np.outer(e_s, s)
                + np.outer(e_c, (0.5 - at) * self.chords()))

    @property
    def area(self) -> float:
        return float(self.chords().sum() * self.span / self.strips)

    def problems(self) -> list[str]:
        out = []
        if not (isinstance(self.strips, (int, np.integer)) and self.strips >= 1):
            out.append(f"strips must be a positive integer, got {self.strips!r}")
        if not (np.isfinite(self.span) and self.span > 0):
            out.append(f"span must be a positive length (m), got {self.span!r}")
        c = np.atleast_1d(np.asarray(self.chord, float))
        if c.size not in (1, 2) or not np.all(np.isfinite(c)) or np.any(c <= 0):
            out.append(f"chord must be a positive length or (root, tip), got {self.chord!r}")
        if np.shape(self.root) != (3,) or not np.all(np.isfinite(np.asarray(self.root, float))):
            out.append(f"root must be 3 finite numbers (body frame), got {self.root!r}")
        return out + self.frame()[1]


@dataclass(frozen=True)
class Part:
    """A surface on a body, with its coefficient set and options (see the module docstring)."""
    body: str
    surface: Surface
    coefficients: _Set
    added_mass: bool = False
    rotational: bool = False
    unsteady: bool = False
    options = ("coefficients", "added_mass", "rotational", "unsteady")  # what is not the plate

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

    def describe(self) -> dict:
        s = self.surface
        return {"body": self.body, "span": s.span, "chord": s.chord, "span_axis": s.span_axis,
                "normal_axis": s.normal_axis, "root": list(s.root), "strips": s.strips,
                "chord_axis": s.chord_axis, "coefficients": type(self.coefficients).__name__,
                "added_mass": self.added_mass, "rotational": self.rotational, "unsteady": self.unsteady}


# -- the port --------------------------------------------------------------------------------
def strip_wrench(air: Air, part: Part, t, R_0_c, T_c, lag=None) -> dict:
    """The air's wrench on the body (body frame, about its origin) from ``part`` at time t,
    orientation ``R_0_c`` and body twist ``T_c = (omega, v)``; ``lag`` the (2 strips) lag
    states of the unsteady option. Returns ``{"wrench", "circulation" (quasi-steady, per
    strip), "lag_rate" (or None)}``.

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
    uc2, un2 = u_c * u_c, u_n * u_n
    q2 = uc2 + un2 + float(air.eps) ** 2
    q, inv = ca.sqrt(q2), 1 / q2
    cl, cd = part.coefficients(2 * u_c * u_n * inv, (uc2 - un2) * inv)
    circulation = 0.5 * cl * q * ca.DM(chord)                # Gamma_qs per strip (m^2/s)
    out = {"circulation": circulation, "lag_rate": None}
    if part.unsteady:
        y = ca.reshape(lag, n, 2)                            # column i: lag state i of every strip
        gamma = (1 - sum(A for A, _ in WAGNER)) * circulation
        rates = []
        for i, (A, b) in enumerate(WAGNER):
            gamma = gamma + A * y[:, i]
            rates.append((2 * q / ca.DM(chord)) * b * (circulation - y[:, i]))
        out["lag_rate"] = ca.vertcat(*rates)
        lift = rho * ds * gamma                              # times (u_c e_n - u_n e_c)
    else:
        lift = cl * q * ca.DM(0.5 * rho * ds * chord)
    drag = cd * q * ca.DM(0.5 * rho * ds * chord)           # times (u_c e_c + u_n e_n)
    normal = lift * u_c + drag * u_n
    along = drag * u_c - lift * u_n
    if part.rotational:
        omega_s = ca.dot(w, ca.DM(np.cross(e_c, e_n)))
        normal = normal - ca.DM(0.5 * np.pi * rho * ds * chord ** 2) * u_c * omega_s
    F0 = ca.DM(e_n) * ca.sum1(normal) + ca.DM(e_c) * ca.sum1(along)
    F1 = ca.DM(e_n) * ca.dot(S, normal) + ca.DM(e_c) * ca.dot(S, along)
    out["wrench"] = ca.vertcat(ca.cross(ca.DM(P0), F0) + ca.cross(ca.DM(P1), F1), F0)
    return out


def added_mass(air: Air, part: Part) -> np.ndarray:
    """The 6x6 added inertia of the surface (body frame, twists (omega, v)): per strip the
    mass ``pi/4 rho c^2 ds`` moving with the strip's mid-chord normal velocity
    ``n . T``, ``n = (r x e_n, e_n)``: ``M_a = sum_k m_k n_k n_k^T``."""
    s = part.surface
    (_, _, e_n), _ = s.frame()
    m = 0.25 * np.pi * float(air.density) * s.chords() ** 2 * s.span / s.strips
    N = np.vstack([np.cross(s.points(0.5).T, e_n).T, np.repeat(e_n[:, None], s.strips, 1)])
    return (N * m) @ N.T


def still_air_drag(drag_area: float, density: float = 1.225) -> Callable:
    """A bluff body's drag in still air as a :meth:`phocp.Model.wrench` function:
    ``-1/2 rho C_D A |v| v`` at the body's origin, ``drag_area = C_D A`` (m^2), ``|v|``
    regularised by 1e-3 m/s like the strips' speeds."""
    def fn(t, H, T):
        v = T[3:6]
        return ca.vertcat(0, 0, 0, -0.5 * density * drag_area * ca.sqrt(ca.dot(v, v) + 1e-6) * v)
    fn.__name__ = f"still_air_drag({drag_area:g} m^2)"
    return fn
