"""Robird: one DC motor flaps both wings through a crank-rod; flaps, tails and rudders (thesis 5.9, table 5.7).

Objective: (1) the flapping run: one DC motor fed by a regulated voltage source drives both
wings through one crank-rod mechanism, the wing flaps follow profiles; the electrical power
in must equal the mechanical power out plus the motor's losses and what it stores (power
continuity) and the energy balance of the whole model must close. (2) The thesis's rudder
run (fig. 5.36): wings and flaps still, the two rudders rotated alternately, the test bed
holding only the pitch (ry): the thesis sees a roll, then a yaw, then a steady lateral
drift along y. State both with numbers.

Setup (table 5.7 in SI units; shapes and placements chosen where the thesis gives none):
- body: cylinder along x, 0.730 kg, length 0.70 m, radius 0.15 m, frame at its centre;
- wings: plates 0.018 kg, span 1.00 m (y), chord 0.20 m, hinged about x at the body surface
  (0, +-0.15, 0); positive angle is the downstroke on both sides; q = 0 is where the
  crank stands at angle 0, and the wing's start pose is turned so that mid-stroke is level;
- flaps: plates 0.004 kg, span 0.20 m, chord 0.10 m, on the outer trailing edge of each
  wing (hinge along the wing's y at x = -0.10 m, flap centred 0.30 m out from the wing's
  centre); flap angle ``0.3 sin(2 pi 4 t)`` rad, its amplitude ramped in over the first second;
- tails: plates 0.006 kg, span ("length") 0.30 m, chord 0.25 m, leading edge at the body's
  rear end (x = -0.35 m), roots on the body axis, inclined 15 deg about x (dihedral),
  held to the body by ``ph.Fixed()``;
- rudders: plates 0.004 kg, span 0.20 m, chord 0.25 m, hinged along x at each tail's tip,
  starting at +-0.6 rad (thesis: "the left ruther is starting at 0.6 rad and the right ruther
  at -0.6 rad"), both raised;
- the drive: ``ph.DCMotor`` of a 380-size brushed hobby motor, R = 0.36 ohm, L = 0 (its
  electrical time constant, ~0.3 ms, is far below the wingbeat's: the current is
  algebraic), Kt = Ke = 0.0043 N m/A, rotor 5e-6 kg m^2, friction 1.5e-6 N m s, gear 64,
  fed by a ``ph.VoltageSource`` ramped smoothly to 7.2 V over 0.5 s (a 2-cell battery); ONE
  ``ph.CrankRod`` (crank 10 mm, rod 50 mm, lever 20 mm, crank centre 50 mm below the hinge)
  drives both wings: about +-30 deg of flapping at about 4 Hz;
- test bed: ry (pitch) held, rx, rz, x, y, z free (the thesis's rudder run), for both runs;
  gravity compensated on every body.

Flapping run 10 s, rudder run 20 s (the thesis's), rtol 1e-12, atol 1e-13.

Rudder run: the left rudder goes from its start angle down to the tail's plane and back,
``-0.6 sin^4(pi t / T)`` rad over one period T = 1 s, while the right one rests; then the
right one does the same while the left rests (``profiles.burst``), and so on: a cycle is
2 s. The summary gives the largest roll, yaw and y of the first left and first right
strokes (with their signs), their net change per cycle, and the drift of y over the last
quarter of the run.

Notes: the thesis's fig. 5.36 shows roll "hand by hand" with yaw, then a continuous
lateral displacement along y. phocp finds the roll and the yaw, together, each stroke,
mirrored between the left and the right stroke, but no steady lateral drift: y swings by
0.14 mm in each stroke and comes back to within 3e-8 m a cycle. It cannot drift: the test
bed's held pitch exerts only a torque, gravity is compensated, and the robot starts at
rest, so its centre of mass stays put (``com_drift_max_m``), and the body's origin moves
only as far as the rudders shift the centre of mass within the robot and the small roll
and yaw turn it. A steady lateral drift in the
thesis's run is the kind of drift 20-sim showed elsewhere (thesis 5.4, B.2).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

import phocp as ph
from phocp import inertia, lie, profiles
from phocp.outputs import report, viz

THESIS = "5.9, table 5.7, fig 5.36"
G0 = 9.80665
BODY = dict(mass=0.730, length=0.70, radius=0.15)
WING = dict(mass=0.018, span=1.00, chord=0.20)
FLAP = dict(mass=0.004, span=0.20, chord=0.10)
TAIL = dict(mass=0.006, span=0.30, chord=0.25, dihedral=np.radians(15.0))
RUDDER = dict(mass=0.004, span=0.20, chord=0.25, start=0.6)
FLAP_AMP, FLAP_FREQ, FLAP_RAMP = 0.3, 4.0, 1.0
MOTOR = dict(R=0.36, L=0.0, Kt=0.0043, Ke=0.0043, J_rotor=5e-6, b=1.5e-6, gear=64.0)
VOLTAGE, VOLTAGE_RAMP = 7.2, 0.5
CRANK = dict(crank=0.010, rod=0.050, lever=0.020, offset=(0.0, -0.050))
RUDDER_AMP, RUDDER_PERIOD = -0.6, 1.0
FREE = ("rx", "rz", "x", "y", "z")
T_FLAP, T_RUDDER, T_QUICK, DT = 10.0, 20.0, 1.0, 0.005
T_RUDDER_QUICK = 4.0
RTOL, ATOL = 1e-12, 1e-13
M3 = np.diag([1.0, -1.0, 1.0])
MIRROR = np.diag([1.0, -1.0, 1.0, 1.0])
SIDES = (("L", 1.0), ("R", -1.0))


# -- mirror images: the right side is built from the left ------------------------------------

def mirrored(side: str, H=None, axis=None, point=None):
    """The right side's pose ``M H M``, rotation axis ``-M a`` (an axial vector) and point
    ``M p`` of the left side's (identity on the left), M = diag(1, -1, 1)."""
    right = side == "R"
    out = []
    if H is not None:
        out.append(MIRROR @ H @ MIRROR if right else H)
    if axis is not None:
        out.append(tuple(-M3 @ np.asarray(axis, float)) if right else tuple(axis))
    if point is not None:
        out.append(tuple(M3 @ np.asarray(point, float)) if right else tuple(point))
    return out[0] if len(out) == 1 else tuple(out)


def motor() -> ph.DCMotor:
    voltage = profiles.smooth_step(0.0, VOLTAGE_RAMP, 0.0, VOLTAGE, "effort")
    return ph.DCMotor(**MOTOR, name="motor", source=ph.VoltageSource(voltage))


def crank_range(crank: ph.CrankRod) -> tuple[float, float]:
    """The smallest and largest joint angle over one crank turn."""
    phi = np.linspace(0.0, 2 * np.pi, 1441) * crank.motor.gear
    q = np.array([float(crank.transmission(p)) for p in phi])
    return float(q.min()), float(q.max())


def flap_angle() -> profiles.Profile:
    """``FLAP_AMP sin(2 pi f t)``, its amplitude ramped from 0 over the first FLAP_RAMP s."""
    ramp = profiles.smooth_step(0.0, FLAP_RAMP)
    w = 2 * np.pi * FLAP_FREQ
    return profiles.Profile(lambda t: FLAP_AMP * ramp(t) * ca.sin(w * t), "angle",
                            f"ramped sine({FLAP_AMP}, {FLAP_FREQ} Hz)")


def rudder_angle(start_on: bool) -> profiles.Profile:
    """``RUDDER_AMP sin^4(pi t / T)`` during every other period T (C2 at the switches)."""
    stroke = profiles.Profile(lambda t: RUDDER_AMP * ca.sin(np.pi * t / RUDDER_PERIOD) ** 4, "angle", "sin^4")
    return profiles.burst(stroke, RUDDER_PERIOD, start_on=start_on)


def build(run: str = "flapping") -> ph.Model:
    """``"flapping"``: motor and crank-rod flap the wings, flaps on profiles, rudders still;
    ``"rudders"``: wings and flaps still, rudders rotated alternately."""
    if run not in ("flapping", "rudders"):
        raise ValueError(f"run must be 'flapping' or 'rudders', got {run!r}")
    m = ph.Model(f"robird_{run}", gravity=G0)
    m.parent("body", inertia=inertia.cylinder(BODY["mass"], BODY["radius"], BODY["length"], axis="x"))
    crank = ph.CrankRod(motor(), **CRANK) if run == "flapping" else None
    q_mid = 0.5 * sum(crank_range(crank)) if crank is not None else 0.0
    for side, _ in SIDES:
        # wing: hinge about -x (downstroke positive) at the body surface; start turned so
        # that mid-stroke is level
        axis, point = mirrored(side, axis=(-1.0, 0, 0), point=(0, BODY["radius"], 0))
        S = np.concatenate([axis, np.cross(point, axis)])
        level = lie.homogeneous(np.eye(3), np.array(point) + mirrored(side, point=(0, WING["span"] / 2, 0)))
        m.child(f"wing_{side}", parent="body",
                joint=ph.Revolute(axis=axis, point=point) if crank else ph.Fixed(),
                inertia=inertia.plate(WING["mass"], WING["span"], WING["chord"], "y"),
                pose=lie.exp_twist(S, -q_mid) @ level, drive=crank)
        # flap on the wing's outer trailing edge, hinged along the wing's y
        axis, point = mirrored(side, axis=(0, 1.0, 0), point=(-WING["chord"] / 2, 0.30, 0))
        m.child(f"flap_{side}", parent=f"wing_{side}",
                joint=ph.Revolute(axis=axis, point=point) if crank else ph.Fixed(),
                inertia=inertia.plate(FLAP["mass"], FLAP["span"], FLAP["chord"], "y"),
                pose=mirrored(side, H=ph.pose((-WING["chord"] / 2 - FLAP["chord"] / 2, 0.30, 0))),
                drive=ph.Velocity(flap_angle()) if crank else None)
        # tail: fixed to the body behind it, inclined 15 deg about x
        tail = lie.homogeneous(lie.rot_x(TAIL["dihedral"]), (-BODY["length"] / 2 - TAIL["chord"] / 2, 0, 0)) \
            @ ph.pose((0, TAIL["span"] / 2, 0))
        m.child(f"tail_{side}", parent="body", joint=ph.Fixed(),
                inertia=inertia.plate(TAIL["mass"], TAIL["span"], TAIL["chord"], "y"),
                pose=mirrored(side, H=tail))
        # rudder at the tail's tip, hinged along the tail's x, starting raised by 0.6 rad
        axis, point = mirrored(side, axis=(1.0, 0, 0), point=(0, TAIL["span"] / 2, 0))
        rudder = ph.pose((0, TAIL["span"] / 2, 0), (RUDDER["start"], 0, 0)) \
            @ ph.pose((0, RUDDER["span"] / 2, 0))
        m.child(f"rudder_{side}", parent=f"tail_{side}",
                joint=ph.Revolute(axis=axis, point=point) if run == "rudders" else ph.Fixed(),
                inertia=inertia.plate(RUDDER["mass"], RUDDER["span"], RUDDER["chord"], "y"),
                pose=mirrored(side, H=rudder),
                drive=ph.Velocity(rudder_angle(side == "L")) if run == "rudders" else None)
    m.testbed(free=FREE)
    m.compensate_gravity()
    return m


# -- measurements -----------------------------------------------------------------------------

def centre_of_mass(res: ph.Result, model: ph.Model) -> np.ndarray:
    """(N, 3) world centre of mass of the whole tree."""
    return res.centre_of_mass(model)


def energy_balance_rel(res: ph.Result) -> float:
    return float(np.max(np.abs(res.energy_balance())) / np.max(res.kinetic()))


def sides_max_diff(res: ph.Result, names=("wing", "flap", "tail", "rudder")) -> float:
    """Largest entry of ``M H_L M - H_R`` over the world poses of the paired bodies."""
    return max(float(np.max(np.abs(MIRROR @ res.pose(f"{n}_L") @ MIRROR - res.pose(f"{n}_R"))))
               for n in names)


def flapping_metrics(res: ph.Result, model: ph.Model) -> dict:
    cont = res["motor/motor/continuity"]
    E_el = res["motor/motor/electrical_work"]
    speed = res["motor/motor/speed"] / MOTOR["gear"]
    last = res.t >= res.t[-1] / 2
    V = np.array([float(model.body("wing_L").drive.motor.source(t)) for t in res.t])
    return {
        "energy_balance_max_rel": energy_balance_rel(res),
        "power_continuity_max_rel": float(np.max(np.abs(cont)) / np.max(np.abs(E_el))),
        "power_balance_max_abs": float(np.max(res.power_balance())),
        "sides_max_diff": sides_max_diff(res),
        "flapping_frequency_hz": float(np.mean(speed[last]) / (2 * np.pi)),
        "flapping_amplitude_deg": float(np.degrees(np.ptp(res.q("wing_L")[last])) / 2),
        "crank_speed_ripple_rel": float(np.ptp(speed[last]) / np.mean(speed[last])),
        "current_mean_A": float(np.mean(res["motor/motor/current"][last])),
        "current_range_A": [float(res["motor/motor/current"][last].min()),
                            float(res["motor/motor/current"][last].max())],
        "electrical_power_mean_W": float(np.mean((V * res["motor/motor/current"])[last])),
        "electrical_power_range_W": [float((V * res["motor/motor/current"])[last].min()),
                                     float((V * res["motor/motor/current"])[last].max())],
        "electrical_work_J": float(E_el[-1]), "losses_J": float(res["motor/motor/losses"][-1]),
        "body_z_range_m": float(np.ptp(res.position("body")[:, 2])),
        "body_roll_yaw_y_max_abs": float(max(np.abs(res.rpy("body")[:, [0, 2]]).max(),
                                             np.abs(res.position("body")[:, 1]).max())),
    }


def rudder_metrics(res: ph.Result, model: ph.Model) -> dict:
    """Roll, yaw and y in the first left and first right rudder strokes (largest value and
    its sign), their net change per cycle (a left and a right stroke) over the run, and
    the drift of y over the last quarter, against the centre of mass (which cannot move)."""
    t = res.t
    roll, yaw = res.q("testbed.rx"), res.q("testbed.rz")
    y = res.position("body")[:, 1]
    com = centre_of_mass(res, model)

    def peak(v, t0):
        w = (t >= t0) & (t <= t0 + RUDDER_PERIOD)
        return float(v[w][np.argmax(np.abs(v[w]))])
    cycle = 2 * RUDDER_PERIOD
    cycles = int(np.floor(t[-1] / cycle + 1e-9))
    k = int(np.argmin(np.abs(t - cycles * cycle)))
    last = t >= 0.75 * t[-1]
    return {
        "energy_balance_max_rel": energy_balance_rel(res),
        "left_stroke_peak": {"roll_rad": peak(roll, 0.0), "yaw_rad": peak(yaw, 0.0), "y_m": peak(y, 0.0)},
        "right_stroke_peak": {"roll_rad": peak(roll, RUDDER_PERIOD), "yaw_rad": peak(yaw, RUDDER_PERIOD),
                              "y_m": peak(y, RUDDER_PERIOD)},
        "roll_per_cycle_rad": float(roll[k] / cycles), "yaw_per_cycle_rad": float(yaw[k] / cycles),
        "y_per_cycle_m": float(y[k] / cycles),
        "y_drift_last_quarter_m_per_s": float(np.polyfit(t[last], y[last], 1)[0]),
        "y_excursion_max_m": float(np.max(np.abs(y))),
        "com_drift_max_m": float(np.max(np.linalg.norm(com - com[0], axis=1))),
    }


def headline(m: dict) -> str:
    f, r = m["flapping"], m["rudders"]
    return (f"one motor and crank-rod: +-{f['flapping_amplitude_deg']:.0f} deg at "
            f"{f['flapping_frequency_hz']:.1f} Hz, power continuity {m['power_continuity_max_rel']:.0e} of "
            f"the electrical energy; alternating rudders: roll {abs(r['left_stroke_peak']['roll_rad']):.1e} "
            f"rad with yaw {abs(r['left_stroke_peak']['yaw_rad']):.1e} rad each stroke, y swings "
            f"{r['y_excursion_max_m'] * 1e3:.2f} mm but moves {abs(r['y_per_cycle_m']):.0e} m a cycle: "
            f"no steady drift (centre of mass fixed to {r['com_drift_max_m']:.0e} m)")


def main(argv=None) -> dict:
    args = report.parse_args("robird", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_flap = T_QUICK if args.quick else T_FLAP
    t_rud = T_RUDDER_QUICK if args.quick else T_RUDDER
    with report.Timer() as timer:
        mf, mr = build("flapping"), build("rudders")
        flap = ph.simulate(mf, t_final=t_flap, dt=DT, rtol=RTOL, atol=ATOL)
        rud = ph.simulate(mr, t_final=t_rud, dt=DT, rtol=RTOL, atol=ATOL)
    fm, rm = flapping_metrics(flap, mf), rudder_metrics(rud, mr)
    metrics = {
        "energy_balance_max_rel": max(fm["energy_balance_max_rel"], rm["energy_balance_max_rel"]),
        "power_continuity_max_rel": fm["power_continuity_max_rel"],
        "sides_max_diff": fm["sides_max_diff"],
        "flapping": fm, "rudders": rm,
        "wall_time_flapping_s": flap.meta["wall_time_s"], "wall_time_rudders_s": rud.meta["wall_time_s"],
        "wall_time_s": timer.s,
    }
    q_lo, q_hi = crank_range(mf.body("wing_L").drive)
    report.write_summary(args, metrics, {
        "body": BODY, "wing": WING, "flap": FLAP,
        "tail": {**TAIL, "dihedral": float(np.degrees(TAIL["dihedral"]))}, "rudder": RUDDER,
        "flap_profile": f"{FLAP_AMP} sin(2 pi {FLAP_FREQ} t) rad, ramped in over {FLAP_RAMP} s",
        "motor": MOTOR, "voltage": f"smooth step 0 -> {VOLTAGE} V over {VOLTAGE_RAMP} s", "crank_rod": CRANK,
        "crank_joint_range_rad": [q_lo, q_hi],
        "rudder_profile": f"{RUDDER_AMP} sin^4(pi t / {RUDDER_PERIOD}) rad, "
                          f"left and right in alternate periods",
        "testbed_free": list(FREE), "gravity": "compensated per body", "g": G0},
        {"t_flapping": t_flap, "t_rudders": t_rud, "dt": DT, "rtol": RTOL, "atol": ATOL,
         "method": [flap.meta["method"], rud.meta["method"]]})
    report.save_motion(args, flap)

    t = flap.t
    V = np.array([float(mf.body("wing_L").drive.motor.source(s)) for s in t])
    i = flap["motor/motor/current"]
    viz.save(viz.time_plots(t, [
        ("electrical power [W]", {"V i": V * i}),
        ("motor current [A]", {"i": i}),
        ("crank speed [rad/s]", {"omega / gear": flap["motor/motor/speed"] / MOTOR["gear"]}),
        ("wing angle [rad]", {"wing_L": flap.q("wing_L"), "flap_L": flap.q("flap_L")}),
    ], "Robird: DC motor and crank-rod flapping both wings"), args.out / "motor.png")
    viz.save(viz.time_plots(t, [
        ("energy [J]", {"electrical in": flap["motor/motor/electrical_work"],
                        "losses": flap["motor/motor/losses"],
                        "mechanical out": flap["motor/motor/mechanical_work"],
                        "stored in motor": flap["motor/motor/stored"]}),
        ("power continuity [J]", {"E_el - losses - E_mech - stored": flap["motor/motor/continuity"]}),
        ("energy balance [J]", {"E - E0 - work": flap.energy_balance()}),
    ], "Robird: power continuity of motor and mechanism"), args.out / "continuity.png")
    tr = rud.t
    viz.save(viz.time_plots(tr, [
        ("rudder angle [rad]", {"left": rud.q("rudder_L"), "right": rud.q("rudder_R")}),
        ("body angle [rad]", {"roll (rx)": rud.q("testbed.rx"), "yaw (rz)": rud.q("testbed.rz")}),
        ("body position [m]", {"x": rud.position("body")[:, 0], "y": rud.position("body")[:, 1],
                               "z": rud.position("body")[:, 2]}),
    ], "Robird: alternating rudders, pitch held (thesis fig. 5.36)"), args.out / "rudders.png")
    print(f"flapping: {fm['flapping_frequency_hz']:.2f} Hz, +-{fm['flapping_amplitude_deg']:.1f} deg, "
          f"mean current {fm['current_mean_A']:.2f} A, power continuity {fm['power_continuity_max_rel']:.1e} "
          f"of the electrical work, energy balance {fm['energy_balance_max_rel']:.1e}")
    lp = rm["left_stroke_peak"]
    print(f"rudders, left stroke: roll {lp['roll_rad']:.2e} rad, yaw {lp['yaw_rad']:.2e} rad, "
          f"y {lp['y_m']:.2e} m; net per cycle: roll {rm['roll_per_cycle_rad']:.1e} rad, yaw "
          f"{rm['yaw_per_cycle_rad']:.1e} rad, y {rm['y_per_cycle_m']:.1e} m; y drift over the last "
          f"quarter {rm['y_drift_last_quarter_m_per_s']:.1e} m/s; centre of mass moved "
          f"{rm['com_drift_max_m']:.1e} m")
    viz.show()
    return metrics


if __name__ == "__main__":
    main()
