"""Time to solve bat_turn (the least-work 10 deg turn per wingbeat) at its default N and degree.

Four ways to give IPOPT the same NLP (same variables, scaling, bounds and initial guess):

- ``compiled``: phocp's default for the problem scripts: the exact Jacobian, Hessian and
  gradient assembled from per-point derivative blocks (``phocp.ocp.nlp``) compiled to C
  (once per machine; the first run's compile time is reported apart);
- ``structured``: the same blocks evaluated as SX functions with ``Function.map``;
- ``mapped-AD``: the same mapped NLP graph, CasADi differentiating it itself
  (``Ipopt(structured=False)``);
- ``plain``: one call of the collocation-point function per point in an MX graph, CasADi's
  derivatives of that: what a plain Opti transcription builds.

Building the compiled variant is timed three ways in the same run, the first the baseline:
``compiled-rebuild`` differentiates the point function and generates its C code again at
every transcription (the code only to find the cached library by its source's hash: what
phocp did before :func:`phocp.ocp.nlp.block_derivatives`); ``compiled`` finds the
derivatives by the hash of the point function in the on-disk cache (a new process); and
``compiled-repeat`` in the process's own cache (the later targets of a map). The NLP, and
so IPOPT's part, is the same for all three.

Each is run ``--repeat`` times (median reported), interleaved, with BLAS and OpenMP held to
one thread (the machine is shared: CPU seconds are reported beside wall seconds). The
transcription's build time (assembly, probe, NLP functions) is reported apart from
IPOPT's own time, and IPOPT's time is split into function evaluations and the rest
(its linear algebra).

    python benchmarks/ocp_speed.py [--repeat 3] [--out results/benchmarks/ocp_speed.json]
"""
from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "problems"))

import _bat  # noqa: E402
import bat_turn  # noqa: E402

from phocp import ocp  # noqa: E402
from phocp.ocp import nlp  # noqa: E402
from phocp.ocp.solution import initial_guess  # noqa: E402


def plain_solver(tr):
    """nlpsol on the same NLP written as one point-function call per collocation point."""
    nlp = tr.nlp
    W = ca.MX.sym("w", nlp.n_w)
    parts = []
    for b in nlp.blocks:
        for m in range(b.M):
            parts.append(b.fn(ca.DM(b.params[:, m]), W[b.index[:, m].tolist()]))
    Phi = ca.vertcat(*parts)
    from phocp.ocp.nlp import _dm
    f = ca.dot(ca.DM(nlp.a), W) + ca.dot(ca.DM(nlp.c), Phi)
    if nlp.Q.nnz:
        f = f + 0.5 * ca.bilin(_dm(nlp.Q), W, W)
    g = ca.mtimes(_dm(nlp.A), W) + ca.mtimes(_dm(nlp.B), Phi)
    return ca.nlpsol("plain", "ipopt", {"x": W, "f": f, "g": g}, tr.settings.casadi_options())


def rebuilt_derivatives(name, fn, compile=False, flags=("-O1",)):
    """The block derivatives as made before the cache: differentiated, and each function's
    C code generated (to hash it) and its library loaded, at every transcription."""
    fj, J, fh, H = nlp.differentiated(name, fn)
    if compile:
        fj, fh = nlp.compiled(fj, flags=flags), nlp.compiled(fh, flags=flags)
    return fj, J, fh, H


def run(variant: str, method, guess) -> dict:
    compiled = variant.startswith("compiled")
    if variant != "compiled-repeat":
        nlp._DERIVATIVES.clear()      # as a new process finds it
    made = nlp.block_derivatives
    if variant == "compiled-rebuild":
        nlp.block_derivatives = rebuilt_derivatives
    c0, t0 = time.process_time(), time.perf_counter()
    try:
        _, problem = bat_turn.build()
        tr = problem.transcribe(method, ocp.Ipopt(structured=variant in ("structured",) or compiled,
                                                  compiled=compiled))
    finally:
        nlp.block_derivatives = made
    solver = plain_solver(tr) if variant == "plain" else tr.solver
    build_wall, build_cpu = time.perf_counter() - t0, time.process_time() - c0
    tg = time.perf_counter()
    w0 = initial_guess(tr, guess)[0] / tr.scale
    guess_wall = time.perf_counter() - tg
    c1, t1 = time.process_time(), time.perf_counter()
    r = solver(x0=w0, lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
    solve_wall, solve_cpu = time.perf_counter() - t1, time.process_time() - c1
    st = solver.stats()
    evals = sum(v for k, v in st.items() if k.startswith("t_proc_nlp") and isinstance(v, float))
    return {"variant": variant, "status": st["return_status"], "iterations": int(st["iter_count"]),
            "objective": float(r["f"]) * tr.objective_scale,
            "build_wall_s": build_wall, "build_cpu_s": build_cpu, "guess_wall_s": guess_wall,
            "solve_wall_s": solve_wall, "solve_cpu_s": solve_cpu,
            "function_evaluations_cpu_s": evals, "ipopt_internal_cpu_s": solve_cpu - evals,
            "per_call_ms": {k[len("t_proc_nlp_"):]: 1e3 * st[k] / max(st.get("n_call_nlp_" + k[len("t_proc_nlp_"):], 1), 1)
                            for k in st if k.startswith("t_proc_nlp_") and isinstance(st[k], float)}}


def linear_algebra(method, guess) -> dict:
    """Where IPOPT's own time goes, from one more run of the compiled variant with IPOPT's
    log in a file (level 7 names every MUMPS call) and its timing statistics: how many
    numerical factorisations of the KKT matrix it took (one per iteration, plus one per
    trial of an inertia correction), their mean wall time, the back solves', and the size
    of the augmented system IPOPT factorises (variables, inequality slacks, multipliers)."""
    import re
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "ipopt.txt"
        _, problem = bat_turn.build()
        options = (("output_file", str(log)), ("file_print_level", 7), ("print_timing_statistics", "yes"))
        tr = problem.transcribe(method, ocp.Ipopt(compiled=True, options=options))
        w0 = initial_guess(tr, guess)[0] / tr.scale
        tr.solver(x0=w0, lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
        iterations = int(tr.solver.stats()["iter_count"])
        text = log.read_text()

    def wall(name):
        return float(re.search(name + r"\.*:.*wall:\s*([0-9.]+)", text).group(1))
    factorizations = text.count("Calling MUMPS-2 for numerical factorization")
    solves = text.count("Calling MUMPS-3 for solve")
    pd, back = wall("PDSystemSolverTotal"), wall(" LinearSystemBackSolve")
    per = (pd - back) / factorizations
    return {"iterations": iterations, "factorizations": factorizations, "back_solves": solves,
            "augmented_system_rows": int(re.search(r"Total number of variables\.*:\s*(\d+)", text).group(1))
            + int(re.search(r"Total number of equality constraints\.*:\s*(\d+)", text).group(1))
            + 2 * int(re.search(r"Total number of inequality constraints\.*:\s*(\d+)", text).group(1)),
            "pd_system_wall_s": pd, "back_solves_wall_s": back, "per_factorization_wall_ms": 1e3 * per,
            "one_factorization_per_iteration_wall_s": iterations * per}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--variants", default="compiled-rebuild,compiled,compiled-repeat,structured,mapped-AD,plain")
    p.add_argument("--out", default=str(ROOT / "results" / "benchmarks" / "ocp_speed.json"))
    args = p.parse_args(argv)
    method = ocp.DirectCollocation(N=bat_turn.N, degree=bat_turn.DEGREE, scheme=bat_turn.SCHEME)
    guess = _bat.hand_guess()
    variants = args.variants.split(",")
    first_compile = None
    if any(v.startswith("compiled") for v in variants):  # fill the compile caches (a fresh machine pays this once)
        first_compile = run("compiled", method, guess)["build_wall_s"]
        run("compiled-rebuild", method, guess)
    runs = {v: [] for v in variants}
    for _ in range(args.repeat):
        for v in variants:
            runs[v].append(run(v, method, guess))
    rows = []
    for v, rs in runs.items():
        row = {"variant": v, "status": rs[0]["status"], "iterations": rs[0]["iterations"],
               "objective": rs[0]["objective"], "runs": rs}
        for key in ("build_wall_s", "build_cpu_s", "guess_wall_s", "solve_wall_s", "solve_cpu_s",
                    "function_evaluations_cpu_s", "ipopt_internal_cpu_s"):
            row[key + "_median"] = float(np.median([r[key] for r in rs]))
        row["per_iteration_cpu_ms"] = 1e3 * row["solve_cpu_s_median"] / max(row["iterations"], 1)
        row["build_plus_ipopt_wall_s_median"] = float(np.median([r["build_wall_s"] + r["solve_wall_s"] for r in rs]))
        rows.append(row)
    base = {r["variant"]: r for r in rows}.get("compiled-rebuild")
    for r in rows:   # against the old build, measured in this run
        if base is not None:
            r["build_plus_ipopt_over_compiled_rebuild"] = r["build_plus_ipopt_wall_s_median"] / base["build_plus_ipopt_wall_s_median"]
            r["build_over_compiled_rebuild"] = r["build_wall_s_median"] / base["build_wall_s_median"]
    out = {"problem": "bat_turn", "N": method.N, "degree": method.degree, "scheme": method.scheme,
           "repeat": args.repeat, "first_build_with_compile_wall_s": first_compile, "threads": {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")},
           "load_average": list(os.getloadavg()), "rows": rows,
           "linear_algebra": linear_algebra(method, guess) if "compiled" in variants else None}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1))
    for r in rows:
        print(f"{r['variant']:>16}: {r['status']}, {r['iterations']} iterations, objective {r['objective']:.6g}; "
              f"build {r['build_wall_s_median']:.2f} s, IPOPT {r['solve_wall_s_median']:.2f} s wall / "
              f"{r['solve_cpu_s_median']:.2f} s CPU (functions {r['function_evaluations_cpu_s_median']:.2f} s, "
              f"linear algebra and the rest {r['ipopt_internal_cpu_s_median']:.2f} s), "
              f"{r['per_iteration_cpu_ms']:.1f} ms/iteration; build + IPOPT {r['build_plus_ipopt_wall_s_median']:.2f} s"
              + (f" ({r['build_plus_ipopt_over_compiled_rebuild']:.2f} of compiled-rebuild's)" if base is not None else ""))
    la = out["linear_algebra"]
    if la:
        print(f"compiled, linear algebra: {la['factorizations']} MUMPS factorisations in {la['iterations']} iterations, "
              f"{la['per_factorization_wall_ms']:.1f} ms each; back solves {la['back_solves_wall_s']:.2f} s; "
              f"one factorisation per iteration would take {la['one_factorization_per_iteration_wall_s']:.2f} s")
    return out


if __name__ == "__main__":
    main()
