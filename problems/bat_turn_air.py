"""Robotic bat in air: the least-work turn of bat_turn at a forward speed, and how much of its yaw is the wings' inertia (thesis 5.11 exp 2 and 6.2; Bergou et al. 2015).

Objective: bat_turn finds, in vacuum, the least-work periodic sweep, elbow and wrist motion
that yaws the bat by 10 deg per wingbeat. Here the bat flies at a forward speed in air: find
the least-work turn again, verify it by re-simulation, and split its yaw into what the
joint motion turns the body by (inertia) and what the air's moment does
(``phocp.split.motion_split`` of the verified re-simulation): ``yaw_inertial_share``, the
inertial part over the yaw per wingbeat. Bergou et al. 2015 ("Falling with style", PLoS
Biology) found that bats turn mainly by wing inertia at low speed; show how the share
changes with the flight speed (``yaw_inertial_share_by_speed``).

Setup (bat_turn's problem; the air chosen here):
- the bat, flap, controls (sweep, elbow, wrist of both wings), joint ranges, periodic shape,
  target (10 deg per wingbeat), objective (positive work plus bat_turn's jerk penalty) and
  test bed (yaw and translations free, roll and pitch held, gravity compensated) of
  problems/bat_turn.py, from the thesis's hand-made profiles as initial guess, each speed
  warm-started from the slower one's optimum;
- air: 1.225 kg/m^3, a wind of the flight speed from ahead: SPEED = 3 m/s, and SPEEDS =
  1, 3, 5 m/s for the share against speed (3 m/s alone with --quick);
- surfaces: the six wing sections, flat plates in their planes, 4 strips each,
  :class:`phocp.aero.Dickinson` coefficients (a flapping bat wing meets the air at high
  angles of attack); the body's 20 deg nose-up pitch is the wings' incidence; no body drag;
- direct collocation, Legendre, N = 40, degree 3 (N = 16 with --quick); IPOPT, exact
  structured derivatives, not compiled (the air's expressions make the C code slow to
  build for a handful of solves).

Notes: the body starts at rest relative to the ground while the air blows past it, and the
translations are free, so the air also pushes the bat along (drag and lift: the position
is not part of the target). The yaw's split is exact on the test bed's free directions
(yaw about the vertical, translations): the robot's angular momentum about the vertical is
its locked inertia times the yaw rate plus the momentum of the joint motion; the air alone
changes it (gravity compensated, the held roll and pitch exert horizontal torques only).
The share is the inertial part of the re-simulated yaw over the whole wingbeat; that part
is what the same joint motion does in vacuum (``yaw_same_motion_vacuum_deg``, the
optimum's accelerations re-simulated without air), since it depends on the shape alone; the
figure shows the two yaw moments on the body over the wingbeat: the air's on every body,
and the inertial one, minus the rate of the wings' angular momentum about the centre of
mass. The robot bat is the thesis's, not a real bat: its wing loading is about 190 N/m^2
(the summary's ``flight.wing_loading_N_m2``), where bats fly at 5-40 N/m^2 (Norberg &
Rayner 1987, Phil Trans R Soc B 316: unverified), so in air at 3 m/s its wings carry a few
per cent of its weight (``flight.lift_over_weight``) and the turn is inertia's; a bat of
real morphology is not among the problems yet.
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import aero, ocp, split
from phocp.outputs import report, viz
from phocp.results.flight import flight_numbers

try:
    from . import _bat, bat_turn
except ImportError:  # run as a script
    import _bat
    import bat_turn

THESIS = "5.11 exp 2, table 5.10 (optimal control); 6.2 (air)"
RHO, SPEED = 1.225, 3.0
SPEEDS = (1.0, 3.0, 5.0)
COEFFICIENTS = aero.Dickinson()
TARGET_DEG = bat_turn.TARGET_DEG
N, QUICK_N, DEGREE, SCHEME = bat_turn.N, bat_turn.QUICK_N, bat_turn.DEGREE, bat_turn.SCHEME
SOLVER = ocp.Ipopt()


def with_air(model: ph.Model, speed: float) -> ph.Model:
    """The bat's six wing sections as lifting surfaces, in a wind of ``speed`` from ahead."""
    for side, s in _bat.SIDES:
        for sec, _, span, chord in _bat.SECTIONS:
            model.aero(f"{sec}_{side}", aero.Surface(span, chord, "y" if s > 0 else "-y", "z", root=(0.0, 0.0, 0.0),
                                                     strips=4), coefficients=COEFFICIENTS)
    model.air(aero.Air(RHO, wind=(-speed, 0.0, 0.0)))
    return model


def build(speed: float = SPEED, target_deg: float = TARGET_DEG) -> tuple[ph.Model, ocp.Problem]:
    """The flapping bat in air at ``speed`` and the least-work turn by ``target_deg``."""
    model = with_air(_bat.flapping_model("bat_turn_air"), speed)
    problem = ocp.Problem(model, controls=_bat.CONTROLS, horizon=_bat.PERIOD)
    _bat.bound_ranges(problem)
    problem.periodic().final(yaw=np.radians(target_deg))
    problem.minimize(ocp.PositiveWork(), bat_turn.JERK_WEIGHT * ocp.Smoothness(order=3))
    return model, problem


def solve(speed: float, method: ocp.DirectCollocation, guess=None) -> tuple[ph.Model, ocp.Solution]:
    model, problem = build(speed)
    return model, problem.solve(method, guess=_bat.hand_guess() if guess is None else guess, solver=SOLVER)


def same_motion_in_vacuum(sol: ocp.Solution, v: ocp.Verification, axis: str = "yaw") -> float:
    """The turn (deg) about ``axis`` of the optimum's joint motion re-simulated without air:
    the verification again (the same start and accelerations, the same sampling) on the
    model in vacuum."""
    tr = sol.transcription
    h = sol.horizon / tr.method.N
    system = ph.assemble(tr.system.model.without_air())
    res = ph.simulate(system, sol.horizon, dt=h / 8, rtol=1e-11, atol=1e-12, segment=h,
                      x0=np.asarray(v.result["x"])[0], inputs=sol.acceleration_inputs(), progress=False)
    return float(np.degrees(ocp.turn(res, axis)))


def measure(model: ph.Model, sol: ocp.Solution) -> tuple[dict, ocp.Verification, split.MotionSplit]:
    """bat_turn's figures of the verified re-simulation, the yaw split and the air's work."""
    m, v = bat_turn.measure(sol)
    res = v.result
    ms = split.motion_split(res, model)
    k = ms.dofs.index("rz")
    yaw = {p: float(np.degrees(ms.angle(p)[-1, k])) for p in ("nu", "inertial", "air", "initial")}
    E = res.energy()["total"]
    scale = max(np.abs(E - E[0]).max(), np.abs(res.work()).max(), res.kinetic().max())
    m.update(yaw_verified_deg=yaw["nu"], yaw_same_motion_vacuum_deg=same_motion_in_vacuum(sol, v), yaw_inertial_deg=yaw["inertial"], yaw_aero_deg=yaw["air"],
             yaw_inertial_share=yaw["inertial"] / yaw["nu"],
             split_yaw_residual_deg=abs(yaw["nu"] - yaw["inertial"] - yaw["air"] - yaw["initial"]),
             air_work_J=float(split.air_work(res)[-1]),
             energy_balance_max_rel=float(np.abs(res.energy_balance()).max() / scale))
    return m, v, ms


def headline(m: dict) -> str:
    shares = ", ".join(f"{float(s):.0f} m/s {100 * v:.0f} %" for s, v in m["yaw_inertial_share_by_speed"].items())
    return (f"least-work turn of {m['achieved']:.1f} deg per wingbeat at {m['speed_m_s']:.0f} m/s in air: "
            f"{m['positive_work_J'] * 1e3:.1f} mJ (vacuum {m['vacuum_positive_work_J'] * 1e3:.1f} mJ); yaw "
            f"{m['yaw_inertial_deg']:+.1f} deg from inertia, {m['yaw_aero_deg']:+.1f} from air; inertial share "
            f"{shares}; verified to {m['verify_max_abs']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("bat_turn_air", argv, __doc__)
    viz.use_backend(not args.no_show)
    method = ocp.DirectCollocation(N=QUICK_N if args.quick else N, degree=DEGREE, scheme=SCHEME)
    speeds = (SPEED,) if args.quick else SPEEDS
    rows, guess, main_run = {}, None, None
    with report.Timer() as timer:
        for speed in speeds:
            model, sol = solve(speed, method, guess)
            m, v, ms = measure(model, sol)
            rows[f"{speed:g}"] = m
            guess = sol
            if speed == SPEED:
                main_run = (model, sol, m, v, ms)
        vacuum = bat_turn.solve(TARGET_DEG, method)
        m_vac, v_vac = bat_turn.measure(vacuum)
    model, sol, metrics, ver, ms = main_run
    metrics = dict(metrics)
    metrics.update({
        "speed_m_s": SPEED, "target_deg": TARGET_DEG,
        "yaw_inertial_share_by_speed": {k: r["yaw_inertial_share"] for k, r in rows.items()},
        "positive_work_by_speed_J": {k: r["positive_work_J"] for k, r in rows.items()},
        "verify_max_abs": max(r["verify_max_abs"] for r in rows.values()),
        "energy_balance_max_rel": max(r["energy_balance_max_rel"] for r in rows.values()),
        "vacuum_positive_work_J": m_vac["positive_work_J"], "vacuum_verify_max_abs": m_vac["verify_max_abs"],
        "by_speed": rows, "wall_time_s": timer.s,
    })
    metrics["flight"] = flight_numbers(ver.result, wings=None)   # docs: phocp.results.flight
    report.write_summary(args, metrics,
                         {"bat": _bat.describe(), "controls": list(_bat.CONTROLS), "air_density": RHO,
                          "wind": "(-speed, 0, 0) m/s", "speeds_m_s": list(speeds),
                          "surfaces": "six wing sections, 4 strips each; no body drag",
                          "coefficients": repr(COEFFICIENTS),
                          "objective": "positive work (slacks) + jerk", "jerk_weight": bat_turn.JERK_WEIGHT},
                         {"transcription": f"direct collocation, {SCHEME}", "N": method.N, "degree": DEGREE,
                          "solver": "IPOPT, exact structured derivatives (not compiled)",
                          "initial_guess": "the thesis's hand-made profiles; each speed from the slower one's optimum",
                          "verify": "phocp.simulate, 8 substeps per interval"})
    res = ver.result
    mom = split.momentum_split(res, model, "body", about="com")
    viz.save(viz.time_plots(res.t, [
        ("body yaw [deg]", {"re-simulated": np.degrees(ms.angle("nu")[:, ms.dofs.index("rz")]),
                            "inertial part": np.degrees(ms.angle("inertial")[:, ms.dofs.index("rz")]),
                            "air part": np.degrees(ms.angle("air")[:, ms.dofs.index("rz")])}),
        ("yaw moment on the body [N m]", {"air (every body)": mom.rate["air"][:, 2],
                                          "inertial (-dL_wings/dt)": mom.rate["inertial"][:, 2]}),
    ], f"Bat turn in air at {SPEED:.0f} m/s: the yaw split into inertia and air"), args.out / "yaw_split.png")
    s = np.array([float(k) for k in rows])
    fig = viz.overlay([("inertial share of the yaw", {"least-work turn": (s, [r["yaw_inertial_share"] for r in rows.values()])}),
                       ("positive work [mJ]", {"air": (s, [1e3 * r["positive_work_J"] for r in rows.values()]),
                                               "vacuum": (s, np.full(s.size, 1e3 * m_vac["positive_work_J"]))})],
                      "Bat turn in air: inertia's share of the turn against flight speed")
    fig.axes[-1].set_xlabel("flight speed [m/s]")
    viz.save(fig, args.out / "share_vs_speed.png")
    report.save_motion(args, res)
    return report.finish(metrics)


if __name__ == "__main__":
    main()
