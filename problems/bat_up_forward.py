"""Bat up and forward: the robotic bat flaps and sweeps its shoulders in a circle at several body pitches; does it climb? (thesis 5.11, experiment 1, table 5.9).

Objective: the thesis's first bat experiment, after Colorado et al. (2012): the body pitched
nose up by alpha, the shoulders flap (x) and sweep (z) at 2.5 Hz (16 rad/s) a quarter period
apart so that the wing tips draw circles, elbows and wrists held; the bat, in no air, is to
move forward and up by inertia alone. The thesis finds it moves forward at every pitch from
5.5 to 20 deg and climbs from alpha ~ 8.35 deg (Colorado et al. measured 5.5 deg). Measure
the climb per wingbeat against the pitch and the threshold pitch, with the thesis's spherical
inertias and with proper plate and cylinder inertias, and explain what sets them.

Setup (table 5.9 in SI units; choices where the thesis is silent):
- bodies as ``problems/_bat.py``: body a cylinder along x, 0.125 kg, 60 mm long, 20 mm radius
  (the table's cm read as mm, see _bat.py); per wing three plate sections with their frames
  at their proximal joints: shoulder section 10 g, 3 x 3 cm, on
  ``Universal((0, +-0.02, 0), ("x", "z"))`` at the body surface; elbow section 18 g,
  6 x 4 cm, and wrist section 20 g, 6 x 4 cm, on revolutes about z at the tips, held (zero
  rate);
- planform (table 5.9, its signs read as in _bat.py): humerus swept back 30 deg, forearm
  45 deg forward of it, hand 90 deg back of the forearm;
- inertias: "correct": plates (``inertia.plate``) and a cylinder; "thesis": every body a solid
  sphere about its centre of mass, ``Ix = Iy = Iz = 2/5 m r^2``, r the body's radius for the
  body (the thesis's ``I_body``, appendix A.4) and half the span for a section (the radius is
  chosen; the thesis gives none);
- wing motion: flap angle ``A sin(wt)``, sweep angle
  ``A cos(wt)`` about its mean, A = 0.6 rad (34 deg, chosen), w = 2 pi 2.5 Hz, mirrored on the
  right wing; the sweep's mean is the table's planform, so the wing starts swept back by A.
  Started abruptly, as the thesis's wave generators do: the flap starts at full rate A w
  while the body is at rest. Control: the same with both amplitudes ramped in over the
  first wingbeat (a smooth start, zero initial momentum);
- test bed: ry (pitch) held at the start pitch, the other five free (thesis: "constrain
  only the movement around Y"); gravity compensated as the thesis's experiment 1 does: one
  world-vertical force of the whole weight at the body's centre of mass
  (``compensate_gravity(lumped=True)``), gravity acting on every section;
- pitches 5.5 to 20 deg (10 values; 2 with --quick), 4 wingbeats each (2 with --quick),
  rtol 1e-10, atol 1e-12.

Notes: nothing but the stand's pitch torque acts on the bat besides gravity and its lumped
compensation, whose forces cancel: the total linear momentum is conserved, so the centre of
mass moves at the constant velocity it got at the start, and the body, whose attitude is held
(roll and yaw stay zero by symmetry), sits at a periodic offset from it. The climb per
wingbeat is that velocity's world z times the period, and it depends on the masses and the
joint rates at t = 0 only: the inertias cannot change it (``climb_thesis_vs_correct_max_m``,
round-off). The abrupt flap start gives the centre of mass a velocity along the body's z
(the sections lie in the body's x-y plane and the flap turns them about x), tilted
backward by the nose-up pitch, so the bat climbs at every pitch and drifts backward by
``sin(alpha)``; with a smooth start it neither climbs nor moves forward (``smooth_*``).
The threshold pitch is the zero of ``v_z cos(alpha) + v_x sin(alpha)`` of the start velocity
``(v_x, v_z)`` in the body frame, and so a fingerprint of the start phase of the
circle: ``threshold_vs_start_phase`` gives it for other phases, and ``phase_for_8_35_deg``
the one start phase at which the thesis's 8.35 deg would come out. None of it is Colorado
et al.'s aerodynamic/inertial thrust, which needs air or a wing that is not a rigid
planform. The 22 runs are independent points of :func:`phocp.sweep`
(``results/bat_up_forward/map/``), run in parallel (``--workers``, ``--scheduler ADDRESS``).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.optimize import brentq

import phocp as ph
from phocp import inertia, lie, profiles
from phocp.outputs import report, viz

try:
    from . import _bat
except ImportError:  # run as a script
    import _bat

THESIS = "5.11 exp 1, table 5.9, fig 5.46-5.47"
G0 = 9.80665
FREQUENCY = _bat.FREQUENCY                  # 2.5 Hz, thesis 16 rad/s
PERIOD = 1.0 / FREQUENCY
BODY = _bat.BODY
SECTIONS = _bat.SECTIONS
PLANFORM_DEG = {"shoulder": 30.0, "elbow": -45.0, "wrist": 90.0}   # left wing, about +z
AMP = 0.6                                   # rad, flap and sweep
FREE = ("rx", "rz", "x", "y", "z")
PITCHES_DEG = tuple(np.round(np.linspace(5.5, 20.0, 10), 3))
PITCHES_QUICK_DEG = (5.5, 20.0)
BEATS, BEATS_QUICK, SAMPLES_PER_BEAT = 4, 2, 100
RTOL, ATOL = 1e-10, 1e-12
SIDES = (("L", 1.0), ("R", -1.0))
THESIS_THRESHOLD_DEG = 8.35
COLORADO_THRESHOLD_DEG = 5.5


def section_inertia(mass: float, span: float, chord: float, s: float, kind: str) -> np.ndarray:
    """A section's inertia in its frame at the proximal joint (centre of mass half a span out)."""
    G = inertia.plate(mass, span, chord, span_axis="y") if kind == "correct" else \
        inertia.sphere(mass, span / 2)
    return inertia.shift(G, (0.0, -s * span / 2, 0.0))


def body_inertia(kind: str) -> np.ndarray:
    if kind == "correct":
        return inertia.cylinder(BODY["mass"], BODY["radius"], BODY["length"], axis="x")
    return inertia.sphere(BODY["mass"], BODY["radius"])


def angle(amplitude: float, phase: float, smooth: bool) -> profiles.Profile:
    """``amplitude sin(wt + phase)`` (minus its start value: joint coordinates start at 0),
    its amplitude ramped in over the first wingbeat if ``smooth``."""
    w = 2 * np.pi * FREQUENCY
    ramp = profiles.smooth_step(0.0, PERIOD) if smooth else (lambda t: 1.0)
    a0 = 0.0 if smooth else amplitude * np.sin(phase)
    return profiles.Profile(lambda t: amplitude * ramp(t) * ca.sin(w * t + phase) - a0, "angle",
                            f"{'ramped ' if smooth else ''}sine({amplitude}, {FREQUENCY} Hz, {phase:.3f})")


def start_rotation(s: float, phase: float, smooth: bool = False) -> np.ndarray:
    """The shoulder's rotation at t = 0: ``Rx(flap(0)) Rz(sweep(0))`` (the universal joint's
    product of exponentials), flap ``A sin(phase)``, sweep ``A cos(phase)``, mirrored."""
    if smooth:
        return np.eye(3)
    return lie.rot_x(s * AMP * np.sin(phase)) @ lie.rot_z(s * AMP * np.cos(phase))


def build(pitch_deg: float = 20.0, kind: str = "correct", smooth: bool = False,
          phase: float = 0.0) -> ph.Model:
    """The bat pitched nose up by ``pitch_deg``; ``kind`` "correct" or "thesis" inertias;
    flap ``A sin(wt + phase)``, sweep ``A cos(wt + phase)`` about the planform; ``smooth``
    ramps both in over the first wingbeat."""
    m = ph.Model(f"bat_up_forward_{kind}", gravity=G0)
    m.parent("body", inertia=body_inertia(kind), pose=ph.pose(rpy=(0.0, -np.radians(pitch_deg), 0.0)))
    for side, s in SIDES:
        parent, point = "body", (0.0, s * BODY["radius"], 0.0)
        for k, (sec, mass, span, chord) in enumerate(SECTIONS):
            R = lie.rot_z(s * np.radians(PLANFORM_DEG[sec]))
            if k == 0:
                # the start values of the flap and the sweep go into the start pose
                R = start_rotation(s, phase, smooth) @ R
                joint = ph.Universal(point, ("x", "z"))
                drive = ph.Velocity([angle(s * AMP, phase, smooth), angle(s * AMP, phase + np.pi / 2, smooth)])
            else:
                joint = ph.Revolute((0, 0, 1), point)
                drive = ph.Velocity(profiles.constant(0.0))
            m.child(f"{sec}_{side}", parent=parent, joint=joint,
                    inertia=section_inertia(mass, span, chord, s, kind),
                    pose=lie.homogeneous(R, point), drive=drive)
            parent, point = f"{sec}_{side}", (0.0, s * span, 0.0)
    m.testbed(free=FREE)
    m.compensate_gravity(lumped=True)
    return m


def run(pitch_deg: float, kind: str, beats: int, smooth: bool = False) -> tuple[dict, ph.Result]:
    res = ph.simulate(build(pitch_deg, kind, smooth), beats * PERIOD, PERIOD / SAMPLES_PER_BEAT,
                      rtol=RTOL, atol=ATOL)
    pos = res.position("body")[::SAMPLES_PER_BEAT]
    n = np.arange(len(pos))
    first = 1 if smooth else 0               # after the ramp
    climb = np.polyfit(n[first:], pos[first:, 2], 1)[0]
    forward = np.polyfit(n[first:], pos[first:, 0], 1)[0]
    rpy = res.rpy("body")
    out = {"pitch_deg": float(pitch_deg), "climb_per_beat_m": float(climb),
           "forward_per_beat_m": float(forward),
           "roll_yaw_max_rad": float(np.abs(rpy[:, [0, 2]]).max()),
           "energy_balance_max_rel": float(np.max(np.abs(res.energy_balance())) / np.max(res.kinetic())),
           "wall_time_s": res.meta["wall_time_s"]}
    return out, res


def start_velocity_body(phase: float = 0.0) -> np.ndarray:
    """Body-frame centre-of-mass velocity at t = 0 of the circle started at ``phase``, the body
    at rest, from the masses and the joint rates alone: ``sum m_i (w_i x (c_i - r_sh)) / M``,
    ``w_i`` the shoulder's angular velocity (flap rate about x, sweep rate about z)."""
    w = 2 * np.pi * FREQUENCY
    M, P = BODY["mass"], np.zeros(3)
    for side, s in SIDES:
        shoulder = np.array([0.0, s * BODY["radius"], 0.0])
        R0 = start_rotation(s, phase)
        flap_rate, sweep_rate = s * AMP * w * np.cos(phase), -s * AMP * w * np.sin(phase)
        # the universal joint's coordinates start at 0 at the start pose: at t = 0 its sweep
        # axis is the body's z
        omega = np.array([flap_rate, 0.0, sweep_rate])
        H, point = np.eye(4), shoulder
        for k, (sec, mass, span, chord) in enumerate(SECTIONS):
            R = lie.rot_z(s * np.radians(PLANFORM_DEG[sec]))
            H = H @ lie.homogeneous(R0 @ R if k == 0 else R, point)
            c = (H @ np.array([0.0, s * span / 2, 0.0, 1.0]))[:3]
            P += mass * np.cross(omega, c - shoulder)
            M += mass
            point = np.array([0.0, s * span, 0.0])
    return P / M


def threshold_for_phase(phase: float) -> float:
    """The pitch (deg) at which the climb changes sign for a circle started at ``phase``
    (flap ``A sin(wt + phase)``, sweep ``A cos(wt + phase)``): from the start velocity."""
    v = start_velocity_body(phase)
    # world z of a body-frame vector with the nose up by alpha: v_z cos(a) + v_x sin(a),
    # zero at tan(a) = -v_z / v_x; the root in (-90, 90] deg
    a = 90.0 if abs(v[0]) < 1e-15 * np.linalg.norm(v) else float(np.degrees(np.arctan(-v[2] / v[0])))
    return 90.0 if np.isclose(a, -90.0) else a


def threshold(pitches, climbs) -> float | None:
    """First pitch where the climb per wingbeat changes sign (linear interpolation)."""
    p, c = np.asarray(pitches, float), np.asarray(climbs, float)
    for i in range(len(p) - 1):
        if c[i] == 0.0:
            return float(p[i])
        if c[i] * c[i + 1] < 0:
            return float(p[i] - c[i] * (p[i + 1] - p[i]) / (c[i + 1] - c[i]))
    return None


def headline(m: dict) -> str:
    thr = m["threshold_pitch_deg_correct_inertia"]
    return (f"climb per wingbeat {m['climb_per_beat_min_m'] * 1e3:.2f}..{m['climb_per_beat_max_m'] * 1e3:.2f} mm "
            f"over 5.5-20 deg pitch, {'no threshold (climbs at every pitch)' if thr is None else f'threshold {thr:.2f} deg'}"
            f"; thesis vs correct inertias agree to {m['climb_thesis_vs_correct_max_m']:.0e} m (linear momentum "
            f"is set by the abrupt start: smooth start climbs {m['smooth_climb_per_beat_max_abs_m']:.0e} m); "
            f"the thesis's 8.35 deg needs start phase {m['phase_for_8_35_deg_deg']:.0f} deg")


def summarise(args, rows: dict, smooth_rows: list, beats: int, done: bool, wall_time_s: float | None = None) -> dict:
    pitches = [r["pitch_deg"] for r in rows["correct"]]
    climbs = {k: [r["climb_per_beat_m"] for r in v] for k, v in rows.items()}
    n = min(len(v) for v in climbs.values())
    v0 = start_velocity_body(0.0)
    phases = np.radians(np.arange(0, 360, 15))
    # the phase at which the threshold would be the thesis's 8.35 deg (climbing above it)
    ph_grid = np.radians(np.linspace(0, 180, 181))   # phase + 180 deg: the same threshold
    gap = np.array([threshold_for_phase(p) for p in ph_grid]) - THESIS_THRESHOLD_DEG
    i = int(np.argmin(np.abs(gap)))
    lo, hi = ph_grid[max(i - 1, 0)], ph_grid[min(i + 1, 180)]
    phase_835 = brentq(lambda p: threshold_for_phase(p) - THESIS_THRESHOLD_DEG, lo, hi) \
        if (threshold_for_phase(lo) - THESIS_THRESHOLD_DEG) * (threshold_for_phase(hi) - THESIS_THRESHOLD_DEG) < 0 \
        else ph_grid[i]
    all_rows = [r for v in rows.values() for r in v] + smooth_rows
    metrics = {
        "complete": done,
        "pitches_deg": pitches,
        "climb_per_beat_correct_m": climbs["correct"], "climb_per_beat_thesis_m": climbs["thesis"],
        "forward_per_beat_correct_m": [r["forward_per_beat_m"] for r in rows["correct"]],
        "threshold_pitch_deg_correct_inertia": threshold(pitches[:n], climbs["correct"][:n]),
        "threshold_pitch_deg_thesis_inertia": threshold(pitches[:n], climbs["thesis"][:n]),
        "threshold_pitch_deg_thesis": THESIS_THRESHOLD_DEG, "threshold_pitch_deg_colorado": COLORADO_THRESHOLD_DEG,
        "threshold_from_start_velocity_deg": threshold_for_phase(0.0),
        "climbs_at_every_pitch": bool(n > 0 and all(c > 0 for c in climbs["correct"][:n])),
        "moves_forward_at_every_pitch": bool(n > 0 and all(r["forward_per_beat_m"] > 0 for r in rows["correct"][:n])),
        "climb_per_beat_min_m": float(min(climbs["correct"][:n])) if n else None,
        "climb_per_beat_max_m": float(max(climbs["correct"][:n])) if n else None,
        "climb_thesis_vs_correct_max_m": float(np.max(np.abs(np.subtract(climbs["correct"][:n],
                                                                        climbs["thesis"][:n])))) if n else None,
        "start_com_velocity_body_m_s": v0.tolist(),
        "threshold_vs_start_phase": {f"{np.degrees(p):.0f}": threshold_for_phase(p) for p in phases},
        "phase_for_8_35_deg_deg": float(np.degrees(phase_835)),
        "smooth_climb_per_beat_max_abs_m": float(max(abs(r["climb_per_beat_m"]) for r in smooth_rows)) if smooth_rows else None,
        "smooth_forward_per_beat_max_abs_m": float(max(abs(r["forward_per_beat_m"]) for r in smooth_rows)) if smooth_rows else None,
        "roll_yaw_max_rad": float(max(r["roll_yaw_max_rad"] for r in all_rows)) if all_rows else None,
        "energy_balance_max_rel": float(max(r["energy_balance_max_rel"] for r in all_rows)) if all_rows else None,
        "runs": {**rows, "smooth": smooth_rows},
        "wall_time_s": wall_time_s,
    }
    report.write_summary(args, metrics, {
        "body": f"{BODY}, cylinder along x (thesis inertia: sphere 2/5 m r^2)",
        "sections": [{"name": n_, "mass": m_, "span": s_, "chord": c_} for n_, m_, s_, c_ in SECTIONS],
        "planform_deg_left": PLANFORM_DEG, "thesis_section_inertia": "sphere 2/5 m (span/2)^2 about the centre of mass",
        "flap": f"{AMP} sin(2 pi {FREQUENCY} t) rad", "sweep": f"{AMP} cos(2 pi {FREQUENCY} t) rad about the planform",
        "start": "abrupt (wave generator); control: amplitudes ramped over one wingbeat",
        "testbed_free": list(FREE), "gravity": "lumped on the parent (thesis 5.11 exp 1)", "g": G0},
        {"beats": beats, "samples_per_beat": SAMPLES_PER_BEAT, "rtol": RTOL, "atol": ATOL})
    return metrics


def point(pitch_deg: float, kind: str, beats: int, smooth: bool) -> dict:
    """One run of the map: the figures of :func:`run` (without the pitch, the map's axis)."""
    out, _ = run(pitch_deg, kind, beats, smooth)
    del out["pitch_deg"]
    return out


def _grid(pitches, beats: int) -> list[dict]:
    """Both inertias at every pitch, and the smooth start at the first and last."""
    return ([{"pitch_deg": float(p), "kind": k, "beats": beats, "smooth": False}
             for p in pitches for k in ("correct", "thesis")] +
            [{"pitch_deg": float(p), "kind": "correct", "beats": beats + 1, "smooth": True}
             for p in (pitches[0], pitches[-1])])


def _rows(table) -> tuple[dict, list]:
    """The finished runs as ``summarise`` takes them: by inertia, and the smooth starts."""
    keys = ("climb_per_beat_m", "forward_per_beat_m", "roll_yaw_max_rad", "energy_balance_max_rel", "wall_time_s")
    rows, smooth = {"correct": [], "thesis": []}, []
    for r in table.rows:
        if r["status"] == "done":
            run_ = {"pitch_deg": r["pitch_deg"], **{k: r[k] for k in keys}}
            (smooth if r["smooth"] else rows[r["kind"]]).append(run_)
    return rows, smooth


def main(argv=None) -> dict:
    args = report.parse_args("bat_up_forward", argv, __doc__, sweeps=True)
    viz.use_backend(not args.no_show)
    pitches = PITCHES_QUICK_DEG if args.quick else PITCHES_DEG
    beats = BEATS_QUICK if args.quick else BEATS
    grid = _grid(pitches, beats)
    with report.Timer() as timer:
        try:
            table = ph.sweep(point, grid, out=args.out / "map", scheduler=args.scheduler, workers=args.workers)
        except KeyboardInterrupt:
            # keep what was computed (issue 7), then stop
            summarise(args, *_rows(ph.sweep_table(grid, args.out / "map")), beats, done=False)
            raise
        rows, smooth_rows = _rows(table)
        if len(rows["correct"]) + len(rows["thesis"]) + len(smooth_rows) < len(grid):
            summarise(args, rows, smooth_rows, beats, done=False)
            raise RuntimeError("bat_up_forward: " + "; ".join(
                f"{r['kind']} at {r['pitch_deg']} deg: {r['error']}" for r in table.rows if r["status"] != "done"))
        _, last = run(pitches[-1], "correct", beats)   # the motion shown: the last pitch (20 ms)
    metrics = summarise(args, rows, smooth_rows, beats, done=True, wall_time_s=timer.s)
    report.save_motion(args, last)
    fig = viz.overlay([("climb per wingbeat [mm]", {
        "correct inertias": (np.array(metrics["pitches_deg"]), 1e3 * np.array(metrics["climb_per_beat_correct_m"])),
        "thesis's spherical inertias": (np.array(metrics["pitches_deg"]), 1e3 * np.array(metrics["climb_per_beat_thesis_m"])),
        "forward per wingbeat, correct [mm]": (np.array(metrics["pitches_deg"]),
                                              1e3 * np.array(metrics["forward_per_beat_correct_m"]))})],
        "Bat up and forward: climb per wingbeat against body pitch (thesis fig. 5.46)")
    fig.axes[0].set_xlabel("body pitch, nose up [deg]")
    fig.axes[0].axhline(0.0, color="k", lw=0.5)
    for x, lab in ((THESIS_THRESHOLD_DEG, "thesis 8.35"), (COLORADO_THRESHOLD_DEG, "Colorado 5.5")):
        fig.axes[0].axvline(x, ls=":", color="gray")
        fig.axes[0].text(x, 0, lab, rotation=90, va="bottom", fontsize=7)
    viz.save(fig, args.out / "climb_vs_pitch.png")
    t = last.t
    viz.save(viz.time_plots(t, [
        ("body z [mm]", {"z": 1e3 * last.position("body")[:, 2]}),
        ("body x [mm]", {"x": 1e3 * last.position("body")[:, 0]}),
        ("shoulder angles [rad]", {"flap": last.q("shoulder_L")[:, 0], "sweep": last.q("shoulder_L")[:, 1]}),
        ("energy balance [J]", {"E - E0 - work": last.energy_balance()}),
    ], f"Bat up and forward at {pitches[-1]} deg pitch (thesis fig. 5.47)"), args.out / "motion.png")
    print(f"climb per wingbeat {metrics['climb_per_beat_min_m'] * 1e3:.3f}..{metrics['climb_per_beat_max_m'] * 1e3:.3f} mm; "
          f"threshold correct {metrics['threshold_pitch_deg_correct_inertia']}, thesis inertia "
          f"{metrics['threshold_pitch_deg_thesis_inertia']}; inertia difference "
          f"{metrics['climb_thesis_vs_correct_max_m']:.1e} m; smooth start {metrics['smooth_climb_per_beat_max_abs_m']:.1e} m; "
          f"energy balance {metrics['energy_balance_max_rel']:.1e}; {timer.s:.1f} s")
    viz.show()
    return metrics


if __name__ == "__main__":
    main()
