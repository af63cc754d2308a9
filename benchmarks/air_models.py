"""What each of the air's models costs: base_flapping (thesis 5.2, zero gravity) in a 5 m/s
head wind with 8 strips per wing, as quasi-steady strips, with the Wagner lag
(``unsteady``) and with the lifting line over both wings; and in still air (hovering, where
axial momentum holds) as strips and with blade-element momentum inflow over the stroke
(``Inflow(swept=60 deg)``); against the vacuum model, all measured in the same run:

- ``eval_us``: one evaluation of the explicit dynamics (CasADi's virtual machine: one call
  of the function mapped over 2000 start states, so no Python per evaluation; the median
  of ``--repeat``);
- ``sim_s``: ``phocp.simulate`` over 2 s at rtol 1e-8 (uncompiled, the median of
  ``--repeat`` runs), and its ratio to vacuum's and to the strips'.

    python benchmarks/air_models.py [--repeat 5] [--out results/benchmarks/air_models.json]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "problems"))

import base_flapping  # noqa: E402

import phocp as ph  # noqa: E402
from phocp import aero  # noqa: E402

STRIPS, WIND, T_FINAL, RTOL, EVALS = 8, 5.0, 2.0, 1e-8, 2000


def model(kind: str) -> ph.Model:
    """base_flapping with the air of ``kind``: vacuum, strips, unsteady, lifting line, inflow."""
    m = base_flapping.build(gravity=0.0, compensate=False)
    if kind == "vacuum":
        return m
    m.air(aero.Air(1.225, wind=(0.0 if kind in ("strips, still air", "inflow") else -WIND, 0.0, 0.0)))
    section = aero.ThinAirfoil(5.0) if kind.startswith("strips") else aero.ThinAirfoil(None)
    for side, s in (("L", 1.0), ("R", -1.0)):
        m.aero(f"wing_{side}", aero.Surface(0.5, 0.2, "y" if s > 0 else "-y", "z", root=(0.0, -s * 0.25, 0.0),
                                            strips=STRIPS), coefficients=section,
               unsteady=kind in ("unsteady", "lifting line"),
               inflow={"lifting line": aero.LiftingLine(), "inflow": aero.Inflow(np.radians(60.0))}.get(kind))
    return m


def measure(kind: str, repeat: int) -> dict:
    system = ph.assemble(model(kind))
    e = system.explicit()
    f = ca.Function("rhs", [e["t"], e["x"], e["u"]], [e["ode"]]).map(EVALS)   # one call, no Python per evaluation
    X, U = np.tile(system.x0[:, None], EVALS), np.zeros((e["u"].numel(), EVALS))
    batch = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f(np.zeros(EVALS), X, U)
        batch.append((time.perf_counter() - t0) / EVALS * 1e6)
    sims = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        ph.simulate(system, T_FINAL, dt=0.01, rtol=RTOL, progress=False, compile=False)
        sims.append(time.perf_counter() - t0)
    return {"states": len(system.x_names), "eval_us": float(np.median(batch)), "sim_s": float(np.median(sims))}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--out", default=str(ROOT / "results" / "benchmarks" / "air_models.json"))
    args = p.parse_args(argv)
    kinds = ("vacuum", "strips", "unsteady", "lifting line", "strips, still air", "inflow")
    rows = {kind: measure(kind, args.repeat) for kind in kinds}
    for kind, r in rows.items():   # against the strips in the same air
        base = rows["strips, still air" if kind == "inflow" else "strips"]
        r["sim_vs_vacuum"] = r["sim_s"] / rows["vacuum"]["sim_s"]
        r["sim_vs_strips"] = r["sim_s"] / base["sim_s"]
        r["eval_vs_strips"] = r["eval_us"] / base["eval_us"]
    out = {"model": "base_flapping, zero gravity, 5 m/s head wind", "strips_per_wing": STRIPS,
           "t_final": T_FINAL, "rtol": RTOL, "repeat": args.repeat, "rows": rows}
    Path(args.out).write_text(json.dumps(out, indent=1))
    for kind, r in rows.items():
        print(f"{kind:17s} {r['states']:3d} states  eval {r['eval_us']:8.1f} us ({r['eval_vs_strips']:.2f} x strips)"
              f"  sim {r['sim_s']:.3f} s ({r['sim_vs_vacuum']:.2f} x vacuum, {r['sim_vs_strips']:.2f} x strips)")
    print(f"wrote {args.out}")
    return out


if __name__ == "__main__":
    main()
