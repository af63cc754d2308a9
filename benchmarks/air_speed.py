"""What the air costs: base_flapping (thesis 5.2, zero gravity) simulated 20 s in vacuum and
with 8 strips per wing, in still air and in a 5 m/s head wind, at the same error targets.
The body is free, so the wind blows it downstream (4.8 m/s after 20 s): the head-wind run
starts in attached flow and ends close to still air.

For each model and target (1e-6, 1e-9) and each ratio atol / rtol in ``ATOL_RATIOS``, the
loosest rtol (a half-decade ladder) whose error, the energy balance over the largest energy
in it (the peak kinetic energy, or the work done, the air's included), is under the target;
each of these settings is then timed (the median of ``--repeat`` interleaved runs) with the
defaults a user gets (method "auto") and with ``compile=True`` (C compiled from the model,
cached on disk; the first, compiling call is not timed), and a row gives the fastest. The
ratio air / vacuum in each column is the cost of the port (the target: at most 2).

Where the steps go in still air (``still_air_steps_vs_eps``): the integrator's steps at one
tolerance as the regularisation speed ``eps`` of :class:`phocp.aero.Air` grows from 1e-3 m/s
(the default) past the wing tips' peak speed (0.25 m/s): drag ``q u`` with
``q = sqrt(u^2 + eps^2)`` turns from quadratic, whose reversing stroke forces every odd
harmonic of the flapping, into linear, a single harmonic, and the steps fall to the vacuum's.

    python benchmarks/air_speed.py [--repeat 5] [--out results/benchmarks/air_speed.json] [--quick]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "problems"))

import base_flapping  # noqa: E402

import phocp as ph  # noqa: E402
from phocp import aero  # noqa: E402

TARGETS = (1e-6, 1e-9)
LADDER = 10.0 ** -np.arange(5.0, 13.5, 0.5)
STRIPS, WINDS = 8, (0.0, 5.0)
COLUMNS = {"default": None, "compiled": True}   # simulate's own default, and compile=True
ATOL_RATIOS = (1e-2, 1e-4, 1e-6)                # atol = rtol * ratio: the states' scales differ
EPS_M_S, EPS_RTOL = (1e-3, 0.05, 0.25, 1.0, 10.0), 3.16e-8


def model(wind: float | None) -> ph.Model:
    """base_flapping in zero gravity; with ``wind`` (m/s, a head wind) in air."""
    m = base_flapping.build(gravity=0.0, compensate=False)
    if wind is not None:
        m.air(aero.Air(1.225, wind=(-wind, 0.0, 0.0)))
        for side, s in (("L", 1.0), ("R", -1.0)):
            m.aero(f"wing_{side}", aero.Surface(0.5, 0.2, "y" if s > 0 else "-y", "z", root=(0.0, -s * 0.25, 0.0),
                                                strips=STRIPS), coefficients=aero.ThinAirfoil(5.0))
    return m


def error(res) -> float:
    """The energy balance over the largest energy in it: the peak kinetic energy, or the work
    done on the model (in air the wings' drag takes out many times the kinetic energy over
    20 s, and the integrated work's error is relative to that)."""
    scale = max(np.abs(res.kinetic()).max(), np.abs(res.work()).max())
    return float(np.abs(res.energy_balance()).max() / scale)


def steps_vs_eps(t_final: float) -> dict:
    """Steps at ``EPS_RTOL`` in vacuum and in still air for each ``eps`` (m/s)."""
    def steps(m):
        res = ph.simulate(m, t_final, dt=0.01, rtol=EPS_RTOL, atol=EPS_RTOL * 1e-4, progress=False)
        return res.meta["steps"]
    out = {"rtol": EPS_RTOL, "vacuum": steps(model(None))}
    for eps in EPS_M_S:
        out[f"eps {eps:g} m/s"] = steps(model(0.0).air(aero.Air(1.225, eps=eps)))
    return out


def run(system, tol, t_final, compile=None):
    kw = {} if compile is None else {"compile": compile}
    t0 = time.perf_counter()
    res = ph.simulate(system, t_final, dt=0.01, rtol=tol[0], atol=tol[1], progress=False, **kw)
    return time.perf_counter() - t0, error(res)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--quick", action="store_true", help="2 s, 1 repeat, written to a temporary file")
    p.add_argument("--out", default=str(ROOT / "results" / "benchmarks" / "air_speed.json"))
    args = p.parse_args(argv)
    t_final, repeat = (2.0, 1) if args.quick else (20.0, args.repeat)
    if args.quick and args.out == p.get_default("out"):
        import tempfile
        args.out = str(Path(tempfile.mkdtemp()) / "air_speed.json")
    systems, setting, assemble_s = {}, {}, {}
    names = {"vacuum": None, **{f"air, wind {w:g} m/s": w for w in WINDS}}
    for name, wind in names.items():
        t0 = time.perf_counter()
        systems[name] = ph.assemble(model(wind))
        assemble_s[name] = time.perf_counter() - t0
        for target in TARGETS:   # per atol ratio, the loosest rtol that reaches the target
            for ratio in ATOL_RATIOS:
                for rtol in LADDER:
                    tol = (float(rtol), float(rtol * ratio))
                    _, err = run(systems[name], tol, t_final)
                    if err < target:
                        setting.setdefault((name, target), []).append((tol, err))
                        break
    for (name, _), tols in setting.items():  # compile (and cache) before timing
        for tol, _ in tols:
            run(systems[name], tol, t_final, compile=True)
    times = {}
    for _ in range(repeat):
        for (name, target), tols in setting.items():
            for tol, _ in tols:
                for c, flag in COLUMNS.items():
                    times.setdefault((name, target, c, tol), []).append(run(systems[name], tol, t_final, flag)[0])
    best = {}   # (name, target, column): the fastest setting's (median, tol, error, times)
    for (name, target), tols in setting.items():
        for c in COLUMNS:
            best[name, target, c] = min((float(np.median(times[name, target, c, tol])), tol, err,
                                         times[name, target, c, tol]) for tol, err in tols)
    rows = []
    for target in TARGETS:
        for name in names:
            for c in COLUMNS:
                if (name, target, c) not in best:
                    continue
                wall, tol, err, all_s = best[name, target, c]
                row = {"target": target, "model": name, "run": c, "rtol": tol[0], "atol": tol[1],
                       "error": err, "wall_s_median": wall, "wall_s_all": all_s}
                if ("vacuum", target, c) in best:
                    row["over_vacuum"] = wall / best["vacuum", target, c][0]
                rows.append(row)
    out = {"model": "base_flapping, zero gravity, 20 s, outputs every 0.01 s", "strips_per_wing": STRIPS,
           "coefficients": "ThinAirfoil(aspect_ratio=5)", "t_final": t_final,
           "repeat": repeat, "atol_ratios": ATOL_RATIOS, "assemble_s": assemble_s, "rows": rows,
           "states": {k: len(s.x_names) for k, s in systems.items()},
           "still_air_steps_vs_eps": steps_vs_eps(t_final)}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1))
    for r in rows:
        print(f"target {r['target']:.0e} {r['model']:>18} {r['run']:>8}: {r['wall_s_median'] * 1e3:7.1f} ms "
              f"(rtol {r['rtol']:.1e}, atol {r['atol']:.0e}, error {r['error']:.0e})"
              + (f", x{r['over_vacuum']:.2f} of vacuum" if "over_vacuum" in r else ""))
    print("still air, steps at rtol %g: " % EPS_RTOL + ", ".join(
        f"{k} {v}" for k, v in out["still_air_steps_vs_eps"].items() if k != "rtol"))
    print(f"wrote {args.out}")
    return out


if __name__ == "__main__":
    main()
