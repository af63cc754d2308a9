"""Robird flexible: wings in four sections on passive spring-damper joints, motor-driven shoulders (thesis 5.10).

Objective: the thesis's flexible-wing Robird (after the bond-graph model of Abbasi et al.
2021): only the shoulders are driven; the sections beyond them follow through passive
joints, each lagging the one before it, their momentum growing with the distance from the
body (thesis fig. 5.41-5.42), and both wings behave exactly alike (the roll stays free to
show it). Also the one-passive-joint wing of thesis fig. 5.37-5.38.

Setup (table 5.8 in SI units; where the thesis gives no value, the choice is stated):
- body: 0.730 kg, radius 0.20 m, no length given: a solid sphere;
- each wing: section 1 (the thesis's "wing") a plate of 0.018 kg and span 1.00 m, then
  three sections ("subwings") of 0.008 kg and span 0.50 m each, as the table reads: a
  2.5 m wing; chord 0.20 m (the Robird's, chosen) for all; the shoulder is at the body
  surface (0, +-0.20, 0), each passive joint at the tip of the section before it, all
  rotations about the body's x axis, positive downwards on both sides;
- passive joints: ``ph.SpringDamper(k_j, c_j)``, with k_j chosen so that the outboard
  part, taken rigid, would swing about joint j at F_N = 12 Hz, ``k_j = I_j (2 pi F_N)^2``,
  and ``c_j = 2 ZETA sqrt(k_j I_j)`` with ZETA = 0.3 (I_j the outboard part's moment of
  inertia about joint j); the passive chain's natural frequencies (shoulder held,
  linearised, in the summary) are then 7.2, 24.6 and 79 Hz, the lowest 2.6 times the
  2.8 Hz at which the motor flaps these wings (3.9 Hz the single-joint wing's). No
  small joint inertias are needed: phocp has no causality problem to dodge (thesis 5.10
  needed them for 20-sim);
- the drive: the Robird's (problem ``robird``): one DC motor (R = 0.36 ohm, L = 0,
  Kt = Ke = 0.0043 N m/A, rotor 5e-6 kg m^2, friction 1.5e-6 N m s, gear 64) fed by 7.2 V
  ramped in over 0.5 s, and one crank-rod (crank 10 mm, rod 50 mm, lever 20 mm, centre
  50 mm below the hinge) on both shoulders, mid-stroke level;
- test bed: z and rx free (thesis), gravity compensated on every body; 10 s,
  rtol 1e-12, atol 1e-13.

Variant ``single``: section 1 and one 0.5 m, 0.008 kg subwing, one passive joint (thesis
fig. 5.37), same rules for k and c.

Both wings alike: the model is mirror symmetric and phocp keeps the left and the right wing
mirror images of each other to round-off (``sides_max_diff_first_3s``). But on the
thesis's test bed the symmetric flapping is unstable in roll: a perturbation that breaks the
symmetry (here a start roll rate of 1e-8 rad/s, run ``kicked``) grows like
``exp(lambda t)``, lambda = ``antisymmetric_growth_rate_per_s`` (about 1.6 /s, five-fold a
second), so over 10 s even the round-off's asymmetry grows to ``sides_max_diff``. It is
not the flexibility: the rigid wing grows alike under the same kick (it stays symmetric
unkicked only because its round-off is exactly symmetric). It is the test bed: with y
free as well, or z held too, the roll only drifts as the kick's angular momentum makes it
(tests/test_problems_thesis_joints_robird.py). The body heaves (z free) while the stand holds it
sideways (y held) at its origin, most likely making the roll a pendulum on a vertically
shaken pivot whose flapping-averaged restoring moment has the destabilising sign. So the thesis's "behave exactly
the same" holds for the equations, but only for a while for the motion. An independent
planar Lagrangian model of the ``single`` variant (all its axes are parallel to x)
reproduces phocp's motion and the growth (same test file).

Measurements (over the second half of the run, when the flapping is steady): the phase of
each section's flapping angle (relative to the body: the sum of the joint angles inboard
of it) and of its world z momentum, taken as the first Fourier coefficient against the
crank angle (the motion is periodic in it); ``section_lag_deg[j]`` is how far section j+1
lags section j, in degrees of crank angle. ``momentum_z_amplitude`` is half the peak to
peak of each section's world z momentum.
"""
from __future__ import annotations

import functools

import numpy as np

import phocp as ph
from phocp import inertia, lie, profiles
from phocp.outputs import report, viz

THESIS = "5.10, table 5.8, fig 5.37-5.42"
G0 = 9.80665
BODY_MASS, BODY_RADIUS = 0.730, 0.20
SECTIONS = [(0.018, 1.00), (0.008, 0.50), (0.008, 0.50), (0.008, 0.50)]  # (mass kg, span m)
CHORD = 0.20
F_N, ZETA = 12.0, 0.3
MOTOR = dict(R=0.36, L=0.0, Kt=0.0043, Ke=0.0043, J_rotor=5e-6, b=1.5e-6, gear=64.0)
VOLTAGE, VOLTAGE_RAMP = 7.2, 0.5
CRANK = dict(crank=0.010, rod=0.050, lever=0.020, offset=(0.0, -0.050))
FREE = ("rx", "z")
T_FINAL, T_QUICK, DT = 10.0, 1.0, 0.002
RTOL, ATOL = 1e-12, 1e-13
KICK = 1e-8  # rad/s: the roll rate of the perturbed run
MIRROR = np.diag([1.0, -1.0, 1.0, 1.0])
SIDES = (("L", 1.0), ("R", -1.0))


def sections(variant: str = "four"):
    if variant == "four":
        return SECTIONS
    if variant == "single":
        return SECTIONS[:2]
    raise ValueError(f"variant must be 'four' or 'single', got {variant!r}")


def outboard_inertia(secs, j: int) -> float:
    """Moment of inertia about joint j (at the tip of section j - 1; j = 0 the shoulder) of
    sections j, j+1, ... taken as one rigid body."""
    y0, I = 0.0, 0.0
    edge = 0.0
    for k, (m, L) in enumerate(secs):
        if k == j:
            y0 = edge
        if k >= j:
            c = edge + L / 2
            I += m * (L * L / 12 + (c - y0) ** 2)
        edge += L
    return I


def spring_dampers(variant: str = "four") -> list[tuple[float, float]]:
    """(k, c) of each passive joint (see the module docstring)."""
    secs = sections(variant)
    out = []
    for j in range(1, len(secs)):
        I = outboard_inertia(secs, j)
        k = I * (2 * np.pi * F_N) ** 2
        out.append((k, 2 * ZETA * np.sqrt(k * I)))
    return out


def natural_frequencies(variant: str = "four") -> list[float]:
    """Natural frequencies (Hz) of the passive joints, shoulder held, linearised about the
    straight wing: ``det(K - w^2 M) = 0`` with M the chain's mass matrix."""
    secs = sections(variant)
    edges = np.concatenate([[0.0], np.cumsum([L for _, L in secs])])
    n = len(secs) - 1
    M = np.zeros((n, n))
    for s, (m, L) in enumerate(secs):
        c = edges[s] + L / 2
        for a in range(n):
            for b in range(n):
                if a + 1 <= s and b + 1 <= s:  # joint a sits at edges[a + 1]
                    M[a, b] += m * ((c - edges[a + 1]) * (c - edges[b + 1]) + L * L / 12)
    K = np.diag([k for k, _ in spring_dampers(variant)])
    w2 = np.linalg.eigvals(np.linalg.solve(M, K)).real
    return sorted(float(np.sqrt(v) / (2 * np.pi)) for v in w2)


def motor() -> ph.DCMotor:
    voltage = profiles.smooth_step(0.0, VOLTAGE_RAMP, 0.0, VOLTAGE, "effort")
    return ph.DCMotor(**MOTOR, name="motor", source=ph.VoltageSource(voltage))


def crank_mid(crank: ph.CrankRod) -> float:
    phi = np.linspace(0.0, 2 * np.pi, 1441) * crank.motor.gear
    q = np.array([float(crank.transmission(p)) for p in phi])
    return 0.5 * float(q.min() + q.max())


def build(variant: str = "four") -> ph.Model:
    """Body and two wings of sections joined by passive joints; ``variant`` "four" (three
    passive joints per wing) or "single" (one)."""
    secs = sections(variant)
    m = ph.Model(f"robird_flexible_{variant}", gravity=G0)
    m.parent("body", inertia=inertia.sphere(BODY_MASS, BODY_RADIUS))
    crank = ph.CrankRod(motor(), **CRANK)
    q_mid = crank_mid(crank)
    springs = spring_dampers(variant)
    for side, s in SIDES:
        parent, half_prev = "body", None
        for j, (mass, span) in enumerate(secs):
            name = f"s{j + 1}_{side}"
            axis = (-s, 0.0, 0.0)  # about -x on the left, +x on the right: positive is down
            if j == 0:
                point = (0.0, s * BODY_RADIUS, 0.0)
                S = np.concatenate([axis, np.cross(point, axis)])
                pose = lie.exp_twist(S, -q_mid) @ ph.pose((0, s * (BODY_RADIUS + span / 2), 0))
                joint, drive = ph.Revolute(axis=axis, point=point), crank
            else:
                point = (0.0, s * half_prev, 0.0)  # the tip of the section before
                pose = ph.pose((0, s * (half_prev + span / 2), 0))
                joint, drive = ph.Revolute(axis=axis, point=point), ph.SpringDamper(*springs[j - 1])
            m.child(name, parent=parent, joint=joint, drive=drive, pose=pose,
                    inertia=inertia.plate(mass, span=span, chord=CHORD, span_axis="y"))
            parent, half_prev = name, span / 2
    m.testbed(free=FREE)
    m.compensate_gravity()
    return m


@functools.lru_cache(maxsize=None)
def assemble(variant: str = "four") -> ph.System:
    """The assembled model (once per variant)."""
    return ph.assemble(build(variant))


def simulate(variant: str = "four", t_final: float = T_FINAL, kick: float = 0.0) -> ph.Result:
    """Run a variant; ``kick`` is a start roll rate (rad/s) that breaks the symmetry."""
    system = assemble(variant)
    x0 = system.x0.copy()
    x0[system.x_names.index("qdot:testbed.rx")] = kick
    return ph.simulate(system, t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL, x0=x0)


# -- measurements -----------------------------------------------------------------------------

def crank_angle(res: ph.Result) -> np.ndarray:
    """(N,) the crank's angle, rotor angle / gear."""
    return res["x"][:, res.meta["x_names"].index("theta:motor")] / MOTOR["gear"]


def fundamental(phi, y, mask) -> complex:
    """First Fourier coefficient of y against the angle phi over the samples in mask
    (trimmed to whole turns): ``sum y e^{-i phi} dphi / pi``."""
    idx = np.flatnonzero(mask)
    turns = np.floor((phi[idx[-1]] - phi[idx[0]]) / (2 * np.pi))
    idx = idx[phi[idx] <= phi[idx[0]] + turns * 2 * np.pi]
    p, v = phi[idx], y[idx] - np.mean(y[idx])
    f = v * np.exp(-1j * p)
    return complex(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(p)) / np.pi)


def section_angles(res: ph.Result, n: int, side: str = "L") -> np.ndarray:
    """(N, n) flapping angle of each section relative to the body (sum of the joint angles
    inboard of it, all axes parallel)."""
    return np.cumsum(np.stack([res.q(f"s{j + 1}_{side}") for j in range(n)], axis=1), axis=1)


def lags_deg(phi, series, mask) -> list[float]:
    """Phase lag (deg of crank angle) of each series behind the one before it."""
    ph_ = [np.angle(fundamental(phi, y, mask)) for y in series]
    return [float(np.degrees(np.angle(np.exp(1j * (a - b))))) for a, b in zip(ph_[:-1], ph_[1:])]


def sides_diff(res: ph.Result, n: int) -> np.ndarray:
    """(N,) largest entry of ``M H_L M - H_R`` over the sections' world poses."""
    return np.max([np.max(np.abs(np.einsum("ij,njk,kl->nil", MIRROR, res.pose(f"s{j + 1}_L"), MIRROR)
                                 - res.pose(f"s{j + 1}_R")), axis=(1, 2)) for j in range(n)], axis=0)


def growth_rate(res: ph.Result, n: int) -> float:
    """Exponential growth rate (1/s) of the left-right difference: the slope of the log of
    its envelope (the largest value in each quarter second) over the second half of the run."""
    d = sides_diff(res, n)
    w = int(round(0.25 / DT))
    env = [(res.t[k:k + w].mean(), d[k:k + w].max()) for k in range(len(d) // 2, len(d) - w + 1, w)]
    t, e = np.array(env).T
    return float(np.polyfit(t, np.log(e), 1)[0])


def measure(res: ph.Result, variant: str) -> dict:
    n = len(sections(variant))
    phi = crank_angle(res)
    steady = res.t >= res.t[-1] / 2
    ang = section_angles(res, n)
    Pz = np.stack([res.momentum(f"s{j + 1}_L", "world")[:, 5] for j in range(n)], axis=1)
    sides = sides_diff(res, n)
    speed = res["motor/motor/speed"][steady] / MOTOR["gear"]
    return {
        "energy_balance_max_rel": float(np.max(np.abs(res.energy_balance())) / np.max(res.kinetic())),
        "power_continuity_max_rel": float(np.max(np.abs(res["motor/motor/continuity"]))
                                          / np.max(np.abs(res["motor/motor/electrical_work"]))),
        "sides_max_diff": float(np.max(sides)),
        "sides_max_diff_first_3s": float(np.max(sides[res.t <= 3.0])),
        "roll_max_abs_rad": float(np.max(np.abs(res.q("testbed.rx")))),
        "flapping_frequency_hz": float(np.mean(speed) / (2 * np.pi)),
        "natural_frequencies_hz": natural_frequencies(variant),
        "section_lag_deg": lags_deg(phi, ang.T, steady),
        "momentum_z_lag_deg": lags_deg(phi, Pz.T, steady),
        "section_angle_amplitude_rad": [float(np.ptp(a[steady]) / 2) for a in ang.T],
        "passive_deflection_amplitude_rad": [float(np.ptp(res.q(f"s{j + 1}_L")[steady]) / 2)
                                             for j in range(1, n)],
        "momentum_z_amplitude": [float(np.ptp(p[steady]) / 2) for p in Pz.T],
        "body_z_range_m": float(np.ptp(res.position("body")[:, 2])),
    }


def headline(m: dict) -> str:
    lags = ", ".join(f"{v:.1f}" for v in m["section_lag_deg"])
    mom = ", ".join(f"{v:.3f}" for v in m["momentum_z_amplitude"])
    return (f"each section lags the one before by {lags} deg, z momentum amplitudes {mom} kg m/s "
            f"growing outwards; both wings agree to {m['sides_max_diff_first_3s']:.0e} over 3 s, but on "
            f"the thesis's test bed the symmetric flapping is unstable in roll (asymmetry grows at "
            f"{m['antisymmetric_growth_rate_per_s']:.1f} /s)")


def main(argv=None) -> dict:
    args = report.parse_args("robird_flexible", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    runs, out = {}, {}
    with report.Timer() as timer:
        for variant in ("four", "single"):
            runs[variant] = simulate(variant, t_final)
            out[variant] = {**measure(runs[variant], variant),
                            "wall_time_s": runs[variant].meta["wall_time_s"]}
        kicked = simulate("four", t_final, kick=KICK)
    four = out["four"]
    metrics = {
        "energy_balance_max_rel": max(o["energy_balance_max_rel"] for o in out.values()),
        "sides_max_diff": max(o["sides_max_diff"] for o in out.values()),
        "sides_max_diff_first_3s": max(o["sides_max_diff_first_3s"] for o in out.values()),
        "antisymmetric_growth_rate_per_s": growth_rate(kicked, len(SECTIONS)),
        "section_lag_deg": four["section_lag_deg"],
        "every_section_lags": bool(all(v > 0 for o in out.values() for v in o["section_lag_deg"])),
        "momentum_z_amplitude": four["momentum_z_amplitude"],
        "momentum_grows_outwards": bool(np.all(np.diff(four["momentum_z_amplitude"]) > 0)),
        "four": four, "single": out["single"],
        "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics, {
        "body": f"sphere {BODY_MASS} kg r {BODY_RADIUS} m (table 5.8 gives no length)",
        "sections": [{"mass": m_, "span": L, "chord": CHORD} for m_, L in SECTIONS],
        "spring_dampers_four": spring_dampers("four"), "spring_dampers_single": spring_dampers("single"),
        "rule": f"k_j = I_j (2 pi {F_N})^2, c_j = 2 {ZETA} sqrt(k_j I_j), "
                f"I_j the outboard part about joint j",
        "motor": MOTOR, "voltage": f"smooth step 0 -> {VOLTAGE} V over {VOLTAGE_RAMP} s", "crank_rod": CRANK,
        "testbed_free": list(FREE), "gravity": "compensated per body", "g": G0,
        "kick_roll_rate_rad_s": KICK},
        {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL, "method": runs["four"].meta["method"]})
    report.save_motion(args, runs["four"])

    res = runs["four"]
    n = len(SECTIONS)
    t = res.t
    show = t >= t[-1] - min(1.0, t[-1] / 2)  # the last second
    ang = section_angles(res, n)
    viz.save(viz.time_plots(t[show], [
        ("section angle [rad]", {f"section {j + 1}": ang[show, j] for j in range(n)}),
        ("passive joint angle [rad]", {f"joint {j}": res.q(f"s{j + 1}_L")[show] for j in range(1, n)}),
        ("world z momentum [kg m/s]", {f"P_Z_LW_s{j + 1}": res.momentum(f"s{j + 1}_L", "world")[show, 5]
                                       for j in range(n)}),
    ], "Robird flexible: left wing sections (thesis fig. 5.42)"), args.out / "sections.png")
    viz.save(viz.time_plots(t, [
        ("log10 |M H_L M - H_R|", {
            "as started": np.log10(np.maximum(sides_diff(res, n), 1e-17)),
            f"roll kicked by {KICK:g} rad/s": np.log10(np.maximum(sides_diff(kicked, n), 1e-17))}),
        ("body roll [rad]", {"as started": res.q("testbed.rx"), "kicked": kicked.q("testbed.rx")}),
        ("body z [m]", {"z": res.position("body")[:, 2]}),
        ("energy balance [J]", {"E - E0 - work": res.energy_balance()}),
    ], "Robird flexible: both wings alike, energy balance"), args.out / "sides.png")
    single = runs["single"]
    viz.save(viz.time_plots(single.t[show], [
        ("angle [rad]", {"wing (shoulder)": single.q("s1_L")[show],
                         "subwing": (single.q("s1_L") + single.q("s2_L"))[show]}),
        ("passive joint [rad]", {"subwing - wing": single.q("s2_L")[show]}),
    ], "Robird flexible: one passive joint (thesis fig. 5.37-5.38)"), args.out / "single.png")
    print(f"four sections: lags {np.round(four['section_lag_deg'], 2)} deg, momentum z amplitudes "
          f"{np.round(four['momentum_z_amplitude'], 4)}, sides differ by {four['sides_max_diff']:.1e}, "
          f"natural frequencies {np.round(four['natural_frequencies_hz'], 1)} Hz at "
          f"{four['flapping_frequency_hz']:.2f} Hz flapping")
    print(f"left-right difference: {metrics['sides_max_diff_first_3s']:.1e} over the first 3 s, "
          f"{metrics['sides_max_diff']:.1e} over the run; it grows at "
          f"{metrics['antisymmetric_growth_rate_per_s']:.2f} /s")
    print(f"single: lag {np.round(out['single']['section_lag_deg'], 2)} deg; energy balance "
          f"{metrics['energy_balance_max_rel']:.1e}")
    viz.show()
    return metrics


if __name__ == "__main__":
    main()
