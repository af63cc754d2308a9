"""Robotic bat: least positive work against the yaw per wingbeat, the map of what a turn costs (thesis 5.11, table 5.10, optimal control).

Objective: the minimum positive actuator work of a wingbeat that yaws the body by a
target angle, for targets from 1 to 20 deg per wingbeat, each optimum warm-started from
its neighbour's (primal and dual), with the thesis's hand-made profile on the same plot.

Setup: the problem of ``bat_turn`` (same model, controls, ranges, objective and
transcription: Legendre, N = 40, degree 3); only the target changes. The first target
starts from the hand-made profiles, every later one from the previous optimum.

Notes: mirror symmetry makes the cost of a turn to the right that of the same turn to
the left, so only positive targets are solved. The prescribed flap's own work is in every
point: the curve starts at what flapping alone costs, and small turns come almost free.
Works are measured on the re-simulated optimum (as in ``bat_turn``). IPOPT's warm start
from a neighbour (``phocp.ocp.solution.WARM_START``) takes about 30 % fewer iterations
than cold solves from the hand-made profiles, and reaches optima at least as good at
every target; neighbouring optima differ in which joint limits are active, so the bound
multipliers are pushed well away from zero. The targets are one continuation chain of
:func:`phocp.sweep` (``results/bat_turn_map/map/``: a directory per target with its record,
motion and warm start); ``--scheduler ADDRESS`` runs it on a Dask cluster. A run stopped
midway keeps the targets it solved (``results/bat_turn_map.failed/map/``), and the next
``phocp run bat_turn_map`` goes on from them.
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import ocp
from phocp.outputs import report, viz

try:
    from . import _bat, bat_rotate, bat_turn
except ImportError:  # run as a script
    import _bat
    import bat_rotate
    import bat_turn

THESIS = "5.11, table 5.10 (optimal control)"
TARGETS_DEG = (1.0, 2.5, 5.0, 7.5, 10.0, 12.5, 15.0, 17.5, 20.0)
QUICK_TARGETS_DEG = (2.0, 5.0, 8.0)


def build(target_deg: float = bat_turn.TARGET_DEG):
    """The problem of one point of the map (that of ``bat_turn``)."""
    return bat_turn.build(target_deg)


def headline(m: dict) -> str:
    w = dict(zip(m["targets_deg"], m["positive_work_J"]))
    return (f"least positive work vs yaw per wingbeat, {len(w)} warm-started optima from "
            f"{min(w):g} to {max(w):g} deg: {min(w.values()) * 1e3:.1f} to {max(w.values()) * 1e3:.1f} mJ "
            f"(hand profile {m['hand_profile_work'] * 1e3:.1f} mJ at {m['hand_profile_yaw_per_beat_deg']:.2f} deg); "
            f"{m['ipopt_iterations']} IPOPT iterations in all")


def summarise(args, method, targets, rows: list[dict], hand: dict, **extra) -> dict:
    """Write the summary of the targets solved so far (all of them, or those before a failed
    or interrupted one: ``complete`` says which) and return its metrics."""
    statuses = [r["ipopt_status"] for r in rows]
    metrics = {
        "complete": len(rows) == len(targets),
        "targets_deg": [r["target_deg"] for r in rows],
        "positive_work_J": [r["positive_work_J"] for r in rows],
        "objective": [r["objective"] for r in rows],
        "achieved": [r["achieved"] for r in rows],
        "iterations": [r["ipopt_iterations"] for r in rows],
        "verify": [r["verify_max_abs"] for r in rows],
        "solve_times_s": [r["solve_time_s"] for r in rows],
        "ipopt_status": next((s for s in statuses if s != "Solve_Succeeded"), "Solve_Succeeded"),
        "ipopt_iterations": int(sum(r["ipopt_iterations"] for r in rows)),
        "solve_time_s": float(sum(r["solve_time_s"] for r in rows)),
        "verify_max_abs": float(max((r["verify_max_abs"] for r in rows), default=np.nan)),
        "intervals": method.N, "degree": method.degree,
        "hand_profile_yaw_per_beat_deg": hand["yaw_per_beat_deg"],
        "hand_profile_work": hand["positive_work_per_beat_J"],
        **extra,
    }
    report.write_summary(args, metrics,
                         {"bat": _bat.describe(), "controls": list(_bat.CONTROLS),
                          "objective": "positive work (slacks) + jerk", "jerk_weight": bat_turn.JERK_WEIGHT},
                         {"transcription": f"direct collocation, {bat_turn.SCHEME}", "N": method.N,
                          "degree": method.degree, "warm_start": "previous target's optimum (primal and dual)",
                          "first_guess": "the thesis's hand-made profiles", "targets_deg": list(targets)})
    return metrics


def point(target_deg: float, N: int, flap_peak_deg: float = _bat.FLAP_PEAK_DEG, previous=None) -> dict:
    """One point of the map: the optimum at ``target_deg`` (N intervals, flap peak
    ``flap_peak_deg``), warm-started from ``previous["state"]`` (the prior target's optimum,
    primal and dual) or, at the start of a chain, from the hand-made profiles; its figures,
    its motion (re-simulated) and its warm start for the next target."""
    method = ocp.DirectCollocation(N=N, degree=bat_turn.DEGREE, scheme=bat_turn.SCHEME)
    guess = _bat.hand_guess() if previous is None else previous["state"]
    sol = bat_turn.solve(target_deg, method, guess=guess, flap_peak_deg=flap_peak_deg)
    m, ver = bat_turn.measure(sol)
    light = ver.result.subset(report.MOTION_KINDS, max(1, len(ver.result.t) // report.MOTION_SAMPLES))
    return dict(m, result=light, state=sol.warm_start())


def _solved(table) -> list[dict]:
    """The rows of the targets solved, in order."""
    return [r for r in table.rows if r["status"] == "done"]


def main(argv=None) -> dict:
    args = report.parse_args("bat_turn_map", argv, __doc__, sweeps=True)
    viz.use_backend(not args.no_show)
    targets = QUICK_TARGETS_DEG if args.quick else TARGETS_DEG
    method = ocp.DirectCollocation(N=bat_turn.QUICK_N if args.quick else bat_turn.N,
                                   degree=bat_turn.DEGREE, scheme=bat_turn.SCHEME)
    grid = {"target_deg": list(targets), "N": [method.N]}
    with report.Timer() as timer:
        hand = bat_rotate.hand_profile_metrics()
        try:                                  # one chain: each target from its neighbour's optimum
            table = ph.sweep(point, grid, out=args.out / "map", chains="target_deg",
                             scheduler=args.scheduler, workers=args.workers)
        except KeyboardInterrupt:
            summarise(args, method, targets, _solved(ph.sweep_table(grid, args.out / "map")), hand)
            raise
        rows = _solved(table)
        if len(rows) < len(targets):          # keep the targets solved, then say which failed
            summarise(args, method, targets, rows, hand)
            raise RuntimeError("bat_turn_map: " + "; ".join(f"target {r['target_deg']} deg: {r['error']}"
                                                  for r in table.rows if r["status"] != "done"))
    metrics = summarise(args, method, targets, rows, hand, wall_time_s=timer.s)
    fig = viz.overlay([
        ("positive work per wingbeat [mJ]", {
            "optimum (re-simulated)": (list(targets), 1e3 * np.array(metrics["positive_work_J"])),
            "thesis's hand-made profile": ([hand["yaw_per_beat_deg"]], [1e3 * hand["positive_work_per_beat_J"]])}),
        ("IPOPT iterations", {"warm-started from the previous target": (list(targets), metrics["iterations"])}),
    ], "Bat: what a turn costs (least positive work, warm-started)")
    for ax in fig.axes:
        for line in ax.lines:
            line.set_marker("o")
    fig.axes[0].lines[1].set_markersize(9)
    fig.axes[-1].set_xlabel("yaw per wingbeat [deg]")
    viz.save(fig, args.out / "work_map.png")
    report.save_motion(args, ph.load_result(rows[-1]["result"]))  # the largest turn
    return report.finish(metrics)


if __name__ == "__main__":
    main()
