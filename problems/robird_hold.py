"""Robird holding its trimmed flight through a gust: the Floquet multipliers of robird_flight's trimmed wingbeat, then 50 wingbeats after a vertical gust, open loop, under the periodic LQR on the motor's voltage and under MPC held to the motor controller's 0-40 V (thesis 5.9 with the air of 6.2).

Objective: does the trimmed level flight of ``robird_flight`` hold itself, and if not, can
the one input it has, the motor's voltage, hold it? Find the orbit's Floquet multipliers
(open loop), the periodic LQR along it and the closed loop's multipliers, then fly open
loop, under the LQR and under MPC through the same gust and measure how the deviation from
the orbit grows or decays per wingbeat, and what voltage the feedback takes.

Setup: robird_flight's model and trim (``robird_flight.build`` and ``robird_flight.trim``:
the same collocation chain, the same optimum), its orbit flown with the optimum's voltage
as ``u_orbit(t)``. The gust: a vertical "1 - cos" gust of ``GUST["peak_m_s"]`` = 0.25 m/s
upward over one wingbeat, the second (``Air(wind=fn(t))``: the wind at every strip;
the body's drag, ``still_air_drag``, does not see it, 0.007 m^2 against the wings' 0.44).
Why this gust: the discrete "1 - cos" gust is the shape the certification rules fly
(CS-25.341, FAR 25.341); a vertical one changes the wings' angle of attack most for its
size (0.25 m/s at 5 m/s is 2.9 deg), so it excites the longitudinal motion the voltage can
act on; it is mirror-symmetric, so the flight stays in its plane; lasting one whole
wingbeat it acts on the whole stroke, not on one phase of it. Why this size: the largest
of those tried that the linear feedback brings back. At 0.5 m/s (``STRONG_GUST_M_S``, 5.7
deg, a tenth of the flight speed; flown as an extra run under the LQR and MPC, the
``strong_`` numbers) the LQR first halves the deviation (1.5 to 0.74 Bryson units by
beat 4) and then loses it: the flight settles 3 cm high and 0.09 m/s fast and drifts away
3 % a beat (4.2 units at beat 50), the voltage swinging from -15 to 48 V, beyond the
motor controller's 0-40 V; at 0.1 and 0.25 m/s it recovers. The linearisation holds only
so far on a wing three quarters stalled. The plant is the gusted model, the controllers'
model the still-air one.

The LQR (:func:`phocp.stability.controller`, run by :func:`phocp.simulate` itself):
the wingbeat cut into ``STEPS`` = 20 samples (12.5 ms, 80 Hz); at each sample the voltage is
the orbit's plus ``-K_k xi_k``, held to the next, ``xi_k`` the state's deviation from the
orbit's at that phase in local coordinates (the rotation as a rotation vector), the orbit
advanced each beat by the rotor's turn (``2 pi gear``) and the distance it flies. Weights
by Bryson's rule (``SCALES``: each state's acceptable deviation, the voltage's 5 V). Only
the longitudinal states are weighed and fed back (``periodic_lqr(states=...)``): the
voltage moves both wings alike, so in this mirror-symmetric flight the lateral states
(roll, yaw, sideways) are not driven by it nor drive the rest (their coupling is 1e-17);
their multipliers stay open loop, and the position along the flight and the motor's work
counters, which nothing reads, carry none.

The MPC (:func:`phocp.stability.linear_mpc`, a :class:`phocp.Controller` as the LQR's, so
the three runs are one plant loop, ``flights``): at each sample one QP over a window of
``MPC_WINDOW`` = 20 samples (one beat) on the same sampled linearisation, with the LQR's
Bryson weights and its periodic Riccati solution as the cost of the window's end, the held
correction bounded so that the voltage, the orbit's plus it, stays in 0-40 V over the whole
sample (``voltage_bounds``: the orbit's voltage at 65 points a sample). Unconstrained it is
the LQR (its first move is ``-K_k xi_k`` for any window: tests/test_linear_mpc.py), so
it differs from it only where a bound is active. Why not :func:`phocp.ocp.mpc` (real-time
iteration on the nonlinear collocation model; measured on this flight by
benchmarks/robird_rti.py, results/benchmarks/robird_rti.json, 10 beats): without a cost on
the window's end state a finite window does not hold the rotor's divergence (1.38 a beat):
with the same gust, weights and samples (N = 20 a beat, degree 3, the tracking cost on the
orbit's states, 0-40 V at the collocation points) the deviation after the gust grew 1.19 a
beat over beats 3-10 with a window of one beat and 1.08 a beat with two. With the LQR's
Riccati solution as its end cost (``ocp.mpc(terminal=)``) and the convexified Hessian, a
one-beat window holds it, decaying at the LQR's rate (0.91 a beat over beats 3-10) from a
larger deviation; but a step takes 71 ms (hpipm on the stage-wise QP), and 50 beats are
1000 steps, over a minute a gust: too slow for this run (it would also fly its own plant
loop: its control is the collocation's polynomial over a sample, which a held Controller
cannot apply).

Measured: the multipliers (``open_loop_multipliers``, ``closed_loop_multipliers``, the
modes named by ``floquet.summary()``), the deviation at each beat's start
(``deviation_per_beat``: the longitudinal deviation in Bryson units, ``|diag(1/SCALES) xi|``),
its growth per beat open loop and decay under the LQR and MPC, the LQR's against the
multiplier that should set it (the nonlinear flight against the linearisation: two
computations), and the voltage each feedback took (``voltage_peak_V``, ``mpc_voltage_*``;
the trim's range is 0-40 V, which the LQR does not enforce and MPC does: the summary says
whether each stayed inside, MPC's to ``VOLTAGE_TOL``, its QP's round-off on an active
bound), MPC's time a step (median: the deviation and the QP) and its QP failures. At 0.25 m/s no bound is active
(the LQR's voltage stays in 2.3-36.2 V), so MPC flies the LQR's flight to the QP's
round-off. At 0.5 m/s MPC holds the voltage in 0-40 V where the LQR's swings -15 to 48 V,
and loses the flight as the LQR does (``strong_mpc_deviation_final`` against
``strong_lqr_deviation_final``): the LQR's voltage first leaves the range at beat 17
(``strong_lqr_leaves_range_beat``), thirteen beats after the deviation has begun to grow
again, so the bound acts on a flight already being lost, and the two runs part only from
beat 24. What loses it is the linear model (the same in both), not the voltage's range.
The deviation does not go to zero: the
re-simulated optimum is periodic only to the transcription's error (``floquet_mismatch``),
so the loop holds a nearby orbit 0.01-0.02 Bryson units off; the decay is measured over
beats 3-15 after the gust, where the deviation is ten times that, the growth over beats
3-9, before the open-loop flight leaves the linear range.

Notes: no published number exists for this thesis model's multipliers, so there are no
validation rows; the checks are internal (the nonlinear runs against the linear analysis)
and in tests/test_stability_control.py (the sampled-data loop against the discrete
closed loop, exactly) and tests/test_linear_mpc.py (MPC against the LQR). robird_flight's
notes hold here: a thesis model twice the real Robird's span, quasi-steady air at a reduced
frequency of 0.44.
"""
from __future__ import annotations

import numpy as np

import casadi as ca
import phocp as ph
from phocp import aero, stability
from phocp.ocp.handover import hand_over
from phocp.ocp.solution import _full_states
from phocp.outputs import report, viz

try:
    from . import robird, robird_flight
except ImportError:  # run as a script
    import robird
    import robird_flight

THESIS = "5.9, table 5.7 with air (6.2)"
PERIOD = robird_flight.PERIOD
build = robird_flight.build   # the model it holds is robird_flight's (its gust is the air's wind, set per run)
STEPS = 20
BEATS, QUICK_BEATS = 50, 6
GUST = {"peak_m_s": 0.25, "start_beat": 1, "beats": 1}
STRONG_GUST_M_S = 0.5   # the gust the LQR loses the flight in (docstring), flown under the LQR and MPC
VOLTAGE_TOL = 1e-6      # V: MPC's voltage on its bound is the QP's solution, to its round-off (6e-11 measured)
# Bryson's rule: each longitudinal state's acceptable deviation (chart units: rad, m, rad/s,
# m/s, rotor rad and rad/s) and the voltage's
SCALES = {"rot:body[1]": 0.035, "pos:body[2]": 0.05, "twist:body[1]": 0.5, "twist:body[3]": 0.2,
          "twist:body[5]": 0.2, "theta:motor": 0.2 * robird.MOTOR["gear"], "omega:motor": 1.0 * robird.MOTOR["gear"]}
VOLTAGE_SCALE = 5.0
# the re-simulated optimum is periodic only to the transcription's error: its rotor speed
# returns to 0.03 rad/s of 1600 at N = 80 (2e-5 of the state's size), to 2.7e-4 at the quick
# run's N = 12; the summary gives the mismatch (floquet_mismatch)
PERIODIC_TOL = 1e-3
# MPC (phocp.stability.linear_mpc): its window in samples (one beat), and the points a sample
# at which the orbit's voltage is read for the bounds on the held correction
MPC_WINDOW = STEPS
BOUND_POINTS = 64
LATERAL = ("rot:body[0]", "rot:body[2]", "pos:body[1]", "twist:body[0]", "twist:body[2]", "twist:body[4]")


def gust(t, peak: float | None = None):
    """The vertical 1 - cos gust (world z, up), as ``Air.wind``; ``peak`` (m/s) default ``GUST``'s."""
    t0, span = GUST["start_beat"] * PERIOD, GUST["beats"] * PERIOD
    w = 0.5 * (GUST["peak_m_s"] if peak is None else peak) * (1 - ca.cos(2 * np.pi * (t - t0) / span))
    return ca.vertcat(0, 0, ca.if_else(ca.logic_and(t >= t0, t <= t0 + span), w, 0))


def gusty_system(sol, peak: float | None = None) -> ph.System:
    """The trim's model in the gust (of ``peak`` m/s, default ``GUST``'s), its voltage handed
    over as the trim's system's is."""
    model = robird_flight.build()
    model.air(aero.Air(robird_flight.RHO, wind=lambda t: gust(t, peak)))
    h, problems = hand_over(model, ["motor"])
    if problems:
        raise ValueError("; ".join(problems))
    if h.system.x_names != sol.transcription.system.x_names:
        raise ValueError("robird_hold: the gusted model's states are not the trim's")
    return h.system


def flights(sol, plant, beats: int, controllers: dict) -> dict:
    """The gusted flight from the trim's start under each of ``controllers`` ({label:
    phocp.Controller, or None for open loop}); a run that leaves its orbit far enough for
    the integrator to fail keeps what it flew."""
    x0 = _full_states(sol.transcription, sol.w)[0]
    run = dict(t_final=beats * PERIOD, dt=PERIOD / (2 * STEPS), x0=x0, inputs=stability.periodic_inputs(sol),
               rtol=1e-9, atol=1e-11, segment=PERIOD)
    out = {}
    for label, controller in controllers.items():
        try:
            out[label] = ph.simulate(plant, controller=controller, **run)
        except ph.SimulationError as exc:
            out[label] = exc.result
    return out


def voltage_bounds(sol) -> tuple[np.ndarray, np.ndarray]:
    """The held correction's range at each phase that keeps the voltage, the orbit's plus it,
    in the motor controller's range over the whole sample: ``(lower, upper)``, (STEPS, 1),
    from the orbit's voltage at ``BOUND_POINTS`` points a sample and both ends."""
    t = ca.SX.sym("t")
    v = ca.Function("v", [t], [stability.periodic_inputs(sol)["motor"][0](t)])
    h = PERIOD / STEPS
    lo, hi = robird_flight.VOLTAGE_RANGE
    lower, upper = np.zeros((STEPS, 1)), np.zeros((STEPS, 1))
    for k in range(STEPS):
        # the polynomials' ends are their limits from inside the sample: 1e-12 s in
        ts = np.linspace(k * h + 1e-12, (k + 1) * h - 1e-12, BOUND_POINTS + 1)
        vk = np.array(v.map(len(ts))(ts)).ravel()
        lower[k], upper[k] = lo - vk.min(), hi - vk.max()
    return lower, upper


def per_beat(res, lqr, advance: dict) -> np.ndarray:
    """The longitudinal deviation from the orbit in Bryson units at each beat's start."""
    names = lqr.linearisation.states
    w = np.array([1 / SCALES[n] if n in SCALES else 0.0 for n in names])
    starts = [k for k, t in enumerate(res.t) if abs(t / PERIOD - round(t / PERIOD)) < 1e-9]
    return np.array([np.linalg.norm(w * stability.deviation(lqr, res.t[k], res["x"][k], advance)) for k in starts])


def rate(dev: np.ndarray, first: int, last: int) -> float:
    """The mean factor per beat between beats ``first`` and ``last``."""
    return float((dev[last] / dev[first]) ** (1.0 / (last - first)))


def sub_multipliers(lqr, states) -> np.ndarray:
    """The closed loop's multipliers on ``states`` alone (a subsystem the rest does not drive)."""
    lin = lqr.linearisation
    idx = [lin.states.index(s) for s in states]
    M = np.eye(len(idx))
    for A, B, K in zip(lin.A, lin.B, lqr.K):
        M = (A - B @ K)[np.ix_(idx, idx)] @ M
    return np.linalg.eigvals(M)


def headline(m: dict) -> str:
    return (f"trimmed Robird, open loop multiplier {m['open_loop_spectral_radius']:.3f} a beat "
            f"({m['open_loop_unstable_mode']}); "
            f"the periodic LQR on the voltage brings the longitudinal modes to {m['closed_loop_longitudinal_radius']:.3f}; "
            f"after a {GUST['peak_m_s']:g} m/s vertical gust the deviation grows x{m['open_loop_growth_per_beat']:.2f} a beat open loop, "
            f"shrinks x{m['closed_loop_decay_per_beat']:.2f} under the LQR, peak {m['voltage_peak_V']:.1f} V, "
            f"x{m['mpc_decay_per_beat']:.2f} under MPC held to 0-40 V ({m['mpc_voltage_least_V']:.1f}-"
            f"{m['mpc_voltage_peak_V']:.1f} V, {1e3 * m['wall_time_mpc_step_median_s']:.1f} ms a step)")


def main(argv=None) -> dict:
    args = report.parse_args("robird_hold", argv, __doc__)
    viz.use_backend(not args.no_show)
    beats = QUICK_BEATS if args.quick else BEATS
    with report.Timer() as timer:
        sol, steps = robird_flight.trim(robird_flight.build(), robird_flight.QUICK_CHAIN if args.quick
                                        else robird_flight.CHAIN)
        with report.Timer() as t_floquet:
            fl = stability.floquet(sol, periodic_tol=PERIODIC_TOL)
        x0 = _full_states(sol.transcription, sol.w)[0]
        longitudinal = list(SCALES)
        Q = np.diag([1 / SCALES[n] ** 2 for n in longitudinal])
        with report.Timer() as t_lqr:
            lqr = stability.periodic_lqr(sol.transcription.system, PERIOD, STEPS, ["motor"], Q,
                                         1 / VOLTAGE_SCALE ** 2, states=longitudinal, x0=x0,
                                         inputs=stability.periodic_inputs(sol))
        orbit = lqr.linearisation.orbit
        names = sol.transcription.system.x_names
        advance = {"theta:motor": 2 * np.pi * robird.MOTOR["gear"],
                   "pos:body[0]": float(orbit[-1][names.index("pos:body[0]")] - orbit[0][names.index("pos:body[0]")])}
        bounds = voltage_bounds(sol)
        mpc, mpc_strong = (stability.linear_mpc(lqr, MPC_WINDOW, *bounds, advance=advance,
                                                name="MPC") for _ in range(2))
        with report.Timer() as t_fly:
            runs = flights(sol, gusty_system(sol), beats, {
                "open loop": None,
                "periodic LQR": stability.controller(lqr, advance),
                "MPC": mpc.controller,
            })
            runs.update({f"{k}, {STRONG_GUST_M_S:g} m/s": r for k, r in flights(
                sol, gusty_system(sol, STRONG_GUST_M_S), beats,
                {"periodic LQR": stability.controller(lqr, advance), "MPC": mpc_strong.controller}).items()})
    dev = {k: per_beat(r, lqr, advance) for k, r in runs.items()}
    held, free = runs["periodic LQR"], runs["open loop"]
    after = GUST["start_beat"] + GUST["beats"] + 1     # a beat after the gust has passed
    lon_cl = sub_multipliers(lqr, longitudinal)
    lon_ol = np.linalg.eigvals(_sub_monodromy(lqr, longitudinal))
    grow_to = min(after + 6, len(dev["open loop"]) - 1)
    decay_to = min(after + 12, len(dev["periodic LQR"]) - 1)
    voltage = held["motor/motor/voltage"]
    v_mpc = runs["MPC"]["motor/motor/voltage"]
    lo, hi = robird_flight.VOLTAGE_RANGE
    strong = {k: runs[f"{k}, {STRONG_GUST_M_S:g} m/s"] for k in ("periodic LQR", "MPC")}
    metrics = {
        "ipopt_status": sol.stats.status, "objective": float(sol.objective),
        "open_loop_multipliers": _pairs(fl.multipliers),
        "open_loop_spectral_radius": float(np.abs([m.multiplier for m in fl.modes]).max()),
        "open_loop_unstable_mode": fl.modes[0].name,
        "open_loop_unstable_modes": [[m.name, abs(m.multiplier)] for m in fl.modes
                                     if not m.stable and m.multiplier.imag >= 0],
        "floquet_mismatch": fl.mismatch,
        "open_loop_longitudinal_multipliers": _pairs(lon_ol),
        "closed_loop_multipliers": _pairs(lqr.multipliers),
        "closed_loop_longitudinal_multipliers": _pairs(lon_cl),
        "closed_loop_longitudinal_radius": float(np.abs(lon_cl).max()),
        "lateral_multipliers_unchanged_max": float(np.abs(np.sort_complex(sub_multipliers(lqr, LATERAL))
                                                          - np.sort_complex(np.linalg.eigvals(
                                                              _sub_monodromy(lqr, LATERAL)))).max()),
        "deviation_per_beat": {k: [float(v) for v in d] for k, d in dev.items()},
        "open_loop_beats_flown": float(free.t[-1] / PERIOD),
        "open_loop_growth_per_beat": rate(dev["open loop"], after, grow_to),
        "open_loop_growth_beats": [after, grow_to],
        "closed_loop_decay_per_beat": rate(dev["periodic LQR"], after, decay_to),
        "closed_loop_decay_beats": [after, decay_to],
        "voltage_peak_V": float(voltage.max()), "voltage_least_V": float(voltage.min()),
        "voltage_within_range": bool(voltage.min() >= robird_flight.VOLTAGE_RANGE[0]
                                     and voltage.max() <= robird_flight.VOLTAGE_RANGE[1]),
        "mpc_decay_per_beat": rate(dev["MPC"], after, decay_to),
        "mpc_deviation_peak": float(dev["MPC"].max()), "mpc_deviation_final": float(dev["MPC"][-1]),
        "mpc_voltage_peak_V": float(v_mpc.max()), "mpc_voltage_least_V": float(v_mpc.min()),
        "mpc_voltage_within_range": bool(lo - VOLTAGE_TOL <= v_mpc.min() and v_mpc.max() <= hi + VOLTAGE_TOL),
        "strong_gust_m_s": STRONG_GUST_M_S,
        "strong_lqr_voltage_least_V": float(strong["periodic LQR"]["motor/motor/voltage"].min()),
        "strong_lqr_voltage_peak_V": float(strong["periodic LQR"]["motor/motor/voltage"].max()),
        "strong_mpc_voltage_least_V": float(strong["MPC"]["motor/motor/voltage"].min()),
        "strong_mpc_voltage_peak_V": float(strong["MPC"]["motor/motor/voltage"].max()),
        "strong_lqr_leaves_range_beat": _first_out(strong["periodic LQR"]),
        "strong_lqr_deviation_final": float(dev[f"periodic LQR, {STRONG_GUST_M_S:g} m/s"][-1]),
        "strong_mpc_deviation_final": float(dev[f"MPC, {STRONG_GUST_M_S:g} m/s"][-1]),
        "strong_lqr_deviation_least_after_gust": float(dev[f"periodic LQR, {STRONG_GUST_M_S:g} m/s"][after:].min()),
        "strong_mpc_deviation_least_after_gust": float(dev[f"MPC, {STRONG_GUST_M_S:g} m/s"][after:].min()),
        "mpc_window_samples": MPC_WINDOW, "mpc_qp_failures": int(np.sum(~np.array(mpc.qp_success))),
        "mpc_steps": len(mpc.qp_success), "strong_mpc_qp_failures": int(np.sum(~np.array(mpc_strong.qp_success))),
        "wall_time_mpc_step_median_s": float(np.median(mpc.step_time_s)),
        "feedback_peak_V": float(np.abs(held["control/u:motor"]).max()),
        "deviation_peak": float(dev["periodic LQR"].max()),
        "deviation_final": float(dev["periodic LQR"][-1]),
        "wall_time_floquet_s": t_floquet.s, "wall_time_lqr_s": t_lqr.s, "wall_time_flights_s": t_fly.s, "trim": steps, "wall_time_s": timer.s,
    }
    metrics["growth_over_multiplier"] = metrics["open_loop_growth_per_beat"] / float(np.abs(lon_ol).max())
    metrics["decay_over_radius"] = metrics["closed_loop_decay_per_beat"] / metrics["closed_loop_longitudinal_radius"]
    print(fl.summary())
    report.write_summary(args, metrics,
                         {"trim": "robird_flight.trim (same chain, same optimum)", "gust": GUST,
                          "gust_shape": "vertical 1 - cos over the beats, Air.wind", "steps_per_beat": STEPS,
                          "bryson_scales": SCALES, "voltage_scale_V": VOLTAGE_SCALE},
                         {"controller": "phocp.stability.controller (sampled periodic LQR, zero-order hold)",
                          "fed_back": longitudinal, "simulate": "rtol 1e-9", "beats": beats})
    _figures(args, {"open loop, longitudinal": lon_ol, "open loop, lateral (the LQR leaves them)":
                    np.linalg.eigvals(_sub_monodromy(lqr, LATERAL)), "periodic LQR, longitudinal": lon_cl}, runs, dev)
    report.save_motion(args, held)
    return report.finish(metrics)


def _first_out(res) -> float | None:
    """The time (in beats) a run's voltage first leaves the motor controller's range; None if never."""
    v, (lo, hi) = res["motor/motor/voltage"], robird_flight.VOLTAGE_RANGE
    out = np.flatnonzero((v < lo - VOLTAGE_TOL) | (v > hi + VOLTAGE_TOL))
    return float(res.t[out[0]] / PERIOD) if len(out) else None


def _sub_monodromy(lqr, states) -> np.ndarray:
    lin = lqr.linearisation
    idx = [lin.states.index(s) for s in states]
    M = np.eye(len(idx))
    for A in lin.A:
        M = A[np.ix_(idx, idx)] @ M
    return M


def _pairs(mu) -> list:
    return [[float(np.real(m)), float(np.imag(m))] for m in sorted(mu, key=lambda m: -abs(m))]


def _figures(args, mu: dict, runs: dict, dev: dict) -> None:
    viz.save(_circle_figure(mu), args.out / "multipliers.png")
    runs = dict(runs)
    strong = {k: runs.pop(f"{k}, {STRONG_GUST_M_S:g} m/s") for k in ("periodic LQR", "MPC")}
    starts = {k: np.flatnonzero(np.abs(r.t / PERIOD - np.round(r.t / PERIOD)) < 1e-9) for k, r in runs.items()}
    panels = []
    for label, f in (("pitch - trim's [deg]", lambda r: np.degrees(r.rpy("body")[:, 1])),
                     ("height - trim's [mm]", lambda r: 1e3 * r.position("body")[:, 2]),
                     ("speed - trim's [m/s]", lambda r: np.linalg.norm(r.twist("body")[:, 3:], axis=1))):
        panels.append((label, {k: (r.t[starts[k]] / PERIOD, f(r)[starts[k]] - f(r)[0]) for k, r in runs.items()}))
    panels.append(("voltage correction [V]", {k: (runs[k].t / PERIOD, runs[k]["control/u:motor"])
                                              for k in ("periodic LQR", "MPC")}))
    panels.append((f"voltage [V], {STRONG_GUST_M_S:g} m/s gust", {k: (r.t / PERIOD, r["motor/motor/voltage"])
                                                                for k, r in strong.items()}))
    fig = viz.overlay(panels, f"Robird after a {GUST['peak_m_s']:g} m/s vertical gust in beat 2, at each beat's "
                      "start\n(open loop leaves the axes: it dives; MPC on the LQR but for its 0-40 V)",
                      xlabel="wingbeats")
    for ax, (_, series) in zip(fig.axes, panels[:3]):
        y = series["periodic LQR"][1]
        ax.set_ylim(-1.5 * np.abs(y).max(), 1.5 * np.abs(y).max())
    viz.save(fig, args.out / "recovery.png")
    viz.save(_deviation_figure(dev), args.out / "deviation.png")


def _circle_figure(mu: dict):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 5.5))
    viz.multipliers(ax, {label: (values, {"marker": m}) for (label, values), m in zip(mu.items(), "osx")},
                    "Robird's trimmed wingbeat: Floquet multipliers per beat")
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    return fig


def _deviation_figure(dev):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for k, d in dev.items():
        ax.semilogy(np.arange(len(d))[1:], d[1:], "o-" if "m/s" not in k else "--", ms=3, label=k)
    ax.set_xlabel("beat")
    ax.set_ylabel("longitudinal deviation (Bryson units)")
    ax.set_title("Deviation from the orbit at each beat's start", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


if __name__ == "__main__":
    main()
