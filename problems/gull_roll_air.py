"""Gull wing in air: the least-effort wing motion that rolls the body by 30 deg at 10 m/s and brings the wings back, found by optimal control (thesis 5.3 and 6.2).

Objective: gull_roll finds, in vacuum, the least-effort shape loop of the four wing joints
that rolls the body by 30 deg by inertia alone. Here the model flies in a 10 m/s wind
(gull_wing_air's air): find the least-effort motion again, verify it by re-simulation, and
split its roll into what the joint motion turns the body by and what the air does
(``phocp.split.motion_split`` of the verified re-simulation): ``roll_inertial_deg``,
``roll_aero_deg``.

Setup: gull_roll's model, test bed (rx only, gravity compensated), controls (shoulder and
elbow of both wings), ranges (+-90 deg), horizon (2 s), start at rest, periodic shape and
target (30 deg); gull_wing_air's air: a 10 m/s wind from ahead, the wing sections at the
incidence that carries the robot's weight (3.3 deg), tail and rudder at zero incidence,
ThinAirfoil coefficients. Objective: ``int sum tau^2 dt`` plus a jerk penalty of weight
``JERK_WEIGHT = 1e-3``: the air damps the roll with a time constant of about 4 ms, so every
jump of the joint accelerations between intervals starts a fast roll transient that the
collocation polynomials cannot follow; the penalty (a third of the objective) keeps the
accelerations smooth. Direct collocation, Radau (stiffly accurate, for that 4 ms mode),
N = 400, degree 3 (N = 100 with --quick); IPOPT from gull_roll's initial loop.

Notes: the roll is not asked to keep the weight carried (no mean-lift constraint): the body
sits on a roll-only test bed with gravity compensated, so its lift need not balance its
weight while it rolls, and the summary's ``flight.lift_over_weight`` says how much the air
carries (about 0.7 of it over the 30-degree roll and back). Holding the straight wings
against their lift already costs effort (the sections carry the weight, about 1.9 N each): ``hold_effort`` is that of the start shape held for
the horizon, the baseline the turn adds to. The roll's split is exact on the single free
rotation; its inertial part is what the same joint accelerations do in vacuum
(``roll_same_motion_vacuum_deg``, re-simulated), since it depends on the shape alone.
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import ocp, split
from phocp.outputs import report, viz
from phocp.results.flight import flight_numbers

try:
    from . import bat_turn_air, gull_roll, gull_wing_air
except ImportError:  # run as a script
    import bat_turn_air
    import gull_roll
    import gull_wing_air

THESIS = "5.3, table 5.1 (optimal control); 6.2 (air)"
SPEED = gull_wing_air.SPEED
ROLL_DEG, HORIZON, RANGE_DEG = gull_roll.ROLL_DEG, gull_roll.HORIZON, gull_roll.RANGE_DEG
N, QUICK_N, DEGREE, SCHEME = 400, 100, 3, "radau"
JERK_WEIGHT = 1e-3
CONTROLS = gull_roll.CONTROLS


def model() -> ph.Model:
    m = gull_roll.model()
    m.name = "gull_roll_air"
    return gull_wing_air.with_air(m, frames_at_centre=False)


def build(roll_deg: float = ROLL_DEG) -> tuple[ph.Model, ocp.Problem]:
    return gull_roll.build(roll_deg, model(), JERK_WEIGHT)


def effort_squared(res: ph.Result) -> float:
    """``int sum tau^2 dt`` over the four wing joints (trapezoidal rule on the samples)."""
    return float(np.trapezoid(sum(res.effort(j) ** 2 for j in CONTROLS), res.t))


def measure(m: ph.Model, sol: ocp.Solution) -> tuple[dict, ocp.Verification, split.MotionSplit]:
    metrics, v = ocp.outcome(sol, axis="roll")
    res = v.result
    ms = split.motion_split(res, m)
    roll = {p: float(np.degrees(ms.angle(p)[-1, 0])) for p in ("nu", "inertial", "air", "initial")}
    E = res.energy()["total"]
    scale = max(np.abs(E - E[0]).max(), np.abs(res.work()).max(), res.kinetic().max())
    metrics.update(roll_verified_deg=roll["nu"], roll_inertial_deg=roll["inertial"], roll_aero_deg=roll["air"],
                   roll_inertial_share=roll["inertial"] / roll["nu"],
                   roll_same_motion_vacuum_deg=bat_turn_air.same_motion_in_vacuum(sol, v, "roll"),
                   split_roll_residual_deg=abs(roll["nu"] - roll["inertial"] - roll["air"] - roll["initial"]),
                   effort_squared=effort_squared(res), air_work_J=float(split.air_work(res)[-1]),
                   energy_balance_max_rel=float(np.abs(res.energy_balance()).max() / scale))
    return metrics, v, ms


def headline(m: dict) -> str:
    return (f"least-effort 30 deg roll in 2 s at {SPEED:.0f} m/s: {m['roll_aero_deg']:+.1f} deg from air, "
            f"{m['roll_inertial_deg']:+.1f} from inertia; effort {m['effort_squared']:.3g} N^2 m^2 s "
            f"(holding the wings against their lift {m['hold_effort']:.3g}, vacuum loop "
            f"{m['vacuum_effort']:.3g}); IPOPT {m['ipopt_iterations']} iterations, verified to {m['verify_max_abs']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("gull_roll_air", argv, __doc__)
    viz.use_backend(not args.no_show)
    method = ocp.DirectCollocation(N=QUICK_N if args.quick else N, degree=DEGREE, scheme=SCHEME)
    m, problem = build()
    with report.Timer() as timer:
        sol = problem.solve(method, guess=gull_roll.guess(), solver=ocp.Ipopt())
        metrics, v, ms = measure(m, sol)
        held = ph.simulate(model(), HORIZON, dt=HORIZON / 400, rtol=1e-10, atol=1e-12)
        _, vac_problem = gull_roll.build()
        vac = vac_problem.solve(ocp.DirectCollocation(N=gull_roll.QUICK_N if args.quick else gull_roll.N,
                                                      degree=gull_roll.DEGREE), guess=gull_roll.guess(),
                                solver=ocp.Ipopt(compiled=True))
    metrics.update(speed_m_s=SPEED, horizon_s=HORIZON, hold_effort=effort_squared(held),
                   vacuum_effort=effort_squared(vac.verify().result), wall_time_s=timer.s)
    metrics["flight"] = flight_numbers(v.result, wings=("wing_L", "wing_R", "subwing_L", "subwing_R"))   # docs: phocp.results.flight
    report.write_summary(args, metrics,
                         {"model": "problems/gull_roll.py in gull_wing_air's air", "speed_m_s": SPEED,
                          "incidence_deg": float(np.degrees(gull_wing_air.incidence())),
                          "wing_airfoil": repr(gull_wing_air.WING_AIRFOIL), "roll_deg": ROLL_DEG,
                          "horizon_s": HORIZON, "range_deg": RANGE_DEG, "jerk_weight": JERK_WEIGHT},
                         {"transcription": f"direct collocation, {SCHEME}", "N": method.N, "degree": DEGREE,
                          "solver": "IPOPT, exact structured derivatives (not compiled)",
                          "initial_guess": "gull_roll's small loop of each wing",
                          "verify": "phocp.simulate, 8 substeps per interval, rtol 1e-11"})
    res = v.result
    mom = split.momentum_split(res, m, "body", about="origin")
    viz.save(viz.time_plots(res.t, [
        ("body roll [deg]", {"re-simulated": np.degrees(ms.angle("nu")[:, 0]),
                             "inertial part": np.degrees(ms.angle("inertial")[:, 0]),
                             "air part": np.degrees(ms.angle("air")[:, 0])}),
        ("roll moment on the body [N m]", {"air (every body)": mom.rate["air"][:, 0],
                                           "inertial (-dL_wings/dt)": mom.rate["inertial"][:, 0]}),
        ("joint angles [deg]", {j: np.degrees(res.q(j)) for j in CONTROLS}),
        ("effort [N m]", {j: ocp.by_interval(sol, res, res.effort(j)) for j in CONTROLS}),
    ], f"Gull wing in air at {SPEED:.0f} m/s: least-effort 30 deg roll, split into air and inertia"),
        args.out / "roll_split.png")
    report.save_motion(args, res)
    return report.finish(metrics)


if __name__ == "__main__":
    main()
