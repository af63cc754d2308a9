"""Flexible wings: time at a fixed error for N = 16, 32, 64 sections per side, the ratio per
doubling of N, and where the time goes.

Two families (``models.py``), both simulated uncompiled (``phocp.simulate``) with two
methods each: the dense form's (the explicit ODE, as method "auto" took it before the sparse
form: CVODES Adams for flex_N, BDF for beam_N) and ``"idas-sparse"`` (IDAS on
:meth:`phocp.System.sparse`, every link's twist, twist rate and joint wrench an algebraic
unknown, CSparse's LU); each row records which of them "auto" now takes:

- ``flex_N``, compare.py's: every mode of the chain below 7.3 Hz, the lowest ones softening
  like 1/N^2, so each N is a limper wing. Not stiff: "auto" takes CVODES Adams with its
  fixed-point corrector, which solves no Newton system;
- ``beam_N``: the chain as a lumped cantilever beam (``models.beam``), whose modes converge
  as N grows while the highest grows like N^2: stiff, with over 24 unknowns, so "auto" takes
  "idas-sparse" (BDF with Newton, as on the explicit form, but with an O(N) Newton matrix).

For each family, method and N: the loosest rtol on a grid of quarter decades (10^(-k/4), atol = rtol 1e-4;
IDAS's error is ragged in rtol, so compare.py's half decades jump by 1.5 in time)
whose error is under ``--target`` (compare.py's error: the energy balance over the peak
kinetic energy and the total momentum's drift over the momentum the body exchanges, both
scales from the run itself), found by walking from the previous N's answer; then the median
wall time of ``--repeat`` runs at that setting, interleaved over N and method. The runs'
``meta["counters"]`` give the integrator's counters (steps, right-hand sides, Newton
iterations, linear-solver set-ups, failures); the right-hand side (and, for BDF
and IDAS, the Jacobian and the numeric factorisation of the Newton matrix by the run's
linear solver) are timed alone, each function evaluated ``MAPPED`` times in one call. A doubling's ratio is time(2N) / time(N); its factors are
the ratios of the steps and of the time per step.

    python benchmarks/flex_scaling.py [--t-final 5] [--repeat 3] [--out results/benchmarks/flex_scaling.json]
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import models  # noqa: E402
import runners  # noqa: E402

import phocp as ph  # noqa: E402

RTOLS = [10.0 ** (-k / 4) for k in range(20, 53)]   # 1e-5 ... 1e-13, quarter decades
FAMILIES = {"flex": models.flexible, "beam": models.beam}
METHODS = {"flex": ("cvodes", "idas-sparse"), "beam": ("cvodes-bdf", "idas-sparse")}


COMPILE = False   # the CasADi virtual machine: BDF's C would hold the dense Jacobian (minutes at N = 64)


def run(sim: runners.PhocpSim, rtol: float, t_final: float, dt: float, method: str) -> runners.Run:
    """One ``phocp.simulate`` at ``rtol`` by ``method``, uncompiled."""
    setting = {"rtol": rtol, "atol": rtol * 1e-4}
    t0 = time.perf_counter()
    try:
        res = ph.simulate(sim.system, t_final, dt, rtol=rtol, atol=rtol * 1e-4, progress=False,
                          compile=COMPILE, method=method)
    except ph.SimulationError as exc:
        return runners.Run("phocp", sim.spec.name, setting, time.perf_counter() - t0,
                           np.zeros(0), ok=False, message=str(exc)[:200])
    wall = time.perf_counter() - t0
    return runners.Run("phocp", sim.spec.name, dict(setting, method=res.meta["method"]), wall,
                       res.t, raw=res)


def error(sim: runners.PhocpSim, run: runners.Run) -> float:
    if not run.ok:
        return np.inf
    run = sim.finish(run)
    return run.errors(float(np.max(run.K)), float(np.max(np.abs(run.P_body))))["error"]


def loosest(sim, target: float, start: int, t_final: float, dt: float, method: str) -> tuple[int, dict]:
    """Index into RTOLS of the loosest rtol whose error is under ``target``, walking from
    ``start``; and the errors seen."""
    seen = {}

    def ok(i):
        if i not in seen:
            seen[i] = error(sim, run(sim, RTOLS[i], t_final, dt, method))
        return seen[i] <= target
    i = start
    if ok(i):
        while i > 0 and ok(i - 1):
            i -= 1
    else:
        while i + 1 < len(RTOLS) and not ok(i + 1):
            i += 1
        i = min(i + 1, len(RTOLS) - 1)
    return i, {f"{RTOLS[k]:.1e}": v for k, v in sorted(seen.items())}


def _median_time(fn, *args, repeat: int = 50) -> float:
    fn(*args)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


MAPPED = 100   # evaluations per timed call of a CasADi function, so Python's call cost drops out


def _evaluation_time(f: ca.Function, *args, repeat: int = 10) -> float:
    """Seconds per evaluation of ``f`` at ``args``, timed as ``f.map(MAPPED)`` (as the
    integrator calls it, without Python's overhead per call)."""
    tiled = [ca.DM(np.tile(np.reshape(np.asarray(a, float), (-1, 1)), (1, MAPPED))) for a in args]
    return _median_time(f.map(MAPPED), *tiled, repeat=repeat) / MAPPED


def unit_costs(sim, method: str) -> dict:
    """The cost of one right-hand side (and, for BDF and IDAS, of one Jacobian and one
    numeric factorisation of the Newton matrix) of the form ``method`` integrates."""
    s = sim.system
    out = {}
    x = s.x0
    if method == "idas-sparse":   # the DAE's residual, its Jacobian in x and z, CSparse's LU
        e = s.sparse()
        z0 = np.array(e["z_of"](0.0, x, s.consistent_z(0.0, x), [])).reshape(-1)   # consistent
        y, r = ca.vertcat(e["x"], e["z"]), ca.vertcat(e["ode"], e["alg"])
        f = ca.Function("f", [e["t"], e["x"], e["z"], e["u"]], [r])
        J = ca.Function("J", [e["t"], e["x"], e["z"], e["u"]], [ca.jacobian(r, y)])
        args, solver = (0.0, x, z0, []), "csparse"
        shift = ca.diag(ca.vertcat(ca.DM.ones(x.size), ca.DM.zeros(z0.size)))
    else:
        e = s.explicit()
        f = ca.Function("f", [e["t"], e["x"], e["u"]], [e["ode"]])
        J = ca.Function("J", [e["t"], e["x"], e["u"]], [ca.jacobian(e["ode"], e["x"])])
        args, solver, shift = (0.0, x, []), "qr", ca.DM.eye(x.size)   # CVODES's default here
    out["rhs_us"] = 1e6 * _evaluation_time(f, *args)
    if method != "cvodes":
        out["jacobian_ms"] = 1e3 * _evaluation_time(J, *args, repeat=3)
        Jv = J(*args)
        A = 1e3 * shift - Jv + ca.DM(Jv.sparsity(), 0.0)   # the Newton matrix's pattern
        lin = ca.Linsol("lin", solver, A.sparsity())
        lin.sfact(A)                                  # once; each Newton set-up refactors
        out["factor_ms"] = 1e3 * _median_time(lin.nfact, A, repeat=5)
        out["jacobian_nnz"] = int(A.nnz())
    return out


def auto(sim) -> str:
    """The method ``simulate(method="auto")`` takes for the model."""
    return ph.simulate(sim.system, 0.01, 0.01, rtol=1e-6, progress=False).meta["method"]


def doublings(rows: list) -> list:
    """Each doubling of N: the ratios of time, steps, time per step, right-hand side, rtol."""
    return [{"from": a["N"], "to": b["N"], "time": b["wall_s"] / a["wall_s"],
             "steps": b["nsteps"] / a["nsteps"], "per_step": b["per_step_ms"] / a["per_step_ms"],
             "rhs": b["rhs_us"] / a["rhs_us"], "rtol": b["rtol"] / a["rtol"]}
            for a, b in zip(rows, rows[1:]) if b["N"] == 2 * a["N"]]


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--ns", type=int, nargs="*", default=[16, 32, 64])
    p.add_argument("--families", nargs="*", default=list(FAMILIES))
    p.add_argument("--target", type=float, default=1e-6)
    p.add_argument("--t-final", type=float, default=5.0)
    p.add_argument("--dt", type=float, default=0.01)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--out", default=str(HERE.parent / "results" / "benchmarks" / "flex_scaling.json"))
    args = p.parse_args(argv)
    t_start = time.perf_counter()
    result = {"description": __doc__.split("\n\n")[0], "target": args.target,
              "t_final": args.t_final, "dt": args.dt, "repeat": args.repeat, "compile": COMPILE,
              "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                          "load_before": os.getloadavg()},
              "versions": {"phocp": ph.__version__, "casadi": ca.__version__},
              "families": {}}
    for fam in args.families:
        sims = {n: runners.PhocpSim(FAMILIES[fam](n)) for n in args.ns}
        rows = {method: [] for method in METHODS[fam]}
        for method in METHODS[fam]:
            guess = RTOLS.index(1e-7)
            for n, sim in sims.items():
                i, seen = loosest(sim, args.target, guess, args.t_final, args.dt, method)
                guess = i
                r = run(sim, RTOLS[i], args.t_final, args.dt, method)
                rows[method].append({"model": sim.spec.name, "N": n, "states": int(sim.system.x0.size),
                                     "assemble_s": sim.setup_s, "rtol": RTOLS[i], "method": method,
                                     "auto_takes": auto(sim), "error": error(sim, r), "errors_seen": seen})
                print(f"{sim.spec.name}: {method} rtol {RTOLS[i]:.1e} "
                      f"error {rows[method][-1]['error']:.1e} (seen {seen})", flush=True)
        everything = [row for method in rows for row in rows[method]]
        times = {id(row): [] for row in everything}
        for _ in range(args.repeat):   # interleaved over N and method
            for row in everything:
                r = run(sims[row["N"]], row["rtol"], args.t_final, args.dt, row["method"])
                times[id(row)].append(r.wall_s)
                row.update(r.raw.meta["counters"])   # the integrator's, the same every run
        for row in everything:
            row["wall_s"] = float(np.median(times[id(row)]))
            row["wall_s_all"] = times[id(row)]
            row.update(unit_costs(sims[row["N"]], row["method"]))
            row["per_step_ms"] = 1e3 * row["wall_s"] / row["nsteps"]
            # where the time goes: the right-hand sides, and the Newton set-ups (Jacobian and LU)
            row["rhs_total_s"] = 1e-6 * row["rhs_us"] * row["nfevals"]
            row["setups_total_s"] = 1e-3 * row["nlinsetups"] * (row.get("jacobian_ms", 0.0) +
                                                                 row.get("factor_ms", 0.0))
        result["families"][fam] = {"methods": {m: {"rows": rows[m], "doublings": doublings(rows[m])}
                                               for m in rows}}
        dense, sparse = (rows[m] for m in METHODS[fam])
        result["families"][fam]["sparse_over_dense"] = {
            row["N"]: b["wall_s"] / row["wall_s"] for row, b in zip(dense, sparse)}
        for m in rows:
            for row in rows[m]:
                print(f"{row['model']} {m}: {row['wall_s']:.3f} s = right-hand sides "
                      f"{row['rhs_total_s']:.3f} s + Newton set-ups {row['setups_total_s']:.3f} s + the rest",
                      flush=True)
            for d in result["families"][fam]["methods"][m]["doublings"]:
                print(f"{fam} {m} N {d['from']} -> {d['to']}: time x{d['time']:.2f} = steps x{d['steps']:.2f}"
                      f" * per step x{d['per_step']:.2f} (right-hand side x{d['rhs']:.2f}; rtol x{d['rtol']:.2g})",
                      flush=True)
        print(f"{fam}: idas-sparse time / {METHODS[fam][0]} time by N: "
              f"{result['families'][fam]['sparse_over_dense']}", flush=True)
    result["machine"]["load_after"] = os.getloadavg()
    result["total_s"] = time.perf_counter() - t_start
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1, default=float) + "\n")
    print(f"wrote {out}")
    return result


if __name__ == "__main__":
    main()
