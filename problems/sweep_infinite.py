"""Sweep infinite: wings on universal joints flap and sweep, their tips draw a figure eight (thesis 5.6, table 5.4).

Objective: the thesis's first multi-DOF joint model. Each wing flaps about the body's x axis
and sweeps about its own normal at twice the flapping frequency (``wz = 2 wx``), so that its
tip draws a figure eight; with equal frequencies (``wz = wx``, a quarter period apart) it
draws a circle. Show (1) that motion, (2) how the body reacts, and (3) how far the thesis's
multi-DOF twist departs from the exact one on this motion.

Setup (table 5.4 in SI units): body 0.730 kg, radius 0.20 m, no length given, so a solid
sphere; wings 0.100 kg thin plates of span 1.00 m along y and chord 0.20 m (the thesis
gives no chord: that of the Robird wing, table 5.7) on ``Universal((0, +-0.20, 0),
axes=("x", "z"))`` joints at the body surface, wing centres at y = +-0.70 m. Joint angles
(chosen; the thesis gives none): flap ``qx = 0.5 sin(2 pi 2 t)`` rad, sweep
``qz = 0.25 sin(2 pi 4 t)`` rad (figure eight); circle variant: ``qz = 0.25 cos(2 pi 2 t)``
(the wing starts swept by 0.25 rad, so the loop is centred on the unswept wing; with these
amplitudes the "circle" is an ellipse twice as tall as it is long). The right
wing is the mirror image of the left (both angles negated). The body flies free (the
thesis does not say what its world attachment held here), gravity compensated on every
body (thesis A.2.3); 10 s, rtol 1e-10, atol 1e-12.

The body's response (the thesis shows it in fig. 5.18 without stating it in the text): no
external force acts on the robot and the body starts with the twist that makes its total
momentum zero, so the centre of mass stays put (``com_drift_max_m``) and the total angular
momentum stays zero. By symmetry the body only heaves, surges and pitches
(``body_out_of_plane_max``). Each wing's centre of mass runs round a closed path in the
body's x-z plane; on the figure eight the two lobes sweep opposite areas, so the body's
pitch oscillates and returns every wingbeat (``body_pitch_per_flap_period_rad`` ~ 0),
while on the circle the area does not cancel and the body turns over in pitch by a fixed
angle every wingbeat, by inertia alone (a geometric phase).

The thesis's multi-DOF joint (4.13-4.15, algorithm 5) takes the relative twist as
``S qdot`` with the constant ``S = [S_x, S_z]`` (unit twists at q = 0), while the exact
relative twist (parent frame) of the pose ``exp(S_x qx) exp(S_z qz) H(0)`` is ``J(q) qdot``
with ``J = [S_x, Ad(exp(S_x qx)) S_z]``. Both are evaluated along the simulated motion:
``constant_S_twist_error_max`` = max |S qdot - J qdot| / max |J qdot| (6-vector norms), and
``constant_S_pose_drift_m``: how far the left tip lands, after one flap period, from where
the product of exponentials puts it, when its pose is integrated from the constant-S twist.

Notes: phocp's twist is ``J qdot`` (see phocp/model/joints.py); the test checks it against the
time derivative of the simulated pose. Frequencies are the peaks of the spectra of the
tip and body coordinates over whole periods.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

import phocp as ph
from phocp import inertia, lie, profiles
from phocp.outputs import report, viz

THESIS = "5.6, table 5.4, fig 5.18"
G0 = 9.80665
BODY_MASS, BODY_RADIUS = 0.730, 0.20
WING_MASS, WING_SPAN, WING_CHORD = 0.100, 1.00, 0.20
FLAP_AMP, SWEEP_AMP = 0.5, 0.25          # rad
FLAP_FREQ = 2.0                          # Hz; the sweep runs at 2x (eight) or 1x (circle)
T_FINAL, T_QUICK, DT = 10.0, 1.0, 0.0025
RTOL, ATOL = 1e-10, 1e-12
MIRROR = np.diag([1.0, -1.0, 1.0, 1.0])


def angles(path: str = "eight") -> list[tuple[float, float, float]]:
    """(amplitude rad, frequency Hz, phase rad) of the left wing's absolute flap and sweep
    angles, ``A sin(2 pi f t + phase)``: "eight" (wz = 2 wx) or "circle" (wz = wx)."""
    flap = (FLAP_AMP, FLAP_FREQ, 0.0)
    if path == "eight":
        return [flap, (SWEEP_AMP, 2 * FLAP_FREQ, 0.0)]
    if path == "circle":
        return [flap, (SWEEP_AMP, FLAP_FREQ, np.pi / 2)]
    raise ValueError(f"path must be 'eight' or 'circle', got {path!r}")


def angle_values(path: str, t) -> np.ndarray:
    """(N, 2) absolute (flap, sweep) of the left wing at numeric times, and their rates."""
    t = np.atleast_1d(np.asarray(t, float))
    q = np.stack([A * np.sin(2 * np.pi * f * t + p) for A, f, p in angles(path)], axis=1)
    qd = np.stack([A * 2 * np.pi * f * np.cos(2 * np.pi * f * t + p) for A, f, p in angles(path)], axis=1)
    return q, qd


def sweep0(path: str) -> float:
    """The sweep angle at t = 0 (the angle profile starts the joint there)."""
    return float(angle_values(path, 0.0)[0][0, 1])


def joint_point(side: str) -> np.ndarray:
    return np.array([0.0, BODY_RADIUS if side == "L" else -BODY_RADIUS, 0.0])


def wing_pose0(path: str, side: str, swept: bool = True) -> np.ndarray:
    """``H_p_c`` at t = 0: the wing centred at y = +-(radius + span / 2), swept by its start
    angle about the joint (``swept=False``: at joint angle 0, the pose the model is given)."""
    s = 1.0 if side == "L" else -1.0
    sweep = lie.homogeneous(lie.rot_z(s * sweep0(path) if swept else 0.0), np.zeros(3))
    return lie.homogeneous(np.eye(3), joint_point(side)) @ sweep \
        @ lie.homogeneous(np.eye(3), (0, s * WING_SPAN / 2, 0))


def zero_momentum_twist(path: str) -> np.ndarray:
    """The body's start twist that makes the robot's total momentum zero, the wings moving
    at their start rates: ``(G_b + sum A.T G A) T_b = -sum A.T G A S qdot(0)``,
    ``A = Ad(H_p_c(0)^-1)`` (as if it had been flapping for ever: no drift of the centre of
    mass from starting the wings abruptly)."""
    G_w = inertia.plate(WING_MASS, span=WING_SPAN, chord=WING_CHORD, span_axis="y")
    M, b = inertia.sphere(BODY_MASS, BODY_RADIUS).copy(), np.zeros(6)
    qd0 = angle_values(path, 0.0)[1][0]
    for side, s in (("L", 1.0), ("R", -1.0)):
        A = lie.Ad(lie.H_inv(wing_pose0(path, side)))
        M += A.T @ G_w @ A
        b += A.T @ G_w @ A @ (unit_twists(side) @ (s * qd0))
    return -np.linalg.solve(M, b)


def build(path: str = "eight", free=ph.TESTBED_DOFS) -> ph.Model:
    """The body and two mirrored wings on universal joints; ``path`` "eight" or "circle".
    The body starts with the twist that makes the total momentum zero."""
    m = ph.Model(f"sweep_infinite_{path}", gravity=G0)
    m.parent("body", inertia=inertia.sphere(BODY_MASS, BODY_RADIUS),
             twist=zero_momentum_twist(path) if len(free) == 6 else None)
    for side, s in (("L", 1.0), ("R", -1.0)):
        r = joint_point(side)
        H0 = wing_pose0(path, side, swept=False)   # the profiles start the joint at its angles
        drive = ph.Velocity([profiles.sine(s * A, f, p, quantity="angle") for A, f, p in angles(path)])
        m.child(f"wing_{side}", parent="body", joint=ph.Universal(tuple(r), axes=("x", "z")),
                inertia=inertia.plate(WING_MASS, span=WING_SPAN, chord=WING_CHORD, span_axis="y"),
                pose=H0, drive=drive)
    m.testbed(free=free)
    m.compensate_gravity()
    return m


# -- the thesis's constant-S twist against the exact one --------------------------------------

def unit_twists(side: str = "L") -> np.ndarray:
    """The constant 6 x 2 ``S = [S_x, S_z]`` of the universal joint at q = 0 (parent frame)."""
    r = joint_point(side)
    return np.stack([np.concatenate([e, np.cross(r, e)]) for e in np.eye(3)[[0, 2]]], axis=1)


def exact_jacobian(S: np.ndarray, q) -> np.ndarray:
    """``J(q) = [S_x, Ad(exp(S_x qx)) S_z]``: the relative twist (parent frame) is ``J qdot``."""
    return np.stack([S[:, 0], lie.Ad(lie.exp_twist(S[:, 0], q[0])) @ S[:, 1]], axis=1)


def twist_comparison(res: ph.Result, side: str = "L") -> dict:
    """Along the simulated joint motion: the thesis's ``S qdot``, the exact ``J qdot``, and
    phocp's relative twist recovered from the recorded body and wing twists,
    ``Ad(H_p_c) T_c - T_p``."""
    S = unit_twists(side)
    q, qd = res.q(f"wing_{side}"), res.qdot(f"wing_{side}")
    const = qd @ S.T
    exact = np.array([exact_jacobian(S, qk) @ vk for qk, vk in zip(q, qd)])
    Hp, Hc = res.pose("body"), res.pose(f"wing_{side}")
    Tp, Tc = res.twist("body"), res.twist(f"wing_{side}")
    phocp_rel = np.array([lie.Ad(lie.H_inv(a) @ b) @ tc - tp for a, b, tc, tp in zip(Hp, Hc, Tc, Tp)])
    scale = np.max(np.linalg.norm(exact, axis=1))
    return {"constant_S": const, "exact": exact, "phocp": phocp_rel,
            "error_rel": float(np.max(np.linalg.norm(const - exact, axis=1)) / scale),
            "angular_error_rel": float(np.max(np.linalg.norm(const[:, :3] - exact[:, :3], axis=1))
                                       / np.max(np.linalg.norm(exact[:, :3], axis=1))),
            "phocp_vs_exact_rel": float(np.max(np.linalg.norm(phocp_rel - exact, axis=1)) / scale)}


def constant_S_pose_drift(path: str = "eight", periods: float = 1.0) -> float:
    """Integrate ``dH/dt = hat(S qdot) H`` (the constant-S twist taken as the pose's rate,
    parent frame) over ``periods`` flap periods and return the distance of the tip from
    where the product of exponentials puts it."""
    S = unit_twists("L")
    H0 = wing_pose0(path, "L")
    T = periods / FLAP_FREQ

    def rhs(t, y):
        return (lie.hat(S @ angle_values(path, t)[1][0]) @ y.reshape(4, 4)).reshape(-1)

    sol = solve_ivp(rhs, (0, T), H0.reshape(-1), rtol=1e-11, atol=1e-13, method="DOP853")
    H_const = sol.y[:, -1].reshape(4, 4)
    dq = angle_values(path, T)[0][0] - angle_values(path, 0.0)[0][0]
    H_exact = lie.exp_twist(S[:, 0], dq[0]) @ lie.exp_twist(S[:, 1], dq[1]) @ H0
    tip = np.array([0, WING_SPAN / 2, 0, 1.0])
    return float(np.linalg.norm((H_const @ tip - H_exact @ tip)[:3]))


# -- measurements -----------------------------------------------------------------------------

def tip_in_body(res: ph.Result, side: str = "L") -> np.ndarray:
    """(N, 3) the wing tip (outer end of the span line) in the body frame."""
    s = 1.0 if side == "L" else -1.0
    H = np.einsum("nij,njk->nik", np.linalg.inv(res.pose("body")), res.pose(f"wing_{side}"))
    return (H @ np.array([0, s * WING_SPAN / 2, 0, 1.0]))[:, :3]


def dominant_frequency(t, y) -> float:
    """The peak of the amplitude spectrum of y (mean removed), in Hz; t uniform, and the
    span of t should hold whole periods of the motion."""
    y = np.asarray(y, float)[:-1] - np.mean(y[:-1])
    f = np.fft.rfftfreq(len(y), t[1] - t[0])
    return float(f[np.argmax(np.abs(np.fft.rfft(y)))])


def centre_of_mass(res: ph.Result, model: ph.Model) -> np.ndarray:
    """(N, 3) world centre of mass of the whole tree."""
    return res.centre_of_mass(model)


def body_pitch(res: ph.Result) -> np.ndarray:
    """(N,) the body's rotation about its y axis, unwrapped (the motion is a pure pitch by
    symmetry; ``body_out_of_plane_max`` checks it)."""
    R = res.pose("body")[:, :3, :3]
    return np.unwrap(np.arctan2(R[:, 0, 2], R[:, 0, 0]))


def body_response(res: ph.Result, model: ph.Model) -> dict:
    x, y, z = res.position("body").T
    R = res.pose("body")[:, :3, :3]
    pitch = body_pitch(res)
    com = centre_of_mass(res, model)
    periods = round(res.t[-1] * FLAP_FREQ)
    k = int(round(periods / FLAP_FREQ / (res.t[1] - res.t[0])))
    return {"body_z_frequency_hz": dominant_frequency(res.t, z),
            "body_x_range_m": float(np.ptp(x)), "body_z_range_m": float(np.ptp(z)),
            "body_pitch_range_rad": float(np.ptp(pitch)),
            "body_pitch_per_flap_period_rad": float((pitch[k] - pitch[0]) / periods),
            "body_out_of_plane_max": float(max(np.abs(y).max(), np.abs(R[:, 1, [0, 2]]).max(),
                                               np.abs(R[:, [0, 2], 1]).max())),
            "com_drift_max_m": float(np.max(np.linalg.norm(com - com[0], axis=1)))}


def run(path: str, t_final: float):
    model = build(path)
    res = ph.simulate(model, t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    tip = tip_in_body(res, "L")
    tw = twist_comparison(res, "L")
    HL, HR = res.pose("wing_L"), res.pose("wing_R")
    out = {
        "energy_balance_max_rel": float(np.max(np.abs(res.energy_balance())) / np.max(res.kinetic())),
        "tip_x_frequency_hz": dominant_frequency(res.t, tip[:, 0]),
        "tip_z_frequency_hz": dominant_frequency(res.t, tip[:, 2]),
        "tip_x_range_m": float(np.ptp(tip[:, 0])), "tip_z_range_m": float(np.ptp(tip[:, 2])),
        "constant_S_twist_error_max": tw["error_rel"],
        "constant_S_angular_error_max": tw["angular_error_rel"],
        "phocp_twist_vs_exact_max_rel": tw["phocp_vs_exact_rel"],
        "sides_max_diff": float(np.max(np.abs(MIRROR @ HL @ MIRROR - HR))),
        **body_response(res, model),
        "wall_time_s": res.meta["wall_time_s"],
    }
    return out, res, tw, tip


def headline(m: dict) -> str:
    return (f"tip runs fore and aft at {m['tip_x_over_z_frequency']:.0f}x the flap frequency (a figure "
            f"eight); the thesis's constant-S twist is off by {m['constant_S_twist_error_max']:.0%} "
            f"of the exact one ({m['constant_S_pose_drift_m'] * 1e3:.0f} mm of tip drift a wingbeat); "
            f"body pitch per wingbeat: eight {m['body_pitch_per_flap_period_eight_rad']:.0e} rad, "
            f"circle {m['body_pitch_per_flap_period_circle_rad']:.2f} rad; energy balance "
            f"{m['energy_balance_max_rel']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("sweep_infinite", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    runs = {}
    with report.Timer() as timer:
        for path in ("eight", "circle"):
            runs[path] = run(path, t_final)
        drift = constant_S_pose_drift("eight")
    eight, circle = runs["eight"][0], runs["circle"][0]
    metrics = {
        "energy_balance_max_rel": max(eight["energy_balance_max_rel"], circle["energy_balance_max_rel"]),
        "constant_S_twist_error_max": eight["constant_S_twist_error_max"],
        "constant_S_pose_drift_m": drift,
        "tip_x_over_z_frequency": eight["tip_x_frequency_hz"] / eight["tip_z_frequency_hz"],
        "body_pitch_per_flap_period_eight_rad": eight["body_pitch_per_flap_period_rad"],
        "body_pitch_per_flap_period_circle_rad": circle["body_pitch_per_flap_period_rad"],
        "eight": eight, "circle": circle,
        "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics, {
        "body": f"sphere {BODY_MASS} kg r {BODY_RADIUS} m (table 5.4 gives no length)",
        "wings": f"plates {WING_MASS} kg span {WING_SPAN} m chord {WING_CHORD} m (chord chosen), "
                 f"universal joints (x, then carried z) at y = +-{BODY_RADIUS}",
        "flap": f"{FLAP_AMP} sin(2 pi {FLAP_FREQ} t) rad",
        "sweep_eight": f"{SWEEP_AMP} sin(2 pi {2 * FLAP_FREQ} t) rad",
        "sweep_circle": f"{SWEEP_AMP} cos(2 pi {FLAP_FREQ} t) rad",
        "testbed": "free, gravity compensated per body", "g": G0},
        {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL,
         "method": runs["eight"][1].meta["method"]})
    report.save_motion(args, runs["eight"][1])

    # the tip trail in the body frame (x forward, z up), seen from the left
    fig = viz.overlay([("tip z in body frame [m]",
                        {f"{p}: wz = {'2 wx' if p == 'eight' else 'wx'}": (runs[p][3][:, 0], runs[p][3][:, 2])
                         for p in runs})], "Sweep infinite: left wing tip, body frame (thesis fig. 5.18)")
    fig.axes[0].set_xlabel("tip x in body frame [m]")
    fig.axes[0].set_aspect("equal", adjustable="box")
    viz.save(fig, args.out / "tip_trail.png")
    res, tw = runs["eight"][1], runs["eight"][2]
    t = res.t
    n2 = int(round(2 / FLAP_FREQ / DT)) + 1  # two wingbeats
    const, exact = tw["constant_S"][:n2], tw["exact"][:n2]
    viz.save(viz.time_plots(t[:n2], [
        *[(f"relative {c} [{u}]", {"exact J qdot": exact[:, k], "thesis S qdot": const[:, k]})
          for k, c, u in ((0, "wx", "rad/s"), (1, "wy", "rad/s"), (2, "wz", "rad/s"), (3, "vx", "m/s"))],
        ("|S qdot - J qdot|", {"6-vector norm": np.linalg.norm(const - exact, axis=1)}),
    ], "Left wing's twist relative to the body (parent frame): constant S (thesis) vs exact"),
        args.out / "twist_error.png")
    rc = runs["circle"][1]
    viz.save(viz.time_plots(t, [
        ("body x [m]", {"eight": res.position("body")[:, 0], "circle": rc.position("body")[:, 0]}),
        ("body z [m]", {"eight": res.position("body")[:, 2], "circle": rc.position("body")[:, 2]}),
        ("body pitch about y [rad]", {"eight": body_pitch(res), "circle": body_pitch(runs["circle"][1])}),
        ("wing angles [rad]", {"flap": res.q("wing_L")[:, 0], "sweep": res.q("wing_L")[:, 1]}),
    ], "Sweep infinite: the body's response (free, gravity compensated)"), args.out / "body.png")
    print(f"energy balance {metrics['energy_balance_max_rel']:.2e} of peak kinetic energy")
    print(f"tip x / z frequency {metrics['tip_x_over_z_frequency']:.3f} (figure eight)")
    print(f"constant-S twist error {metrics['constant_S_twist_error_max']:.3f} of the twist; "
          f"pose drift after one period {drift * 1e3:.2f} mm")
    print(f"body pitch per flap period: eight {eight['body_pitch_per_flap_period_rad']:.2e} rad "
          f"(oscillates over {eight['body_pitch_range_rad']:.3f} rad), circle "
          f"{circle['body_pitch_per_flap_period_rad']:.4f} rad; centre of mass drift "
          f"{max(eight['com_drift_max_m'], circle['com_drift_max_m']):.1e} m")
    viz.show()
    return metrics


if __name__ == "__main__":
    main()
