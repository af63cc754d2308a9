"""Sweeping wing in air: the asymmetric flap-and-sweep that yaws the body by inertia, now in still air; how much of the yaw is air, how much inertia (thesis 5.6 and 6.2).

Objective: problems/sweeping_wing.py shows that the asymmetric sweep yaws the gull model by a
fixed angle every wingbeat in vacuum, a geometric phase of the joint motion. With air, the
flapping wings push on it, and the air can add yaw or take it away. Run the same joint
motion with air and without it (``model.without_air()``) and split the body's yaw per
wingbeat into what the joint motion turns it by (``yaw_inertial_deg``) and what the air's
momentum does to the robot (``yaw_aero_deg``), by ``phocp.split.motion_split``.

Setup (the sweeping_wing model, motion and test bed; the air chosen here):
- bodies, joints, flap-sweep motion (flap 0.5 sin wt, sweep and subwing 0.3 sin 2wt, 2 Hz,
  ramped in over the first wingbeat) and test bed (rz, x, y, z free, gravity compensated
  per body) as problems/sweeping_wing.py;
- air: still, 1.225 kg/m^3: the thesis's bench (the body held in roll and pitch, free to
  yaw and translate), no flight speed;
- surfaces: wings and subwings plates of 0.50 x 0.20 m (8 strips each), tail (0.40 x
  0.20 m, 4 strips) and rudder (0.20 x 0.20 m, 4 strips), at zero incidence;
  coefficients :class:`phocp.aero.Dickinson` (the revolving-wing set: a flapping wing in
  still air meets the air at high angles of attack, where attached-flow coefficients
  do not hold);
- 10 s (20 wingbeats; 2 s with --quick), rtol 1e-10, atol 1e-12, samples every 5 ms.

Notes: with a single free rotation (yaw about the world z) and free translations, the split
is exact: the robot's angular momentum about the vertical through its start is its locked
inertia times the yaw rate plus the momentum of the joint motion ``h``, and only the air
changes it (the held roll and pitch exert horizontal torques only, gravity is compensated).
So the yaw rate is ``(int M_air - h) / I_lock``: its inertial part ``-h / I_lock``, the
vacuum's geometric phase, and its air part; both per wingbeat over whole wingbeats after
the ramp. In vacuum the air part is zero and the split reduces to the conservation of
angular momentum (``vacuum_yaw_aero_deg``). The air also drives the robot along the free
translations (``com_drift_per_wingbeat_m``): the test bed holds only roll and pitch.
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import aero, split
from phocp.outputs import report, viz
from phocp.results.flight import flight_numbers

try:
    from . import sweeping_wing as sw
except ImportError:  # run as a script
    import sweeping_wing as sw

THESIS = "5.6, table 5.5, fig 5.20-5.22; 6.2 (air)"
RHO = 1.225
COEFFICIENTS = aero.Dickinson()
T_FINAL, T_QUICK, DT = 10.0, 2.0, 0.001
RTOL, ATOL = sw.RTOL, sw.ATOL


def build(mode: str = "asymmetric", air: bool = True) -> ph.Model:
    """sweeping_wing's model with lifting surfaces in still air (``air=False``: the same
    model without air)."""
    m = sw.build(mode, name="sweeping_wing_air")
    for side, s in sw.SIDES:
        for body, dims in ((f"wing_{side}", sw.WING), (f"subwing_{side}", sw.SUBWING)):
            m.aero(body, aero.Surface(dims["span"], dims["chord"], "y" if s > 0 else "-y", "z",
                                      root=(0.0, -s * dims["span"] / 2, 0.0), strips=8),
                   coefficients=COEFFICIENTS)
    m.aero("tail", aero.Surface(sw.TAIL["chord"], sw.TAIL["length"], "y", "z",
                                root=(0.0, -sw.TAIL["chord"] / 2, 0.0), strips=4), coefficients=COEFFICIENTS)
    m.aero("rudder", aero.Surface(sw.RUDDER["width"], sw.RUDDER["length"], "z", "y",
                                  root=(0.0, 0.0, -sw.RUDDER["width"] / 2), strips=4), coefficients=COEFFICIENTS)
    m.air(aero.Air(RHO))
    return m if air else m.without_air()


def per_beat(res: ph.Result, y: np.ndarray) -> np.ndarray:
    """Increments of ``y`` over the whole wingbeats after the ramp."""
    return np.diff(y[sw.beat_ends(res)])


def run(mode: str, air: bool, t_final: float):
    model = build(mode, air)
    res = ph.simulate(model, t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    ms = split.motion_split(res, model)
    k = ms.dofs.index("rz")
    angles = {p: np.degrees(ms.angle(p)[:, k]) for p in ("inertial", "air", "initial", "external", "gravity", "stand")}
    psi = np.degrees(sw.yaw(res))
    com = res.centre_of_mass(model)
    E = res.energy()["total"]
    scale = max(np.abs(E - E[0]).max(), np.abs(res.work()).max(), res.kinetic().max())
    out = {"yaw_per_wingbeat_deg": float(per_beat(res, psi).mean()),
           "yaw_aero_deg": float(per_beat(res, angles["air"]).mean()),
           "yaw_inertial_deg": float(per_beat(res, angles["inertial"]).mean()),
           "yaw_final_deg": float(psi[-1]),
           "split_yaw_residual_max_deg": float(np.abs(sum(angles.values()) - (psi - psi[0])).max()),
           "split_momentum_residual_rel": split.momentum_split(res, model).relative_residual(),
           "com_drift_per_wingbeat_m": float(np.linalg.norm(com[-1] - com[sw.beat_ends(res)[0]])
                                             / max(len(sw.beat_ends(res)) - 1, 1)),
           "energy_balance_max_rel": float(np.abs(res.energy_balance()).max() / scale),
           "air_work_per_wingbeat_J": float(per_beat(res, split.air_work(res)).mean()),
           "wall_time_s": res.meta["wall_time_s"]}
    mom = split.momentum_split(res, model, "body", about="com")
    return out, res, angles, mom


def headline(m: dict) -> str:
    return (f"asymmetric flap + sweep in still air: yaw {m['yaw_per_wingbeat_deg']:+.3f} deg per wingbeat = air "
            f"{m['yaw_aero_deg']:+.3f} + inertia {m['yaw_inertial_deg']:+.3f} (vacuum {m['yaw_per_wingbeat_vacuum_deg']:+.3f}, "
            f"all inertia); split closes to {m['split_yaw_residual_max_deg']:.0e} deg; energy balance "
            f"{m['energy_balance_max_rel']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("sweeping_wing_air", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    with report.Timer() as timer:
        with_air, res, angles, mom = run("asymmetric", True, t_final)
        vacuum, res_v, angles_v, mom_v = run("asymmetric", False, t_final)
        symmetric, res_s, _, _ = run("symmetric", True, t_final)
    metrics = {
        "yaw_per_wingbeat_deg": with_air["yaw_per_wingbeat_deg"],
        "yaw_aero_deg": with_air["yaw_aero_deg"], "yaw_inertial_deg": with_air["yaw_inertial_deg"],
        "yaw_per_wingbeat_vacuum_deg": vacuum["yaw_per_wingbeat_deg"],
        "vacuum_yaw_aero_deg": vacuum["yaw_aero_deg"], "vacuum_yaw_inertial_deg": vacuum["yaw_inertial_deg"],
        "yaw_per_wingbeat_symmetric_air_deg": symmetric["yaw_per_wingbeat_deg"],
        "split_yaw_residual_max_deg": max(r["split_yaw_residual_max_deg"] for r in (with_air, vacuum, symmetric)),
        "energy_balance_max_rel": max(r["energy_balance_max_rel"] for r in (with_air, vacuum, symmetric)),
        "wingbeats": int(len(sw.beat_ends(res)) - 1), "t_final_s": t_final,
        "air": with_air, "vacuum": vacuum, "symmetric_air": symmetric, "wall_time_s": timer.s,
    }
    metrics["flight"] = flight_numbers(res, wings=("wing_L", "wing_R", "subwing_L", "subwing_R"))   # docs: phocp.results.flight
    report.write_summary(args, metrics, {
        "model": "problems/sweeping_wing.py (asymmetric sweep; control: symmetric)", "air_density": RHO,
        "wind": "still air", "surfaces": "wings and subwings 8 strips, tail and rudder 4 strips, zero incidence",
        "coefficients": repr(COEFFICIENTS), "testbed_free": list(sw.FREE), "gravity": "compensated per body"},
        {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL, "method": res.meta["method"]})
    report.save_motion(args, res)
    t = res.t
    viz.save(viz.time_plots(t, [
        ("body yaw [deg]", {"with air": np.degrees(sw.yaw(res)), "air part": angles["air"],
                            "inertial part": angles["inertial"], "vacuum": np.degrees(sw.yaw(res_v))}),
        ("yaw moment on the body [N m]", {"air (every body)": mom.rate["air"][:, 2],
                                          "inertial (-dL_rest/dt)": mom.rate["inertial"][:, 2]}),
        ("left wing angles [rad]", {"flap": res.q("wing_L")[:, 0], "sweep": res.q("wing_L")[:, 1],
                                    "subwing sweep": res.q("subwing_L")}),
    ], "Sweeping wing in still air: the yaw split into air and inertia"), args.out / "yaw_split.png")
    viz.save(viz.time_plots(t, [("energy balance [J]", {"air": res.energy_balance(),
                                                        "vacuum": res_v.energy_balance()})],
                            "Sweeping wing in air: energy balance with the air's work"), args.out / "energy.png")
    return report.finish(metrics)


if __name__ == "__main__":
    main()
