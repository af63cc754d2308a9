"""Robotic bat turning by hand-made tuck profiles (thesis 5.11, experiment 2, table 5.10).

Objective: reproduce the thesis's way of turning the bat: flap and sweep at 2.5 Hz on
both wings, tuck the elbow and wrist (at 5 Hz) of one wing during one stroke and of the
other wing during the next; measure the yaw per wingbeat and the positive work of the
actuators, and show that swapping the starting wing reverses the turn (thesis fig. 5.49a).

Setup: the bat of ``problems/_bat.py`` (table 5.10; its docstring records every choice
the thesis leaves open): test bed with yaw and the three translations free, roll and
pitch held, gravity compensated on every body, starting at rest. Flap
``a (sin wt - sin 2wt / 2)`` (peak 45 deg), sweep ``-0.13 (1 - cos wt)`` rad (the table's
-20 to -34.9 deg), elbow and wrist ``A (1 - cos w5 t)^2 / 4`` during every other stroke
(0.2 s): elbow 0.5 rad (30 to 58.65 deg), wrist 0.3 rad (90 to 107.2 deg). Five wingbeats
(2 s), rtol 1e-10.

Notes: the bat starts at rest and every joint returns to its start with zero rate at the
end of each wingbeat, so (no air, gravity compensated, momentum conserved) every wingbeat
repeats: the yaw grows by the same angle per beat and the body is at rest at the end of
each, in either direction according to the starting wing. The thesis saw the bat "gain
momentum" and keep rotating; an inertial turn of a body that starts and ends each beat at
rest cannot. The positive work counts ``max(0, tau qdot)`` of every actuated coordinate
(8 DOFs: flap, sweep, elbow, wrist per wing).
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp.outputs import report, viz
from phocp.ocp import positive_work

try:
    from . import _bat
except ImportError:  # run as a script
    import _bat

THESIS = "5.11 exp 2, table 5.10, fig 5.49"
BEATS, SAMPLES_PER_BEAT = 5, 200
RTOL, ATOL = 1e-10, 1e-12


def build(left_first: bool = True) -> ph.Model:
    """The bat with the thesis's hand-made profiles, the left wing tucking first (or the right)."""
    return _bat.build("bat_rotate", _bat.hand_drives(left_first))


def run(left_first: bool, beats: int):
    res = ph.simulate(build(left_first), beats * _bat.PERIOD, _bat.PERIOD / SAMPLES_PER_BEAT,
                      rtol=RTOL, atol=ATOL)
    yaw = np.unwrap(res.rpy("body")[:, 2])
    ends = yaw[::SAMPLES_PER_BEAT]
    per_beat = np.diff(ends)
    return res, yaw, per_beat


def hand_profile_metrics(beats: int = 1) -> dict:
    """Yaw per wingbeat (deg) and positive work per wingbeat (J) of the hand-made profiles
    (left wing first), for comparison with the optimum (bat_turn)."""
    res, _, per_beat = run(True, beats)
    return {"yaw_per_beat_deg": float(np.degrees(per_beat.mean())),
            "positive_work_per_beat_J": positive_work(res) / beats, "result": res}


def headline(m: dict) -> str:
    return (f"hand-made tucks: {m['yaw_per_beat_deg']:.2f} deg of yaw per wingbeat for "
            f"{m['positive_work_per_beat_J'] * 1e3:.1f} mJ of positive work; the right wing first turns "
            f"{m['yaw_per_beat_deg_right_first']:.2f} deg (mirror to {m['mirror_mismatch_deg']:.0e} deg)")


def main(argv=None) -> dict:
    args = report.parse_args("bat_rotate", argv, __doc__)
    viz.use_backend(not args.no_show)
    beats = 2 if args.quick else BEATS
    with report.Timer() as timer:
        left, yaw_l, beat_l = run(True, beats)
        right, yaw_r, beat_r = run(False, beats)
    peak = float(np.max(left.kinetic()))
    pos = left.position("body")
    metrics = {
        "yaw_per_beat_deg": float(np.degrees(beat_l.mean())),
        "yaw_per_beat_deg_right_first": float(np.degrees(beat_r.mean())),
        "yaw_per_beat_spread_deg": float(np.degrees(np.ptp(beat_l))),
        "turn_reverses": bool(np.sign(beat_l.mean()) == -np.sign(beat_r.mean()) and abs(beat_l.mean()) > 0),
        "mirror_mismatch_deg": float(np.degrees(np.max(np.abs(yaw_l + yaw_r)))),
        "yaw_swing_within_beat_deg": float(np.degrees(np.ptp(yaw_l[:SAMPLES_PER_BEAT + 1]))),
        "positive_work_per_beat_J": positive_work(left) / beats,
        "net_work_per_beat_J": float(left.work()[-1]) / beats,
        "body_rate_at_beat_ends_max": float(np.max(np.abs(left.twist("body")[::SAMPLES_PER_BEAT]))),
        "body_xy_range_mm": float(1e3 * np.max(np.ptp(pos[:, :2], axis=0))),
        "energy_balance_max_rel": float(np.max(np.abs(left.energy_balance())) / peak),
        "peak_kinetic_energy_J": peak,
        "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics, {"bat": _bat.describe(), "beats": beats},
                         {"rtol": RTOL, "atol": ATOL, "dt": _bat.PERIOD / SAMPLES_PER_BEAT,
                          "method": left.meta.get("method")})
    t = left.t
    q = {j: left.q(j) for j in left.joints}
    viz.save(viz.time_plots(t, [
        ("shoulder [deg]", {"flap L": np.degrees(q["shoulder_L"][:, 0]),
                            "sweep L": np.degrees(q["shoulder_L"][:, 1]),
                            "sweep R": np.degrees(q["shoulder_R"][:, 1])}),
        ("tuck [deg]", {f"{j} {s}": np.degrees(q[f"{j}_{s}"]) for j in ("elbow", "wrist") for s in "LR"}),
        ("body yaw [deg]", {"left wing first": np.degrees(yaw_l), "right wing first": np.degrees(yaw_r)}),
    ], "Bat turning by hand-made tuck profiles (thesis fig. 5.49a)"), args.out / "yaw.png")
    report.save_motion(args, left)
    return report.finish(metrics)


if __name__ == "__main__":
    main()
