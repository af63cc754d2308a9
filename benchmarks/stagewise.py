"""A real-time iteration step on bat_turn's NLP with its QP made stage-wise for hpipm
(phocp.ocp.stagewise), against IPOPT on the same NLP in the same run.

Per N (10, and bat_turn's own 40): the cold IPOPT solve from the hand profiles and the warm
IPOPT re-solve of the problem with its start moved by ``--dx`` (scaled), medians of
``--repeats``; then ``--steps`` RTI steps at that moved state (projected Hessian): the
first QP (its stage-wise form made in it), the median of the other steps (linearisation +
projection + QP) and of their parts, the QP's hpipm iterations and
success, and after each step the distance (max, scaled) to IPOPT's moved optimum; in the
same run one step's QP by IPOPT (``Rti("nlpsol")``: the QP as it is, not stage-wise) as the
QP's baseline; and the NLP itself made stage-wise (``StageNlp``) solved cold by IPOPT and
by fatrop (``--fatrop-iterations`` at most), against the original's cold IPOPT solve. Then
bat_turn_mpc's setup (a 10 % heavier body) at N = 10 with the shrinking
horizon re-planned by one hpipm step per sample: the final yaw miss against IPOPT's
re-plans (benchmarks/mpc.py's ``bat_loop``).

    PYTHONPATH=$PWD python benchmarks/stagewise.py [--n 10 40] [--out results/benchmarks/stagewise.json]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

if __name__ == "__main__":   # one BLAS thread, before numpy loads (as benchmarks/mpc.py); not when a test imports it
    for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_v, "1")

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT / "benchmarks"), str(ROOT / "problems")]

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from phocp import ocp  # noqa: E402
from phocp.ocp.mpc import Rti, RtiQp  # noqa: E402
from phocp.ocp.solution import initial_guess  # noqa: E402
from phocp.ocp.stagewise import StageNlp  # noqa: E402


def _median_ms(times) -> float:
    return 1e3 * float(np.median(times))


def bat_row(N: int, dx: float, steps: int, repeats: int, fatrop_iterations: int) -> dict:
    """bat_turn at N intervals: IPOPT cold and warm, then RTI steps by hpipm at the moved state."""
    import _bat
    import bat_turn
    _, problem = bat_turn.build()
    tr = problem.transcribe(ocp.DirectCollocation(N=N, degree=3, scheme="legendre"), bat_turn.SOLVER)
    cold = [tr.solve(_bat.hand_guess()) for _ in range(repeats)]
    sol = cold[-1]
    s = tr.layout.X[0]
    lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
    lbx[s] += dx
    ubx[s] += dx
    x = np.zeros(len(tr.system.x_names))
    x[tr.xc] = lbx[s] * tr.scale[s]
    moved = tr.rebound(start=x)
    warm = [moved.solve(sol) for _ in range(repeats)]
    target = warm[-1].w / tr.scale
    row = {"N": N, "n_variables": tr.layout.n_w, "n_constraints": len(tr.lbg), "start_moved_by": dx,
           "ipopt_cold_ms": _median_ms([c.stats.solve_time_s for c in cold]),
           "ipopt_cold_iterations": cold[-1].stats.iterations,
           "ipopt_warm_ms": _median_ms([c.stats.solve_time_s for c in warm]),
           "ipopt_warm_iterations": warm[-1].stats.iterations}
    q = RtiQp(tr, Rti("hpipm", "project"))
    w, lam_g, lam_x = sol.w / tr.scale, sol.lam_g, sol.lam_x
    prep, qp, ok, iters, dist = [], [], [], [], []
    for _ in range(steps):
        t0 = time.perf_counter()
        q.prepare(w, lam_g)
        t1 = time.perf_counter()
        w, lam_g, lam_x, stats = q.feedback(lbx, ubx, lam_x)
        prep.append(t1 - t0), qp.append(time.perf_counter() - t1), ok.append(stats["success"])
        iters.append(stats["iterations"]), dist.append(float(np.abs(w - target).max()))
    st = q.solver.last
    row["stages"] = {"nx": st.nx, "nu": st.nu, "ng": st.ng, "n_lifted": st.n_y}
    H, J = q.point[3], q.point[1]
    g = np.array(q.point[0]).ravel()
    t = time.perf_counter()
    for _ in range(5):
        st.condense(H, J, q.point[2], tr.lbg - g, lbx - q.w)
    row.update(first_qp_ms=1e3 * qp[0], step_ms=_median_ms(np.add(prep, qp)[1:]), prepare_ms=_median_ms(prep[1:]),
               qp_ms=_median_ms(qp[1:]),
               condense_ms=1e3 * (time.perf_counter() - t) / 5,
               hpipm_iterations=iters, qp_success=f"{sum(ok)}/{steps}", distance_to_ipopt=dist)
    ref = RtiQp(tr, Rti("nlpsol", "project"))
    ref.prepare(sol.w / tr.scale, sol.lam_g)
    t = time.perf_counter()
    ref.feedback(lbx, ubx, sol.lam_x)
    row["nlpsol_qp_ms"] = 1e3 * (time.perf_counter() - t)
    row["step_over_ipopt_warm"] = row["step_ms"] / row["ipopt_warm_ms"]
    row["stagewise_nlp"] = cold_rows(tr, sol, fatrop_iterations)
    print(json.dumps(row), flush=True)
    return row


def cold_rows(tr, sol, fatrop_iterations: int) -> dict:
    """The NLP itself made stage-wise (StageNlp), solved cold from the hand profiles by IPOPT
    and by fatrop (its iterations capped): time, iterations, status, objective against the
    original NLP's optimum and the distance to it (max, scaled)."""
    import _bat
    t = time.perf_counter()
    st = StageNlp(tr)
    out = {"build_s": time.perf_counter() - t, "nx": st.plan.nx[1], "nu": st.plan.nu[1], "ng": st.plan.ng[1]}
    y0 = st.lift(initial_guess(tr, _bat.hand_guess())[0] / tr.scale)
    f_opt = sol.objective / tr.objective_scale
    for name, opts in (("ipopt", {"ipopt.print_level": 0, "print_time": False}),
                       ("fatrop", {"print_time": False, "fatrop": {"print_level": 0, "max_iter": fatrop_iterations}})):
        S = st.solver(name, opts)
        t = time.perf_counter()
        r = S(x0=y0, lbx=st.lbx, ubx=st.ubx, lbg=st.lbg, ubg=st.ubg, p=[0.0])
        wall = time.perf_counter() - t
        stats = S.stats()
        out[name] = {"ms": 1e3 * wall, "iterations": int(stats.get("iter_count", -1)), "success": bool(stats["success"]),
                     "status": str(stats.get("return_status", "")), "objective_over_original": float(r["f"]) / f_opt,
                     "distance_to_original": float(np.abs(st.unlift(np.array(r["x"]).ravel()) - sol.w / tr.scale).max()),
                     "ms_per_iteration": 1e3 * wall / max(int(stats.get("iter_count", 1)), 1)}
        print(name, out[name], flush=True)
    return out


def _bat_loop() -> dict:
    import mpc as mpc_bench   # benchmarks/mpc.py's loop (it sets the BLAS threads only where unset)
    return mpc_bench.bat_loop(10, Rti("hpipm", "project"))


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[10, 40])
    ap.add_argument("--dx", type=float, default=1e-3)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--fatrop-iterations", type=int, default=200)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "benchmarks" / "stagewise.json")
    args = ap.parse_args(argv)
    out = {"casadi": ca.__version__, "python": platform.python_version(), "machine": platform.machine(),
           "bat": [bat_row(N, args.dx, args.steps, args.repeats, args.fatrop_iterations) for N in args.n],
           "bat_loop": _bat_loop()}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
