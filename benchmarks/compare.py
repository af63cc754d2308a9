"""Cross-tool speed benchmark: phocp against MuJoCo, Pinocchio and hand-written CasADi.

MuJoCo integrates with RK4, Pinocchio with scipy's DOP853, and the hand-written baseline is
the same dynamics written by hand in CasADi and integrated with CVODES.

The same models (``benchmarks/models.py``: base_flapping, base_flapping with one wing 90
degrees behind, large_flapping (a sphere whose wings flap at joint angles 0.5 sin(2 pi 2 t),
outputs every 0.02 s, its error on fixed momentum scales: models.py), and flexible wings of
N = 1 ... 64 passive sections per side) are built in the tools (the hand-written CasADi
model, ``handwritten.py``, exists for the three rigid models only), checked to agree with phocp over 1.75 s (MuJoCo and Pinocchio:
every body's pose to 1e-5; the hand-written model, the same equations: every pose and the
momentum to the tighter target, 1e-9, both at rtol 1e-12), then timed simulating 20 s
(zero gravity, free-flying body, output every 0.01 s, 2001 samples; large_flapping 0.02 s) at two error targets,
1e-6 and 1e-9.

The error of a run is the worst of
  - the energy balance ``max |E(t) - E(0) - W(t)|`` over the peak kinetic energy
    (E kinetic + spring potential, W the work of the drives and dampers), and
  - the momentum drift ``max |P(t) - P(0)|`` of the tree's total world momentum over the
    momentum the wings exchange with the body (``max |P_body|``),
both on the output grid; the two scales come from one MuJoCo run (RK4, h = 2.5 ms) per
model, so every tool is measured against the same numbers.

Settings searched (``runners.py`` says how each tool is driven): phocp rtol with
atol = rtol*1e-4, method cvodes and idas, compiled to C (``compile=True``; IDAS up to
``--compile-max-dof``), and on the rigid models "default" too: only rtol given, atol, method
and compile left at what a user gets (its own table in table.md, with the ratios issue 16
asks for); Pinocchio/scipy DOP853 rtol, atol = rtol*1e-4; MuJoCo the RK4 timestep
10 ms / 2^k; hand-written CasADi CVODES Adams rtol, atol = rtol*1e-4, with a fixed-point
and with a Newton corrector, its right-hand side compiled to C. rtols step by sqrt(10).
For each tool, method and target the *loosest* setting whose error is under the target is
found: on the rigid models by sweeping every setting from the loosest on (these give the
accuracy-vs-time curves), on the flexible wings by walking from a guess (the previous N's
answer). A run that would pass ``--max-run-s`` ends the walk towards tighter settings (the
target is then recorded as missed, with the best error reached); a tool and method whose
cheapest run, extrapolated from the last two N, would pass the cap at the next N gets one
run per target there (timeout 3x the cap) or, beyond that, is skipped (noted in the row).
Search runs go in a forked child with a hard timeout.

Timing: the chosen settings (phocp and the hand-written model: the candidate of each
method, the faster one is reported) are run again in this process, median of ``--repeat`` runs interleaved tool by
tool; a run longer than 8 s is not repeated and its search run is its timing (noted).
Setup (phocp's assemble and first call, which compiles the C, MuJoCo's compile,
Pinocchio's model, the hand-written model's build and C compile) is reported separately;
phocp's disk cache of compiled models is pointed at a fresh temporary directory for the
run (``$PHOCP_CACHE``), so its first call pays for the compiler as a new model would.
One thread per tool (OMP/OPENBLAS/MKL_NUM_THREADS=1 unless set).

    python benchmarks/compare.py            # the full benchmark (about 15 min on 2 cores)
    python benchmarks/compare.py --quick --out /tmp/bench   # 2 s horizon, 1 repeat, N in (1, 2)
    python benchmarks/compare.py --models large_flapping --out results/benchmarks/large_flapping

Writes summary.json (``rows``: one per model, tool and target), table.md,
accuracy_vs_time.png and time_vs_n.png to ``--out`` (default results/benchmarks/; with
``--quick``, phocp_bench_quick in the temporary directory, so a quick run never replaces
the full results).
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")   # one thread per tool: the machine is shared and small

import argparse
import json
import multiprocessing as mp
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import models  # noqa: E402
import runners  # noqa: E402

TARGETS = (1e-6, 1e-9)
TOOLS = ("phocp", "mujoco", "pinocchio", "casadi")
T_CHECK = 1.75          # agreement horizon: wings at full stroke
AGREE_TOL = 1e-5        # body poses (entries of H) must agree to this before timing
RTOLS = [10 ** (-e / 2) for e in range(8, 27)]             # 1e-4 ... 1e-13
COMPILE_MAX_DOF = 40    # phocp's IDAS compiles up to flex_16: the DAE's Jacobian makes flex_32's
                        # C 28 MB, minutes and GBs of RAM for gcc -O2 (CVODES compiles always)
TIMESTEPS = [0.01 / 2 ** k for k in range(0, 9)]            # 1e-2 ... 3.9e-5


def log(msg: str = "") -> None:
    print(msg, flush=True)


# ---------------------------------------------------------------------------------------
# one run, optionally in a forked child with a timeout
# ---------------------------------------------------------------------------------------
def _execute(sim, setting: dict, t_final: float, finish: bool = True) -> runners.Run:
    if sim.tool == "phocp":     # method "default": the user's defaults (runners.PhocpSim.run)
        r = sim.run(setting["rtol"], setting["method"], t_final=t_final)
    elif sim.tool == "mujoco":
        r = sim.run(setting["timestep"], t_final=t_final)
    elif sim.tool == "casadi":
        r = sim.run(setting["rtol"], setting["method"], t_final=t_final)
    else:
        r = sim.run(setting["rtol"], t_final=t_final)
    return sim.finish(r) if finish else r


def _child(conn, sim, setting, t_final):
    try:
        conn.send(_execute(sim, setting, t_final))
    except BaseException as exc:  # report, never hang the parent
        conn.send(exc)
    finally:
        conn.close()


def run_limited(sim, setting: dict, t_final: float, timeout: float) -> runners.Run:
    """The run in a forked child (so the assembled model is shared), killed after timeout."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    p = ctx.Process(target=_child, args=(child, sim, setting, t_final), daemon=True)
    p.start()
    child.close()
    t0 = time.perf_counter()
    got = None
    if parent.poll(timeout):
        try:
            got = parent.recv()
        except EOFError:
            got = RuntimeError("the run's process died")
    p.join(1.0)
    if p.is_alive():
        p.kill()
        p.join()
    parent.close()
    if got is None:
        return runners.Run(sim.tool, sim.spec.name, dict(setting), time.perf_counter() - t0,
                           np.zeros(0), ok=False, message=f"timeout after {timeout:g} s")
    if isinstance(got, BaseException):
        return runners.Run(sim.tool, sim.spec.name, dict(setting), time.perf_counter() - t0,
                           np.zeros(0), ok=False, message=f"{type(got).__name__}: {got}")
    return got


# ---------------------------------------------------------------------------------------
# per model: agreement, scales, search, timing
# ---------------------------------------------------------------------------------------
def phocp_methods(sim) -> list[str]:
    """The phocp methods searched: CVODES (Adams on the explicit form) and IDAS (the DAE),
    compiled; on the models that are swept (not the flexible wings) also "default", what a
    user gets who gives only rtol (atol, method and compile left at their defaults)."""
    return (["default"] if swept(sim.spec) else []) + ["cvodes", "idas"]


def swept(spec) -> bool:
    """Searched over every setting (accuracy-vs-time curves) rather than walked from a guess."""
    return not spec.name.startswith("flex_")


def agreement(sims: dict, args) -> dict:
    """Every tool against phocp over T_CHECK (rounded up to whole output intervals, so that
    every tool samples the same times): body pose over time, every body's pose at the end,
    energy, work and momentum (scaled by the reference's peaks)."""
    ph_sim = sims["phocp"]
    dt = ph_sim.spec.dt
    t_check = dt * np.ceil(T_CHECK / dt - 1e-9)
    ref = None
    tried = []
    for method, rtol in [("cvodes", 1e-9), ("idas", 1e-9), ("idas", 1e-8),
                         ("idas", 1e-7), ("idas", 1e-6)]:
        if method not in phocp_methods(ph_sim):
            continue
        r = run_limited(ph_sim, {"method": method, "rtol": rtol}, t_check, args.max_run_s * 2)
        tried.append(f"{method} rtol={rtol:g}: {'ok' if r.ok else r.message}")
        if r.ok:
            ref = r
            break
    out = {"t_check": t_check, "phocp_reference": ref.setting if ref else None,
           "phocp_tried": tried, "tools": {}}
    if ref is None:
        return out
    peak_k = float(np.max(ref.K))
    scale_p = float(np.max(np.abs(ref.P_body)))
    out["body_moved"] = float(np.max(np.abs(ref.H_body - ref.H_body[0])))
    tight = None    # the hand-written model has phocp's equations: compared much closer
    for tool, setting in (("mujoco", {"timestep": 5e-4}), ("pinocchio", {"rtol": 1e-8}),
                          ("casadi", {"method": "adams-functional", "rtol": 1e-12})):
        if tool not in sims:
            continue
        base, tol, checked = ref, AGREE_TOL, ("body_pose", "all_poses_end")
        if tool == "casadi":
            if tight is None:
                tight = run_limited(ph_sim, {"method": "cvodes", "rtol": 1e-12}, t_check,
                                    args.max_run_s * 2)
            if not tight.ok:
                out["tools"][tool] = {"ok": False, "message": "phocp's rtol 1e-12 reference "
                                      f"did not finish: {tight.message}"}
                continue
            base, tol = tight, min(TARGETS)
            checked = ("body_pose", "all_poses_end", "momentum", "momentum_end")
        r = run_limited(sims[tool], setting, t_check, args.max_run_s * 2)
        if not r.ok:
            out["tools"][tool] = {"ok": False, "message": f"agreement run did not finish: {r.message}"}
            continue
        d = {"setting": setting, "reference": base.setting,
             "body_pose": float(np.max(np.abs(r.H_body - base.H_body))),
             "all_poses_end": float(max(np.max(np.abs(r.H_final[b] - base.H_final[b]))
                                        for b in base.H_final)),
             "energy": float(np.max(np.abs(r.E - base.E)) / peak_k),
             "work": float(np.max(np.abs(r.W - base.W)) / peak_k),
             "momentum": float(np.max(np.abs(r.P - base.P)) / scale_p),
             "momentum_end": float(np.max(np.abs(r.P[-1] - base.P[-1])) / scale_p),
             "tolerance": tol, "checked": list(checked)}
        d["ok"] = all(d[k] <= tol for k in checked)
        out["tools"][tool] = d
    return out


def settings_for(tool: str, sim, args) -> list[dict]:
    if tool == "phocp":
        return [{"method": m, "rtol": r} for m in phocp_methods(sim) for r in args.rtols]
    if tool == "pinocchio":
        return [{"rtol": r} for r in args.rtols]
    if tool == "casadi":
        return [{"method": m, "rtol": r} for m in sim.METHODS for r in args.rtols]
    return [{"timestep": h} for h in args.timesteps]


def _default_index(tool: str, group: list[dict], target: float) -> int:
    """First guess of the setting that reaches the target (phocp's error runs at about 30x
    rtol, DOP853's at about 3x; RK4's error goes as h^4, about 1e-5 at h = 10 ms)."""
    if tool == "mujoco":
        k = int(np.ceil(np.log2((1e-5 / target) ** 0.25)))
    else:
        want = target / (30.0 if tool in ("phocp", "casadi") else 3.0)
        k = int(np.argmin([abs(np.log(s["rtol"] / want)) for s in group]))
    return int(np.clip(k, 0, len(group) - 1))


def search(tool: str, sim, scales, args) -> list[dict]:
    """For each setting group (phocp: per method) and target, the loosest setting whose
    error is under the target. ``args.sweep``: every setting from the loosest until the
    tightest target is met (for the accuracy-vs-time curves); otherwise a walk from a guess
    (the previous model's answer, or :func:`_default_index`): looser while the target is
    met, tighter until it is. A run that fails twice in a row, times out, or takes over half
    the cap ends the walk towards tighter settings."""
    groups = {}
    for st in settings_for(tool, sim, args):
        groups.setdefault(st.get("method", tool), []).append(st)
    points = []
    for gname, group in groups.items():
        why = args.skip.get(sim.spec.name, {}).get((tool, gname))
        if why:
            log(f"    {tool:9s} {gname}: skipped ({why})")
            points.append({"setting": dict(group[0]), "wall_s": None, "ok": False,
                           "message": f"skipped: {why}", "energy": None, "momentum": None,
                           "error": None, "skipped": True, "group": gname})
            continue
        single = args.single.get(sim.spec.name, {}).get((tool, gname))
        cache, state = {}, {"blocked": len(group), "fails": 0}
        timeout = args.max_run_s * (3 if single else 1)

        def run(i):
            if i in cache:
                return cache[i]
            st = group[i]
            r = run_limited(sim, st, args.t_final, timeout)
            e = r.errors(*scales, sim.spec.scales) if r.ok else \
                {"energy": None, "momentum": None, "error": None}
            pt = {"setting": {**st, **{k: v for k, v in r.setting.items() if k not in st}},
                  "wall_s": r.wall_s, "ok": r.ok, "message": r.message, "group": gname,
                  "index": i, **e}
            cache[i] = pt
            points.append(pt)
            err = "-" if not r.ok else f"{e['error']:.1e}"
            log(f"    {tool:9s} {_fmt_setting(st):24s} {r.wall_s:8.3f} s  error {err}"
                + ("" if r.ok else f"  ({r.message[:70]})"))
            if not r.ok and "timeout" in r.message:
                state["blocked"] = -1      # every other setting of the group is as slow
            elif r.ok and r.wall_s * (2.0 if tool == "mujoco" else 1.5) > timeout:
                state["blocked"] = min(state["blocked"], i + 1)   # the next would pass the cap
            state["fails"] = 0 if r.ok else state["fails"] + 1
            if state["fails"] >= 2:
                state["blocked"] = min(state["blocked"], i + 1)
            return pt

        def meets(pt, target):
            return pt["ok"] and pt["error"] < target

        found = {}
        if single:
            log(f"    {tool:9s} {gname}: one run per target ({single})")
            hint = args.hints.get((tool, gname), {})
            for target in sorted(args.targets, reverse=True):
                i = hint.get(target, _default_index(tool, group, target)) + 1  # errors grow with N
                if state["blocked"] < 0:
                    break
                pt = run(min(i, len(group) - 1))
                if not pt["ok"] or pt["wall_s"] > timeout / 2:
                    break
        elif args.sweep:
            for i in range(len(group)):
                if i >= state["blocked"]:
                    break
                if meets(run(i), min(args.targets)):
                    break
        else:
            hint = args.hints.get((tool, gname), {})
            for target in sorted(args.targets, reverse=True):
                i = hint.get(target, _default_index(tool, group, target))
                i = max([i] + [found[t] for t in found if t > target])  # not looser than that
                i = min(i, state["blocked"] - 1)
                if i < 0:
                    break
                if meets(run(i), target):
                    while i > 0 and state["blocked"] >= 0 and meets(run(i - 1), target):
                        i -= 1
                    found[target] = i
                    continue
                while i + 1 < state["blocked"]:
                    i += 1
                    if meets(run(i), target):
                        found[target] = i
                        break
            args.hints[(tool, gname)] = found
    return points


def candidates(points: list[dict], target: float):
    """Per setting group (phocp: per method), the loosest setting under the target; if none
    anywhere: ([the most accurate point], False)."""
    groups = {}
    for p in points:
        groups.setdefault(p["setting"].get("method", "-") if "rtol" in p["setting"] else "-",
                          []).append(p)
    good = []
    for pts in groups.values():
        under = [p for p in pts if p["ok"] and p["error"] < target]
        if under:
            good.append(min(under, key=lambda p: p["index"]))
    if good:
        return good, True
    ok = [p for p in points if p["ok"]]
    return ([min(ok, key=lambda p: p["error"])] if ok else []), False


def _fmt_setting(s: dict) -> str:
    if "timestep" in s:
        return f"RK4 h={s['timestep']:.3g}"
    m = s.get("method", "DOP853")
    c = " C" if s.get("compile") or s.get("compiled") or s.get("codegen") else ""
    return f"{m}{c} rtol={s['rtol']:.1e}"


def bench_model(spec, args) -> dict:
    log(f"\n== {spec.name}  ({spec.info.get('dof')} DOF"
        + (f", chain frequencies {spec.info['chain_freq_hz'][0]:.3g}-"
           f"{spec.info['chain_freq_hz'][1]:.3g} Hz" if "chain_freq_hz" in spec.info else "")
        + ")")
    compile_c = spec.info.get("dof", 0) <= args.compile_max_dof
    sims = {t: (runners.PhocpSim(spec, compile_idas=compile_c) if t == "phocp" else runners.TOOLS[t](spec))
            for t in TOOLS if t in args.tools
            and (t != "casadi" or runners.CasadiSim.supports(spec))}
    setup = {t: s.setup_s for t, s in sims.items()}
    if "phocp" in sims:
        setup["phocp_compiled"] = compile_c
    if "casadi" in sims:
        setup["casadi_compile"] = sims["casadi"].compile_s
    if "phocp" in sims:
        for m in phocp_methods(sims["phocp"]):
            if ("phocp", m) not in args.skip.get(spec.name, {}):
                setup[f"phocp_first_call_{m}"] = sims["phocp"].warm(m)
    log("  setup (s): " + ", ".join(f"{k} {v:.3f}" for k, v in setup.items()))

    agree = agreement(sims, args) if "phocp" in sims else {}
    if agree:
        log(f"  agreement over {agree['t_check']:g} s vs phocp ({agree.get('phocp_reference')}):")
        for tool, d in agree["tools"].items():
            if d.get("ok") is None or "body_pose" not in d:
                log(f"    {tool}: FAILED {d.get('message', '')}")
            else:
                log(f"    {tool}: body pose {d['body_pose']:.1e}, all poses {d['all_poses_end']:.1e}, "
                    f"energy {d['energy']:.1e}, momentum {d['momentum']:.1e} -> "
                    f"{'agrees' if d['ok'] else 'DISAGREES'}")

    # scales: one fine MuJoCo run (RK4 at 2.5 ms: error ~1e-8, cheap at any N)
    sc = run_limited(sims["mujoco"], {"timestep": 0.0025}, args.t_final, args.max_run_s * 2)
    scales = (float(np.max(sc.K)), float(np.max(np.abs(sc.P_body))))
    log(f"  scales: peak kinetic energy {scales[0]:.4g} J, exchanged momentum "
        + (f"{scales[1]:.4g}" if spec.scales is None else
           f"linear {spec.scales['linear']:.4g}, angular {spec.scales['angular']:.4g} (fixed)"))

    searched, chosen = {}, {}
    for tool, sim in sims.items():
        if tool != "phocp" and agree and not agree["tools"].get(tool, {}).get("ok", False):
            log(f"  {tool}: not timed (agreement with phocp not shown: "
                f"{agree['tools'].get(tool, {}).get('message', 'disagrees')})")
            searched[tool] = [{"setting": {}, "wall_s": None, "ok": False, "skipped": True,
                               "message": "not timed: agreement with phocp not shown",
                               "energy": None, "momentum": None, "error": None}]
            continue
        args.sweep = swept(spec)
        searched[tool] = search(tool, sim, scales, args)
        for target in args.targets:
            chosen[tool, target] = candidates(searched[tool], target)

    # timing: interleaved repeats of every candidate setting (phocp: one per method; the
    # faster median is reported)
    unique, est = {}, {}
    for (tool, target), (pts, _) in chosen.items():
        for pt in pts:
            key = (tool, json.dumps(pt["setting"], sort_keys=True))
            unique.setdefault(key, pt)
            est[key] = pt["wall_s"]
    # a run longer than the cell budget is not repeated: its search run is its timing
    reps = {key: 0 if est[key] > args.cell_budget_s else
            max(1, min(args.repeat, int(args.cell_budget_s // max(est[key], 1e-9))))
            for key in unique}
    walls = {key: [] if reps[key] else [est[key]] for key in unique}
    for rep in range(max(reps.values(), default=0)):
        for key in unique:
            if rep < reps[key]:
                walls[key].append(_execute(sims[key[0]], json.loads(key[1]), args.t_final,
                                              finish=False).wall_s)
    rows = []
    for tool in sims:
        for target in args.targets:
            pts, reached = chosen.get((tool, target), ([], False))
            row = {"model": spec.name, "tool": tool, "error_target": target,
                   "error_reached": None, "wall_s": None, "setting": None, "reached": False}
            timed = [(float(np.median(walls[k])), walls[k], p) for p in pts
                     for k in [(tool, json.dumps(p["setting"], sort_keys=True))]]
            if timed:
                wall, w, point = min(timed, key=lambda x: x[0])
                row.update(error_reached=point["error"], energy_error=point["energy"],
                           momentum_error=point["momentum"], setting=point["setting"],
                           reached=reached, wall_s=wall, wall_s_all=w, n_runs=len(w))
                if not reps[(tool, json.dumps(point["setting"], sort_keys=True))]:
                    row["timing"] = "one run (the search run): longer than the repeat budget"
                if len(timed) > 1:
                    row["other_candidates"] = [{"setting": p["setting"], "wall_s": wl,
                                                "error": p["error"]}
                                               for wl, _, p in timed if p is not point]
                if not reached:
                    row["note"] = "target not reached within the search (best error shown)"
                    single = [m for (t, g), m in args.single.get(spec.name, {}).items()
                              if t == tool]
                    if single:
                        row["note"] += "; one run per target only: " + single[0]
            else:
                skipped = [p["message"] for p in searched.get(tool, []) if p.get("skipped")]
                row["note"] = "; ".join(skipped) or "no successful run"
            rows.append(row)
    for target in args.targets:
        line = f"  target {target:.0e}:"
        for row in rows:
            if row["error_target"] == target:
                w = "-" if row["wall_s"] is None else f"{row['wall_s'] * 1e3:.1f} ms"
                e = "-" if row["error_reached"] is None else f"{row['error_reached']:.1e}"
                line += f"  {row['tool']} {w} ({e}{'' if row['reached'] else ', MISSED'})"
        log(line)
    return {"spec": spec, "rows": rows, "setup_s": setup, "agreement": agree,
            "scales": {"peak_kinetic_J": scales[0], "exchanged_momentum": scales[1]
                       if spec.scales is None else spec.scales}, "search": searched}


# ---------------------------------------------------------------------------------------
# budget: skip what the previous N showed to be out of reach
# ---------------------------------------------------------------------------------------
def update_skips(result: dict, next_name: str, args) -> None:
    """Predict each (tool, method)'s cheapest run at the next N from this one's and the
    growth since the previous N (at least 4x per doubling); skip it there when the prediction
    passes the per-run cap (recorded in the rows' notes)."""
    name = result["spec"].name
    # a phocp method slower than the other one by 1.5x at every target is not followed
    pts = result["search"].get("phocp", [])
    best = {}
    for g in ("cvodes", "idas"):
        for target in args.targets:
            under = [p["wall_s"] for p in pts if p.get("group") == g and p["ok"]
                     and p["error"] < target]
            best[g, target] = min(under) if under else np.inf
    for g, other in (("cvodes", "idas"), ("idas", "cvodes")):
        if all(best[g, t] > 1.5 * best[other, t] for t in args.targets) and \
                all(np.isfinite(best[other, t]) for t in args.targets):
            args.skip.setdefault(next_name, {})[("phocp", g)] = (
                f"dominated: over 1.5x slower than {other} at both targets at {name}")
    for tool, pts in result["search"].items():
        for g in {p.get("group") for p in pts if p.get("group")}:
            gp = [p for p in pts if p.get("group") == g]
            if any(p.get("skipped") for p in gp):
                args.skip.setdefault(next_name, {})[(tool, g)] = args.skip[name][(tool, g)]
                continue
            if (tool, g) in args.skip.get(next_name, {}):
                continue
            done = [p["wall_s"] for p in gp if p["ok"]]
            cheapest = min(done) if done else max(p["wall_s"] for p in gp)
            hist = args.history.setdefault((tool, g), [])
            hist.append(cheapest)
            growth = max(4.0, hist[-1] / hist[-2]) if len(hist) > 1 else 4.0
            if args.max_run_s < cheapest * growth <= 3 * args.max_run_s:
                args.single.setdefault(next_name, {})[(tool, g)] = (
                    f"its cheapest run at {name} took {cheapest:.1f} s, predicted "
                    f"{cheapest * growth:.0f} s here: over the {args.max_run_s:g} s cap, so no search")
            elif cheapest * growth > args.max_run_s:
                args.skip.setdefault(next_name, {})[(tool, g)] = (
                    f"over budget: its cheapest run at {name} took {cheapest:.1f} s, "
                    f"predicted {cheapest * growth:.0f} s here (cap {args.max_run_s:g} s per run)")


# ---------------------------------------------------------------------------------------
# outputs
# ---------------------------------------------------------------------------------------
def _cell(row) -> str:
    if row is None or row["wall_s"] is None:
        return "-"
    miss = "" if row["reached"] else " **missed**"
    return f"{row['wall_s'] * 1e3:.1f} ms ({row['error_reached']:.0e}, {_fmt_setting(row['setting'])}){miss}"


def table(results: list[dict], args) -> str:
    dts = ", ".join(sorted({f"{r['spec'].name} {r['spec'].dt:g} s" for r in results}))
    lines = [f"Wall time to simulate {args.t_final:g} s (output every dt: {dts}), median of up to "
             f"{args.repeat} interleaved runs; in brackets the error reached and the setting. "
             "Ratios: the other tool's time over phocp's (both reaching the target). "
             "phocp and the hand-written CasADi model run compiled C (\"C\"); the hand-written "
             "model exists for the rigid models only.", "",
             "| model | target | phocp | MuJoCo (RK4) | Pinocchio + scipy (DOP853) "
             "| hand-written CasADi + CVODES | MuJoCo / phocp | Pinocchio / phocp | casadi / phocp |",
             "|---|---|---|---|---|---|---|---|---|"]
    for res in results:
        by = {(r["tool"], r["error_target"]): r for r in res["rows"]}
        for target in args.targets:
            p, m, q, c = (by.get((t, target)) for t in TOOLS)

            def ratio(o):
                if not (o and p and o["wall_s"] and p["wall_s"] and o["reached"] and p["reached"]):
                    return "-"
                return f"{o['wall_s'] / p['wall_s']:.1f}x"
            lines.append(f"| {res['spec'].name} | {target:.0e} | {_cell(p)} | {_cell(m)} | "
                         f"{_cell(q)} | {_cell(c)} | {ratio(m)} | {ratio(q)} | {ratio(c)} |")

    lines += defaults_table(results, args)

    def num(v, digits):
        return "-" if v is None else f"{v:.{digits}f}"
    lines += ["", "Setup, not in the times above (s); phocp's first call compiles its C "
              "(an empty disk cache):"]
    lines += ["", "| model | phocp assemble | phocp first call | MuJoCo compile | Pinocchio build "
              "| hand-written build | hand-written C compile |",
              "|---|---|---|---|---|---|---|"]
    for res in results:
        s = res["setup_s"]
        first = ", ".join(f"{k.rsplit('_', 1)[1]} {v:.3f}" for k, v in s.items()
                          if k.startswith("phocp_first_call"))
        if not s.get("phocp_compiled", True):
            first += " (idas not compiled: over --compile-max-dof)"
        lines.append(f"| {res['spec'].name} | {num(s.get('phocp'), 3)} | {first} | "
                     f"{num(s.get('mujoco'), 4)} | {num(s.get('pinocchio'), 4)} | "
                     f"{num(s.get('casadi'), 4)} | {num(s.get('casadi_compile'), 3)} |")
    return "\n".join(lines) + "\n"


def _group_cell(row, group: str):
    """(wall_s, point) of the row's candidate from setting group ``group``, or None."""
    if row is None or row["wall_s"] is None or not row["reached"]:
        return None
    cands = [(row["wall_s"], row["setting"], row["error_reached"])] + \
        [(c["wall_s"], c["setting"], c["error"]) for c in row.get("other_candidates", [])]
    return next((c for c in cands if c[1].get("method") == group), None)


def defaults_table(results: list[dict], args) -> list[str]:
    """phocp as a user gets it (only the tolerances given) against the others, same run."""
    lines = ["", "phocp with the defaults a user gets (only rtol given: atol, method and compile "
             "left at their defaults; the settings it ran in brackets), timed in the "
             "same interleaved runs. Issue 16's targets: at 1e-9 at least 20x Pinocchio and "
             "50x MuJoCo, and at 1e-6 no slower than the hand-written model (at least 1x).", "",
             "| model | target | phocp defaults | Pinocchio / it | MuJoCo / it | hand-written / it |",
             "|---|---|---|---|---|---|"]
    for res in results:
        by = {(r["tool"], r["error_target"]): r for r in res["rows"]}
        if not any(p.get("group") == "default" for p in res["search"].get("phocp", [])):
            continue
        for target in args.targets:
            d = _group_cell(by.get(("phocp", target)), "default")
            if d is None:
                lines.append(f"| {res['spec'].name} | {target:.0e} | not reached | - | - | - |")
                continue
            wall, st, err = d

            def over(o):
                ok = o and o["wall_s"] and o["reached"]
                return f"{o['wall_s'] / wall:.1f}x" if ok else "-"
            ran = f"{st.get('ran', '?')}{' C' if st.get('compiled') else ''}"
            lines.append(f"| {res['spec'].name} | {target:.0e} | {wall * 1e3:.1f} ms ({err:.0e}, "
                         f"{ran} rtol={st['rtol']:.1e}) | {over(by.get(('pinocchio', target)))} | "
                         f"{over(by.get(('mujoco', target)))} | {over(by.get(('casadi', target)))} |")
    return lines


COLORS = {"phocp": "tab:blue", "mujoco": "tab:orange", "pinocchio": "tab:green",
          "casadi": "tab:red"}


def plots(results: list[dict], args, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter
    flex = [r for r in results if r["spec"].name.startswith("flex_")]
    panels = [r for r in results if not r["spec"].name.startswith("flex_")]
    if flex:
        panels += [flex[len(flex) // 2]] if len(flex) > 2 else []
        panels += [flex[-1]]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.8), squeeze=False)
    for ax, res in zip(axes[0], panels):
        for tool, pts in res["search"].items():
            pts = [p for p in pts if p["ok"]]
            groups = {}
            for p in pts:
                groups.setdefault(p["setting"].get("method", tool)
                                  if tool in ("phocp", "casadi") else tool, []).append(p)
            for g, gp in groups.items():
                gp = sorted(gp, key=lambda p: p.get("index", 0))
                style = {"idas": "--", "adams-newton": "--", "default": ":"}.get(g, "-")
                label = f"{tool} {g}" if tool in ("phocp", "casadi") else tool
                ax.loglog([p["wall_s"] for p in gp], [max(p["error"], 1e-16) for p in gp],
                          style, marker="o", ms=3, color=COLORS[tool], label=label, alpha=0.8)
        for row in res["rows"]:
            if row["wall_s"] is not None:
                ax.loglog(row["wall_s"], max(row["error_reached"], 1e-16), "*", ms=12,
                          color=COLORS[row["tool"]], mec="k")
        for t in args.targets:
            ax.axhline(t, color="grey", lw=0.8, ls=":")
        ax.set_title(res["spec"].name, fontsize=10)
        ax.set_xlabel("wall time [s]")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("error (energy balance, momentum drift)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"Accuracy vs wall time, {args.t_final:g} s simulated (stars: timed medians)",
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(out / "accuracy_vs_time.png", dpi=120)
    plt.close(fig)

    if not flex:    # no flexible wing run: no time-vs-N plot
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for tool in TOOLS:
        for target, ls in zip(args.targets, ("-", "--")):
            ns, ws, hollow = [], [], []
            for res in flex:
                row = next((r for r in res["rows"] if r["tool"] == tool
                            and r["error_target"] == target), None)
                if row and row["wall_s"] is not None:
                    ns.append(res["spec"].info["N"])
                    ws.append(row["wall_s"])
                    hollow.append(not row["reached"])
            if ns:
                ax.loglog(ns, ws, ls, color=COLORS[tool], label=f"{tool} {target:.0e}")
                for n, w, h in zip(ns, ws, hollow):
                    ax.loglog(n, w, "o", color=COLORS[tool], mfc="white" if h else COLORS[tool])
    if flex:
        ns = np.array([r["spec"].info["N"] for r in flex], float)
        ref = next((r["wall_s"] for r in flex[0]["rows"] if r["wall_s"]), None)
        if ref:
            ax.loglog(ns, ref * ns / ns[0], ":", color="grey", label="slope 1 (linear in N)")
    if flex:
        ax.set_xticks([r["spec"].info["N"] for r in flex])
        ax.set_xticklabels([str(r["spec"].info["N"]) for r in flex])
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("passive sections per side N")
    ax.set_ylabel(f"wall time for {args.t_final:g} s [s]")
    ax.set_title("Flexible wings: wall time vs N (hollow: target missed, best shown)",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "time_vs_n.png", dpi=120)
    plt.close(fig)


def _jsonable(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="2 s horizon, 1 repeat, N in (1, 2)")
    p.add_argument("--repeat", type=int, default=None, help="timed runs per cell (default 5)")
    p.add_argument("--ns", type=int, nargs="*", default=None, help="flexible-wing N values")
    p.add_argument("--max-run-s", type=float, default=None, help="time cap of one search run")
    p.add_argument("--tools", nargs="*", default=list(TOOLS))
    p.add_argument("--models", nargs="*", default=None,
                   help="the models to run, by name (default: base_flapping, base_flapping_roll, "
                        "large_flapping and flex_N for the --ns)")
    p.add_argument("--compile-max-dof", type=int, default=COMPILE_MAX_DOF,
                   help="phocp's IDAS runs compiled C on models of at most this many DOF, "
                        f"CasADi's virtual machine above (default {COMPILE_MAX_DOF}: up to "
                        "flex_16; CVODES always runs compiled)")
    p.add_argument("--out", default=None,
                   help="output directory (default results/benchmarks; with --quick, "
                        "phocp_bench_quick in the temporary directory)")
    args = p.parse_args(argv)
    quick = args.quick
    if args.out is None:
        args.out = str(Path(tempfile.gettempdir()) / "phocp_bench_quick" if quick
                       else ROOT / "results" / "benchmarks")
    args.t_final = 2.0 if quick else runners.T_FINAL
    args.repeat = args.repeat or (1 if quick else 5)
    args.ns = args.ns if args.ns is not None else ([1, 2] if quick else [1, 2, 4, 8, 16, 32, 64])
    args.max_run_s = args.max_run_s or (5.0 if quick else 45.0)
    args.cell_budget_s = 3.0 if quick else 8.0      # timing: about this many seconds per cell
    args.targets = TARGETS
    args.rtols = RTOLS[::2] if quick else RTOLS
    args.timesteps = TIMESTEPS[:6] if quick else TIMESTEPS
    args.skip, args.single, args.history, args.hints = {}, {}, {}, {}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # phocp's first call compiles its C as for a model it has never seen (module docstring)
    fresh_cache = tempfile.mkdtemp(prefix="phocp-bench-cache-")
    os.environ["PHOCP_CACHE"] = fresh_cache

    import mujoco
    import pinocchio
    import casadi
    import scipy
    import phocp
    versions = {"phocp": phocp.__version__, "casadi": casadi.__version__,
                "mujoco": mujoco.__version__, "pinocchio": pinocchio.__version__,
                "scipy": scipy.__version__, "numpy": np.__version__,
                "python": platform.python_version()}
    log(f"cross-tool benchmark: {args.t_final:g} s simulated, targets {args.targets}, "
        f"repeat {args.repeat}, N {args.ns}; {versions}")
    t_start = time.perf_counter()
    specs = models.catalogue(args.ns)
    if args.models is not None:
        unknown = sorted(set(args.models) - {s.name for s in specs})
        if unknown:
            p.error(f"--models: no model {unknown}; the models are {[s.name for s in specs]}")
        specs = [s for s in specs if s.name in args.models]
    results = []
    for k, spec in enumerate(specs):
        res = bench_model(spec, args)
        results.append(res)
        if k + 1 < len(specs) and spec.name.startswith("flex_"):
            update_skips(res, specs[k + 1].name, args)
        log(f"  [{time.perf_counter() - t_start:.0f} s elapsed]")

    rows = [r for res in results for r in res["rows"]]
    summary = {
        "description": "wall time to simulate the models at an error target; error = max(energy "
                       "balance / peak kinetic energy, momentum drift / exchanged momentum)",
        "t_final": args.t_final, "dt": {s.name: s.dt for s in specs}, "targets": list(args.targets),
        "repeat": args.repeat, "quick": quick, "machine": {"cpus": os.cpu_count(),
                                                          "platform": platform.platform()},
        "versions": versions, "rows": rows,
        "models": {res["spec"].name: {"info": res["spec"].info, "setup_s": res["setup_s"],
                                      "agreement": res["agreement"], "scales": res["scales"],
                                      "search": res["search"]} for res in results},
        "total_s": time.perf_counter() - t_start}
    shutil.rmtree(fresh_cache, ignore_errors=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=_jsonable))
    tab = table(results, args)
    (out / "table.md").write_text(tab)
    plots(results, args, out)
    log("\n" + tab)
    log(f"wrote {out}/summary.json, table.md and the plots "
        f"in {time.perf_counter() - t_start:.0f} s")
    return summary


if __name__ == "__main__":
    main()
