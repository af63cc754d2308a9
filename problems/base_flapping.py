"""Base flapping model: a body with two synchronously flapping wings (thesis 5.2, fig 5.2-5.4).

Objective: validate the parent, child and joint blocks: the power balance of every joint
and the energy balance of the whole model stay at zero, and the inertial reaction of the
flapping moves the body up and down (momentum along body z only, positive on the
downstroke).

Setup: body a cylinder along x (0.73 kg, radius 0.15 m, length 0.70 m); wings thin plates
(0.01 kg, span 0.5 m along y, chord 0.2 m) hinged on revolute joints about x at the body
surface, (0, +-0.15, 0); positive joint angle is the downstroke on both sides. Each joint
rate is ``0.5 sin(2 pi 2 t)`` rad/s. The parent flies free; gravity is compensated on
every body by the exact opposite wrench (thesis A.2.3). A second run with gravity off
checks that the world momentum of the whole tree stays constant.

Notes: the thesis gives no body or wing numbers for this model; these are the ones of the
phocp README example. The energy balance is ``E(t) - E(0) - work of the drives``;
compensated bodies are weightless, so E is their kinetic energy.
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import inertia, profiles
from phocp.outputs import report, viz

THESIS = "5.2, fig 5.2-5.4"
T_FINAL, DT = 20.0, 0.01
RTOL, ATOL = 1e-10, 1e-14
AMPLITUDE, FREQUENCY = 0.5, 2.0


def build(gravity: float = 9.80665, compensate: bool = True) -> ph.Model:
    m = ph.Model("base_flapping", gravity=gravity)
    m.parent("body", inertia=inertia.cylinder(0.73, radius=0.15, length=0.70, axis="x"),
             pose=ph.pose(xyz=(0, 0, 0)))
    for side, s in (("L", 1.0), ("R", -1.0)):
        m.child(f"wing_{side}", parent="body",
                joint=ph.Revolute(axis=(-s, 0, 0), point=(0, s * 0.15, 0)),
                inertia=inertia.plate(0.01, span=0.5, chord=0.2, span_axis="y"),
                pose=ph.pose(xyz=(0, s * 0.40, 0)),
                drive=ph.Velocity(profiles.sine(amplitude=AMPLITUDE, frequency=FREQUENCY)))
    if compensate:
        m.compensate_gravity()
    return m


def headline(m: dict) -> str:
    return (f"energy balance {m['energy_balance_max_rel']:.1e} of peak kinetic energy over 20 s, "
            f"joint power balance {m['power_balance_max_abs']:.0e} W, zero-gravity momentum drift "
            f"{m['momentum_drift_max_rel']:.1e}")


def main(argv=None) -> dict:
    args = report.parse_args("base_flapping", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = 2.0 if args.quick else T_FINAL
    with report.Timer() as timer:
        res = ph.simulate(build(), t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    free = ph.simulate(build(gravity=0.0, compensate=False), t_final=t_final, dt=DT,
                       rtol=RTOL, atol=ATOL)
    peak_kin = float(np.max(res.kinetic()))
    P = free.total_momentum()
    exchanged = np.max(np.abs(free.momentum("body", "world")))
    rpy = res.rpy("body")
    metrics = {
        "energy_balance_max_rel": float(np.max(np.abs(res.energy_balance())) / peak_kin),
        "power_balance_max_abs": float(np.max(res.power_balance())),
        "momentum_drift_max_rel": float(np.max(np.abs(P - P[0])) / exchanged),
        "peak_kinetic_energy_J": peak_kin,
        "body_z_range_m": [float(res.position("body")[:, 2].min()),
                           float(res.position("body")[:, 2].max())],
        "body_roll_yaw_max_abs_rad": float(np.max(np.abs(rpy[:, [0, 2]]))),
        "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics,
                         {"amplitude_rad_s": AMPLITUDE, "frequency_hz": FREQUENCY,
                          "body": "cylinder 0.73 kg r 0.15 L 0.70 (x)",
                          "wings": "plates 0.01 kg span 0.5 chord 0.2, hinge at y = +-0.15"},
                         {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL,
                          "method": res.meta["method"]})
    report.save_motion(args, res)
    free.subset(("pose", "q", "twist", "momentum"), 5).save(args.out / "result_zero_gravity")
    t = res.t
    viz.save(viz.time_plots(t, [
        ("wing angle [rad]", {"wing_L": res.q("wing_L"), "wing_R": res.q("wing_R")}),
        ("power balance [W]", {j: res.power_balance(j) for j in res.joints}),
        ("energy balance [J]", {"E - E0 - work": res.energy_balance()}),
    ], "Base flapping: power and energy balance (thesis fig. 5.3)"), args.out / "balance.png")
    mom = res.momentum("body")
    viz.save(viz.time_plots(t, [
        ("body momentum", {n: mom[:, k] for k, n in enumerate(("Lx", "Ly", "Lz", "px", "py", "pz"))}),
        ("wing angle [rad]", {"wing_L": res.q("wing_L")}),
        ("body z [m]", {"z": res.position("body")[:, 2]}),
    ], "Base flapping: inertial bobbing of the body (thesis fig. 5.4)"), args.out / "momentum.png")
    return report.finish(metrics)


if __name__ == "__main__":
    main()
