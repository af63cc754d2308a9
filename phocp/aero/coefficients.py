"""Coefficient sets: ``(C_L, C_D)`` of the angle of attack, handed to a surface (:mod:`phocp.aero`)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np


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
