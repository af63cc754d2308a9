"""Robotic bat: the least-work wing motion that turns the body by a target yaw per wingbeat, found by optimal control (thesis 5.11, experiment 2, table 5.10).

Objective: at the thesis's 2.5 Hz wingbeat, find the periodic motion of the sweep, elbow
and wrist of both wings that yaws the body by a target angle per wingbeat (default 10 deg)
with the least positive actuator work, within joint ranges close to the robot's. Compare
with the thesis's hand-made tuck profiles (``bat_rotate``): their yaw per wingbeat and
work, and the optimum's work at that same yaw.

Setup: the bat of ``problems/_bat.py`` (table 5.10; the choices the thesis leaves open are
in its docstring): yaw and translations free, roll and pitch held, gravity compensated.
The flap is the thesis's 2.5 Hz stroke, prescribed exactly (a drive, not a constraint);
the optimiser takes the shoulder sweep (``shoulder_L.rz``, the universal joint's second
DOF), elbow and wrist of both wings (6 controls: their accelerations). One wingbeat,
0.4 s: start at rest, the wing shape (q and qdot of the 6 coordinates) periodic, the
body's yaw at the end the target. Objective: positive work of all 8 actuated coordinates
(flap included), ``int sum_i max(0, tau_i qdot_i) dt``, exact through slack variables,
plus a small jerk penalty (``JERK_WEIGHT``, about 5 % of the objective) that makes the
optimum smooth and unique. Direct collocation, Legendre, N = 40, degree 3; IPOPT from the
hand-made profiles as initial guess.

Notes: because the bat starts at rest and the shape returns with zero rate, the body is
at rest again after the wingbeat, so the motion repeats beat after beat with the same
yaw. Work is reported from the verified re-simulation (``phocp.simulate`` driven by the
optimal accelerations, 8 samples per interval, trapezoidal rule), like the hand profile's,
so both are measured the same way. The optimum is a local one: IPOPT from other guesses
finds others (within a few per cent of work here).
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import ocp
from phocp.outputs import report, viz

try:
    from . import _bat, bat_rotate
except ImportError:  # run as a script
    import _bat
    import bat_rotate

THESIS = "5.11, table 5.10 (optimal control)"
TARGET_DEG = 10.0
N, DEGREE, SCHEME = 40, 3, "legendre"
QUICK_N = 16
JERK_WEIGHT = 1e-11
SOLVER = ocp.Ipopt(compiled=True)   # per-point derivatives compiled to C (cached per machine)


def build(target_deg: float = TARGET_DEG, flap_peak_deg: float = _bat.FLAP_PEAK_DEG) -> tuple[ph.Model, ocp.Problem]:
    """The flapping bat (flap peak ``flap_peak_deg``) and the least-work turn by
    ``target_deg`` per wingbeat."""
    model = _bat.flapping_model("bat_turn", flap_peak_deg)
    problem = ocp.Problem(model, controls=_bat.CONTROLS, horizon=_bat.PERIOD)
    _bat.bound_ranges(problem)
    problem.periodic().final(yaw=np.radians(target_deg))
    problem.minimize(ocp.PositiveWork(), JERK_WEIGHT * ocp.Smoothness(order=3))
    return model, problem


def solve(target_deg: float, method: ocp.DirectCollocation, guess=None,
          flap_peak_deg: float = _bat.FLAP_PEAK_DEG) -> ocp.Solution:
    """The optimum for one target, from ``guess`` (default: the thesis's hand profiles)."""
    _, problem = build(target_deg, flap_peak_deg)
    return problem.solve(method, guess=_bat.hand_guess() if guess is None else guess, solver=SOLVER)


def measure(sol: ocp.Solution) -> tuple[dict, ocp.Verification]:
    """Summary figures of one solution (:func:`phocp.ocp.outcome`) and the positive work,
    both from the verified re-simulation."""
    m, v = ocp.outcome(sol)
    m.update(positive_work_J=ocp.positive_work(v.result), verify_work_max_abs=v.work_max_abs)
    return m, v


def headline(m: dict) -> str:
    return (f"least-work turn of {m['achieved']:.1f} deg per wingbeat: {m['positive_work_J'] * 1e3:.1f} mJ; "
            f"the thesis's hand profile turns {m['hand_profile_yaw_per_beat_deg']:.2f} deg for "
            f"{m['hand_profile_work'] * 1e3:.1f} mJ, the optimum at that yaw needs "
            f"{m['optimal_work_at_hand_yaw'] * 1e3:.1f} mJ; IPOPT {m['ipopt_iterations']} iterations, "
            f"verified to {m['verify_max_abs']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("bat_turn", argv, __doc__)
    viz.use_backend(not args.no_show)
    method = ocp.DirectCollocation(N=QUICK_N if args.quick else N, degree=DEGREE, scheme=SCHEME)
    with report.Timer() as timer:
        sol = solve(TARGET_DEG, method)
        metrics, ver = measure(sol)
        hand = bat_rotate.hand_profile_metrics()
        at_hand = solve(hand["yaw_per_beat_deg"], method)
        m_hand, ver_hand = measure(at_hand)
    metrics.update({
        "target_deg": TARGET_DEG, "scheme": method.scheme,
        "hand_profile_yaw_per_beat_deg": hand["yaw_per_beat_deg"],
        "hand_profile_work": hand["positive_work_per_beat_J"],
        "optimal_work_at_hand_yaw": m_hand["positive_work_J"],
        "optimal_over_hand_work": m_hand["positive_work_J"] / hand["positive_work_per_beat_J"],
        "at_hand_yaw": {k: m_hand[k] for k in ("ipopt_status", "ipopt_iterations", "solve_time_s",
                                                "objective", "achieved", "verify_max_abs")},
        "wall_time_s": timer.s,
    })
    report.write_summary(args, metrics,
                         {"bat": _bat.describe(), "controls": list(_bat.CONTROLS),
                          "objective": "positive work (slacks) + jerk", "jerk_weight": JERK_WEIGHT},
                         {"transcription": f"direct collocation, {SCHEME}", "N": method.N, "degree": DEGREE,
                          "solver": "IPOPT (mumps_scaling 0, AMD ordering, adaptive mu, objective scaled per slack pair), exact structured derivatives compiled to C",
                          "initial_guess": "the thesis's hand-made sweep and tuck profiles",
                          "verify": "phocp.simulate, 8 substeps per interval, rtol 1e-11"})
    _figures(args, sol, at_hand, ver, ver_hand, hand["result"])
    report.save_motion(args, ver.result)
    return report.finish(metrics)


def _figures(args, sol, at_hand, ver, ver_hand, hand_res):
    r, h = ver.result, hand_res
    panels = []
    for key, label, idx in (("shoulder", "sweep", 1), ("elbow", "elbow", None), ("wrist", "wrist", None)):
        series = {}
        for side in "LR":
            q = r.q(f"{key}_{side}")
            qh = h.q(f"{key}_{side}")
            series[f"optimum {side}"] = (r.t, np.degrees(q[:, idx] if idx is not None else q))
            series[f"hand {side}"] = (h.t, np.degrees(qh[:, idx] if idx is not None else qh))
        panels.append((f"{label} [deg]", series))
    panels.append(("body yaw [deg]", {
        f"optimum ({np.degrees(ocp.turn(r)):.1f} deg)": (r.t, np.degrees(np.unwrap(r.rpy("body")[:, 2]))),
        "optimum at the hand yaw": (ver_hand.result.t, np.degrees(np.unwrap(ver_hand.result.rpy("body")[:, 2]))),
        "hand profile": (h.t, np.degrees(np.unwrap(h.rpy("body")[:, 2])))}))
    viz.save(viz.overlay(panels, "Bat turn: least-work wing motion vs the thesis's hand profile"),
             args.out / "motion.png")

    def power(res):
        P = 0.0
        for j in res.meta["actuated"] if "actuated" in res.meta else [b for b in res.joints if not b.startswith("testbed")]:
            P = P + np.maximum((np.asarray(res.effort(j)).reshape(len(res.t), -1)
                                * np.asarray(res.qdot(j)).reshape(len(res.t), -1)), 0).sum(axis=1)
        return P
    viz.save(viz.overlay([("positive power [W], optima:\none piece per collocation interval", {
        f"optimum, {ocp.positive_work(r) * 1e3:.1f} mJ": (r.t, ocp.by_interval(sol, r, power(r))),
        f"optimum at the hand yaw, {ocp.positive_work(ver_hand.result) * 1e3:.1f} mJ":
            (ver_hand.result.t, ocp.by_interval(at_hand, ver_hand.result, power(ver_hand.result))),
        f"hand profile, {ocp.positive_work(h) * 1e3:.1f} mJ": (h.t, power(h))})],
        "Bat turn: positive actuator power over one wingbeat"), args.out / "power.png")


if __name__ == "__main__":
    main()
