"""The air a model's surfaces move in: its density, its wind and the regularisation speed."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np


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


def still_air_drag(drag_area: float, density: float = 1.225) -> Callable:
    """A bluff body's drag in still air as a :meth:`phocp.Model.wrench` function:
    ``-1/2 rho C_D A |v| v`` at the body's origin, ``drag_area = C_D A`` (m^2), ``|v|``
    regularised by 1e-3 m/s like the strips' speeds."""
    def fn(t, H, T):
        v = T[3:6]
        return ca.vertcat(0, 0, 0, -0.5 * density * drag_area * ca.sqrt(ca.dot(v, v) + 1e-6) * v)
    fn.__name__ = f"still_air_drag({drag_area:g} m^2)"
    return fn
