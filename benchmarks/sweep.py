"""ph.sweep on this machine: the bat_turn_map on 1 and 2 local workers, and the cost of the map itself.

- ``speedup_2_workers``: wall time of the map of 9 targets x 2 flap amplitudes (two
  continuation chains of 9 warm-started optima, ``problems/bat_turn_map.py``'s ``point``)
  on a local cluster of 1 worker over that on 2 workers, each from a fresh directory, the
  cluster's start and close included (the median of ``--repeat`` interleaved runs), for
  two layouts of the chains (``LAYOUTS``): along the targets from 1 deg, as
  ``bat_turn_map`` runs them, and outward from 10 deg (``bat_turn``'s target) both ways;
- ``speedup_bound_from_chains``: on 2 workers, the points' summed time over that of the
  longest path of points that run one after the other (a chain, or the start and the
  longer side of an outward chain): the speed-up if the map cost nothing and the cluster
  started at once; the chains are unequal (their optima take different numbers of IPOPT
  iterations), so it is below 2;
- ``outward_over_along_objective``: the outward layout's optimum over the one along the
  axis at each point (continuation is path-dependent: the two may reach different optima);
- ``points_s_1_over_2_workers``: the points' summed time on 1 worker over that on 2: at
  most 1 on a steady machine (on 1 worker a point has the other core's caches and memory
  bandwidth to itself); above 1, the machine slowed during the 1-worker runs and the
  speed-up is overstated;
- ``overhead_per_point_s``: what the map adds to the points' own time: for the bat map
  (wall time x workers - the points' summed time) / points, cluster start included; and
  for maps of points that do nothing on 2 workers (``--noop`` and a quarter of it), the
  wall time per added point (scheduling, task transfer, the atomic write of each point) and
  the cluster's start and close (``cluster_start_and_close_s``);
- ``projection_1000_points_64_cores``: from the measured mean cost of an optimum and the
  per-point overhead, the time of 1,000 independent points on 64 cores.

Timed runs need a quiet machine (two idle cores); ``--quick`` (3 targets, N = 16, 40 no-op
points) only checks that the benchmark runs and writes nothing unless ``--out`` is given.

    python benchmarks/sweep.py [--repeat 3] [--out results/benchmarks/sweep.json]
    python benchmarks/sweep.py --quick
"""
from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import phocp as ph  # noqa: E402
from phocp.problems import bat_turn, bat_turn_map  # noqa: E402
from phocp.outputs.sweep import _chains, point_key  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FLAP_PEAKS_DEG = (45.0, 40.0)
LAYOUTS = {"along the targets from the first": "target_deg",
           "outward from bat_turn's target": ("target_deg", bat_turn.TARGET_DEG)}


def noop(i: int) -> dict:
    """A point that costs nothing: what is left is the map's own cost."""
    return {"twice": 2.0 * i}


def longest_path_s(table, chains) -> float:
    """The summed time of the longest path of points that must run one after the other."""
    wall = {point_key({a: r[a] for a in table.axes}): r["wall_s"] for r in table.rows}
    ends = {}
    for chain in _chains(table.axes, [{a: r[a] for a in table.axes} for r in table.rows], chains):
        for p, start in chain:              # a point's start comes before it in the chain
            ends[point_key(p)] = wall[point_key(p)] + (ends[point_key(start)] if start else 0.0)
    return max(ends.values())


def timed_map(fn, grid, workers: int, chains=None) -> dict:
    out = Path(tempfile.mkdtemp(prefix="phocp-sweep-bench-"))
    try:
        t0 = time.perf_counter()
        table = ph.sweep(fn, grid, out=out, workers=workers, chains=chains, progress=False)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)
    failed = [r for r in table.rows if r["status"] != "done"]
    if failed:
        raise RuntimeError(f"benchmark map: {len(failed)} points failed: {failed[0]['error']}")
    points_s = float(sum(r["wall_s"] for r in table.rows))
    return {"workers": workers, "points": len(table), "wall_s": wall, "points_s": points_s,
            "longest_path_s": longest_path_s(table, chains),
            "overhead_per_point_s": (wall * workers - points_s) / len(table),
            "ipopt_iterations": [r.get("ipopt_iterations") for r in table.rows],
            "objective": [r.get("objective") for r in table.rows]}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="a short check that it runs (writes nothing)")
    p.add_argument("--noop", type=int, default=400, help="points of the no-op map")
    p.add_argument("--out", default=None, help="default results/benchmarks/sweep.json (not with --quick)")
    args = p.parse_args(argv)
    targets = bat_turn_map.QUICK_TARGETS_DEG if args.quick else bat_turn_map.TARGETS_DEG
    N = bat_turn.QUICK_N if args.quick else bat_turn.N
    repeat, n_noop = (1, 40) if args.quick else (args.repeat, args.noop)
    grid = {"target_deg": list(targets), "flap_peak_deg": list(FLAP_PEAKS_DEG), "N": [N]}
    layouts = {name: (c if not isinstance(c, tuple) or c[1] in targets else (c[0], targets[len(targets) // 2]))
               for name, c in LAYOUTS.items()}       # --quick: the middle of its targets
    bat_turn_map.point(targets[0], N)         # fill the compile cache (once per machine)
    runs = {(name, w): [] for name in layouts for w in (1, 2)}
    for _ in range(repeat):                   # interleaved: a load change hits every run
        for name, w in runs:
            runs[name, w].append(timed_map(bat_turn_map.point, grid, w, chains=layouts[name]))
    per_layout = {}
    for name, chains in layouts.items():
        one, two = runs[name, 1], runs[name, 2]
        wall = [float(np.median([r["wall_s"] for r in rs])) for rs in (one, two)]
        per_layout[name] = {
            "chains": chains, "wall_1_worker_s_median": wall[0], "wall_2_workers_s_median": wall[1],
            "speedup_2_workers": wall[0] / wall[1],
            "same_optima_1_and_2_workers": all(r["objective"] == one[0]["objective"] for r in one + two),
            "points_s_1_over_2_workers": float(np.median([r["points_s"] for r in one])
                                               / np.median([r["points_s"] for r in two])),
            "speedup_bound_from_chains": float(np.median([r["points_s"] / r["longest_path_s"] for r in two])),
            "overhead_per_point_s": {f"bat_map_{w}_worker{'s' * (w > 1)}": float(np.median(
                [r["overhead_per_point_s"] for r in rs])) for w, rs in ((1, one), (2, two))},
            "ipopt_iterations": one[0]["ipopt_iterations"], "objective": one[0]["objective"]}
    along, outward = (per_layout[n]["objective"] for n in layouts)
    small = max(n_noop // 4, 1)               # two sizes: the marginal cost and the start
    noop_runs = [(timed_map(noop, {"i": list(range(n_noop))}, 2), timed_map(noop, {"i": list(range(small))}, 2))
                 for _ in range(repeat)]
    marginal = float(np.median([(a["wall_s"] - b["wall_s"]) / (n_noop - small) for a, b in noop_runs]))
    startup = float(np.median([b["wall_s"] - small * marginal for _, b in noop_runs]))
    per_point = float(np.median([r["points_s"] / r["points"] for rs in runs.values() for r in rs]))
    waves = math.ceil(1000 / 64)
    projection = startup + waves * per_point + 1000 * marginal
    out = {
        "problem": "bat_turn_map point", "targets_deg": list(targets), "flap_peaks_deg": list(FLAP_PEAKS_DEG),
        "N": N, "repeat": repeat,
        "quick": args.quick, "cores": os.cpu_count(), "load_average_at_end": os.getloadavg(),
        "speedup_2_workers": {name: v["speedup_2_workers"] for name, v in per_layout.items()},
        "layouts": per_layout,
        "outward_over_along_objective": [b / a for a, b in zip(along, outward)],
        "point_cost_s_mean": per_point,
        "noop_map_2_workers_marginal_wall_s": marginal,
        "cluster_start_and_close_s": startup,
        "noop_points": [n_noop, small],
        "projection_1000_points_64_cores": {
            "s": projection,
            "note": (f"1,000 independent points of {per_point:.2f} s each (the measured mean cost of "
                     f"an optimum here) on 64 single-threaded workers: the cluster's start "
                     f"({startup:.1f} s here), {waves} waves of one point each ({waves * per_point:.0f} s) "
                     f"and the map's own cost, {marginal * 1e3:.1f} ms of wall time per point (measured on "
                     f"2 workers, counted as if it did not overlap): {projection:.0f} s. Chains of "
                     f"length L run their points in turn: 1,000 / L chains take about "
                     f"ceil(1000 / (64 L)) L waves")},
        "runs": {f"{name}, {w} worker(s)": rs for (name, w), rs in runs.items()},
        "noop_runs": [r for pair in noop_runs for r in pair],
    }
    if args.out is not None or not args.quick:
        path = Path(args.out) if args.out is not None else ROOT / "results" / "benchmarks" / "sweep.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(out, indent=1))
    for name, v in per_layout.items():
        print(f"bat_turn_map {len(targets)} targets x {len(FLAP_PEAKS_DEG)} flap amplitudes (N = {N}), "
              f"chains {name}: 1 worker {v['wall_1_worker_s_median']:.1f} s, 2 workers "
              f"{v['wall_2_workers_s_median']:.1f} s, speed-up {v['speedup_2_workers']:.2f}x (same optima: "
              f"{v['same_optima_1_and_2_workers']}; at most {v['speedup_bound_from_chains']:.2f}x from the "
              f"chains' lengths)")
    print(f"outward / along optimum: {min(out['outward_over_along_objective']):.4f} to "
          f"{max(out['outward_over_along_objective']):.4f}; an optimum {per_point:.2f} s; map overhead per "
          f"point {marginal * 1e3:.1f} ms, cluster start {startup:.1f} s; 1,000 points on 64 cores ~{projection:.0f} s")
    return out


if __name__ == "__main__":
    main()
