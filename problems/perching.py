"""Perching: the sweeping-wing gull model flaps and twists its wings, the body held in rotation moves in x and z (thesis 5.7, table 5.5).

Objective: the thesis's perching (landing) manoeuvre after Ji et al. (2020): the model of
sweeping_wing with the shoulder's second rotation about y (twist, about the span) instead
of z, on a test bed that holds the three rotations and frees the translations. The thesis
(fig. 5.25) shows that the wings moving "up and down while forward and backwards" and the
subwings sweeping displace the body along both x and z. Give those displacements as numbers
and say whether any of it is a net motion.

Setup: table 5.5 in SI units, every body, shape and placement as in ``sweeping_wing`` (its
docstring): body cylinder 0.730 kg, 0.70 m x 0.15 m radius; wings and subwings plates
0.010 kg, 0.50 x 0.20 m; fixed tail (0.008 kg) and rudder (0.006 kg). Shoulders
``Universal((0, +-0.15, 0), axes=("x", "y"))``: flap ``0.5 sin(wt)`` rad, mirrored; twist
``0.3 sin(wt + pi/2)`` rad, the same on both wings (a twist about y is its own mirror
image), a quarter period ahead of the flap (the flapping-pitching wing; chosen, the thesis
gives no angles); subwing sweep about z ``0.3 sin(wt + pi/2)`` rad, mirrored; w = 2 pi 2 Hz,
amplitudes ramped in over the first wingbeat so the robot starts at rest. Test bed x, y, z
free, rotations held; gravity compensated on every body. 10 s, rtol 1e-10, atol 1e-12.

Notes: with the rotations held the stand exerts only torques, gravity is compensated and the
robot starts at rest, so its linear momentum stays zero and its centre of mass stays put
(``com_drift_max_m``): the body's x and z displacements are the opposite of the wings'
centre-of-mass excursions, scaled by the mass ratio. The flap lifts the wings' centres of
mass (z, at twice the wingbeat frequency, a cos^2 effect, plus the subwings), the subwing
sweep moves them fore and aft (x); the twist about the span line moves no centre of mass.
The motion is periodic: the net displacement per wingbeat is round-off
(``x_per_wingbeat_m``, ``z_per_wingbeat_m``), unlike a steady drift in the thesis's plot.
By symmetry y stays zero (``y_max_m``).
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp.outputs import report, viz

try:
    from . import sweeping_wing as sw
except ImportError:  # run as a script
    import sweeping_wing as sw

THESIS = "5.7, table 5.5, fig 5.24-5.25"
FREE = ("x", "y", "z")
TWIST_PHASE = np.pi / 2
T_FINAL, T_QUICK, DT = 10.0, 2.0, 0.005
RTOL, ATOL = 1e-10, 1e-12


def build() -> ph.Model:
    """The sweeping-wing model with flap + twist shoulders, rotations held."""
    return sw.build("symmetric", second="y", free=FREE, name="perching", harmonic=1, phase=TWIST_PHASE)


def headline(m: dict) -> str:
    return (f"flap + twist moves the body {m['x_range_m'] * 1e3:.1f} mm in x and {m['z_range_m'] * 1e3:.1f} mm "
            f"in z each wingbeat and back (net {max(abs(m['x_per_wingbeat_m']), abs(m['z_per_wingbeat_m'])):.0e} "
            f"m a wingbeat: no drift, centre of mass fixed to {m['com_drift_max_m']:.0e} m); "
            f"energy balance {m['energy_balance_max_rel']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("perching", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    with report.Timer() as timer:
        model = build()
        res = ph.simulate(model, t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    pos = res.position("body")
    ends = sw.beat_ends(res)
    after = slice(ends[0], None)
    com = sw.centre_of_mass(res, model)
    beats = len(ends) - 1
    metrics = {
        "energy_balance_max_rel": sw.energy_balance_rel(res),
        "x_range_m": float(np.ptp(pos[after, 0])), "z_range_m": float(np.ptp(pos[after, 2])),
        "x_mean_m": float(pos[after, 0].mean()), "z_mean_m": float(pos[after, 2].mean()),
        "x_per_wingbeat_m": float((pos[ends[-1], 0] - pos[ends[0], 0]) / beats),
        "z_per_wingbeat_m": float((pos[ends[-1], 2] - pos[ends[0], 2]) / beats),
        "y_max_m": float(np.abs(pos[:, 1]).max()),
        "com_drift_max_m": float(np.max(np.linalg.norm(com - com[0], axis=1))),
        "wingbeats": int(beats), "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics, {
        "model": "sweeping_wing's bodies (table 5.5), shoulders universal (x, then y)",
        "flap": f"{sw.FLAP_AMP} sin(2 pi {sw.FREQ} t) rad, mirrored",
        "twist": f"{sw.SWEEP_AMP} sin(2 pi {sw.FREQ} t + {TWIST_PHASE:.4f}) rad, same on both wings",
        "subwing_sweep": f"{sw.SUB_AMP} sin(2 pi {sw.FREQ} t + {TWIST_PHASE:.4f}) rad, mirrored",
        "ramp_s": sw.RAMP, "testbed_free": list(FREE), "gravity": "compensated per body", "g": sw.G0},
        {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL, "method": res.meta["method"]})
    report.save_motion(args, res)
    t = res.t
    viz.save(viz.time_plots(t, [
        ("left wing angles [rad]", {"flap": res.q("wing_L")[:, 0], "twist": res.q("wing_L")[:, 1],
                                    "subwing sweep": res.q("subwing_L")}),
        ("body x [mm]", {"x": 1e3 * pos[:, 0]}),
        ("body z [mm]", {"z": 1e3 * pos[:, 2]}),
        ("energy balance [J]", {"E - E0 - work": res.energy_balance()}),
    ], "Perching: wing motion and body position (thesis fig. 5.25)"), args.out / "position.png")
    print(f"body x range {metrics['x_range_m'] * 1e3:.2f} mm, z range {metrics['z_range_m'] * 1e3:.2f} mm, "
          f"net per wingbeat {metrics['x_per_wingbeat_m']:.1e}, {metrics['z_per_wingbeat_m']:.1e} m; "
          f"energy balance {metrics['energy_balance_max_rel']:.1e}")
    viz.show()
    return metrics


if __name__ == "__main__":
    main()
