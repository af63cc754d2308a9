"""Gull wing in air: the asymmetric gull morph on its roll test bed in a real wind; how much of the roll is air, how much inertia (thesis 5.3 and 6.2).

Objective: the thesis's gull-wing turn (fig. 5.8, problems/gull_wing.py) used a hand-set
thrust on every wing section as its stand-in for air. Here the air is real: the model sits
on the same roll test bed in a wind of the flight speed, its four wing sections, tail and
rudder lifting surfaces. Run the same gull schedule with air and without it
(``model.without_air()``), and split the body's roll into what the joint motion turns it by
(inertia) and what the air does (``phocp.split.motion_split``): ``roll_inertial_deg``,
``roll_aero_deg``, and gravity's share.

Setup (the gull_wing model and schedule; the air chosen here):
- bodies, joints, gull shape and schedule as problems/gull_wing.py: the right wing gulls
  over 0-0.25 s, at 0.5-0.75 s it straightens while the left one gulls; gravity on every
  body; test bed: rx free only; no thrust;
- air: 1.225 kg/m^3, a wind of SPEED = 10 m/s from ahead (the body flies along its +x at 10
  m/s, a cruising speed for a 0.8 kg bird);
- surfaces: every wing section a flat plate (span 0.50 m, chord 0.20 m, 8 strips) set at an
  incidence INCIDENCE (leading edge up) at which the four straight sections carry the whole
  weight at SPEED, ``sum 1/2 rho V^2 S C_L(i) = M g`` (i = 3.3 deg); tail (4 strips) and
  rudder (4 strips) at zero incidence; coefficients :class:`phocp.aero.ThinAirfoil`
  (attached flow at these small angles; finite-wing slope of the whole wing's aspect ratio
  2.3^2 / 0.4 = 13.2 for the wing sections, of their own for tail and rudder);
- 3 s (1.5 s with --quick), rtol 1e-10, atol 1e-12, samples every 2 ms.

Notes: on a single free rotation the split is exact: the robot's angular momentum about the
roll axis is its locked inertia times the roll rate plus the momentum of the joint motion
``h``; only the air and gravity change it. So the roll rate is
``(int M_air + int M_grav - h) / I_lock``: its inertial part ``-h / I_lock`` vanishes when
no joint moves, and integrated in time the parts add up to the recorded roll
(``split_roll_residual_max_deg``). The air damps the roll strongly (the wing tips' vertical
speed is felt as a change of incidence: a time constant of a few ms against the body's roll
inertia), so with air the roll rate follows the air's moment, not the morph's inertia:
the inertial kick of each morph is nearly cancelled by the air's damping, while the
asymmetric lift keeps the body rolling at a steady rate towards the gull side.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

import phocp as ph
from phocp import aero, split
from phocp.outputs import report, viz
from phocp.results.flight import flight_numbers

try:
    from . import gull_wing
except ImportError:  # run as a script
    import gull_wing

THESIS = "5.3, table 5.1, fig 5.8; 6.2 (air)"
G0, RHO, SPEED = gull_wing.G0, 1.225, 10.0
WING, SUBWING, TAIL, RUDDER = gull_wing.WING, gull_wing.SUBWING, gull_wing.TAIL, gull_wing.RUDDER
SWITCH, MORPH = gull_wing.SWITCH, gull_wing.MORPH
T_FINAL, T_QUICK, DT = 3.0, 1.5, 0.002
RTOL, ATOL = 1e-10, 1e-12
SPAN_TOTAL = 2 * (gull_wing.BODY["radius"] + WING["span"] + SUBWING["span"])
AREA = 2 * (WING["span"] * WING["chord"] + SUBWING["span"] * SUBWING["chord"])
WING_AIRFOIL = aero.ThinAirfoil(aspect_ratio=SPAN_TOTAL ** 2 / AREA)
TAIL_AIRFOIL = aero.ThinAirfoil(aspect_ratio=TAIL["span"] / TAIL["chord"])
RUDDER_AIRFOIL = aero.ThinAirfoil(aspect_ratio=RUDDER["height"] / RUDDER["chord"])


def total_mass() -> float:
    return (gull_wing.BODY["mass"] + 2 * WING["mass"] + 2 * SUBWING["mass"] + TAIL["mass"]
            + RUDDER["mass"])


def incidence() -> float:
    """The wing sections' incidence (rad) at which they carry the whole weight at SPEED."""
    need = total_mass() * G0 / (0.5 * RHO * SPEED ** 2 * AREA)
    return brentq(lambda a: float(WING_AIRFOIL.evaluate(np.array([a]))[0][0]) - need, 0.0, 0.2)


def build(air: bool = True) -> ph.Model:
    """gull_wing's model without thrust, in a wind of SPEED from ahead (``air=False``: the
    same model without air)."""
    m = gull_wing.build(thrust_on=False)
    m.name = "gull_wing_air"
    with_air(m, frames_at_centre=True)
    return m if air else m.without_air()


def with_air(m: ph.Model, frames_at_centre: bool) -> ph.Model:
    """The surfaces and the wind of the docstring on a gull model (wing sections named
    ``wing_<s>``, ``subwing_<s>``; tail and rudder frames at their centres); the sections'
    frames at their centres (gull_wing) or at their proximal joints (gull_roll)."""
    i = incidence()
    normal = (-np.sin(i), 0.0, np.cos(i))        # leading edge (+x) up by i
    for side, s in gull_wing.SIDES:
        for body, dims in ((f"wing_{side}", WING), (f"subwing_{side}", SUBWING)):
            root = (0.0, -s * dims["span"] / 2 if frames_at_centre else 0.0, 0.0)
            m.aero(body, aero.Surface(dims["span"], dims["chord"], "y" if s > 0 else "-y", normal,
                                      root=root, strips=8), coefficients=WING_AIRFOIL)
    m.aero("tail", aero.Surface(TAIL["span"], TAIL["chord"], "y", "z", root=(0.0, -TAIL["span"] / 2, 0.0),
                                strips=4), coefficients=TAIL_AIRFOIL)
    m.aero("rudder", aero.Surface(RUDDER["height"], RUDDER["chord"], "z", "y",
                                  root=(0.0, 0.0, -RUDDER["height"] / 2), strips=4),
           coefficients=RUDDER_AIRFOIL)
    return m.air(aero.Air(RHO, wind=(-SPEED, 0.0, 0.0)))


def roll_parts(res: ph.Result, model: ph.Model) -> dict:
    """The body's roll (deg) and its parts from the motion split, at every sample."""
    ms = split.motion_split(res, model)
    return {"split": ms, **{k: np.degrees(ms.angle(k)[:, 0]) for k in
                            ("nu", "inertial", "air", "gravity", "initial")}}


def run(air: bool, t_final: float):
    model = build(air)
    res = ph.simulate(model, t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    parts = roll_parts(res, model)
    roll = np.degrees(res.rpy("body")[:, 0])
    E = res.energy()["total"]
    scale = max(np.abs(E - E[0]).max(), np.abs(res.work()).max(), res.kinetic().max())
    k_sw = int(np.argmin(np.abs(res.t - SWITCH)))
    mom = split.momentum_split(res, model, "body", about="origin")
    out = {"roll_deg": float(roll[-1]), "roll_aero_deg": float(parts["air"][-1]),
           "roll_inertial_deg": float(parts["inertial"][-1]), "roll_gravity_deg": float(parts["gravity"][-1]),
           "roll_at_switch_deg": float(roll[k_sw]), "roll_aero_at_switch_deg": float(parts["air"][k_sw]),
           "roll_inertial_at_switch_deg": float(parts["inertial"][k_sw]),
           "roll_gravity_at_switch_deg": float(parts["gravity"][k_sw]),
           **gull_wing.roll_response(res),
           "split_roll_residual_max_deg": float(np.abs(parts["inertial"] + parts["air"] + parts["gravity"]
                                                       + parts["initial"] - (roll - roll[0])).max()),
           "split_momentum_residual_rel": mom.relative_residual(),
           "energy_balance_max_rel": float(np.abs(res.energy_balance()).max() / scale),
           "air_work_J": float(split.air_work(res)[-1]),
           "wall_time_s": res.meta["wall_time_s"]}
    return out, res, parts, mom


def headline(m: dict) -> str:
    a, v = m["air"], m["vacuum"]
    return (f"gull morph at {SPEED:.0f} m/s: roll {a['roll_deg']:+.1f} deg in {m['t_final_s']:.0f} s = air "
            f"{m['roll_aero_deg']:+.1f} + inertia {m['roll_inertial_deg']:+.1f} + gravity {a['roll_gravity_deg']:+.1f} "
            f"(after the first morph: air {m['roll_aero_at_switch_deg']:+.1f}, inertia {m['roll_inertial_at_switch_deg']:+.1f}); "
            f"the same morph in vacuum {v['roll_deg']:+.1f} deg (inertia {v['roll_inertial_deg']:+.1f}); "
            f"split closes to {m['split_roll_residual_max_deg']:.0e} deg")


def main(argv=None) -> dict:
    args = report.parse_args("gull_wing_air", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    with report.Timer() as timer:
        with_air, res, parts, mom = run(True, t_final)
        vacuum, res_v, parts_v, mom_v = run(False, t_final)
    metrics = {
        "roll_aero_deg": with_air["roll_aero_deg"], "roll_inertial_deg": with_air["roll_inertial_deg"],
        "roll_aero_at_switch_deg": with_air["roll_aero_at_switch_deg"],
        "roll_inertial_at_switch_deg": with_air["roll_inertial_at_switch_deg"],
        "roll_vacuum_deg": vacuum["roll_deg"], "roll_inertial_vacuum_deg": vacuum["roll_inertial_deg"],
        "split_roll_residual_max_deg": max(with_air["split_roll_residual_max_deg"],
                                           vacuum["split_roll_residual_max_deg"]),
        "energy_balance_max_rel": max(with_air["energy_balance_max_rel"], vacuum["energy_balance_max_rel"]),
        "speed_m_s": SPEED, "incidence_deg": float(np.degrees(incidence())), "t_final_s": t_final,
        "air": with_air, "vacuum": vacuum, "wall_time_s": timer.s,
    }
    metrics["flight"] = flight_numbers(res, wings=("wing_L", "wing_R", "subwing_L", "subwing_R"))   # docs: phocp.results.flight
    report.write_summary(args, metrics, {
        "model": "problems/gull_wing.py without thrust", "air_density": RHO,
        "wind": f"({-SPEED}, 0, 0) m/s (flight at {SPEED} m/s along +x)",
        "wing_sections": f"plates, 8 strips each, incidence {np.degrees(incidence()):.3f} deg "
                         "(the weight carried at the flight speed)",
        "tail_rudder": "plates at zero incidence, 4 strips each",
        "wing_airfoil": repr(WING_AIRFOIL), "tail_airfoil": repr(TAIL_AIRFOIL),
        "rudder_airfoil": repr(RUDDER_AIRFOIL), "mass_kg": total_mass(), "g": G0,
        "testbed": "rx only, gravity on every body"},
        {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL, "method": res.meta["method"]})
    report.save_motion(args, res)
    t = res.t
    viz.save(viz.time_plots(t, [
        ("roll [deg]", {"with air": np.degrees(res.rpy("body")[:, 0]), "air part": parts["air"],
                        "inertial part": parts["inertial"], "gravity part": parts["gravity"],
                        "vacuum": np.degrees(res_v.rpy("body")[:, 0])}),
        ("roll moment on the body [N m]", {"air (every body)": mom.rate["air"][:, 0],
                                           "inertial (-dL_rest/dt)": mom.rate["inertial"][:, 0],
                                           "gravity": mom.rate["gravity"][:, 0]}),
        ("joint angles [rad]", {j: res.q(j) for j in ("wing_L", "subwing_L", "wing_R", "subwing_R")}),
    ], f"Gull wing in air at {SPEED:.0f} m/s: the roll split into air, inertia and gravity"),
        args.out / "roll_split.png")
    viz.save(viz.time_plots(t, [("energy balance [J]", {"air": res.energy_balance(),
                                                        "vacuum": res_v.energy_balance()})],
                            "Gull wing in air: energy balance with the air's work"), args.out / "energy.png")
    return report.finish(metrics)


if __name__ == "__main__":
    main()
