"""Glider: a rigid bird-sized glider in air, trimmed for steady glide at 6-16 m/s, its glide polar against the Harris' hawk of Tucker & Heine 1990.

Objective: the first model that flies in air. Trim a rigid glider of the Harris' hawk's
mass and span for steady straight glide at every speed of Tucker & Heine's wind-tunnel
range (6.1-16.2 m/s), plot its glide polar (sink against airspeed) beside theirs (L/D max
10.9, minimum sink 0.81 m/s), and check that the trim is a steady flight of the full
equations: simulated from a trim, the glider keeps its speed and glide angle.

Setup (SI; choices where the hawk is not a rigid plate, recorded in the summary):
- mass 0.702 kg and span 1.02 m (Tucker & Heine 1990); a body (0.60 kg ellipsoid, 0.40 m
  long, 0.10 m wide) and two wings on fixed joints, each a plate of 0.04 kg, 0.46 m span and
  0.217 m chord: wing area 0.20 m^2, aspect ratio 5.2. The area is chosen so that the
  slowest glide they measured (6.1 m/s) needs C_L = 1.5, below the C_L max of at least 1.6
  they report; the wings' quarter chord is 20 mm behind the body's centre, so the glider
  is statically stable in pitch.
- wings: strip theory (8 strips each) with :class:`phocp.aero.ThinAirfoil`: the
  finite-wing slope for aspect ratio 5.2, span efficiency 0.9, profile drag 0.026 (their
  C_D,pr at C_L 0.6), stall blended in about 26 deg (C_L max 1.63; theirs at least 1.6);
- tail: a 0.022 kg plate, 0.16 m span, 0.12 m chord (aspect ratio 1.3: such low-aspect-ratio
  plates stall late, here about 35 deg), hinged 0.26 m behind the centre on a
  pitch joint whose angle (the elevator) is the trim's third unknown (held by an
  Input("acceleration") joint at zero acceleration);
- body drag: drag area 0.00094 m^2 (a 0.10 m wide body at C_D 0.12, the lowest raptor-body
  value measured, Tucker 2000), an external wrench on the body;
- air at 1.225 kg/m^3, still; gravity 9.80665.

Trim: at airspeed V, the body pitch, the glide angle and the elevator that make the
longitudinal residuals of the free body vanish with every acceleration zero (the model's
own ``residual_jac``), by Newton's method. Verification: the glider simulated from the
trim at the speed of least sink for 2 s (``trim_hold_max_abs``: the largest deviation of
the body twist from the trimmed one), and the same trim found by optimal control as a
flight orbit with free speed (``phocp.ocp``'s ``orbit``, elevator held at the trim's),
which must agree (``orbit_vs_trim_speed``). The animation and ``energy_balance_max_rel``
(over the energy the glide loses) come from a start 1 m/s faster than the least-sink
trim: the glider pitches up and down as it settles (its phugoid), 6 s.

Notes: a rigid glider cannot fold its wings as the hawk does at high speed (Tucker & Heine
measured the span shrinking from 1.02 to 0.68 m), so its polar departs from theirs where
the hawk flexes: compare the shape, not every point. The summary's ``validation`` rows hold
its best lift to drag and least sink to within 15 % of the hawk's (10.9 and 0.81 m/s): a
rigid plate of the hawk's mass, span and area with one profile drag, against a bird that
flexes and whose profile drag changes with speed, can promise no closer.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

import phocp as ph
from phocp import aero, inertia, ocp
from phocp.outputs import report, viz
from phocp.results.flight import flight_numbers

THESIS = "6.2 (air: future work)"
G0, RHO = 9.80665, 1.225
MASS, SPAN = 0.702, 1.02
BODY = {"mass": 0.60, "length": 0.40, "width": 0.10}
WING = {"mass": 0.04, "span": 0.46, "chord": 0.217, "quarter_chord_x": -0.020}
TAIL = {"mass": 0.022, "span": 0.16, "chord": 0.12, "hinge_x": -0.26}
AR = SPAN ** 2 / (2 * WING["span"] * WING["chord"])
WING_AIRFOIL = aero.ThinAirfoil(aspect_ratio=AR, cd0=0.026, efficiency=0.9, stall_deg=26.0)
TAIL_AIRFOIL = aero.ThinAirfoil(aspect_ratio=TAIL["span"] / TAIL["chord"], cd0=0.026, efficiency=0.9,
                                stall_deg=35.0)
BODY_DRAG_AREA = 0.00094
SPEEDS = np.arange(6.0, 16.5, 1.0)
TH_SPEEDS, TH_GLIDE_DEG = np.array([6.1, 8.0, 14.7]), np.array([8.5, 5.0, 5.0])   # Tucker & Heine's glide angles
TUCKER_HEINE = {"lift_to_drag_max": 10.9, "min_sink_m_s": 0.81, "speeds_m_s": (6.1, 16.2),
                "glide_angle_slowest_deg": 8.5, "glide_angle_min_deg": 5.0}


def build(name: str = "glider", start=None) -> ph.Model:
    """The glider; ``start`` = (pitch, glide angle, speed) sets its initial pose and twist."""
    m = ph.Model(name, gravity=G0)
    pitch, gamma, V = start if start is not None else (-0.1, 0.1, 10.0)
    R = ph.pose(rpy=(0.0, pitch, 0.0))[:3, :3]
    m.parent("body", inertia=inertia.ellipsoid(BODY["mass"], BODY["length"] / 2, BODY["width"] / 2,
                                                                BODY["width"] / 2),
             pose=ph.pose(rpy=(0.0, pitch, 0.0)),
             twist=np.r_[0.0, 0.0, 0.0, R.T @ (V * np.array([np.cos(gamma), 0.0, -np.sin(gamma)]))])
    mid = WING["quarter_chord_x"] - WING["chord"] / 4          # the wing's mid-chord line
    for side, s in (("L", 1.0), ("R", -1.0)):
        m.child(f"wing_{side}", parent="body", joint=ph.Fixed(),
                inertia=inertia.plate(WING["mass"], WING["span"], WING["chord"], span_axis="y"),
                pose=ph.pose(xyz=(mid, s * (BODY["width"] / 2 + WING["span"] / 2), 0.0)))
        m.aero(f"wing_{side}", aero.Surface(WING["span"], WING["chord"], "y" if s > 0 else "-y", "z",
                                            root=(0.0, -s * WING["span"] / 2, 0.0), strips=8),
               coefficients=WING_AIRFOIL)
    c = TAIL["chord"]
    m.child("tail", parent="body", joint=ph.Revolute((0, 1, 0), (TAIL["hinge_x"], 0.0, 0.0)),
            inertia=inertia.shift(inertia.plate(TAIL["mass"], TAIL["span"], c, span_axis="y"), (-c / 2, 0, 0)),
            pose=ph.pose(xyz=(TAIL["hinge_x"], 0.0, 0.0)), drive=ph.Input("acceleration"))
    m.aero("tail", aero.Surface(TAIL["span"], c, "y", "z", root=(-c / 2, -TAIL["span"] / 2, 0.0), strips=4),
           coefficients=TAIL_AIRFOIL)
    m.wrench("body", aero.still_air_drag(BODY_DRAG_AREA, RHO))
    m.air(aero.Air(RHO))
    return m


def _state(sys, pitch, gamma, V, elevator):
    """The full state vector of a steady glide (CasADi expressions welcome)."""
    x = [ca.SX(0)] * len(sys.x_names)
    R = ca.vertcat(ca.horzcat(ca.cos(pitch), 0, ca.sin(pitch)), ca.horzcat(0, 1, 0),
                   ca.horzcat(-ca.sin(pitch), 0, ca.cos(pitch)))           # Ry(pitch)
    v = R.T @ ca.vertcat(V * ca.cos(gamma), 0, -V * ca.sin(gamma))
    values = {"quat:body[0]": ca.cos(pitch / 2), "quat:body[2]": ca.sin(pitch / 2),
              "twist:body[3]": v[0], "twist:body[4]": v[1], "twist:body[5]": v[2], "q:tail": elevator}
    for n, e in values.items():
        x[sys.x_names.index(n)] = e
    return ca.vertcat(*x)


def trim(sys, V: float, guess=(-0.02, 0.1, 0.0)) -> dict:
    """Body pitch, glide angle and elevator of steady glide at airspeed V: the free body's
    force along x and z and its pitching moment vanish with every acceleration zero."""
    p = ca.SX.sym("p", 3)
    b = sys.residual_jac(0.0, _state(sys, p[0], p[1], V, p[2]), ca.DM.zeros(len(sys.u_names)))[1]
    solver = ca.rootfinder("trim", "newton", ca.Function("r", [p], [b[[1, 3, 5]]]), {"abstol": 1e-13})
    pitch, gamma, elevator = np.array(solver(ca.DM(guess)), float).ravel()
    x = np.array(ca.Function("x", [p], [_state(sys, p[0], p[1], V, p[2])])([pitch, gamma, elevator]),
                 float).ravel()
    residual = np.array(sys.residual_jac(0.0, x, np.zeros(len(sys.u_names)))[1], float).ravel()
    return {"speed_m_s": float(V), "pitch_deg": float(np.degrees(pitch)), "glide_angle_deg": float(np.degrees(gamma)),
            "angle_of_attack_deg": float(np.degrees(gamma - pitch)), "elevator_deg": float(np.degrees(elevator)),
            "sink_m_s": float(V * np.sin(gamma)), "lift_to_drag": float(1 / np.tan(gamma)),
            "residual_max_abs": float(np.abs(residual).max()), "x": x}


def polar(sys, speeds, start: float = 10.0) -> list[dict]:
    """Trims at ``speeds``, each from its neighbour's, outwards from ``start`` m/s."""
    first = trim(sys, start, (-0.02, 0.1, 0.0))
    out = {}
    for side in (np.sort(speeds[speeds < start])[::-1], np.sort(speeds[speeds >= start])):
        last = first
        for V in side:
            last = trim(sys, V, tuple(np.radians([last["pitch_deg"], last["glide_angle_deg"],
                                                  last["elevator_deg"]])))
            out[float(V)] = last
    return [out[k] for k in sorted(out)]


def hold(sys, point: dict, t_final: float):
    """Simulate from a trim with the elevator held: the body twist's largest deviation."""
    res = ph.simulate(sys, t_final, dt=0.01, x0=point["x"], inputs={"tail": lambda t: 0 * t},
                      rtol=1e-10, atol=1e-12)
    T0 = point["x"][[sys.x_names.index(f"twist:body[{k}]") for k in range(6)]]
    return float(np.abs(res.twist("body") - T0).max()), res


def perturbed(sys, point: dict, t_final: float):
    """The glide from the trim 1 m/s too fast (elevator held): the pitch oscillation that
    follows (the phugoid) exchanges speed and height, and the air's work keeps the energy
    balance closed."""
    x = point["x"].copy()
    twist = [sys.x_names.index(f"twist:body[{k}]") for k in (3, 4, 5)]
    v = x[twist]
    x[twist] = v * (1 + 1.0 / np.linalg.norm(v))
    return ph.simulate(sys, t_final, dt=0.01, x0=x, inputs={"tail": lambda t: 0 * t},
                       rtol=1e-10, atol=1e-12)


def orbit_trim(point: dict, N: int = 4):
    """The same trim by optimal control: a flight orbit of 0.2 s with free speed, the elevator
    held at the trim's, started from a glide 10 % faster."""
    g, p, V = np.radians(point["glide_angle_deg"]), np.radians(point["pitch_deg"]), point["speed_m_s"]
    model = build("glider_orbit", start=(p, g, 1.1 * V))
    model.body("tail").drive = ph.Velocity(ph.profiles.constant(0.0))
    model.body("tail").pose = ph.pose(xyz=(TAIL["hinge_x"], 0.0, 0.0), rpy=(0.0, np.radians(point["elevator_deg"]), 0.0))
    problem = ocp.Problem(model, controls=[], horizon=0.2).orbit("x", speed=None, free=("z",))
    problem.minimize(ocp.Custom(lambda s: 0 * s.t))
    sol = problem.solve(ocp.DirectCollocation(N=N, degree=3), solver=ocp.Ipopt(tol=1e-12))
    speed = float(np.linalg.norm(sol.result.twist("body")[0, 3:]))
    return sol, speed


def headline(m: dict) -> str:
    return (f"rigid hawk-sized glider: L/D max {m['lift_to_drag_max']:.1f} at {m['speed_best_glide_m_s']:.0f} m/s "
            f"(Tucker & Heine's hawk 10.9), least sink {m['min_sink_m_s']:.2f} m/s (0.81); trim held to "
            f"{m['trim_hold_max_abs']:.0e} m/s over 2 s, orbit OCP speed {m['orbit_vs_trim_speed']:.0e} off the trim")


def main(argv=None) -> dict:
    args = report.parse_args("glider", argv, __doc__)
    viz.use_backend(not args.no_show)
    speeds = SPEEDS[::5] if args.quick else SPEEDS
    with report.Timer() as timer:
        sys = ph.assemble(build())
        points = polar(sys, speeds)
        fine = polar(sys, np.linspace(speeds[0], speeds[-1], 101))
        best = min(fine, key=lambda q: q["sink_m_s"])
        glide = max(fine, key=lambda q: q["lift_to_drag"])
        start = trim(sys, best["speed_m_s"])
        hold_err, _ = hold(sys, start, 0.5 if args.quick else 2.0)
        res = perturbed(sys, start, 1.0 if args.quick else 6.0)
        sol, speed = orbit_trim(trim(sys, 10.0))
        E = res.energy()["total"]
        energy = np.abs(res.energy_balance()).max() / np.abs(E - E[0]).max()
        speed_end = float(np.linalg.norm(res.twist("body")[-1, 3:]))
    metrics = {
        "polar": [{k: v for k, v in p.items() if k != "x"} for p in points],
        "lift_to_drag_max": glide["lift_to_drag"], "speed_best_glide_m_s": glide["speed_m_s"],
        "min_sink_m_s": best["sink_m_s"], "speed_min_sink_m_s": best["speed_m_s"],
        "trim_residual_max_abs": max(p["residual_max_abs"] for p in fine),
        "trim_hold_max_abs": hold_err, "orbit_vs_trim_speed": abs(speed - 10.0),
        "orbit_ipopt_status": sol.stats.status, "orbit_verify_max_abs": sol.verify().max_abs,
        "energy_balance_max_rel": float(energy), "perturbed_speed_end_m_s": speed_end,
        "tucker_heine": TUCKER_HEINE, "wall_time_s": timer.s,
    }
    source = "Tucker & Heine 1990, J Exp Biol 149:469, Harris' hawk in a tilting wind tunnel"
    metrics["validation"] = [
        report.validation("best lift to drag", glide["lift_to_drag"], TUCKER_HEINE["lift_to_drag_max"], source, (0.85, 1.15)),
        report.validation("least sink [m/s]", best["sink_m_s"], TUCKER_HEINE["min_sink_m_s"], source, (0.85, 1.15))]
    metrics["flight"] = flight_numbers(res, wings=("wing_L", "wing_R"))   # docs: phocp.results.flight
    report.write_summary(args, metrics,
                         {"mass": MASS, "span": SPAN, "body": BODY, "wing": WING, "tail": TAIL,
                          "wing_area_m2": 2 * WING["span"] * WING["chord"], "aspect_ratio": AR,
                          "wing_airfoil": repr(WING_AIRFOIL), "tail_airfoil": repr(TAIL_AIRFOIL),
                          "body_drag_area_m2": BODY_DRAG_AREA, "air_density": RHO, "g": G0},
                         {"trim": "Newton on the free body's longitudinal residuals (abstol 1e-13)",
                          "hold": "phocp.simulate, rtol 1e-10, 2 s from the least-sink trim",
                          "perturbed": "phocp.simulate, rtol 1e-10, 6 s from the least-sink trim + 1 m/s",
                          "orbit": "phocp.ocp orbit, 0.2 s, N = 4, degree 3, free speed"})
    V = np.array([p["speed_m_s"] for p in fine])
    fig = viz.overlay([
        ("sink [m/s]", {"phocp glider": (V, [p["sink_m_s"] for p in fine]),
                        "Tucker & Heine: least sink 0.81 m/s": (V, np.full(V.size, 0.81)),
                        "Tucker & Heine: glide angle 8.5 deg at 6.1, 5 deg at 8.0 and 14.7 m/s":
                            (TH_SPEEDS, TH_SPEEDS * np.sin(np.radians(TH_GLIDE_DEG)))}),
        ("lift / drag", {"phocp glider": (V, [p["lift_to_drag"] for p in fine]),
                         "Tucker & Heine: L/D max 10.9": (V, np.full(V.size, 10.9))}),
        ("trim [deg]", {"angle of attack": (V, [p["angle_of_attack_deg"] for p in fine]),
                        "elevator": (V, [p["elevator_deg"] for p in fine])})],
        "Glider: trimmed steady glide, 6-16 m/s")
    fig.axes[-1].set_xlabel("airspeed [m/s]")
    viz.save(fig, args.out / "polar.png")
    report.save_motion(args, res)
    return report.finish(metrics)


if __name__ == "__main__":
    main()
