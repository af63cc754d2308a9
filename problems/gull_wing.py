"""Gull wing: an asymmetric straight/gull morph under constant thrust reverses the roll (thesis 5.3, table 5.1).

Objective: the thesis's gull-wing turn (fig. 5.8). Each wing has two sections, wing and
subwing, on a shoulder and an elbow joint; each section carries a constant thrust slightly
above its weight, normal to its plane at its centre (the thesis's stand-in for air). On a
test bed that leaves only the roll (rx) free, one wing bending into a gull shape while the
other stays straight rolls the body towards the gull side; the thesis starts with the bird
turning one way and shows the roll reverse when the other wing bends. State it with
numbers: the roll rate before and after, and when it changes sign.

Setup (table 5.1 in SI units; shapes and placements chosen where the thesis gives none):
- body: cylinder along x, 0.730 kg, length 0.70 m, radius 0.15 m, frame at its centre;
- wings (inner sections): plates 0.010 kg, span 0.50 m (y), chord 0.20 m, shoulder about x
  at the body surface (0, +-0.15, 0), centred 0.40 m out;
- subwings (outer sections): plates 0.010 kg, span 0.50 m, chord 0.20 m, elbow about x at
  the wing's tip (0.25 m out from the wing's centre), centred 0.25 m beyond it;
- tail: plate 0.008 kg, span ("length") 0.40 m along y, chord 0.20 m, leading edge at the
  body's rear end (x = -0.35 m), in the body's x-y plane; rudder: plate 0.006 kg, 0.20 m
  ("length") up along z by 0.20 m ("width") along x, standing on the tail's centre line;
  both held to the body by ``ph.Fixed()``;
- gull shape (chosen): shoulder up by GULL = 0.5 rad, elbow down by 2 GULL (the subwing
  then slopes down by GULL); a wing's shape is ``s(t)`` in [0, 1] of it, shoulder
  ``GULL s``, elbow ``-2 GULL s``, moved by a C2 quintic step over MORPH = 0.25 s;
- schedule: the right wing bends into a gull over 0-0.25 s (the body rolls towards it,
  positive roll: the bird turns right), at 0.5-0.75 s it straightens while the left one
  bends; both hold to the end (3 s). Short phases keep the roll small (the weight's moment
  depends on the roll angle, the thrust's does not);
- thrust: ``THRUST_RATIO = 1.05`` times the section's weight along its own +z, at its
  centre (``m.wrench(..., frame="body")``), on all four wing sections; gravity acts on every
  body (the thesis compares the thrust with the weight, so it is not compensated here);
- test bed: rx free only; 3 s, rtol 1e-10, atol 1e-12.

A control run without thrust and with g = 0 does the same morphs: the roll's angular
momentum about the test bed's axis is then conserved (zero), so the body rolls only while a
wing moves and stops when it stops (``no_thrust_roll_rate_end_rad_s`` ~ 0): the turn and
its reversal come from the thrust, the kicks during the morphs from inertia.

Notes: straight, a wing's thrust and weight cancel in their moment about the roll axis to
the 5 % margin, and the two sides cancel each other; bending a wing into a gull moves its
sections' centres (weight arm) and tilts their normals (thrust arm) inwards, so its side
loses moment and the body rolls towards it. The roll rate is the body's x angular velocity.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

import phocp as ph
from phocp import inertia, profiles
from phocp.outputs import report, viz

THESIS = "5.3, table 5.1, fig 5.8"
G0 = 9.80665
BODY = dict(mass=0.730, length=0.70, radius=0.15)
WING = dict(mass=0.010, span=0.50, chord=0.20)
SUBWING = dict(mass=0.010, span=0.50, chord=0.20)
TAIL = dict(mass=0.008, span=0.40, chord=0.20)
RUDDER = dict(mass=0.006, height=0.20, chord=0.20)
GULL, MORPH = 0.5, 0.25
SWITCH = 0.5
THRUST_RATIO = 1.05
T_FINAL, T_QUICK, DT = 3.0, 2.0, 0.005
RTOL, ATOL = 1e-10, 1e-12
SIDES = (("L", 1.0), ("R", -1.0))


def shape(side: str) -> profiles.Profile:
    """The side's gull fraction s(t): right 0 -> 1 over [0, MORPH], 1 -> 0 over
    [SWITCH, SWITCH + MORPH]; left 0 -> 1 over [SWITCH, SWITCH + MORPH]."""
    up0 = profiles.smooth_step(0.0, MORPH)
    up1 = profiles.smooth_step(SWITCH, SWITCH + MORPH)
    fn = (lambda t: up0(t) - up1(t)) if side == "R" else (lambda t: up1(t))
    return profiles.Profile(fn, "angle", f"gull fraction {side}")


def scaled(p: profiles.Profile, k: float) -> profiles.Profile:
    return profiles.Profile(lambda t: k * p(t), "angle", f"{k} x {p.label}")


def thrust(mass: float):
    f = THRUST_RATIO * mass * G0
    return lambda t, H, T: ca.DM([0, 0, 0, 0, 0, f])


def build(thrust_on: bool = True, gravity: float = G0) -> ph.Model:
    m = ph.Model("gull_wing", gravity=gravity)
    r = BODY["radius"]
    m.parent("body", inertia=inertia.cylinder(BODY["mass"], r, BODY["length"], axis="x"))
    for side, s in SIDES:
        g = shape(side)
        # positive angle raises the wing on both sides: about +x on the left, -x on the right
        m.child(f"wing_{side}", parent="body", joint=ph.Revolute(axis=(s, 0, 0), point=(0, s * r, 0)),
                inertia=inertia.plate(WING["mass"], WING["span"], WING["chord"], "y"),
                pose=ph.pose((0, s * (r + WING["span"] / 2), 0)),
                drive=ph.Velocity(scaled(g, GULL)))
        m.child(f"subwing_{side}", parent=f"wing_{side}",
                joint=ph.Revolute(axis=(s, 0, 0), point=(0, s * WING["span"] / 2, 0)),
                inertia=inertia.plate(SUBWING["mass"], SUBWING["span"], SUBWING["chord"], "y"),
                pose=ph.pose((0, s * (WING["span"] + SUBWING["span"]) / 2, 0)),
                drive=ph.Velocity(scaled(g, -2 * GULL)))
        if thrust_on:
            m.wrench(f"wing_{side}", thrust(WING["mass"]), frame="body")
            m.wrench(f"subwing_{side}", thrust(SUBWING["mass"]), frame="body")
    x_tail = -BODY["length"] / 2 - TAIL["chord"] / 2
    m.child("tail", parent="body", joint=ph.Fixed(),
            inertia=inertia.plate(TAIL["mass"], TAIL["span"], TAIL["chord"], "y"),
            pose=ph.pose((x_tail, 0, 0)))
    m.child("rudder", parent="tail", joint=ph.Fixed(),
            inertia=inertia.plate(RUDDER["mass"], RUDDER["height"], RUDDER["chord"], "z", "x"),
            pose=ph.pose((0, 0, RUDDER["height"] / 2)))
    m.testbed(free=("rx",))
    return m


def at(res: ph.Result, t: float, y) -> float:
    return float(np.interp(t, res.t, y))


def roll_response(res: ph.Result) -> dict:
    """The roll rate p (body x angular velocity) at the switch, once the switching morph is
    over, and at the end; the first time after the morph that p takes the other sign (the
    morph itself kicks the roll rate by inertia while it lasts, so the reversal is measured
    after it)."""
    t, p = res.t, res.twist("body")[:, 0]
    t_done = SWITCH + MORPH
    p_done = at(res, t_done, p)
    k = np.nonzero((t > t_done) & (np.sign(p) != np.sign(p_done)))[0]
    during = (t >= SWITCH) & (t <= t_done)
    return {"roll_rate_at_switch_rad_s": at(res, SWITCH, p),
            "roll_rate_after_morph_rad_s": p_done,
            "roll_rate_during_morph_range_rad_s": [float(p[during].min()), float(p[during].max())],
            "roll_rate_at_end_rad_s": float(p[-1]),
            "roll_rate_sign_change_t_s": float(t[k[0]]) if len(k) else None,   # None: no sign change
            "roll_angle_max_abs_rad": float(np.max(np.abs(res.rpy("body")[:, 0])))}


def headline(m: dict) -> str:
    return (f"right wing gulled: roll rate {m['roll_rate_at_switch_rad_s']:+.2f} rad/s; the gull switches "
            f"sides at {SWITCH:.1f} s, the roll rate changes sign at {m['roll_rate_sign_change_t_s']:.2f} s "
            f"and reaches {m['roll_rate_at_end_rad_s']:+.2f} rad/s at {T_FINAL:.0f} s; without thrust the "
            f"same morphs leave {m['no_thrust_roll_rate_end_rad_s']:.0e} rad/s; energy balance "
            f"{m['energy_balance_max_rel']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("gull_wing", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    with report.Timer() as timer:
        res = ph.simulate(build(), t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
        bare = ph.simulate(build(thrust_on=False, gravity=0.0), t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    metrics = {
        "energy_balance_max_rel": float(np.max(np.abs(res.energy_balance())) / np.max(res.kinetic())),
        "power_balance_max_abs": float(np.max(res.power_balance())),
        **roll_response(res),
        "no_thrust_roll_rate_end_rad_s": float(bare.twist("body")[-1, 0]),
        "no_thrust_roll_end_rad": float(bare.rpy("body")[-1, 0]),
        "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics, {
        "body": f"cylinder {BODY['mass']} kg r {BODY['radius']} L {BODY['length']} (x)",
        "wings": f"plates {WING['mass']} kg span {WING['span']} chord {WING['chord']}, shoulders at y = +-{BODY['radius']}",
        "subwings": f"plates {SUBWING['mass']} kg span {SUBWING['span']} chord {SUBWING['chord']}, elbows at the wing tips",
        "tail": f"plate {TAIL['mass']} kg span {TAIL['span']} (y) chord {TAIL['chord']}, leading edge at x = -0.35, fixed",
        "rudder": f"plate {RUDDER['mass']} kg {RUDDER['height']} (z) x {RUDDER['chord']} (x) on the tail, fixed",
        "gull": f"shoulder +{GULL} s(t), elbow -{2 * GULL} s(t) rad; quintic steps of {MORPH} s (chosen)",
        "schedule": f"right gull over 0-{MORPH} s; at {SWITCH} s right straightens, left gulls",
        "thrust": f"{THRUST_RATIO} x section weight along section +z at its centre (ratio chosen)",
        "testbed": "rx only, gravity on (not compensated)", "g": G0},
        {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL, "method": res.meta["method"]})
    report.save_motion(args, res)
    t = res.t
    viz.save(viz.time_plots(t, [
        ("roll rate [rad/s]", {"thrust": res.twist("body")[:, 0], "no thrust, g = 0": bare.twist("body")[:, 0]}),
        ("roll [rad]", {"thrust": res.rpy("body")[:, 0], "no thrust, g = 0": bare.rpy("body")[:, 0]}),
        ("joint angles [rad]", {j: res.q(j) for j in ("wing_L", "subwing_L", "wing_R", "subwing_R")}),
        ("z momentum [kg m/s]", {w: res.momentum(w)[:, 5] for w in ("wing_L", "subwing_L", "wing_R", "subwing_R")}),
    ], "Gull wing: the asymmetric morph reverses the roll (thesis fig. 5.8a)"), args.out / "roll.png")
    viz.save(viz.time_plots(t, [
        ("energy balance [J]", {"E - E0 - work": res.energy_balance()}),
        ("power balance [W]", {"max over joints": res.power_balance()}),
    ], "Gull wing: energy and power balance"), args.out / "balance.png")
    return report.finish(metrics)


if __name__ == "__main__":
    main()
