"""A cockatiel's power curve: trimmed level flight at fixed speeds from 2 to 14 m/s, each found by optimal control, as one warm-started Dask sweep; against Pennycuick's ideal and the U-shaped curves of Tobalske et al. 2003.

Objective: the least mean power a cockatiel-sized flapping flier puts into the air in
level flight at each speed of 2, 3, ... 14 m/s (the speed fixed per point, the wingbeat
frequency fixed), the curve that power makes against the speed, its minimum-power
speed, and how it compares with Pennycuick's ideal (induced plus profile) power and with
the U-shaped power curves Tobalske et al. (2003, Nature 421:363) measured in cockatiels
(Nymphicus hollandicus) from pectoralis strain and force.

Setup (:mod:`problems._flier`, SI): 85 g (the issue's 80-90 g; unverified in a source),
wing area 0.0339 m^2 from the wing loading 2.51 kg/m^2 of Hedrick, Tobalske & Biewener
(2002, J Exp Biol 205:1389, table 1: checked in the table as printed on the journal's page),
aspect ratio 7.0 (a course page quoting Tobalske et al. 2003; unverified), hence span
0.487 m; wingbeat frequency 13 Hz (unverified: a typical cockatiel figure, not checked).
A 71 g ellipsoid body 0.12 m long, 0.04 m wide (drag area C_D 0.1 on its frontal disc), on
each side an arm wing (4 g) and a hand wing (2 g) on a feathering joint, a 0.06 x 0.10 m
tail 0.07 m behind on an elevator joint; flap within +-60 deg, feather +-40 deg. Air and
strips as in ``robird_real``.

Trim (per speed): one wingbeat (T = 1/13 s), a periodic orbit at that mean forward speed
(``_flier.problem(model, bird, speed)``), mirror-symmetric, least mean air power plus a jerk
penalty (``ocp.Smoothness(order=3)``) of weight :data:`SMOOTH` = 8.5e-15, from
:func:`jerk_weight`: the jerk of a 1-rad beat at the wingbeat frequency costs
:data:`JERK_SHARE` (0.3 %) of Pennycuick's least ideal energy per beat. The jerk of A
sin(wt) is A w^3 cos(wt), so a fixed weight grows as f^6 beside the power: ``robird_real``'s
1e-6 at 4 Hz is a share of 31 by this measure, and at 13 Hz even 1e-8 left the jerk 99 % of
the objective, the trim flying at 9.2 W, 20 times the ideal (measured at 7 m/s); the weight
set so, the jerk's share of each trim's objective is reported per speed (``jerk_share``). A
cold trim (the chain's first point, or one after a failure) starts from the flapping guess
of :func:`problems._flier.guess` at weight 1e-8 and steps down through 1e-10 and 1e-12 to
:data:`SMOOTH`, each solve warm-started from the one before (a small weight does not
converge cold: 1e-10 ran past 5 min). That cold solve is ill-conditioned (IPOPT corrects the
Hessian's inertia by 1e7-1e10 from its third iteration on), so its path follows the
round-off of the linear algebra: with OpenBLAS on one thread, as Dask's workers run it
(``distributed`` sets OPENBLAS_NUM_THREADS=1 in them), its iterates part from those of the
same solve on this machine's two threads at the third iteration; at 7 m/s the two-thread
solve converged in 140 iterations (35 s), the one-thread one had not after 6 min in the
session nor after 16 min in a worker: why 7 and 8 m/s failed in workers and not in the
session. The workers are therefore given :data:`BLAS_THREADS` = 2 (``--workers 1`` on this
machine; a point is then solved as in the session, which the tests re-solve), set in the
environment they inherit for the sweep's length (a caller's OPENBLAS_NUM_THREADS, which
Dask's own setting would not override, included). Starting
instead on N = 5 (converged cold in one thread, 269 iterations) and refining to N = 10 did
not help: the coarse optimum is no start for the fine grid (primal infeasibility 9.5, the
inertia correction again 1e15). Every later point starts from its neighbour's optimum
(primal and dual) at :data:`SMOOTH`, a :func:`phocp.sweep` chain along the speed
(``results/bird_power_curve/curve/``: a directory per speed). Direct collocation N = 10,
degree 3 (``--quick``: 7, 8 and 9 m/s, the full chain's first three points). A speed whose
IPOPT does not converge is recorded failed with its status and drawn as such; the chain goes
on cold from the guess. Each optimum is re-simulated (IDAS, rtol 1e-11): powers and speeds
are the re-simulation's. The stalled share is given for the arm and hand wings apart (the
arm wing has no feathering joint: its angle of attack is the body's plus the flap's, and it
cannot twist out of the stall). Issue 26 asks for a stalled share under 20 % in forward flight
unless the animal is known to stall: the slow trims here (``stalled_fraction`` per speed) fly
another gait than the fast ones, a larger flap at a high angle of attack, stalled on both
panels; birds flying slowly do flap at high angles of attack, but that a cockatiel's wing
stalls as much is not checked in a source, and the rigid arm wing is the likelier cause.

Validation (bands, and why):
- minimum-power speed (the curve's least point, refined by the parabola through it and its
  neighbours; at 8 m/s the lower neighbour, 7 m/s, is on the stalled gait, so the vertex,
  8.46 m/s, leans high: the grid's 8 m/s gives 1.38 and 1.14 in the two rows, in band as
  well) against Pennycuick's least-power speed (:func:`phocp.results.flight.least_power_speed`):
  band 0.6-1.6. The ideal counts no body drag and a flat profile drag; the model's profile
  drag rises with the lift coefficient (thin-airfoil polar), which moves the minimum to
  higher speed, its unsteady and stalled strips at slow speed likewise;
- air power at that minimum and at 14 m/s against Pennycuick's ideal at the same speed: band
  0.8-8 (issue 26: a flapping wing cannot beat the ideal by much, and a model needing more than
  eight times it is not flying as a bird does);
- the curve's depth max(P(2), P(14)) / P(min) against the 2.97-fold range of the cockatiel's
  mechanical power over 0-16 m/s (Morris & Askew 2010, J Exp Biol 213:2770, abstract: 40-120
  W/kg): band 0.3-1.2 (the measured range spans hovering and 16 m/s, beyond this curve's ends,
  so the model's depth should be at most about theirs; a third of it would be a flat curve,
  not a U);
- minimum-power speed against Tobalske et al. 2003's cockatiel (about 7 m/s; unverified: the
  figure could not be read here; Hedrick et al. 2002 do put the cockatiel's gait change at 7
  m/s): band 0.6-1.6.
Pennycuick's constants are unverified as in ``robird_real``.
"""
from __future__ import annotations

import os
from unittest import mock

import numpy as np

import phocp as ph
from phocp import ocp
from phocp.outputs import report, viz
from phocp.results.flight import flight_numbers, ideal_power, least_power_speed

try:
    from . import _flier
except ImportError:  # run as a script
    import _flier

THESIS = "none (Tobalske et al. 2003's cockatiel)"
SPEEDS = tuple(float(v) for v in range(2, 15))
QUICK_SPEEDS = (7.0, 8.0, 9.0)   # the full chain's start and its first two steps up
N, MAX_ITER = 10, 1500
JERK_SHARE = 0.003      # what a 1-rad beat's jerk may cost beside the ideal's least energy per beat
COLD_WEIGHTS = (1e-8, 1e-10, 1e-12)   # the jerk weights a cold trim goes through to SMOOTH
MASS, AREA, ASPECT = 0.085, 0.085 / 2.51, 7.0
SPAN, BODY_WIDTH = float(np.sqrt(ASPECT * AREA)), 0.04
COCKATIEL = _flier.Flier("bird_power_curve", mass=MASS, span=SPAN, chord=AREA / (SPAN - BODY_WIDTH), frequency=13.0,
                         body_length=0.12, body_width=BODY_WIDTH, arm_mass=0.004, hand_mass=0.002, tail_mass=0.002,
                         tail_span=0.06, tail_chord=0.10, tail_arm=0.07, flap_deg=60.0, guess_speed=7.0,
                         guess_nose_up_deg=3.0, guess_flap_deg=12.0, guess_feather_deg=10.0)
PUBLISHED = {"mass_kg": MASS, "wing_loading_kg_m2": 2.51, "aspect_ratio": ASPECT, "frequency_Hz": 13.0,
             "tobalske_min_power_speed_m_s": 7.0, "morris_askew_power_range": 120.0 / 40.0,
             "source": "Hedrick et al. 2002 table 1 (wing loading 2.51 kg/m^2, verified); Morris & Askew 2010 "
                       "abstract (40-120 W/kg over 0-16 m/s, verified); mass 85 g, aspect ratio 7.0, 13 Hz and "
                       "Tobalske et al. 2003's ~7 m/s minimum unverified"}
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
BLAS_THREADS = 2   # the workers' OpenBLAS threads, as in a session on this two-core machine (module docstring)


def jerk_weight(p: _flier.Flier, share: float = JERK_SHARE) -> float:
    """The jerk weight at which a beat of 1 rad on one joint (``sin(w t)``, ``w = 2 pi f``:
    its jerk squared integrates to ``w^6 / (2 f)`` over the beat) costs ``share`` of the
    ideal's least energy per beat (Pennycuick's power at his least-power speed over ``f``):
    ``share * 2 P_min / w^6``, the same small share at any wingbeat frequency."""
    V = least_power_speed(p.mass, p.span, p.wing_area, _flier.RHO, _flier.G0)
    P = ideal_power(p.mass, p.span, p.wing_area, V, _flier.RHO, _flier.G0)["total_W"]
    return share * 2 * P / (2 * np.pi * p.frequency) ** 6


SMOOTH = jerk_weight(COCKATIEL)   # 8.5e-15; robird_real's 1e-6 at 4 Hz is a share of 31 by this measure


def build(speed: float = COCKATIEL.guess_speed):
    """The cockatiel flying at ``speed`` (:func:`problems._flier.build`)."""
    return _flier.build(COCKATIEL, {"speed": speed, "pitch": -np.radians(COCKATIEL.guess_nose_up_deg)})


def trim(speed: float, N: int = N, guess=None, smooth: float = SMOOTH) -> tuple:
    """The least-air-power orbit at ``speed`` (m/s) on N intervals with jerk weight
    ``smooth``: from ``guess`` (a warm start) in one solve, or (None) from the flapping guess
    through the larger weights of :data:`COLD_WEIGHTS` down to ``smooth``, each solve starting
    from the one before (a cold solve at a small weight does not converge). ``(solution,
    steps)``; a step that does not converge raises, naming its weight and IPOPT's status."""
    model, steps = build(speed), []
    weights = [smooth] if guess is not None else [w for w in COLD_WEIGHTS if w > smooth] + [smooth]
    start = _flier.guess(COCKATIEL) if guess is None else guess
    for w in weights:
        sol = _flier.problem(model, COCKATIEL, speed, smooth=w).solve(
            ocp.DirectCollocation(N=N, degree=_flier.DEGREE), guess=start,
            solver=ocp.Ipopt(max_iter=MAX_ITER, compiled=True))
        steps.append({"N": N, "smooth": w, "status": sol.stats.status, "iterations": sol.stats.iterations,
                      "solve_time_s": sol.stats.solve_time_s})
        if sol.stats.status not in SUCCESS:
            raise RuntimeError(f"bird_power_curve: the trim at {speed} m/s (N = {N}, jerk weight {w:g}, "
                               f"{'warm' if guess is not None else 'cold'}) did not converge: IPOPT "
                               f"{sol.stats.status} after {sol.stats.iterations} iterations")
        start = sol
    return sol, steps


def point(speed: float, N: int, previous=None) -> dict:
    """One point of the curve: the trim at ``speed``, warm-started from ``previous["state"]``
    (the neighbour's optimum) or cold; its re-simulated numbers, motion and warm start."""
    sol, steps = trim(speed, N, None if previous is None else previous["state"])
    out, ver = ocp.outcome(sol, axis="pitch")
    res = ver.result
    m = _flier.numbers(COCKATIEL, res)
    fl = m["flight"]
    stalled = {part: flight_numbers(res, wings=(f"{part}_L", f"{part}_R"))["stalled_fraction"]
               for part in ("arm", "hand")}
    jerk = sum(t["share"] for t in out["objective_terms"] if t["term"] != "air power")
    light = res.subset(report.MOTION_KINDS, max(1, len(res.t) // report.MOTION_SAMPLES))
    return {"objective": sol.objective, "objective_terms": out["objective_terms"], "jerk_share": jerk,
            "continuation": steps, "ipopt_status": sol.stats.status, "ipopt_iterations": sol.stats.iterations,
            "solve_time_s": sum(s["solve_time_s"] for s in steps), "verify_max_abs": out["verify_max_abs"],
            "speed_verified_m_s": m["speed_m_s"], "air_power_W": m["air_power_W"],
            "positive_drive_power_W": m["positive_drive_power_W"], "drive_power_W": m["drive_power_W"],
            "pennycuick_W": m["pennycuick_W"]["total_W"], "flap_amplitude_deg": m["flap_amplitude_deg"],
            "feather_amplitude_deg": m["feather_amplitude_deg"], "tip_strouhal": fl["tip_strouhal"],
            "pitch_deg_start": m["pitch_deg_start"], "stalled_fraction": fl["stalled_fraction"],
            "stalled_fraction_arm": stalled["arm"], "stalled_fraction_hand": stalled["hand"],
            **{f"{j}_max_deg": float(np.degrees(np.abs(res.q(f"{j}_L")).max())) for j in ("arm", "hand")},
            "tail_max_deg": float(np.degrees(np.abs(res.q("tail")).max())),
            "energy_balance_max_rel": m["energy_balance_max_rel"], "result": light, "state": sol.warm_start()}


def minimum(speeds, power) -> tuple[float, int]:
    """The minimum-power speed: the vertex of the parabola through the least point and its
    two neighbours (the least point itself at an end), and the least point's index."""
    V, P = np.asarray(speeds, float), np.asarray(power, float)
    i = int(np.nanargmin(P))
    if i == 0 or i == len(P) - 1 or not np.isfinite(P[i - 1:i + 2]).all():
        return float(V[i]), i
    a, b, _ = np.polyfit(V[i - 1:i + 2], P[i - 1:i + 2], 2)
    return float(-b / (2 * a)), i


def rows(m: dict) -> list[dict]:
    """The validation table (module docstring: the bands, and why a row may miss)."""
    V_mp, P, i = m["min_power_speed_m_s"], dict(zip(m["speeds_m_s"], m["air_power_W"])), m["min_index"]
    flap, stall, st = (m[k][i] for k in ("flap_amplitude_deg", "stalled_fraction", "tip_strouhal"))
    power_why = (f"the fixed 13 Hz beat of a rigid, unfolding wing: at its least power the trim flaps +-{flap:.0f} deg "
                 f"at tip Strouhal {st:.2f} with {stall:.0%} of the strip-time stalled, and its upstroke lifts down; "
                 f"Pennycuick's ideal has no stalled drag, no upstroke and no body; the measured cockatiel's mechanical "
                 f"power (40-120 W/kg, Morris & Askew 2010) is itself 8-25 times this ideal")
    speed_why = ("the model's least power sits where its strips stop stalling, not at Pennycuick's balance of induced "
                 "and profile power: stalled drag dominates the slow speeds")
    row = report.validation
    out = [row("minimum-power speed (m/s)", V_mp, m["pennycuick_least_power_speed_m_s"],
               "Pennycuick 2008's least-power speed from mass, span and area (k 1.2, C_D,pro 0.026)", (0.6, 1.6),
               outside=speed_why),
           row("air power at the curve's least point (W)", m["air_power_W"][i], m["pennycuick_W"][i],
               "Pennycuick 2008 ideal (induced k 1.2 + profile 0.026) at that speed", (0.8, 8.0), outside=power_why)]
    if 14.0 in P:
        j = m["speeds_m_s"].index(14.0)
        out.append(row("air power at 14 m/s (W)", P[14.0], m["pennycuick_W"][j],
                       "Pennycuick 2008 ideal (induced k 1.2 + profile 0.026) at 14 m/s", (0.8, 8.0),
                       outside=power_why))
    depth = max(P[m["speeds_m_s"][0]], P[m["speeds_m_s"][-1]]) / m["air_power_W"][i]
    out.append(row("curve depth max(P(ends)) / P(min)", depth, PUBLISHED["morris_askew_power_range"],
                   "Morris & Askew 2010 (J Exp Biol 213:2770, abstract): cockatiel 40-120 W/kg over 0-16 m/s",
                   (0.3, 1.2), verified=True,
                   outside="the model's slow flight is far costlier than the bird's: a rigid wing at a fixed 13 Hz "
                           "stalls where the bird folds and twists its wing, so its U is deeper"))
    out.append(row("minimum-power speed vs Tobalske (m/s)", V_mp, PUBLISHED["tobalske_min_power_speed_m_s"],
                   "Tobalske et al. 2003 (Nature 421:363), cockatiel: about 7 m/s, as recalled (their figure not read)", (0.6, 1.6),
                   outside=speed_why))
    return out


def summarise(table, speeds) -> dict:
    """The curve's metrics from the sweep's table: the numbers of the speeds that converged
    (``speeds_m_s``, every list in their order) and each failed speed with its error."""
    done = {r["speed"]: r for r in table.rows if r["status"] == "done"}
    solved = [s for s in speeds if s in done]
    col = lambda k: [done[s][k] for s in solved]   # noqa: E731
    if len(solved) < 3:
        raise RuntimeError("bird_power_curve: fewer than three speeds converged: " + "; ".join(
            f"{r['speed']} m/s: {r['error']}" for r in table.rows if r["status"] != "done"))
    V_mp, i = minimum(solved, [done[s]["air_power_W"] for s in solved])
    b = COCKATIEL
    return {"speeds_m_s": solved, "failed": {str(r["speed"]): r["error"] for r in table.rows if r["status"] != "done"},
            "air_power_W": col("air_power_W"), "positive_drive_power_W": col("positive_drive_power_W"),
            "pennycuick_W": col("pennycuick_W"),
            "min_power_speed_m_s": V_mp, "min_index": i, "min_power_W": done[solved[i]]["air_power_W"],
            "pennycuick_least_power_speed_m_s": least_power_speed(b.mass, b.span, b.wing_area, _flier.RHO, _flier.G0),
            "speed_verified_m_s": col("speed_verified_m_s"), "objective": col("objective"),
            "objective_terms": col("objective_terms"),
            "ipopt_status_per_speed": col("ipopt_status"), "iterations": col("ipopt_iterations"),
            "solve_times_s": col("solve_time_s"), "verify_max_abs": max(done[s]["verify_max_abs"] for s in solved),
            "energy_balance_max_rel": max(done[s]["energy_balance_max_rel"] for s in solved),
            "flap_amplitude_deg": col("flap_amplitude_deg"), "tip_strouhal": col("tip_strouhal"),
            "stalled_fraction": col("stalled_fraction"), "stalled_fraction_arm": col("stalled_fraction_arm"),
            "stalled_fraction_hand": col("stalled_fraction_hand"), "jerk_share": col("jerk_share"),
            "jerk_share_max": max(done[s]["jerk_share"] for s in solved), "pitch_deg_start": col("pitch_deg_start"),
            **{f"{j}_max_deg": col(f"{j}_max_deg") for j in ("arm", "hand", "tail")},
            "continuation_per_speed": col("continuation"), "smooth": SMOOTH, "mass_kg": b.mass, "span_m": b.span,
            "wing_area_m2": b.wing_area, "frequency_Hz": b.frequency}


def curve_figure(m: dict):
    """Air power and positive drive power against speed, with Pennycuick's ideal (and its
    parts), the minimum-power speeds, the failed speeds and Tobalske's minimum (unverified)."""
    import matplotlib.pyplot as plt
    b, V = COCKATIEL, np.asarray(m["speeds_m_s"])
    fine = np.linspace(1.5, 14.5, 200)
    ideal = [ideal_power(b.mass, b.span, b.wing_area, v, _flier.RHO, _flier.G0) for v in fine]
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(V, m["air_power_W"], "o-", label="phocp: mean power into the air (re-simulated)")
    ax.plot(V, m["positive_drive_power_W"], "s--", label="phocp: positive drive work per time")
    ax.plot(fine, [p["total_W"] for p in ideal], "k-", label="Pennycuick ideal (induced + profile)")
    ax.plot(fine, [p["induced_W"] for p in ideal], "k:", lw=0.8, label="  induced")
    ax.plot(fine, [p["profile_W"] for p in ideal], "k-.", lw=0.8, label="  profile")
    ax.axvline(m["min_power_speed_m_s"], color="C0", lw=0.8, label=f"phocp V_mp {m['min_power_speed_m_s']:.1f} m/s")
    ax.axvline(m["pennycuick_least_power_speed_m_s"], color="k", lw=0.8, ls="--",
               label=f"Pennycuick V_mp {m['pennycuick_least_power_speed_m_s']:.1f} m/s")
    ax.axvline(PUBLISHED["tobalske_min_power_speed_m_s"], color="C3", lw=0.8, ls=":",
               label="Tobalske et al. 2003 cockatiel minimum ~7 m/s (unverified)")
    failed = [float(s) for s in m["failed"]]
    if failed:
        ax.plot(failed, np.full(len(failed), 0.03), "x", color="C3", ms=10, transform=ax.get_xaxis_transform(),
                label="did not converge")
    ax.set_xlabel("flight speed [m/s]")
    ax.set_ylabel("power [W]")
    ax.set_yscale("log")
    ax.set_ylim(0.1, None)
    ax.legend(fontsize=7)
    ax.set_title(f"Cockatiel ({b.mass * 1e3:.0f} g, {b.span:.2f} m, {b.frequency:.0f} Hz): power curve")
    fig.tight_layout()
    return fig


def headline(m: dict) -> str:
    P = m["air_power_W"]
    return (f"power curve of a {m['mass_kg'] * 1e3:.0f} g cockatiel over {m['speeds_m_s'][0]:g}-{m['speeds_m_s'][-1]:g} "
            f"m/s, {len(P)} trims warm-started along the speed ({len(m['failed'])} failed): least "
            f"{m['min_power_W']:.2f} W at {m['min_power_speed_m_s']:.1f} m/s (Pennycuick's V_mp "
            f"{m['pennycuick_least_power_speed_m_s']:.1f} m/s), {P[0]:.2f} W at the slowest, {P[-1]:.2f} W at the fastest")


def main(argv=None) -> dict:
    args = report.parse_args("bird_power_curve", argv, __doc__, sweeps=True)
    viz.use_backend(not args.no_show)
    speeds = list(QUICK_SPEEDS if args.quick else SPEEDS)
    grid = {"speed": speeds, "N": [N]}
    threads = {k: str(BLAS_THREADS) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    with report.Timer() as timer, mock.patch.dict(os.environ, threads):   # the workers inherit it
        table = ph.sweep(point, grid, out=args.out / "curve", chains=("speed", COCKATIEL.guess_speed),
                         scheduler=args.scheduler, workers=args.workers)
    metrics = summarise(table, speeds)
    metrics["wall_time_s"] = timer.s
    metrics["validation"] = rows(metrics)
    report.write_summary(args, metrics, {"flier": _flier.asdict(COCKATIEL), "published": PUBLISHED,
                                         "air_density": _flier.RHO, "speeds_m_s": speeds},
                         {"transcription": "direct collocation, legendre", "N": N, "degree": _flier.DEGREE,
                          "orbit": "x periodic at the fixed speed, symmetric, left = right at every point",
                          "objective": f"mean air power + {SMOOTH:.3g} jerk (JERK_SHARE {JERK_SHARE:g}), "
                                       f"cold through {', '.join(f'{w:g}' for w in COLD_WEIGHTS)}",
                          "warm_start": f"chain along the speed from {COCKATIEL.guess_speed} m/s outward"})
    viz.save(curve_figure(metrics), args.out / "power_curve.png")
    best = table.where(speed=metrics["speeds_m_s"][metrics["min_index"]])[0]
    report.save_motion(args, ph.load_result(best["result"]))
    return report.finish(metrics)


if __name__ == "__main__":
    main()
