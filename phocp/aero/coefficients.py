"""Coefficient sets: ``(C_L, C_D)``, or ``(C_L, C_D, C_m)``, of the angle of attack, handed
to a surface (:mod:`phocp.aero`).

The angle of attack ``a`` of a strip is the full angle in (-pi, pi] from the surface's
``chord_axis`` (its leading edge) to the air coming at it, positive when the air comes from
the side opposite the ``normal_axis``: with ``u_c``, ``u_n`` the air's velocity relative to
the strip along the chord axis and the normal, ``a = atan2(u_n, -u_c)``. Lift is
perpendicular to the relative air and points to the normal axis's side at ``a = 0`` and small
positive angles; drag is along the relative air; ``C_m`` is the pitching moment about the
quarter chord, positive when it turns the leading edge toward the normal (raising ``a``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import casadi as ca
import numpy as np


class Angle(NamedTuple):
    """A strip's angle of attack ``a`` in the forms a set reads: ``sin2`` and ``cos2``, of 2a
    (rational in the velocities, smooth everywhere: the 180-degree periodic sets of a flat
    plate read these), and ``full``, ``a`` itself in (-pi, pi] (an airfoil's own curves)."""
    sin2: object
    cos2: object
    full: object

    @classmethod
    def of(cls, alpha) -> "Angle":
        """The forms at numeric angles (rad), wrapped into (-pi, pi]."""
        a = np.asarray(alpha, float)
        return cls(np.sin(2 * a), np.cos(2 * a), np.pi - np.mod(np.pi - a, 2 * np.pi))


class _Set:
    """A coefficient set: ``(C_L, C_D)`` or ``(C_L, C_D, C_m)`` of an :class:`Angle`
    (CasADi or numpy)."""
    label = "coefficients"
    periodic_deg = 180   # a flat plate's set repeats every 180 deg; an airfoil's (full angle) every 360

    def __call__(self, angle: Angle):
        raise NotImplementedError

    def static_stall_deg(self) -> float:
        """The static stall angle: where C_L is largest over 0-90 deg (in steps of 0.05 deg)."""
        deg = np.arange(0.05, 90.0 + 1e-9, 0.05)
        return float(deg[np.argmax(self.evaluate(np.radians(deg))[0])])

    def _numeric(self, alpha) -> list[np.ndarray]:
        """Every coefficient of the set at numeric angles of attack (rad)."""
        full = Angle.of(alpha).full
        x = ca.SX.sym("a")
        f = ca.Function("coefficients", [x], [ca.SX(c) for c in self(Angle(ca.sin(2 * x), ca.cos(2 * x), x))])
        return [np.array(v, float).reshape(full.shape) for v in f.map(max(full.size, 1))(full.reshape(1, -1))]

    def evaluate(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """``(C_L, C_D)`` at numeric angles of attack (rad), for plots and checks."""
        cl, cd, *_ = self._numeric(alpha)
        return cl, cd

    def moment(self, alpha) -> np.ndarray:
        """``C_m`` about the quarter chord at numeric angles of attack (rad); zero for a set without one."""
        out = self._numeric(alpha)
        return out[2] if len(out) > 2 else np.zeros(np.shape(alpha))

    def problems(self) -> list[str]:
        return []


@dataclass(frozen=True)
class Wang(_Set):
    """2D flat plate (Wang, Birch & Dickinson 2004): ``C_L = 1.2 sin 2a``, ``C_D = 1.4 - cos 2a``."""
    label = "Wang 2004"

    def __call__(self, angle: Angle):
        return 1.2 * angle.sin2, 1.4 - angle.cos2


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

    def __call__(self, angle: Angle):
        def poly(coef):  # Horner's rule
            out = coef[-1]
            for k in coef[-2::-1]:
                out = out * angle.cos2 + k
            return out
        return angle.sin2 * poly(self.g), poly(self.h)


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

    def __call__(self, angle: Angle):
        return self.blend(angle, self.separation(angle))

    def separation(self, angle: Angle):
        """The stall weight w of the static set (0 attached, 1 separated) at ``angle``."""
        # w in terms of c2 (sin^2 a = (1 - c2) / 2), as the logistic 1 / (1 + e^(-2x)) that
        # (1 + tanh x) / 2 is, with the constants folded: exp is cheaper than tanh in C
        b = 1 / (np.sin(np.radians(self.stall_deg)) ** 2 * self.width)
        return 1 / (1 + ca.exp(b * angle.cos2 - (b - 2 / self.width)))

    def blend(self, angle: Angle, w):
        """``(C_L, C_D)`` with the flow separated by the weight ``w``: the static set at
        ``w = separation(angle)``, a lagging one under :class:`DynamicStall`."""
        s2, c2 = angle.sin2, angle.cos2
        k = 0.5 * self.slope                                 # C_L attached = k s2
        induced = 0 if self.aspect_ratio is None else k * k / (np.pi * self.efficiency * self.aspect_ratio)
        di = induced * s2 * s2                               # induced drag, attached
        return s2 * (k + w * (0.99 - k)), self.cd0 + di + w * (0.99 * (1 - c2) - di)

    def problems(self):
        AR, ok = self.aspect_ratio, True
        ok &= AR is None or (np.isfinite(AR) and AR > 0)
        ok &= self.cd0 >= 0 and 0 < self.efficiency <= 1 and 0 < self.stall_deg < 90 and self.width > 0
        return [] if ok else [f"ThinAirfoil: needs aspect_ratio > 0 (or None for 2D), cd0 >= 0, "
                              f"0 < efficiency <= 1, 0 < stall_deg < 90, width > 0; got {self}"]


@dataclass(frozen=True)
class DynamicStall(_Set):
    """Dynamic stall after Goman & Khrabrov 1994 (J Aircraft 31(5):1109): the static set's
    separation (a :class:`ThinAirfoil`'s stall weight w, 0 attached, 1 separated) is a state
    of each strip that lags its static value at a delayed angle,
    ``tau_1 dw/dt + w = w_static(a - tau_2 da/dt)``, with ``tau_i = tau1 (or tau2) c / q``
    (chords travelled): smooth, one state per strip (``stall:<body>``), started steady. The
    lift and drag are the static set's blend at the lagging w, so at low reduced frequency
    the static curve returns and at higher ones the lift overshoots the static maximum on
    the way up and falls below it on the way down."""
    static: ThinAirfoil = None
    tau1: float = 3.0
    tau2: float = 1.0
    label = "dynamic stall"

    def __call__(self, angle: Angle, w=None):
        return self.static.blend(angle, self.static.separation(angle) if w is None else w)

    def problems(self):
        if not isinstance(self.static, ThinAirfoil):
            return [f"DynamicStall: static must be a ThinAirfoil (its stall weight lags), got {self.static!r}"]
        out = list(self.static.problems())
        if not all(np.isfinite(v) and v >= 0 for v in (self.tau1, self.tau2)) or self.tau1 <= 0:
            out.append(f"DynamicStall: tau1 must be > 0 and tau2 >= 0 (chords travelled), got "
                       f"{self.tau1!r}, {self.tau2!r}")
        return out


@dataclass(frozen=True)
class Coefficients(_Set):
    """User functions ``cl(a)``, ``cd(a)`` and, optionally, ``cm(a)`` of the full angle of
    attack a in (-pi, pi] (rad, a CasADi symbol; the convention of the module docstring). A
    cambered airfoil's curve, not odd and not 180-degree periodic, is written as it is. For
    forces smooth when the air comes from behind, the functions should be 2 pi periodic (equal
    values and slopes at -pi and pi)."""
    cl: Callable = None
    cd: Callable = None
    cm: Callable | None = None
    label: str = "user coefficients"
    periodic_deg = 360

    def __call__(self, angle: Angle):
        a = angle.full
        return (self.cl(a), self.cd(a)) + ((self.cm(a),) if self.cm is not None else ())

    def problems(self):
        names = ("cl", "cd") + (("cm",) if self.cm is not None else ())
        if not all(callable(getattr(self, k)) for k in names):
            return [f"Coefficients: {', '.join(names)} must be functions of the angle of attack (rad)"]
        a = ca.SX.sym("a")
        try:
            vals = ca.Function("c", [a], [ca.SX(getattr(self, k)(a)) for k in names])(0.3)
        except Exception as exc:  # a function that cannot take a CasADi symbol
            return [f"Coefficients: {', '.join(names)} must each take a CasADi symbol (the angle, rad) "
                    f"and return one number ({exc})"]
        vals = vals if isinstance(vals, tuple) else (vals,)
        bad = [k for k, v in zip(names, vals) if ca.DM(v).numel() != 1 or not np.isfinite(float(v))]
        return [f"Coefficients: {k} is not one finite number at a = 0.3 rad" for k in bad]


@dataclass(frozen=True)
class Table(_Set):
    """An airfoil's polar as a table: ``cl``, ``cd`` and, optionally, ``cm`` at the full angles
    of attack ``alpha_deg`` (degrees, increasing from -180 to 180, the same values at both
    ends: the circle closed), interpolated by cubic B-splines (CasADi's ``bspline``
    interpolant: twice differentiable, so IPOPT and the integrators see smooth forces). The
    table is continued periodically by three samples beyond either end before the spline is
    fitted, so its slope runs on across +-180 deg. A polar measured over a few degrees is
    extended to the circle by the user (a flat plate's ``C_N = 1.98 sin a`` past the stall,
    say) before it is handed here: phocp does not guess the air beyond the data."""
    alpha_deg: tuple
    cl: tuple
    cd: tuple
    cm: tuple | None = None
    label = "airfoil table"
    periodic_deg = 360
    _PAD = 3

    def __post_init__(self):
        for k in ("alpha_deg", "cl", "cd", "cm"):   # numbers, hashable: a set is compared and written
            v = getattr(self, k)
            if v is not None and not isinstance(v, str):
                try:
                    object.__setattr__(self, k, tuple(float(x) for x in np.asarray(v, float).ravel()))
                except (TypeError, ValueError):
                    pass                            # left as given: problems() names it

    def _columns(self) -> dict:
        return {k: getattr(self, k) for k in ("cl", "cd", "cm") if getattr(self, k) is not None}

    def _splines(self) -> list:
        a, p = np.asarray(self.alpha_deg, float), self._PAD
        grid = np.concatenate([a[-1 - p:-1] - 360, a, a[1:1 + p] + 360])   # -180 and 180: one angle
        return [ca.interpolant(f"{k}_table", "bspline", [grid.tolist()],
                               np.concatenate([v[-1 - p:-1], v, v[1:1 + p]]).tolist())
                for k, v in ((k, np.asarray(v, float)) for k, v in self._columns().items())]

    def __call__(self, angle: Angle):
        deg = angle.full * (180 / np.pi)
        return tuple(f(deg) for f in self._splines())

    def problems(self):
        try:
            a = np.asarray(self.alpha_deg, float).ravel()
        except (TypeError, ValueError):
            return [f"Table: alpha_deg must be numbers (deg), got {self.alpha_deg!r}"]
        if a.size < 2 * self._PAD + 2 or not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0):
            return [f"Table: alpha_deg must be at least {2 * self._PAD + 2} finite angles (deg), "
                    f"strictly increasing; got {self.alpha_deg!r}"]
        out = [] if (a[0], a[-1]) == (-180, 180) else [
            f"Table: alpha_deg must run from -180 to 180 deg (a strip meets the air at any angle), "
            f"got {a[0]:g} to {a[-1]:g}"]
        for k, v in self._columns().items():
            try:
                v = np.asarray(v, float).ravel()
            except (TypeError, ValueError):
                v = np.array([np.nan])
            if v.size != a.size or not np.all(np.isfinite(v)):
                out.append(f"Table: {k} must be {a.size} finite numbers, one per angle in alpha_deg")
            elif abs(v[0] - v[-1]) > 1e-12 * max(1.0, abs(v[0])):
                out.append(f"Table: {k} at -180 deg is {v[0]:g} and at 180 deg {v[-1]:g}: the table "
                           f"must close the circle (one angle, one value)")
        return out
