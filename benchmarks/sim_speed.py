"""Wall time to simulate 20 s of base_flapping (thesis 5.2) at rtol 1e-6 and 1e-8.

Medians of 5 runs, interleaved, each method against the others in the same run (machines
are shared and noisy, so the ratios mean more than the seconds). Assembly (building the
CasADi functions) and integrator construction are timed apart from integration.

    python benchmarks/sim_speed.py [--repeat 5] [--out results/benchmarks/sim_speed.json]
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


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--out", default=str(ROOT / "results" / "benchmarks" / "sim_speed.json"))
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    system = ph.assemble(base_flapping.build())
    assemble_s = time.perf_counter() - t0
    cases = [(m, r) for r in (1e-6, 1e-8) for m in ("cvodes", "idas")]
    times = {c: [] for c in cases}
    errors = {}
    for _ in range(args.repeat):
        for method, rtol in cases:
            t0 = time.perf_counter()
            res = ph.simulate(system, 20.0, 0.01, rtol=rtol, atol=rtol * 1e-4, method=method)
            times[method, rtol].append(time.perf_counter() - t0)
            errors[method, rtol] = float(np.max(np.abs(res.energy_balance())) / np.max(res.kinetic()))
    rows = []
    for (method, rtol), ts in times.items():
        rows.append({"model": "base_flapping", "method": method, "rtol": rtol,
                     "wall_s_median": float(np.median(ts)), "wall_s_all": ts,
                     "energy_balance_rel": errors[method, rtol]})
    for r in rows:
        base = np.median(times["cvodes", r["rtol"]])
        r["ratio_to_cvodes"] = r["wall_s_median"] / base
    out = {"assemble_s": assemble_s, "repeat": args.repeat, "rows": rows,
           "note": "wall time includes building the integrator and sampling 2001 outputs"}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1))
    print(f"assemble: {assemble_s * 1e3:.1f} ms")
    for r in rows:
        print(f"{r['method']:>6} rtol={r['rtol']:.0e}: median {r['wall_s_median'] * 1e3:7.1f} ms "
              f"(x{r['ratio_to_cvodes']:.2f} of cvodes), energy balance {r['energy_balance_rel']:.1e}")
    return out


if __name__ == "__main__":
    main()
