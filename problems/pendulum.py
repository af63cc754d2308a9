"""Pendulum: a wing hinged at one end swings under gravity (thesis B.1).

Objective: check the dynamics against the exact period of a compound pendulum released
from rest at theta0, ``T = 4 sqrt(I_pivot / (m g d)) K(sin(theta0 / 2))`` (K the complete
elliptic integral of the first kind), for a thin rod (m 0.1 kg, length 1 m, so
I_pivot = m L^2 / 3, d = L / 2) and for a point mass at d = 0.5 m (I_pivot = m d^2).

Setup: a fixed parent (the test bed holds all six DOFs) and one child on a free revolute
joint about x through the origin; the child hangs along -z and starts at rest at theta0 =
0.1 rad and 1.0 rad. The period is measured from the times the joint rate crosses zero,
located by cubic Hermite interpolation of (qdot, qddot) between output samples.

Notes: the thesis predicts 1.4187 s (a point mass's small-angle period) and measured
1.4122 s at 0.1 rad for what it modelled as a rod, whose small-angle period is
2 pi sqrt(2 L / (3 g)) = 1.638 s; no pendulum beats its small-angle period.
"""
from __future__ import annotations

import numpy as np
from scipy.special import ellipk

import phocp as ph
from phocp import inertia, lie
from phocp.outputs import report, viz

THESIS = "B.1"
G0 = 9.80665
MASS, LENGTH = 0.1, 1.0
THETAS = (0.1, 1.0)
RTOL, ATOL = 1e-12, 1e-14


def build(body: str = "rod", theta0: float = 0.1) -> ph.Model:
    """The pendulum with a thin rod (``body="rod"``) or a point mass (``"point"``)."""
    m = ph.Model(f"pendulum_{body}", gravity=G0)
    m.parent("stand", inertia=inertia.sphere(1.0, 0.05))
    m.testbed(free=())
    G = inertia.rod(MASS, LENGTH, axis="z") if body == "rod" else inertia.point(MASS)
    hanging = lie.homogeneous(np.eye(3), (0, 0, -LENGTH / 2))
    S = np.array([1.0, 0, 0, 0, 0, 0])
    m.child("wing", parent="stand", joint=ph.Revolute(axis=(1, 0, 0), point=(0, 0, 0)),
            inertia=G, pose=lie.exp_twist(S, theta0) @ hanging)
    return m


def exact_period(body: str, theta0: float) -> float:
    d = LENGTH / 2
    I_pivot = MASS * LENGTH ** 2 / 3 if body == "rod" else MASS * d ** 2
    return 4 * np.sqrt(I_pivot / (MASS * G0 * d)) * ellipk(np.sin(theta0 / 2) ** 2)


def rate_zeros(t, f, df) -> np.ndarray:
    """Times where f crosses zero, from the cubic Hermite interpolant of (f, df)."""
    roots = []
    for i in np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)[0]:
        h = t[i + 1] - t[i]
        p0, p1, m0, m1 = f[i], f[i + 1], df[i] * h, df[i + 1] * h
        # Hermite cubic in s in [0, 1]: a s^3 + b s^2 + c s + d
        a = 2 * p0 - 2 * p1 + m0 + m1
        b = -3 * p0 + 3 * p1 - 2 * m0 - m1
        s = [r.real for r in np.roots([a, b, m0, p0]) if abs(r.imag) < 1e-12 and -1e-9 <= r.real <= 1 + 1e-9]
        roots.append(t[i] + h * min(s, key=lambda r: abs(r - 0.5)))
    return np.array(roots)


def measure(body: str, theta0: float, periods: float = 2.0):
    T_exact = exact_period(body, theta0)
    res = ph.simulate(build(body, theta0), t_final=periods * T_exact * 1.02, dt=T_exact / 400,
                      rtol=RTOL, atol=ATOL)
    zeros = rate_zeros(res.t, res.qdot("wing"), res.qddot("wing"))
    zeros = zeros[zeros > 1e-6]
    T_sim = 2 * zeros[-1] / len(zeros)  # the k-th zero of the rate falls at k T / 2
    return {"body": body, "theta0": theta0, "period_exact": float(T_exact),
            "period_sim": float(T_sim), "rel_error": float(abs(T_sim - T_exact) / T_exact),
            "energy_balance_max_rel": float(np.abs(res.energy_balance()).max() / res.kinetic().max())}, res


def headline(m: dict) -> str:
    return (f"period vs the exact elliptic integral, rod and point mass at 0.1 and 1.0 rad: "
            f"relative error at most {m['rel_error_max']:.1e}")


def main(argv=None) -> dict:
    args = report.parse_args("pendulum", argv, __doc__)
    viz.use_backend(not args.no_show)
    cases, runs = [], {}
    with report.Timer() as timer:
        for body in ("rod", "point"):
            for theta0 in THETAS:
                case, res = measure(body, theta0, 1.0 if args.quick else 4.0)
                cases.append(case)
                runs[body, theta0] = res
    metrics = {
        "cases": cases,
        "rel_error_max": max(c["rel_error"] for c in cases),
        "energy_balance_max_rel": max(c["energy_balance_max_rel"] for c in cases),
        "small_angle_period_rod": float(2 * np.pi * np.sqrt(2 * LENGTH / (3 * G0))),
        "thesis_prediction": 1.4187, "thesis_measured": 1.4122,
        "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics, {"mass": MASS, "length": LENGTH, "g": G0, "theta0": THETAS},
                         {"rtol": RTOL, "atol": ATOL, "method": "auto"})
    fig = viz.overlay([(f"{body} angle [rad]", {f"theta0 = {th}": (runs[body, th].t, th + runs[body, th].q("wing"))
                                               for th in THETAS}) for body in ("rod", "point")],
                      "Pendulum: rod and point mass, periods as the elliptic integral gives")
    viz.save(fig, args.out / "angle.png")
    report.save_motion(args, runs["rod", 1.0])
    for c in cases:
        print(f"{c['body']:>5} theta0={c['theta0']:.1f}: T_exact={c['period_exact']:.10f} s "
              f"T_sim={c['period_sim']:.10f} s rel_error={c['rel_error']:.2e}")
    viz.show()
    return metrics


if __name__ == "__main__":
    main()
