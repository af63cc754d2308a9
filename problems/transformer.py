"""Transformer: flapping wings with prismatic subwings, and no height drift over 200 s (thesis 5.4, table 5.2; B.2).

Objective: the thesis's prismatic-joint model: each wing flaps while a subwing slides out
of it and back along the span at twice the flapping frequency. On a test bed leaving only
the height (z) free the body bobs up and down; in 20-sim its height drifted downwards, by
0.0007 m at 100 s and 0.0035 m at 157 s against a 0.0188 m amplitude (3.7 % and 18 %), and
the energy balance drifted with it; the gravity-compensated free-flying variant (B.2)
drifted too. Show that phocp's does not: ``z_drift_rel``, the largest change of the
per-wingbeat mean height over 200 s relative to the height's peak-to-peak amplitude.

Setup (table 5.2 in SI units; shapes and placements chosen where the thesis gives none):
- body: cylinder along x, 0.730 kg, length 0.70 m, radius 0.15 m, frame at its centre;
- wings: plates 0.010 kg, span 0.50 m (y), chord 0.20 m, hinged about x at the body
  surface (0, +-0.15, 0), centred 0.40 m out;
- subwings: plates 0.008 kg, span 0.40 m, chord 0.15 m, on a prismatic joint along the
  wing's span; retracted (q = 0) the subwing lies inside the wing, its outer end at the
  wing's tip (centred 0.05 m out from the wing's centre); extended it slides out by up to
  EXT = 0.20 m;
- tail: plate 0.008 kg, span 0.40 m (y), chord 0.20 m, leading edge at the body's rear
  end; rudder: plate 0.006 kg, 0.20 m up (z) by 0.20 m (x) on the tail's centre line; both
  ``ph.Fixed()``;
- motion (chosen; the thesis gives none): flap angle ``0.5 cos(2 pi 1 t)`` rad (the
  wing starts at the bottom of its stroke, at rest), positive down on both sides; extension
  ``EXT (1 - cos(2 pi 2 t)) / 2`` (twice the flap frequency, starting retracted, at rest);
  everything starts at rest, so the robot's momentum is zero and stays zero;
- 5.4: test bed z only, gravity compensated on every body (without it the body, free in z,
  would fall); B.2: no test bed, gravity compensated on every body;
- 200 s each (the thesis's runs were 157 s and more), CVODES, rtol 1e-11, atol 1e-13,
  output every 0.01 s.

Notes: the mean height over each wingbeat (1 s) is compared with the first wingbeat's.
In B.2 the body is free in all six DOFs; by symmetry it moves only in x, z and pitch, and
the robot's centre of mass stays put (``b2_com_drift_max_m``).
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import inertia, profiles
from phocp.outputs import report, viz

THESIS = "5.4, table 5.2, fig 5.11; B.2"
G0 = 9.80665
BODY = dict(mass=0.730, length=0.70, radius=0.15)
WING = dict(mass=0.010, span=0.50, chord=0.20)
SUBWING = dict(mass=0.008, span=0.40, chord=0.15)
TAIL = dict(mass=0.008, span=0.40, chord=0.20)
RUDDER = dict(mass=0.006, height=0.20, chord=0.20)
FLAP_AMP, FLAP_FREQ, EXT = 0.5, 1.0, 0.20
THESIS_DRIFT = {"t_s": 157.126, "drift_m": 0.0035, "amplitude_m": 0.0188}
T_FINAL, T_QUICK, DT = 200.0, 10.0, 0.01
RTOL, ATOL = 1e-11, 1e-13
SIDES = (("L", 1.0), ("R", -1.0))


def build(variant: str = "5.4") -> ph.Model:
    """``"5.4"``: test bed z only; ``"B.2"``: free flight; gravity compensated in both."""
    if variant not in ("5.4", "B.2"):
        raise ValueError(f"variant must be '5.4' or 'B.2', got {variant!r}")
    m = ph.Model(f"transformer_{variant}", gravity=G0)
    r = BODY["radius"]
    m.parent("body", inertia=inertia.cylinder(BODY["mass"], r, BODY["length"], axis="x"))
    for side, s in SIDES:
        axis, point = (-s, 0.0, 0.0), (0.0, s * r, 0.0)
        level = ph.pose((0, s * (r + WING["span"] / 2), 0))  # angle 0; the profile starts it at FLAP_AMP
        m.child(f"wing_{side}", parent="body", joint=ph.Revolute(axis=axis, point=point),
                inertia=inertia.plate(WING["mass"], WING["span"], WING["chord"], "y"), pose=level,
                drive=ph.Velocity(profiles.cosine(FLAP_AMP, FLAP_FREQ, quantity="angle")))
        y0 = WING["span"] / 2 - SUBWING["span"] / 2  # outer ends flush when retracted
        m.child(f"subwing_{side}", parent=f"wing_{side}", joint=ph.Prismatic(axis=(0, s, 0)),
                inertia=inertia.plate(SUBWING["mass"], SUBWING["span"], SUBWING["chord"], "y"),
                pose=ph.pose((0, s * y0, 0)),
                drive=ph.Velocity(profiles.cosine(-EXT / 2, 2 * FLAP_FREQ, offset=EXT / 2, quantity="angle")))
    m.child("tail", parent="body", joint=ph.Fixed(),
            inertia=inertia.plate(TAIL["mass"], TAIL["span"], TAIL["chord"], "y"),
            pose=ph.pose((-BODY["length"] / 2 - TAIL["chord"] / 2, 0, 0)))
    m.child("rudder", parent="tail", joint=ph.Fixed(),
            inertia=inertia.plate(RUDDER["mass"], RUDDER["height"], RUDDER["chord"], "z", "x"),
            pose=ph.pose((0, 0, RUDDER["height"] / 2)))
    if variant == "5.4":
        m.testbed(free=("z",))
    m.compensate_gravity()
    return m


def cycle_means(t, y, period: float = 1.0 / FLAP_FREQ) -> np.ndarray:
    """Mean of y over each whole period (trapezoidal), t uniform from 0."""
    n = int(round(period / (t[1] - t[0])))
    k = (len(t) - 1) // n
    return np.array([np.trapezoid(y[i * n:(i + 1) * n + 1], t[i * n:(i + 1) * n + 1]) / period for i in range(k)])


def drift(res: ph.Result) -> dict:
    z = res.position("body")[:, 2]
    means = cycle_means(res.t, z)
    amp = float(np.ptp(z))
    return {"z_amplitude_m": amp, "z_cycle_mean_drift_m": float(np.max(np.abs(means - means[0]))),
            "z_drift_rel": float(np.max(np.abs(means - means[0])) / amp),
            "energy_balance_max_rel": float(np.max(np.abs(res.energy_balance())) / np.max(res.kinetic())),
            "wall_time_s": res.meta["wall_time_s"]}


def centre_of_mass(res: ph.Result, model: ph.Model) -> np.ndarray:
    """(N, 3) world centre of mass of the whole tree."""
    return res.centre_of_mass(model)


def headline(m: dict) -> str:
    return (f"per-wingbeat mean height over {m['t_final_s']:.0f} s moves {m['z_drift_rel']:.0e} of the "
            f"{m['z_amplitude_m'] * 1e3:.1f} mm amplitude on the z test bed, {m['b2_z_drift_rel']:.0e} in free "
            f"flight (20-sim: 18 % at 157 s); energy balance {m['energy_balance_max_rel']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("transformer", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    with report.Timer() as timer:
        res = ph.simulate(build("5.4"), t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
        free_model = build("B.2")
        free = ph.simulate(free_model, t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    main_run, b2 = drift(res), drift(free)
    com = centre_of_mass(free, free_model)
    rpy = free.rpy("body")
    metrics = {
        **{k: v for k, v in main_run.items() if k != "wall_time_s"},
        "t_final_s": t_final,
        "power_balance_max_abs": float(np.max(res.power_balance())),
        "b2_z_drift_rel": b2["z_drift_rel"], "b2_z_amplitude_m": b2["z_amplitude_m"],
        "b2_energy_balance_max_rel": b2["energy_balance_max_rel"],
        "b2_com_drift_max_m": float(np.max(np.linalg.norm(com - com[0], axis=1))),
        "b2_pitch_range_rad": float(np.ptp(rpy[:, 1])),
        "b2_out_of_plane_max": float(max(np.abs(free.position("body")[:, 1]).max(),
                                         np.abs(rpy[:, [0, 2]]).max())),
        "thesis_drift_rel_at_157_s": THESIS_DRIFT["drift_m"] / THESIS_DRIFT["amplitude_m"],
        "sim_wall_time_5_4_s": main_run["wall_time_s"], "sim_wall_time_b2_s": b2["wall_time_s"],
        "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics, {
        "body": f"cylinder {BODY['mass']} kg r {BODY['radius']} L {BODY['length']} (x)",
        "wings": f"plates {WING['mass']} kg span {WING['span']} chord {WING['chord']}, hinge at y = +-{BODY['radius']}",
        "subwings": f"plates {SUBWING['mass']} kg span {SUBWING['span']} chord {SUBWING['chord']}, prismatic "
                    f"along the wing span, retracted flush with the wing tip",
        "tail": f"plate {TAIL['mass']} kg span {TAIL['span']} chord {TAIL['chord']}, fixed",
        "rudder": f"plate {RUDDER['mass']} kg {RUDDER['height']} x {RUDDER['chord']}, fixed",
        "flap": f"{FLAP_AMP} cos(2 pi {FLAP_FREQ} t) rad (chosen)",
        "extension": f"{EXT} (1 - cos(2 pi {2 * FLAP_FREQ} t)) / 2 m (chosen)",
        "testbed": "5.4: z only; B.2: free; gravity compensated per body in both", "g": G0},
        {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL, "method": res.meta["method"]})
    report.save_motion(args, _first(res, 5.0))  # five wingbeats
    t = res.t
    z, zf = res.position("body")[:, 2], free.position("body")[:, 2]
    tc = np.arange(len(cycle_means(t, z))) / FLAP_FREQ + 0.5 / FLAP_FREQ
    n = min(len(t), int(round(3.0 / DT)) + 1)
    viz.save(viz.time_plots(t[:n], [
        ("joint coordinates", {"flap [rad]": res.q("wing_L")[:n], "extension [m]": res.q("subwing_L")[:n]}),
        ("body z [m]", {"5.4 (z test bed)": z[:n], "B.2 (free)": zf[:n]}),
    ], "Transformer: flap and prismatic extension at twice the frequency (thesis fig. 5.11)"),
        args.out / "motion.png")
    viz.save(viz.overlay([
        ("per-wingbeat mean z - first [m]", {"5.4 (z test bed)": (tc, cycle_means(t, z) - cycle_means(t, z)[0]),
                                              "B.2 (free)": (tc, cycle_means(t, zf) - cycle_means(t, zf)[0])}),
        ("energy balance [J]", {"5.4": (t, res.energy_balance()), "B.2": (t, free.energy_balance())}),
    ], f"Transformer: no drift over {t_final:.0f} s (20-sim: 18 % of the amplitude at 157 s)"),
        args.out / "drift.png")
    return report.finish(metrics)


def _first(res: ph.Result, seconds: float) -> ph.Result:
    """The result's first ``seconds`` (for the animation and the saved motion)."""
    k = int(np.searchsorted(res.t, seconds + 1e-9))
    return ph.Result(res.t[:k], {key: v[:k] if np.ndim(v) else v for key, v in res.data.items()}, res.meta)


if __name__ == "__main__":
    main()
