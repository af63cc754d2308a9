"""Gull wing: the least-effort shape loop that rolls the body by 30 deg and brings the wings back (thesis 5.3, table 5.1, optimal control).

Objective: with only the roll axis free (the thesis's test bed) and no air, the body can
still roll by changing its shape: a closed loop of the four wing joints (shoulder and elbow
of each wing) turns it by a net angle, as a falling cat turns. Find the loop that rolls
the body by 30 deg and returns the wings to their start, at rest, with the least effort
``int sum tau^2 dt``.

Setup: table 5.1 in SI units: body a cylinder along x (730 g, 70 cm long, 15 cm radius);
wing and subwing plates (10 g each, 50 cm span, 20 cm chord) hinged about the body's x at
the body surface (shoulder) and at the wing's tip (elbow), positive angle up on both
wings; tail (8 g, 40 x 20 cm) and rudder (6 g, 20 x 20 cm) plates fixed behind the body.
Test bed: rx only; gravity compensated on every body. The optimiser takes all four wing
joints; joint ranges +-90 deg; horizon 2 s; start at rest, the shape (q, qdot) periodic,
the roll at the end 30 deg. Objective: ``int sum tau^2 dt`` plus a small jerk penalty.
Direct collocation, Legendre, N = 40, degree 3; initial guess a small loop of each wing.

Notes: every joint axis is parallel to the roll axis, so this is a planar five-body chain
whose only free rigid-body DOF is the roll: the net roll of a loop is the area the loop
encloses in shape space, weighted by the curvature of the mechanical connection. The
thesis's gull-wing turn (5.3) uses thrust; this one uses inertia only. The ranges decide
how many loops it takes: with +-90 deg one loop rolls the body by 30 deg; with +-60 deg
the optimum makes three loops at the limits and needs about 50 times the effort.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

import phocp as ph
from phocp import inertia, lie, ocp, profiles
from phocp.outputs import report, viz

THESIS = "5.3, table 5.1 (optimal control)"
BODY = {"mass": 0.730, "length": 0.70, "radius": 0.15}
WING = {"mass": 0.010, "span": 0.50, "chord": 0.20}
TAIL = {"mass": 0.008, "span": 0.40, "chord": 0.20}
RUDDER = {"mass": 0.006, "span": 0.20, "chord": 0.20}
ROLL_DEG, HORIZON, RANGE_DEG = 30.0, 2.0, 90.0
N, DEGREE, QUICK_N = 40, 3, 20
JERK_WEIGHT = 1e-8
CONTROLS = ("wing_L", "subwing_L", "wing_R", "subwing_R")


def model() -> ph.Model:
    """The gull-wing model, wings held at their start (the optimiser replaces the holds)."""
    m = ph.Model("gull_roll")
    m.parent("body", inertia=inertia.cylinder(BODY["mass"], BODY["radius"], BODY["length"], axis="x"))
    hold = ph.Velocity(profiles.constant(0.0))
    for side, s in (("L", 1.0), ("R", -1.0)):
        for name, parent, point in ((f"wing_{side}", "body", (0, s * BODY["radius"], 0)),
                                    (f"subwing_{side}", f"wing_{side}", (0, s * WING["span"], 0))):
            m.child(name, parent=parent, joint=ph.Revolute(axis=(s, 0, 0), point=point),
                    inertia=inertia.shift(inertia.plate(WING["mass"], WING["span"], WING["chord"], "y"),
                                          (0, -s * WING["span"] / 2, 0)),
                    pose=lie.homogeneous(np.eye(3), point), drive=hold)
    x_tail = -BODY["length"] / 2 - TAIL["chord"] / 2
    m.child("tail", parent="body", joint=ph.Fixed(),
            inertia=inertia.plate(TAIL["mass"], TAIL["span"], TAIL["chord"], "y"),
            pose=ph.pose((x_tail, 0, 0)))
    m.child("rudder", parent="body", joint=ph.Fixed(),
            inertia=inertia.plate(RUDDER["mass"], RUDDER["span"], RUDDER["chord"], "z", "x"),
            pose=ph.pose((x_tail, 0, RUDDER["span"] / 2)))
    m.testbed(free=("rx",))
    m.compensate_gravity()
    return m


def build(roll_deg: float = ROLL_DEG, m: ph.Model | None = None,
          jerk_weight: float = JERK_WEIGHT) -> tuple[ph.Model, ocp.Problem]:
    """The least-effort roll problem on ``m`` (default :func:`model`; gull_roll_air passes
    the same robot in air, with its own jerk weight)."""
    m = model() if m is None else m
    problem = ocp.Problem(m, controls=CONTROLS, horizon=HORIZON)
    for j in CONTROLS:
        problem.bounds(j, q=(-np.radians(RANGE_DEG), np.radians(RANGE_DEG)))
    problem.periodic().final(roll=np.radians(roll_deg))
    problem.minimize(ocp.EffortSquared(), jerk_weight * ocp.Smoothness(order=3))
    return m, problem


def guess(amplitude_deg: float = 60.0) -> dict:
    """A small loop of each wing in shape space, starting and ending at rest: shoulder
    ``a (1 - cos wt) / 2``, elbow ``+-a (sin wt - sin 2wt / 2) / 1.3``, the right wing's loop
    run the other way round, so that both roll the body the same way."""
    w, a = 2 * np.pi / HORIZON, np.radians(amplitude_deg)
    shoulder = profiles.Profile(lambda t: 0.5 * a * (1 - ca.cos(w * t)), "angle", "loop shoulder")

    def elbow(sign):
        return profiles.Profile(lambda t: sign * a * (ca.sin(w * t) - 0.5 * ca.sin(2 * w * t)) / 1.3,
                                "angle", "loop elbow")
    return {"wing_L": shoulder, "subwing_L": elbow(1.0), "wing_R": shoulder, "subwing_R": elbow(-1.0)}


def headline(m: dict) -> str:
    return (f"inertial roll of {m['achieved']:.0f} deg by a shape loop in {HORIZON:g} s, least effort "
            f"{m['objective']:.3g} N^2 m^2 s; IPOPT {m['ipopt_iterations']} iterations, verified to "
            f"{m['verify_max_abs']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("gull_roll", argv, __doc__)
    viz.use_backend(not args.no_show)
    method = ocp.DirectCollocation(N=QUICK_N if args.quick else N, degree=DEGREE)
    _, problem = build()
    with report.Timer() as timer:
        sol = problem.solve(method, guess=guess(), solver=ocp.Ipopt(compiled=True))
        metrics, v = ocp.outcome(sol, axis="roll")
    res = v.result
    metrics.update(effort_max_Nm=float(max(np.abs(res.effort(j)).max() for j in CONTROLS)),
                   shape_return_max_abs=float(max(abs(res.q(j)[-1]) for j in CONTROLS)),
                   wall_time_s=timer.s)
    report.write_summary(args, metrics,
                         {"body": BODY, "wing": WING, "tail": TAIL, "rudder": RUDDER, "roll_deg": ROLL_DEG,
                          "horizon_s": HORIZON, "range_deg": RANGE_DEG, "jerk_weight": JERK_WEIGHT},
                         {"transcription": "direct collocation, legendre", "N": method.N, "degree": DEGREE,
                          "initial_guess": "a small loop of each wing (guess())"})
    t = res.t
    viz.save(viz.time_plots(t, [
        ("shoulder [deg]", {j: np.degrees(res.q(j)) for j in ("wing_L", "wing_R")}),
        ("elbow [deg]", {j: np.degrees(res.q(j)) for j in ("subwing_L", "subwing_R")}),
        ("effort [N m], one piece\nper collocation interval", {j: ocp.by_interval(sol, res, res.effort(j)) for j in CONTROLS}),
        ("body roll [deg]", {"roll": np.degrees(np.unwrap(res.rpy("body")[:, 0]))}),
    ], f"Gull wing: least-effort shape loop rolling the body by {ROLL_DEG:g} deg"), args.out / "roll.png")
    fig = viz.overlay([("elbow [deg]", {f"{s} wing": (np.degrees(res.q(f"wing_{s}")), np.degrees(res.q(f"subwing_{s}")))
                                        for s in "LR"})], "Gull wing: the loops in shape space",
                      xlabel="shoulder [deg]")
    viz.save(fig, args.out / "shape_loop.png")
    report.save_motion(args, res)
    return report.finish(metrics)


if __name__ == "__main__":
    main()
