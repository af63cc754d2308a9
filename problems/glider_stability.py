"""Glider stability: the trimmed glider's modes against Lanchester's phugoid, and the linearisation against the glide it describes.

Objective: ask whether the glider of ``glider`` holds its steady glide. At each trimmed
speed, the modes of the full equations linearised about the glide
(:func:`phocp.stability.modes`: the free body's twist and attitude, the position and
heading structural), named by what they move. The phugoid (the slow oscillation of speed
and height) is compared with Lanchester's approximation (Lanchester 1908, Aerodonetics; as
Etkin & Reid, Dynamics of Flight, 3rd ed. 1996, sec. 6.5, give it): period
``pi sqrt(2) V / g``, damping ratio ``1 / (sqrt(2) L/D)``. The linearisation is checked
against the nonlinear glide: started 0.2 m/s faster than the 10 m/s trim, the glider's
speed oscillates; its period and decay per period, measured from the simulation, are the
phugoid's.

Setup: the glider of ``problems/glider.py`` as it is (body, two wings, a horizontal tail
held at its trimmed elevator; no vertical fin, so its lateral modes are a finless
glider's), trimmed by Newton's method at each speed.

Notes: Lanchester's approximation assumes a constant angle of attack and lift slope, no
pitch dynamics and thrust-free level flight; the glider has all of those only roughly, so
agreement within about 10 % is what the approximation promises: the summary's
``validation`` rows hold the phugoid's period to that band at every speed. Its damping
ratio (0.64-1.41 times Lanchester's over the speeds) is reported, not held: the
approximation's damping is known to be rough.
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import stability
from phocp.outputs import report, viz
from phocp.results.flight import flight_numbers

try:
    from . import glider
except ImportError:  # run as a script
    import glider

THESIS = "6.2 (air: future work)"
SPEEDS = np.array([7.0, 8.0, 10.0, 12.0, 14.0, 16.0])
KICK = 0.2               # m/s faster than the trim, along the body's velocity
HOLD = {"tail": lambda t: 0 * t}


def build() -> ph.Model:
    """The glider of ``problems/glider.py``."""
    return glider.build("glider_stability")


def phugoid(fp) -> object:
    """The phugoid: the slowest oscillatory mode that moves the surge most."""
    slow = [m for m in fp.modes if m.period_s and m.multiplier.imag > 0 and m.largest[0][0].endswith("[3]")]
    return max(slow, key=lambda m: m.period_s)


def lanchester(point: dict) -> tuple[float, float]:
    """(period, damping ratio) of Lanchester's phugoid at the trim's speed and L/D."""
    return np.pi * np.sqrt(2) * point["speed_m_s"] / glider.G0, 1 / (np.sqrt(2) * point["lift_to_drag"])


def row(sys, point: dict) -> dict:
    fp = stability.modes(sys, point["x"], inputs=HOLD)
    ph_mode = phugoid(fp)
    lam = ph_mode.multiplier
    T_l, zeta_l = lanchester(point)
    short = max((m for m in fp.modes if m.period_s and m.multiplier.imag > 0 and "pitch rate" in m.name),
                key=lambda m: -m.period_s)
    return {"speed_m_s": point["speed_m_s"], "lift_to_drag": point["lift_to_drag"],
            "phugoid_period_s": ph_mode.period_s, "lanchester_period_s": T_l,
            "phugoid_period_ratio": ph_mode.period_s / T_l,
            "phugoid_damping_ratio": -lam.real / abs(lam), "lanchester_damping_ratio": zeta_l,
            "phugoid_rate_per_s": lam.real,
            "phugoid_damping_ratio_ratio": (-lam.real / abs(lam)) / zeta_l,
            "short_period_s": short.period_s, "short_period_damping_ratio": -short.multiplier.real / abs(short.multiplier),
            "unstable_modes": [m.name for m in fp.modes if not m.stable and m.multiplier.imag >= 0],
            "eigenvalues": [[m.multiplier.real, m.multiplier.imag] for m in fp.modes]}


def simulated_phugoid(sys, point: dict, t_final: float):
    """The glide from the trim ``KICK`` faster: the surge's period (mean spacing of its
    upward crossings of the trimmed value) and its growth rate (the log of successive
    peaks' ratio over their spacing: negative where it decays)."""
    x = point["x"].copy()
    idx = [sys.x_names.index(f"twist:body[{k}]") for k in (3, 4, 5)]
    v = x[idx]
    x[idx] = v * (1 + KICK / np.linalg.norm(v))
    res = ph.simulate(sys, t_final, dt=0.01, x0=x, inputs=HOLD, rtol=1e-10, atol=1e-12)
    du = res.twist("body")[:, 3] - v[0]
    t = res.t
    up = np.where((du[:-1] < 0) & (du[1:] >= 0))[0]
    crossings = t[up] - du[up] * (t[up + 1] - t[up]) / (du[up + 1] - du[up])
    period = float(np.mean(np.diff(crossings)))
    peaks = [np.max(du[(t >= a) & (t < b)]) for a, b in zip(crossings[:-1], crossings[1:])]
    decay = float(np.mean(np.log(np.array(peaks[1:]) / np.array(peaks[:-1]))) / period)
    return period, decay, res, du


def headline(m: dict) -> str:
    lo, hi = m["phugoid_period_ratio_range"]
    return (f"phugoid period {lo:.2f}-{hi:.2f} x Lanchester's pi sqrt(2) V/g over 7-16 m/s; the simulated "
            f"glide's phugoid is the linearisation's to {abs(m['simulated_over_linear_period'] - 1):.0e} in "
            f"period; unstable: {', '.join(sorted({n for r in m['modes'] for n in r['unstable_modes']})) or 'none'}")


def main(argv=None) -> dict:
    args = report.parse_args("glider_stability", argv, __doc__)
    viz.use_backend(not args.no_show)
    speeds = SPEEDS[[1, 3]] if args.quick else SPEEDS
    with report.Timer() as timer:
        sys = ph.assemble(build())
        points = glider.polar(sys, speeds)
        rows = [row(sys, p) for p in points]
        ten = glider.trim(sys, 10.0)
        linear = row(sys, ten)
        period, decay, res, du = simulated_phugoid(sys, ten, 16.0 if args.quick else 25.0)
        rate = linear["phugoid_rate_per_s"]
        E = res.energy()["total"]
        energy = np.abs(res.energy_balance()).max() / np.abs(E - E[0]).max()
    metrics = {
        "modes": rows,
        "phugoid_period_ratio_range": [min(r["phugoid_period_ratio"] for r in rows),
                                       max(r["phugoid_period_ratio"] for r in rows)],
        "phugoid_damping_ratio_ratio_range": [min(r["phugoid_damping_ratio_ratio"] for r in rows),
                                              max(r["phugoid_damping_ratio_ratio"] for r in rows)],
        "simulated_phugoid_period_s": period, "linear_phugoid_period_s": linear["phugoid_period_s"],
        "simulated_over_linear_period": period / linear["phugoid_period_s"],
        "simulated_phugoid_rate_per_s": decay, "linear_phugoid_rate_per_s": rate,
        "simulated_over_linear_rate": decay / rate,
        "energy_balance_max_rel": float(energy), "wall_time_s": timer.s,
    }
    metrics["validation"] = [
        report.validation(f"phugoid period at {r['speed_m_s']:g} m/s [s]", r["phugoid_period_s"],
                          r["lanchester_period_s"], "Lanchester 1908, Aerodonetics; as Etkin & Reid, Dynamics "
                          "of Flight, 1996, sec. 6.5: pi sqrt(2) V / g", (0.9, 1.1)) for r in rows]
    metrics["flight"] = flight_numbers(res, wings=("wing_L", "wing_R"))   # docs: phocp.results.flight
    report.write_summary(args, metrics,
                         {"glider": "problems/glider.py", "speeds_m_s": list(map(float, speeds)), "kick_m_s": KICK},
                         {"trim": "glider.trim: Newton on the longitudinal residuals (abstol 1e-13)",
                          "modes": "phocp.stability.modes: eigenvalues of the linearised explicit dynamics",
                          "simulated": "phocp.simulate, rtol 1e-10, from the 10 m/s trim + 0.2 m/s"})
    fig = viz.overlay([
        ("phugoid period [s]", {"phocp, linearised": (speeds, [r["phugoid_period_s"] for r in rows]),
                                "Lanchester: pi sqrt(2) V / g": (speeds, [r["lanchester_period_s"] for r in rows])}),
        ("phugoid damping ratio", {"phocp, linearised": (speeds, [r["phugoid_damping_ratio"] for r in rows]),
                                   "Lanchester: 1 / (sqrt(2) L/D)": (speeds, [r["lanchester_damping_ratio"] for r in rows])}),
        ("short period [s]", {"phocp, linearised": (speeds, [r["short_period_s"] for r in rows])})],
        "Glider: the phugoid against Lanchester's", xlabel="airspeed [m/s]")
    viz.save(fig, args.out / "modes.png")
    envelope = np.abs(du).max() * np.exp(rate * res.t)
    fig = viz.overlay([("surge - trim [m/s]", {"simulated": (res.t, du),
                                              "exp(Re lambda t) of the linear phugoid": (res.t, envelope)})],
                      f"Glider at 10 m/s, {KICK} m/s faster: the phugoid simulated")
    viz.save(fig, args.out / "phugoid.png")
    report.save_motion(args, res)
    return report.finish(metrics)


if __name__ == "__main__":
    main()
