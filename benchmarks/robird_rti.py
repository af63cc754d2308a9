"""phocp.ocp.mpc's real-time iteration on robird_hold's flight: the nonlinear MPC that
robird_hold does not fly, measured without an end cost (it loses the flight) and with the
periodic LQR's Riccati solution as the window's end cost (it holds it).

robird_hold's trim (robird_flight's chain), its gust (0.25 m/s, beat 2; and its strong
0.5 m/s one) and its Bryson weights; per loop of ``CASES`` (window in beats, the QP's
Hessian, end cost or none, gust): ``ocp.mpc`` on the still-air model transcribed
as robird_flight's (Legendre, degree 3) with 20 intervals a beat (one a sample, the LQR's
12.5 ms), the objective the integral of the Bryson-weighed deviation of the longitudinal
states from the re-simulated orbit's (tabulated at 960 points a beat, interpolated
linearly; the rotor angle advanced a beat; the pitch from the quaternion, the chart's
body-frame rotation vector's y in this mirror-symmetric flight) and of the voltage from
the trim's, the voltage bounded to 0-40 V at the collocation points; RTI with the QP
solver hpipm on the stage-wise QP (:mod:`phocp.ocp.stagewise`; proxqp on the whole QP in
two rows, for its times and its accuracy) and the objective's Hessian ("objective",
Gauss-Newton-like) or the Lagrangian's made convex ("project"); the plant the gusted
model, flown ``--beats`` beats from the trim's start. The end cost (:func:`end_cost`): at
the window's end phase, the LQR's Riccati P taken to the window's end state through the
chart's Jacobian there (the quaternion's rotation vector) and from the LQR's sum over
samples to the window's integral over time (``2 h``), about the re-simulated orbit at that
phase; the first window settled by ``SETTLE`` = 3 RTI steps (IPOPT solves it without the
end cost, which the first steps then add). Recorded: the deviation at each beat's start in robird_hold's units (its
``per_beat``, the LQR's chart), its factor a beat after the gust (beats 3-10) and late
(4-10), the voltage's range, the median times of a step, its shift and linearisation and
its QP, the QP failures, or the error that stopped a run; and robird_hold's own LQR and
linear MPC over the same beats (read from its summary, its full run).

Without an end cost a finite window sees the rotor's divergence (1.38 a beat) only within
it: after the 0.25 m/s gust the deviation grows x1.19 a beat with a window of one beat
(with either Hessian) and x1.08 with two. With the LQR's end cost the window sees what
lies beyond it, and one RTI step a sample holds the flight: x0.91 a beat over beats 3-10
with the convexified Hessian, the LQR's and linear MPC's rate over the same beats (0.92),
from a larger deviation (0.63 at beat 3 against their 0.40; 0.33 at beat 10 against 0.22),
the voltage in 1.4-37.1 V, 71 ms a step with hpipm (its QP 4 ms; the rest the
linearisation and the Hessian's projection), 0.25 s with proxqp (its QP 0.19 s) on the
same loop. With the objective's Hessian the end cost holds it too (x0.91, less regularly:
0.32-0.67 from beat 3) through hpipm, but not through proxqp, whose solutions of that QP
(no curvature on most collocation variables, a heavy end block) leave the loop erratic
(x1.00). At 0.5 m/s, where the LQR and linear MPC first halve the deviation and then lose
the flight over 50 beats (robird_hold's summary), the nonlinear loop brings it from 1.8
(beat 2) to 0.77 (beat 4) and then holds it at 0.86-0.94 to beat 10 (x1.02 a beat late,
the LQR's x1.02): ten beats do not tell whether it would be lost as theirs is, and its
voltage leaves 0-40 V between the collocation points (to -1.7 V: the bound holds at the
points only).

The window's model is the N = 20 collocation, whose orbit is not quite the re-simulated
one it tracks (by beat 1, before the gust, the loop is 0.026 Bryson units off it without
the end cost, 0.016 with it, where the LQR, on the exact sampled map, is 0.006). The
tracking cost reads states through ``Signals.state``; the plant is integrated as
``phocp.simulate`` chooses for this system (CVODES on the explicit form: IDAS on the DAE
failed its consistent start at the rotor's speed peak).

    python benchmarks/robird_rti.py [--beats 10] [--cases 0 1 2 3 4 5 6 7] [--quick] [--out results/benchmarks/robird_rti.json]
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "problems"))

import phocp as ph  # noqa: E402
from phocp import aero, ocp, stability  # noqa: E402
from phocp.ocp.solution import _full_states  # noqa: E402
import robird_flight  # noqa: E402
import robird_hold as rh  # noqa: E402

ORBIT_SAMPLES = 960
SETTLE = 3   # RTI steps on the first window with its end cost: the voltage to ~1e-5 V of the converged (docstring)
# the loops flown: (window in beats, the QP's Hessian, the LQR's end cost or none, the gust in m/s,
# the QP solver: hpipm on the stage-wise QP, proxqp on the whole for its times)
GUST, STRONG = rh.GUST["peak_m_s"], rh.STRONG_GUST_M_S
CASES = ((1, "objective", False, GUST, "hpipm"), (2, "objective", False, GUST, "hpipm"),
         (1, "project", False, GUST, "hpipm"), (1, "objective", True, GUST, "hpipm"),
         (1, "project", True, GUST, "hpipm"), (1, "project", True, STRONG, "hpipm"),
         (1, "project", True, GUST, "proxqp"), (1, "objective", True, GUST, "proxqp"))


def reference(sol, x0) -> tuple[dict, callable]:
    """The still-air orbit's weighed states as periodic functions of time (the pitch as an
    angle, the rotor angle advanced a beat) and the trim's voltage ``u_orbit(t)``."""
    names = sol.transcription.system.x_names
    run = ph.simulate(sol.transcription.system, rh.PERIOD, dt=rh.PERIOD / ORBIT_SAMPLES, x0=x0,
                      inputs=stability.periodic_inputs(sol), rtol=1e-9, atol=1e-11)
    X, t = np.asarray(run["x"]), run.t
    table = {n: X[:, names.index(n)] for n in rh.SCALES if n != "rot:body[1]"}
    table["pitch"] = 2 * np.arctan2(X[:, names.index("quat:body[2]")], X[:, names.index("quat:body[0]")])
    turn = 2 * np.pi * rh.robird.MOTOR["gear"]
    table["theta:motor"] = table["theta:motor"] - turn * t / rh.PERIOD
    ref = {n: (lambda y: lambda tt: ca.pw_lin(ca.fmod(tt, rh.PERIOD), ca.DM(t), ca.DM(y)))(y) for n, y in table.items()}
    theta = ref["theta:motor"]
    ref["theta:motor"] = lambda tt: theta(tt) + turn * tt / rh.PERIOD
    return ref, stability.periodic_inputs(sol)["motor"][0]


def tracking(ref: dict, voltage):
    """``sum (dx_i / SCALES_i)^2 + (dV / VOLTAGE_SCALE)^2`` at an instant of the window."""
    def cost(s):
        phi = ref["pitch"](s.t)
        dev = {"rot:body[1]": 2 * (ca.cos(phi / 2) * s.state("quat:body[2]") - ca.sin(phi / 2) * s.state("quat:body[0]"))}
        dev.update({n: s.state(n) - ref[n](s.t) for n in rh.SCALES if n != "rot:body[1]"})
        return sum((dev[n] / rh.SCALES[n]) ** 2 for n in rh.SCALES) + \
            ((s["motor/motor/voltage"] - voltage(s.t)) / rh.VOLTAGE_SCALE) ** 2
    return cost


def window(sol, x0, beats: int):
    p = ocp.Problem(robird_flight.build(), controls=["motor"], horizon=beats * rh.PERIOD)
    p.path(lambda s: s["motor/motor/voltage"], *robird_flight.VOLTAGE_RANGE, "motor controller's range")
    p.minimize(ocp.Custom(tracking(*reference(sol, x0)), "Bryson-weighed deviation from the orbit"))
    return p.transcribe(ocp.DirectCollocation(N=rh.STEPS * beats, degree=robird_flight.DEGREE))


def plant(peak: float | None = None):
    """The gusted model (``peak`` m/s, default robird_hold's gust)."""
    model = robird_flight.build(name="robird_gust")
    model.air(aero.Air(robird_flight.RHO, wind=lambda t: rh.gust(t, peak)))
    return model


def end_cost(lqr, advance: dict, beats: int):
    """The window's end cost from the periodic LQR, ``fn(k, t) -> (x_ref, P)`` for
    ``ocp.mpc(terminal=)``: window k (of ``beats`` beats, one interval a sample) ends at
    sample ``e = k + beats * STEPS``, phase ``e mod STEPS``; x_ref is the re-simulated orbit
    there (``lqr.linearisation.orbit``, advanced ``e // STEPS`` beats by ``advance``), P the
    Riccati solution there taken to the window's states and units: ``xi = E (x - x_ref)`` to
    first order (E the chart's Jacobian at x_ref: the quaternion's rotation vector), and the
    LQR's value ``xi' P_lqr xi`` is a sum over samples of what the window integrates over
    time (the same Bryson weights), so the window's value is ``h xi' P_lqr xi``:
    ``P = 2 h E' P_lqr E`` in ``1/2 dx' P dx``."""
    lin = lqr.linearisation
    names, N, h = lin.chart.system_names, len(lin.A), float(lin.times[1] - lin.times[0])
    idx = [lin.states.index(s) for s in lqr.states]
    shift = np.zeros(len(names))
    for n, amount in advance.items():
        shift[names.index(n)] = amount
    xs, table = ca.SX.sym("x", len(names)), []
    for j in range(N):
        E = np.array(ca.evalf(ca.substitute(ca.jacobian(lin.chart.at(lin.orbit[j]).local(xs), xs), xs,
                                            ca.DM(lin.orbit[j]))), float)[idx]
        P = 2 * h * E.T @ lqr.P[j] @ E
        table.append(0.5 * (P + P.T))

    def fn(k, t):
        e = k + beats * N
        return lin.orbit[e % N] + (e // N) * shift, table[e % N]
    return fn


def fly(sol, x0, lqr, advance, beats: int, window_beats: int, hessian: str, terminal: bool, peak: float,
        qp: str) -> dict:
    """One closed loop: the row of the record (or the error that stopped it)."""
    tr = window(sol, x0, window_beats)
    row = {"window_beats": window_beats, "hessian": hessian, "end_cost": "periodic LQR" if terminal else None,
           "gust_m_s": peak, "qp": qp, "n_variables": tr.layout.n_w}
    after = rh.GUST["start_beat"] + rh.GUST["beats"] + 1
    t0 = time.perf_counter()
    try:
        loop = ocp.mpc(tr, beats * rh.PERIOD, plant=plant(peak), x0=x0, rti=ocp.Rti(qp=qp, hessian=hessian),
                       guess=sol,
                       terminal=end_cost(lqr, advance, window_beats) if terminal else None,
                       settle=SETTLE if terminal else 0)
    except Exception as e:   # the plant's integrator or the first window failing
        row["error"] = str(e).splitlines()[-1][:200]
        return row
    dev = rh.per_beat(loop.result, lqr, advance)
    v = loop.result["motor/motor/voltage"]
    row.update(deviation_per_beat=[float(d) for d in dev], factor_per_beat_after_gust=rh.rate(dev, after, beats),
               factor_beats=[after, beats], factor_per_beat_late=rh.rate(dev, after + 1, beats),
               voltage_least_V=float(v.min()), voltage_peak_V=float(v.max()),
               step_ms=1e3 * float(np.median(loop.step_time_s)), prepare_ms=1e3 * float(np.median(loop.prepare_time_s)),
               qp_ms=1e3 * float(np.median(loop.qp_time_s)), qp_failures=int((~loop.qp_success).sum()),
               first_window=loop.first.stats.status, wall_s=time.perf_counter() - t0)
    return row


def held(beats: int) -> dict:
    """robird_hold's own loops (its results/robird_hold/summary.json, the full run's): the
    deviation's factor a beat over the same beats as the rows', LQR and linear MPC."""
    path = ROOT / "results" / "robird_hold" / "summary.json"
    dev = json.loads(path.read_text())["metrics"]["deviation_per_beat"]
    after = rh.GUST["start_beat"] + rh.GUST["beats"] + 1
    loops = [k for k in dev if k != "open loop"]
    return {"source": str(path.relative_to(ROOT)), "factor_beats": [after, beats],
            "factor_per_beat_after_gust": {k: rh.rate(np.array(dev[k]), after, beats) for k in loops},
            "factor_per_beat_late": {k: rh.rate(np.array(dev[k]), after + 1, beats) for k in loops},
            "open_loop_growth_per_beat": rh.rate(np.array(dev["open loop"]), after, min(beats, 9))}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beats", type=int, default=10)
    ap.add_argument("--cases", type=int, nargs="+", default=list(range(len(CASES))),
                    help="which of CASES to fly (window beats, Hessian, LQR end cost, gust): " +
                    "; ".join(f"{i}: {c}" for i, c in enumerate(CASES)))
    ap.add_argument("--quick", action="store_true", help="robird_flight's quick trim (N = 12)")
    ap.add_argument("--out", default=str(ROOT / "results" / "benchmarks" / "robird_rti.json"))
    a = ap.parse_args(argv)
    sol, _ = robird_flight.trim(robird_flight.build(), robird_flight.QUICK_CHAIN if a.quick else robird_flight.CHAIN)
    x0 = _full_states(sol.transcription, sol.w)[0]
    lon = list(rh.SCALES)
    lqr = stability.periodic_lqr(sol.transcription.system, rh.PERIOD, rh.STEPS, ["motor"],
                                 np.diag([1 / rh.SCALES[n] ** 2 for n in lon]), 1 / rh.VOLTAGE_SCALE ** 2,
                                 states=lon, x0=x0, inputs=stability.periodic_inputs(sol))
    names, orbit = sol.transcription.system.x_names, lqr.linearisation.orbit
    advance = {"theta:motor": 2 * np.pi * rh.robird.MOTOR["gear"],
               "pos:body[0]": float(orbit[-1][names.index("pos:body[0]")] - orbit[0][names.index("pos:body[0]")])}
    out = {"casadi": ca.__version__, "python": platform.python_version(), "quick": a.quick, "beats": a.beats,
           "settle": SETTLE, "rti": [], "robird_hold": held(a.beats)}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    for case in a.cases:   # the record written after each loop
        out["rti"].append(fly(sol, x0, lqr, advance, a.beats, *CASES[case]))
        out["load_average"] = list(np.round(__import__("os").getloadavg(), 2))
        Path(a.out).write_text(json.dumps(out, indent=1))
        print(json.dumps({k: v for k, v in out["rti"][-1].items() if k != "deviation_per_beat"}), flush=True)
    return out


if __name__ == "__main__":
    main()
