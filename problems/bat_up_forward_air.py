"""Bat up and forward in air: the flapping, sweeping bat at a forward speed, body pitch swept 0-20 deg; from which pitch does it climb? (thesis 5.11 exp 1, table 5.9; 6.2).

Objective: problems/bat_up_forward.py found that in vacuum the bat's climb is set by the
abrupt start of its wing motion, not by the pitch: a start-phase artefact. Here the bat
flies in air at a forward speed, its wing motion ramped in (a smooth start, so no start
momentum can enter), and the climb comes from the air alone. Measure the climb per wingbeat
against the body pitch and the threshold pitch where it starts to climb
(``threshold_pitch_deg_air``; Colorado et al. 2012 report 5.5 deg, the thesis 8.35 deg in
vacuum), and split the vertical momentum into air and inertia.

Setup (the bat_up_forward model and wing motion; the air chosen here):
- bodies, planform, correct (plate and cylinder) inertias and wing motion of
  problems/bat_up_forward.py: flap ``0.6 sin wt`` and sweep ``0.6 cos wt`` about the
  planform, 2.5 Hz, both amplitudes ramped in over the first wingbeat (``smooth=True``);
- air: 1.225 kg/m^3, a wind of SPEED = 3 m/s from ahead (flight at 3 m/s, the slow end of a
  small bat's range; the flapping wing tips move at up to 1.6 m/s, an advance ratio near 2);
- surfaces: the six wing sections, flat plates in their planes (4 strips each), at the
  body's pitch; coefficients :class:`phocp.aero.Dickinson` (revolving-wing data: a flapping
  bat wing meets the air at high angles of attack, where attached-flow coefficients fail);
  no body drag;
- test bed: pitch (ry) held at the stated pitch and the streamwise position (x) held, so the
  flight speed stays the stated one whether or not thrust balances drag; roll, yaw, y, z
  free; gravity compensated as in bat_up_forward (one world-vertical force of the whole
  weight at the body's centre of mass): the 0.22 kg robot's 0.011 m^2 of wing could not
  carry its weight at any bat speed (C_L of 10 at 3 m/s), so the climb measures the air's
  mean vertical force against that compensated weight;
- pitches 0 to 20 deg in 2.5 deg steps, and -2.5 and -5 deg (nose down) to find where the
  climb starts if it climbs at every nose-up pitch (-5, 0, 20 with --quick); 5 wingbeats (3
  with --quick), the climb per wingbeat the mean z increment over the wingbeats after the
  ramp (from rest: the vertical speed grows under a steady mean force, so the sign, not the
  size, is the finding), rtol 1e-10, atol 1e-12, 400 samples per wingbeat.

Notes: with x and the pitch held, the vertical force on the robot is the air's (gravity and
its lumped compensation cancel, the stand holds no vertical force): the vertical momentum
of the whole robot changes by the air's vertical impulse alone (``split`` checks it, and
that the inertial part of the whole robot's linear momentum is nothing). The body's climb
per wingbeat is split into the air's (its vertical impulse over the mass, integrated twice:
``climb_air_per_beat_m``) and the body's motion about the centre of mass, the inertial
part (``climb_inertial_per_beat_m``, periodic once the ramp is over). The threshold is
the first sign change of the climb against the pitch (linear interpolation). Its value is
the model's, not the animal's: a rigid plate wing at zero incidence, its flap a circle
with the sweep, gives a small mean lift already at zero pitch, and every nose-up degree
adds incidence, so the climb starts near zero pitch, not at Colorado et al.'s 5.5 deg,
which belongs to a robot carrying its own weight with membrane wings.
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import aero, split
from phocp.outputs import report, viz
from phocp.results.flight import flight_numbers

try:
    from . import bat_up_forward as buf
except ImportError:  # run as a script
    import bat_up_forward as buf

THESIS = "5.11 exp 1, table 5.9, fig 5.46; 6.2 (air)"
RHO, SPEED = 1.225, 3.0
COEFFICIENTS = aero.Dickinson()
FREE = ("rx", "rz", "y", "z")
PITCHES_DEG = tuple(np.arange(-5.0, 20.01, 2.5))
PITCHES_QUICK_DEG = (-5.0, 0.0, 20.0)
BEATS, BEATS_QUICK, SAMPLES_PER_BEAT = 5, 3, 400
RTOL, ATOL = buf.RTOL, buf.ATOL
PERIOD = buf.PERIOD


def build(pitch_deg: float = 10.0, air: bool = True) -> ph.Model:
    """bat_up_forward's bat (correct inertias, smooth start) at ``pitch_deg`` in a wind of
    SPEED from ahead, x and pitch held (``air=False``: the same model without air)."""
    m = buf.build(pitch_deg, "correct", smooth=True)
    m.name = "bat_up_forward_air"
    for side, s in buf.SIDES:
        for sec, mass, span, chord in buf.SECTIONS:
            m.aero(f"{sec}_{side}", aero.Surface(span, chord, "y" if s > 0 else "-y", "z",
                                                 root=(0.0, 0.0, 0.0), strips=4), coefficients=COEFFICIENTS)
    m.testbed(free=FREE)
    m.air(aero.Air(RHO, wind=(-SPEED, 0.0, 0.0)))
    return m if air else m.without_air()


def run(pitch_deg: float, beats: int, air: bool = True) -> tuple[dict, ph.Result]:
    model = build(pitch_deg, air)
    res = ph.simulate(model, beats * PERIOD, PERIOD / SAMPLES_PER_BEAT, rtol=RTOL, atol=ATOL)
    z = res.position("body")[::SAMPLES_PER_BEAT, 2]
    climb = np.diff(z[1:])                       # whole wingbeats after the ramp
    whole = split.momentum_split(res, model)
    M = sum(ph.inertia.mass(np.asarray(b.inertia, float)) for b in model.bodies)
    E = res.energy()["total"]
    scale = max(np.abs(E - E[0]).max(), np.abs(res.work()).max(), res.kinetic().max())
    k0 = SAMPLES_PER_BEAT
    # the body's climb = the centre of mass's (the air's vertical impulse over the mass, twice
    # integrated, plus the start's) + the body's motion about the centre of mass (inertial)
    com = res.centre_of_mass(model)[:, 2]
    z_air = split.integral(res.t, whole.air[:, 5:6] / M)[:, 0]
    z_start = res.t * sum(res.momentum(b, "world")[0, 5] for b in res.bodies) / M
    beat = slice(SAMPLES_PER_BEAT, None, SAMPLES_PER_BEAT)
    out = {"pitch_deg": float(pitch_deg), "climb_per_beat_m": float(climb.mean()),
           "climb_air_per_beat_m": float(np.diff(z_air[beat]).mean()),
           "climb_start_momentum_per_beat_m": float(np.diff(z_start[beat]).mean()),
           "climb_inertial_per_beat_m": float(np.diff((res.position("body")[:, 2] - com)[beat]).mean()),
           "climb_per_beat_each_m": climb.tolist(),
           "mean_vertical_air_force_N": float((whole.air[-1, 5] - whole.air[k0, 5]) / (res.t[-1] - res.t[k0])),
           "weight_N": float(M * buf.G0),
           "vertical_momentum_air_Ns": float(whole.air[-1, 5]),
           "vertical_momentum_change_Ns": float(whole.change[-1, 5]),
           "split_momentum_residual_rel": whole.relative_residual(),
           "roll_yaw_max_rad": float(np.abs(res.rpy("body")[:, [0, 2]]).max()),
           "energy_balance_max_rel": float(np.abs(res.energy_balance()).max() / scale),
           "air_work_per_beat_J": float(split.air_work(res)[-1] / beats),
           "wall_time_s": res.meta["wall_time_s"]}
    return out, res


def headline(m: dict) -> str:
    thr = m["threshold_pitch_deg_air"]
    return (f"bat at {SPEED:.0f} m/s in air, smooth start: climb per wingbeat {1e3 * min(m['climb_per_beat_m']):+.1f}.."
            f"{1e3 * max(m['climb_per_beat_m']):+.1f} mm over {m['pitches_deg'][0]:.0f}..{m['pitches_deg'][-1]:.0f} deg pitch, "
            + ("climbs at every pitch" if thr is None else f"climbs from {thr:.1f} deg")
            + f" (Colorado et al. 5.5 deg); in vacuum with the same start {1e3 * m['vacuum_climb_per_beat_max_abs_m']:.0e} mm")


def main(argv=None) -> dict:
    args = report.parse_args("bat_up_forward_air", argv, __doc__)
    viz.use_backend(not args.no_show)
    pitches = PITCHES_QUICK_DEG if args.quick else PITCHES_DEG
    beats = BEATS_QUICK if args.quick else BEATS
    rows, last = [], None
    with report.Timer() as timer:
        for p in pitches:
            out, res = run(p, beats)
            rows.append(out)
            if last is None or abs(p - 10.0) < abs(last[0] - 10.0):
                last = (p, res)
        vacuum = [run(p, beats, air=False)[0] for p in (pitches[0], pitches[-1])]
    climbs = [r["climb_per_beat_m"] for r in rows]
    metrics = {
        "pitches_deg": list(map(float, pitches)), "climb_per_beat_m": climbs,
        "mean_vertical_air_force_N": [r["mean_vertical_air_force_N"] for r in rows],
        "threshold_pitch_deg_air": buf.threshold(pitches, climbs),
        "threshold_pitch_deg_colorado": buf.COLORADO_THRESHOLD_DEG,
        "threshold_pitch_deg_thesis_vacuum": buf.THESIS_THRESHOLD_DEG,
        "climbs_at_every_pitch": bool(all(c > 0 for c in climbs)),
        "vacuum_climb_per_beat_max_abs_m": float(max(abs(r["climb_per_beat_m"]) for r in vacuum)),
        "split_momentum_residual_rel": float(max(r["split_momentum_residual_rel"] for r in rows + vacuum)),
        "energy_balance_max_rel": float(max(r["energy_balance_max_rel"] for r in rows + vacuum)),
        "roll_yaw_max_rad": float(max(r["roll_yaw_max_rad"] for r in rows)),
        "speed_m_s": SPEED, "beats": beats, "runs": rows, "vacuum_runs": vacuum, "wall_time_s": timer.s,
    }
    metrics["flight"] = flight_numbers(last[1], wings=None)   # docs: phocp.results.flight
    report.write_summary(args, metrics, {
        "model": "problems/bat_up_forward.py, correct inertias, amplitudes ramped over the first wingbeat",
        "air_density": RHO, "wind": f"({-SPEED}, 0, 0) m/s (flight at {SPEED} m/s)",
        "surfaces": "six wing sections, plates in their planes, 4 strips each; no body drag",
        "coefficients": repr(COEFFICIENTS), "testbed_free": list(FREE),
        "gravity": "lumped on the parent (thesis 5.11 exp 1)", "g": buf.G0},
        {"beats": beats, "samples_per_beat": SAMPLES_PER_BEAT, "rtol": RTOL, "atol": ATOL})
    report.save_motion(args, last[1])
    p = np.array(metrics["pitches_deg"])
    fig = viz.overlay([
        ("climb per wingbeat [mm]", {f"air, {SPEED:.0f} m/s": (p, 1e3 * np.array(climbs))}),
        ("mean vertical air force [N]", {"air": (p, metrics["mean_vertical_air_force_N"])})],
        f"Bat up and forward in air at {SPEED:.0f} m/s: climb against body pitch")
    fig.axes[-1].set_xlabel("body pitch, nose up [deg]")
    for ax in fig.axes:
        ax.axhline(0.0, color="k", lw=0.5)
        ax.axvline(buf.COLORADO_THRESHOLD_DEG, ls=":", color="gray")
    fig.axes[0].text(buf.COLORADO_THRESHOLD_DEG, 0, "Colorado 5.5", rotation=90, va="bottom", fontsize=7)
    viz.save(fig, args.out / "climb_vs_pitch.png")
    res = last[1]
    viz.save(viz.time_plots(res.t, [
        ("body z [mm]", {"z": 1e3 * res.position("body")[:, 2]}),
        ("shoulder angles [rad]", {"flap": res.q("shoulder_L")[:, 0], "sweep": res.q("shoulder_L")[:, 1]}),
        ("energy balance [J]", {"E - E0 - work": res.energy_balance()}),
    ], f"Bat in air at {last[0]:.1f} deg pitch"), args.out / "motion.png")
    return report.finish(metrics)


if __name__ == "__main__":
    main()
