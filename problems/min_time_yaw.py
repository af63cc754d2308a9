"""Robotic bat: the fastest 90 deg yaw reorientation under joint speed limits, a free-horizon optimal control (thesis 5.11, table 5.10).

Objective: starting at rest, turn the body by 90 deg about the vertical and come to rest
with the wings back in their start shape, as fast as the joints allow: every joint of
both wings (flap and sweep of the shoulder, elbow, wrist: 8 coordinates) is handed to the
optimiser, within joint ranges and rate limits.

Setup: the bat of ``problems/_bat.py`` (yaw and translations free, roll and pitch held,
gravity compensated). Ranges: flap +-50 deg (Colorado et al.'s robot), sweep, elbow and
wrist as ``_bat.RANGES_DEG``; rate limits ``RATES`` (rad/s). Start at rest, the shape (q and
qdot) periodic, the body's yaw at the end 90 deg, horizon free. Objective: the horizon,
plus a small penalty on the squared accelerations that makes the optimum unique.
Direct collocation, Legendre, degree 3, N = 100, after N = 25 and 50 (``GRIDS``, see
Notes); initial guess of the first: the thesis's hand-made flap, sweep and tuck profiles,
two wingbeats slowed to 1.6 s (so that they keep, nearly, to the rate limits).

Notes: with the rates at their limits the optimum is close to bang-bang in the joint
rates; the acceleration penalty rounds its corners, so that the collocation resolves them
(the optimum re-simulates to 1e-5); its share of the objective is reported
(``penalty_share``): a smaller weight gives a shorter time but sharper corners, which need
more intervals. Rate limits of 10 rad/s are those of hobby servos (60 deg in 0.1 s).
No air: the turn is inertial; the number of wing cycles is the optimiser's.

Three grids: each solve starts from the last optimum moved onto its grid, primal and
multipliers (:func:`phocp.ocp.refine`), so the N = 100 solve starts near its optimum with
a small barrier and takes about 30 iterations (``stages`` records every solve; about
88 + 185 + 32 in all, under half the wall time of one solve at N = 100). From the hand
profiles, N = 100 alone took 308 iterations, about 230 of them creeping at barrier
parameters of 1e-5 to 1e-6 with inertia corrections, to a slower local optimum (0.790 s
against 0.747 s). N = 25 alone is too coarse a start: its rate polynomials exceed the
limits by up to 70 % between the points where they are bounded (a 0.710 s turn), and N =
100 from it took 338 iterations. Scaling (the probe's rates are 1/40 to 1/80 of the
optimum's) is not the lever: with the rates scaled by their limits and the accelerations
by rate^2 / range, N = 100 alone took 206 iterations; with the optimum's own magnitudes, 232.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

import phocp as ph
from phocp import ocp, profiles
from phocp.outputs import report, viz

try:
    from . import _bat
except ImportError:  # run as a script
    import _bat

THESIS = "5.11, table 5.10 (minimum time)"
YAW_DEG = 90.0
FLAP_RANGE_DEG = 50.0
RATES = {"flap": 10.0, "sweep": 10.0, "elbow": 10.0, "wrist": 10.0}
HORIZON_GUESS, BEATS_GUESS = 1.6, 2
DEGREE = 3
GRIDS, QUICK_GRIDS = (25, 50, 100), (10, 20)   # intervals of the solves, coarse to fine
ACCEL_WEIGHT = 1e-7
CONTROLS = tuple(f"{j}_{s}" for s, _ in _bat.SIDES for j in ("shoulder", "elbow", "wrist"))


def build(yaw_deg: float = YAW_DEG) -> tuple[ph.Model, ocp.Problem]:
    model = _bat.build("min_time_yaw")
    problem = ocp.Problem(model, controls=CONTROLS,
                          horizon=ocp.FreeTime(guess=HORIZON_GUESS, lower=0.05, upper=10.0))
    flap = np.radians(FLAP_RANGE_DEG)
    for side, s in _bat.SIDES:
        r = _bat.ranges(s)
        problem.bounds(f"shoulder_{side}.rx", q=(-flap, flap), qdot=(-RATES["flap"], RATES["flap"]))
        for key, name in (("sweep", f"shoulder_{side}.rz"), ("elbow", f"elbow_{side}"), ("wrist", f"wrist_{side}")):
            problem.bounds(name, q=r[key], qdot=(-RATES[key], RATES[key]))
    problem.periodic().final(yaw=np.radians(yaw_deg))
    problem.minimize(ocp.FinalTime(), ACCEL_WEIGHT * ocp.Smoothness())
    return model, problem


def guess(horizon: float = HORIZON_GUESS, beats: int = BEATS_GUESS) -> dict:
    """The thesis's hand profiles, time-scaled to ``beats`` wingbeats over ``horizon``."""
    k = beats * _bat.PERIOD / horizon
    hand = _bat.hand_drives(True)

    def stretched(p):
        return profiles.Profile(lambda t: p(k * t), "angle", f"stretched {p.label}")
    out = {}
    for side, _ in _bat.SIDES:
        flap, sweep = hand[f"shoulder_{side}"].profile
        out[f"shoulder_{side}"] = [stretched(flap), stretched(sweep)]
        out[f"elbow_{side}"] = stretched(hand[f"elbow_{side}"].profile)
        out[f"wrist_{side}"] = stretched(hand[f"wrist_{side}"].profile)
    return out


def solve_on_grids(problem: ocp.Problem, grids=GRIDS) -> tuple[ocp.Solution, list]:
    """Solve on each grid of ``grids`` (intervals, coarse to fine), the first from the hand
    profiles, each next from the last optimum moved onto its grid (:func:`phocp.ocp.refine`);
    the last optimum and, per stage, its intervals, iterations, solve time and objective."""
    sol, stages = None, []
    for n in grids:
        tr = problem.transcribe(ocp.DirectCollocation(N=n, degree=DEGREE), ocp.Ipopt(compiled=True, max_iter=1000))
        sol = tr.solve(guess() if sol is None else ocp.refine(sol, tr))
        stages.append({"N": n, "ipopt_iterations": sol.stats.iterations, "solve_time_s": sol.stats.solve_time_s,
                       "build_time_s": sol.stats.build_time_s, "objective": sol.objective, "horizon_s": sol.horizon})
    return sol, stages


def headline(m: dict) -> str:
    return (f"fastest {m['achieved']:.0f} deg yaw under rate limits: {m['horizon_s']:.3f} s; IPOPT "
            f"{m['ipopt_iterations']} iterations at N = {m['intervals']} "
            f"({m['ipopt_iterations_all_stages']} on all grids), verified to {m['verify_max_abs']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("min_time_yaw", argv, __doc__)
    viz.use_backend(not args.no_show)
    _, problem = build()
    with report.Timer() as timer:
        sol, stages = solve_on_grids(problem, QUICK_GRIDS if args.quick else GRIDS)
        metrics, v = ocp.outcome(sol)
    method = sol.transcription.method
    res = v.result
    limits = {"shoulder": [RATES["flap"], RATES["sweep"]], "elbow": [RATES["elbow"]], "wrist": [RATES["wrist"]]}
    rate_use = max(float((np.abs(np.asarray(res.qdot(j)).reshape(len(res.t), -1)).max(axis=0)
                          / limits[j.split("_")[0]]).max()) for j in CONTROLS)
    metrics.update(horizon_s=sol.horizon, penalty_share=(sol.objective - sol.horizon) / sol.objective,
                   rate_limit_use_max=rate_use, stages=stages,
                   ipopt_iterations_all_stages=sum(st["ipopt_iterations"] for st in stages), wall_time_s=timer.s)
    report.write_summary(args, metrics,
                         {"bat": _bat.describe(), "yaw_deg": YAW_DEG, "flap_range_deg": FLAP_RANGE_DEG,
                          "rates_rad_s": RATES, "accel_weight": ACCEL_WEIGHT},
                         {"transcription": "direct collocation, legendre", "N": method.N, "degree": DEGREE,
                          "grids": list(QUICK_GRIDS if args.quick else GRIDS),
                          "initial_guess": f"hand profiles, {BEATS_GUESS} beats over {HORIZON_GUESS} s"})
    t = res.t
    viz.save(viz.time_plots(t, [
        ("flap [deg]", {s: np.degrees(res.q(f"shoulder_{s}")[:, 0]) for s in "LR"}),
        ("sweep [deg]", {s: np.degrees(res.q(f"shoulder_{s}")[:, 1]) for s in "LR"}),
        ("elbow, wrist [deg]", {f"{j} {s}": np.degrees(res.q(f"{j}_{s}")) for j in ("elbow", "wrist") for s in "LR"}),
        ("body yaw [deg]", {"yaw": np.degrees(np.unwrap(res.rpy("body")[:, 2]))}),
    ], f"Bat: fastest {YAW_DEG:g} deg yaw ({sol.horizon:.3f} s)"), args.out / "yaw.png")
    viz.save(viz.time_plots(t, [
        (f"{j} rate [rad/s]", {s: np.asarray(res.qdot(f"{j}_{s}")).reshape(len(t), -1)[:, 0] for s in "LR"})
        for j in ("shoulder", "elbow", "wrist")], "Bat: joint rates against their limits"), args.out / "rates.png")
    report.save_motion(args, res)
    return report.finish(metrics)


if __name__ == "__main__":
    main()
