"""LisHawk: flapping wings with a sweeping subwing and a two-plate tail on multi-DOF joints (thesis 5.8, table 5.6).

Objective: the thesis's LisHawk (after Ajanic et al. 2020, made to flap): each wing has a
shoulder (flap) and an elbow (subwing sweep), and the tail is two plates, one on top of the
other when tucked, each on a multi-DOF joint that tilts it up and down and spreads it
sideways. The thesis shows (fig. 5.30) an energy balance "always around 0" and (fig. 5.31)
that the wing's z momentum is "a constant sine" while the subwing's "varies accordingly to
the distance of its CG to the main body": less when tucked. State both as numbers.

Setup (table 5.6 in SI units; shapes, placements and motions chosen where the thesis gives
none):
- body: solid cylinder along x, 0.1562 kg, length 0.80 m, radius 0.20 m;
- wings: plates 0.03112 kg, span 0.525 m (y), chord 0.32 m, on ``Revolute`` about x at the
  body surface (0, +-0.20, 0), frame at the plate's centre;
- subwings: plates 0.020 kg, span 0.525 m, chord 0.32 m, on ``Revolute`` about z (sweep)
  at the wing's tip (the elbow); the subwing starts tucked, swept back 2.0 rad (115 deg)
  about the elbow, its centre of mass 0.11 m behind and 0.11 m out of the elbow;
- tail: two plates 0.01278 kg, length 0.24 m along x, chord 0.161 m, both on
  ``MultiDof((-0.40, 0, 0), ("ry", "rz"))`` at the body's rear end (the thesis's
  r_tail_joint): tilt about y, then spread about the carried z; tucked they lie on top of
  each other (the left 5 mm above the right);
- motions: flap ``0.5 sin(2 pi 3 t)`` rad (mirrored); elbow from tucked to extended and back,
  ``-2.0 (1 - cos(2 pi 0.25 t)) / 2`` rad (mirrored); tail tilt ``0.3 sin(2 pi 1 t)`` rad on
  both plates, spread ``+-0.4 (1 - cos(2 pi 0.5 t)) / 2`` rad (left +, right -);
- test bed: all six held (the thesis gives none for LisHawk; as in 5.6, "the eye is put on
  the morphing"): the momenta are then the wings' own; gravity compensated on every body.

8 s (two tuck-extend cycles, 24 wingbeats), rtol 1e-10, atol 1e-12.

Notes: per wingbeat, the amplitude of the left subwing's world z momentum
(``subwing_pz_amplitude``, half its peak-to-peak) against the mean distance of its centre
of mass from the shoulder's flap axis in that wingbeat: the two are proportional
(``subwing_pz_vs_distance_corr``), about ``m w A`` times the distance, and the amplitude is
``subwing_pz_extended_over_tucked`` times larger extended than tucked; the wing's own z
momentum amplitude changes by ``wing_pz_amplitude_spread_rel`` (its centre of mass does not
move: a constant sine). ``energy_balance_max_rel`` is the largest |E - E0 - work| over the
peak kinetic energy.
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import inertia, lie, profiles
from phocp.outputs import report, viz

THESIS = "5.8, table 5.6, fig 5.29-5.31"
G0 = 9.80665
BODY = dict(mass=0.1562, length=0.80, radius=0.20)
WING = dict(mass=0.03112, span=0.525, chord=0.32)
SUBWING = dict(mass=0.020, span=0.525, chord=0.32)
TAIL = dict(mass=0.01278, length=0.24, chord=0.161, stack=0.005)
FLAP_AMP, FLAP_FREQ = 0.5, 3.0
TUCK, MORPH_FREQ = 2.0, 0.25             # rad, Hz (tucked -> extended -> tucked)
TILT_AMP, TILT_FREQ = 0.3, 1.0
SPREAD_AMP, SPREAD_FREQ = 0.4, 0.5
T_FINAL, T_QUICK, DT = 8.0, 2.0, 0.002
RTOL, ATOL = 1e-10, 1e-12
SIDES = (("L", 1.0), ("R", -1.0))


def subwing_pose0(s: float) -> np.ndarray:
    """``H_wing_subwing(0)``: tucked by ``TUCK`` about the elbow (at the wing's tip)."""
    elbow = lie.homogeneous(np.eye(3), (0.0, s * WING["span"] / 2, 0.0))
    return elbow @ lie.homogeneous(lie.rot_z(s * TUCK), np.zeros(3)) \
        @ lie.homogeneous(np.eye(3), (0.0, s * SUBWING["span"] / 2, 0.0))


def one_minus_cos(amplitude: float, frequency: float) -> profiles.Profile:
    """``amplitude (1 - cos(2 pi f t)) / 2`` as an angle: 0 with zero rate at t = 0."""
    return profiles.cosine(-amplitude / 2, frequency, offset=amplitude / 2, quantity="angle")


def build() -> ph.Model:
    m = ph.Model("lishawk", gravity=G0)
    m.parent("body", inertia=inertia.cylinder(BODY["mass"], BODY["radius"], BODY["length"], axis="x"))
    for side, s in SIDES:
        m.child(f"wing_{side}", parent="body",
                joint=ph.Revolute((1, 0, 0), (0.0, s * BODY["radius"], 0.0)),
                inertia=inertia.plate(WING["mass"], WING["span"], WING["chord"], span_axis="y"),
                pose=ph.pose(xyz=(0.0, s * (BODY["radius"] + WING["span"] / 2), 0.0)),
                drive=ph.Velocity(profiles.sine(s * FLAP_AMP, FLAP_FREQ, quantity="angle")))
        m.child(f"subwing_{side}", parent=f"wing_{side}",
                joint=ph.Revolute((0, 0, 1), (0.0, s * WING["span"] / 2, 0.0)),
                inertia=inertia.plate(SUBWING["mass"], SUBWING["span"], SUBWING["chord"], span_axis="y"),
                pose=subwing_pose0(s),
                drive=ph.Velocity(one_minus_cos(-s * TUCK, MORPH_FREQ)))
        m.child(f"tail_{side}", parent="body",
                joint=ph.MultiDof((-BODY["length"] / 2, 0.0, 0.0), ("ry", "rz")),
                inertia=inertia.plate(TAIL["mass"], TAIL["length"], TAIL["chord"], span_axis="x"),
                pose=ph.pose(xyz=(-BODY["length"] / 2 - TAIL["length"] / 2, 0.0,
                                  TAIL["stack"] if side == "L" else 0.0)),
                drive=ph.Velocity([profiles.sine(TILT_AMP, TILT_FREQ, quantity="angle"),
                                   one_minus_cos(s * SPREAD_AMP, SPREAD_FREQ)]))
    m.testbed(free=())
    m.compensate_gravity()
    return m


def axis_distance(res: ph.Result, body: str, s: float) -> np.ndarray:
    """(N,) distance of ``body``'s centre of mass from the shoulder's flap axis (the line
    along the body's x through (0, s r, 0))."""
    G = dict((b.name, b.inertia) for b in build().bodies)[body]
    c = np.append(inertia.com(G), 1.0)
    H = np.einsum("nij,njk->nik", np.linalg.inv(res.pose("body")), res.pose(body))
    p = (H @ c)[:, :3]
    return np.hypot(p[:, 1] - s * BODY["radius"], p[:, 2])


def per_beat(res: ph.Result, y: np.ndarray, fn) -> np.ndarray:
    k = int(round(1.0 / FLAP_FREQ / (res.t[1] - res.t[0])))
    return np.array([fn(y[i:i + k + 1]) for i in range(0, len(res.t) - k, k)])


def headline(m: dict) -> str:
    return (f"subwing z momentum amplitude {m['subwing_pz_tucked']:.3f} kg m/s tucked to "
            f"{m['subwing_pz_extended']:.3f} extended ({m['subwing_pz_extended_over_tucked']:.1f}x), "
            f"proportional to its centre of mass's distance from the flap axis (correlation "
            f"{m['subwing_pz_vs_distance_corr']:.4f}); wing's stays within "
            f"{m['wing_pz_amplitude_spread_rel']:.0e}; energy balance {m['energy_balance_max_rel']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("lishawk", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    with report.Timer() as timer:
        res = ph.simulate(build(), t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    pz_sub = res.momentum("subwing_L", "world")[:, 5]
    pz_wing = res.momentum("wing_L", "world")[:, 5]
    d_sub = axis_distance(res, "subwing_L", 1.0)
    amp_sub = per_beat(res, pz_sub, lambda y: np.ptp(y) / 2)
    amp_wing = per_beat(res, pz_wing, lambda y: np.ptp(y) / 2)
    dist = per_beat(res, d_sub, np.mean)
    fit = float(np.sum(amp_sub * dist) / np.sum(dist * dist))   # amplitude = fit * distance
    mirror = np.diag([1.0, -1.0, 1.0, 1.0])
    metrics = {
        "energy_balance_max_rel": float(np.max(np.abs(res.energy_balance())) / np.max(res.kinetic())),
        "subwing_pz_amplitude": amp_sub.tolist(), "subwing_cg_distance_m": dist.tolist(),
        "subwing_pz_tucked": float(amp_sub.min()), "subwing_pz_extended": float(amp_sub.max()),
        "subwing_pz_extended_over_tucked": float(amp_sub.max() / amp_sub.min()),
        "subwing_cg_distance_tucked_m": float(dist.min()), "subwing_cg_distance_extended_m": float(dist.max()),
        "subwing_pz_vs_distance_corr": float(np.corrcoef(dist, amp_sub)[0, 1]),
        "subwing_pz_per_distance": fit,
        "subwing_pz_per_distance_m_w_A": SUBWING["mass"] * 2 * np.pi * FLAP_FREQ * FLAP_AMP,
        "wing_pz_amplitude": float(amp_wing.mean()),
        "wing_pz_amplitude_spread_rel": float(np.ptp(amp_wing) / amp_wing.mean()),
        "sides_max_diff": float(max(np.max(np.abs(mirror @ res.pose(f"{b}_L") @ mirror - res.pose(f"{b}_R")))
                                    for b in ("wing", "subwing"))),
        "wingbeats": int(len(amp_sub)), "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics, {
        "body": f"cylinder along x {BODY}", "wings": f"plates {WING}, revolute x at y = +-{BODY['radius']}",
        "subwings": f"plates {SUBWING}, revolute z at the wing tip, start tucked {TUCK} rad",
        "tails": f"two plates {TAIL}, MultiDof (ry, rz) at x = {-BODY['length'] / 2}",
        "flap": f"{FLAP_AMP} sin(2 pi {FLAP_FREQ} t) rad, mirrored",
        "elbow": f"-{TUCK} (1 - cos(2 pi {MORPH_FREQ} t)) / 2 rad, mirrored",
        "tail_tilt": f"{TILT_AMP} sin(2 pi {TILT_FREQ} t) rad",
        "tail_spread": f"+-{SPREAD_AMP} (1 - cos(2 pi {SPREAD_FREQ} t)) / 2 rad",
        "testbed": "all held", "gravity": "compensated per body", "g": G0},
        {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL, "method": res.meta["method"]})
    report.save_motion(args, res)
    t = res.t
    viz.save(viz.time_plots(t, [
        ("wing z momentum [kg m/s]", {"wing_L": pz_wing}),
        ("subwing z momentum [kg m/s]", {"subwing_L": pz_sub}),
        ("subwing CG distance [m]", {"from the flap axis": d_sub}),
        ("joint angles [rad]", {"elbow_L": res.q("subwing_L"), "tail tilt": res.q("tail_L")[:, 0],
                                "tail spread L": res.q("tail_L")[:, 1], "tail spread R": res.q("tail_R")[:, 1]}),
    ], "LisHawk: wing and subwing z momentum while the subwing extends and tucks (thesis fig. 5.31)"),
        args.out / "momentum.png")
    viz.save(viz.time_plots(t, [("energy balance [J]", {"E - E0 - work": res.energy_balance()}),
                                ("kinetic energy [J]", {"total": res.kinetic()})],
                            "LisHawk: energy consistency (thesis fig. 5.30)"), args.out / "energy.png")
    print(f"subwing z momentum amplitude {metrics['subwing_pz_tucked']:.4f} (tucked) .. "
          f"{metrics['subwing_pz_extended']:.4f} kg m/s (extended), corr with CG distance "
          f"{metrics['subwing_pz_vs_distance_corr']:.5f}; wing spread {metrics['wing_pz_amplitude_spread_rel']:.1e}; "
          f"energy balance {metrics['energy_balance_max_rel']:.1e}; {timer.s:.1f} s")
    viz.show()
    return metrics


if __name__ == "__main__":
    main()
