"""Joint types: a universal joint against two one-DOF joints with a massless link between them (thesis A.2.2).

Objective: the thesis builds one flapping bird whose right wing hangs on a multi-DOF
(universal) joint and whose left wing hangs on two simple joints, to show that both give
the same two-DOF motion and that the multi-DOF joint takes fewer blocks. Show that the two
give the same motion and the same joint efforts to round-off, and compare what each costs
(assembly time, simulation time, states).

Setup: the bird of the thesis's test file ("Robird_1dof_vs_3dof"), with the Robird's
numbers (table 5.7, SI): body a cylinder along x, 0.730 kg, radius 0.15 m, length 0.70 m;
wings thin plates, 0.018 kg, span 1.00 m along y, chord 0.20 m, centred at y = +-0.65 m.
Right wing: ``Universal((0, -0.15, 0), axes=("x", "z"))``. Left wing: a revolute joint about
the body's x axis through (0, 0.15, 0) carrying a massless link (``inertia.massless()``,
its frame at the joint point), then a revolute joint about the link's z axis carrying the
wing: ``exp(S_x qx) exp(S_z' qz) H(0)``, the same product of exponentials. Both wings flap
and sweep on the figure eight of problem ``sweep_infinite`` (flap ``0.5 sin(2 pi 2 t)`` rad,
sweep ``0.25 sin(2 pi 4 t)`` rad, chosen; mirrored on the right). Gravity compensated per
body. Runs of 10 s, rtol 1e-12, atol 1e-14:

1. ``mixed``: the thesis's model, one wing of each kind, the body held (test bed fixed, as
   the thesis's test file): the left wing's pose, twist, joint wrench and efforts are the
   mirror images of the right wing's (``mixed_*`` metrics).
2. ``universal`` and ``chain``: both wings of one kind, the body flying free (all six DOFs,
   starting with the twist that makes the total momentum zero, so it does not drift off),
   so the body's motion depends on the joints' dynamics: the two models' body and wing
   poses agree (``free_pose_max_diff``), and their costs are compared (``cost``).

Notes: the thesis's multi-DOF joint used a constant twist matrix (see problem
``sweep_infinite``), so in 20-sim the two wings did not move alike when both DOFs moved at
once; phocp's product-of-exponentials joint and the chain are the same mechanism. Timings
are the median of five runs on this machine; the massless link costs a link in both
passes and a drive, neither a state (the drives' work is one state) nor an algebraic
unknown, since both joints are prescribed.
"""
from __future__ import annotations

import time

import numpy as np

import phocp as ph
from phocp import inertia, lie, profiles
from phocp.outputs import report, viz

THESIS = "A.2.2, fig A.11"
G0 = 9.80665
BODY_MASS, BODY_RADIUS, BODY_LENGTH = 0.730, 0.15, 0.70
WING_MASS, WING_SPAN, WING_CHORD = 0.018, 1.00, 0.20
FLAP = (0.5, 2.0)     # amplitude rad, frequency Hz
SWEEP = (0.25, 4.0)
T_FINAL, T_QUICK, DT = 10.0, 1.0, 0.005
RTOL, ATOL = 1e-12, 1e-14
REPEAT = 5
MIRROR = np.diag([1.0, -1.0, 1.0, 1.0])
SIDES = (("L", 1.0), ("R", -1.0))


def _wing_inertia():
    return inertia.plate(WING_MASS, span=WING_SPAN, chord=WING_CHORD, span_axis="y")


def _rates(s: float):
    return [profiles.sine(s * a, f, quantity="angle") for a, f in (FLAP, SWEEP)]


def add_universal(m: ph.Model, side: str, s: float) -> None:
    r = (0.0, s * BODY_RADIUS, 0.0)
    m.child(f"wing_{side}", parent="body", joint=ph.Universal(r, axes=("x", "z")),
            inertia=_wing_inertia(), pose=ph.pose((0, s * (BODY_RADIUS + WING_SPAN / 2), 0)),
            drive=ph.Velocity(_rates(s)))


def add_chain(m: ph.Model, side: str, s: float) -> None:
    r = (0.0, s * BODY_RADIUS, 0.0)
    flap, sweep = _rates(s)
    m.child(f"link_{side}", parent="body", joint=ph.Revolute(axis=(1, 0, 0), point=r),
            inertia=inertia.massless(), pose=ph.pose(r), drive=ph.Velocity(flap))
    m.child(f"wing_{side}", parent=f"link_{side}", joint=ph.Revolute(axis=(0, 0, 1), point=(0, 0, 0)),
            inertia=_wing_inertia(), pose=ph.pose((0, s * WING_SPAN / 2, 0)), drive=ph.Velocity(sweep))


def zero_momentum_twist() -> np.ndarray:
    """The body's start twist that makes the total momentum zero with the wings at their
    start rates (so the free body does not drift away): ``(G_b + sum A.T G A) T_b =
    -sum A.T G A S qdot(0)``, ``A = Ad(H_p_c(0)^-1)``."""
    M = inertia.cylinder(BODY_MASS, BODY_RADIUS, BODY_LENGTH, axis="x").copy()
    b = np.zeros(6)
    for side, s in SIDES:
        r = np.array([0.0, s * BODY_RADIUS, 0.0])
        S = np.stack([np.concatenate([e, np.cross(r, e)]) for e in np.eye(3)[[0, 2]]], axis=1)
        qd0 = np.array([s * a * 2 * np.pi * f for a, f in (FLAP, SWEEP)])
        A = lie.Ad(lie.H_inv(ph.pose((0, s * (BODY_RADIUS + WING_SPAN / 2), 0))))
        M += A.T @ _wing_inertia() @ A
        b += A.T @ _wing_inertia() @ A @ S @ qd0
    return -np.linalg.solve(M, b)


def build(kind: str = "mixed") -> ph.Model:
    """``"mixed"``: left wing on a chain, right on a universal joint, body held (the
    thesis's model); ``"universal"`` / ``"chain"``: both wings alike, body free."""
    kinds = {"mixed": (add_chain, add_universal), "universal": (add_universal,) * 2,
             "chain": (add_chain,) * 2}
    if kind not in kinds:
        raise ValueError(f"kind must be one of {sorted(kinds)}, got {kind!r}")
    m = ph.Model(f"joint_types_{kind}", gravity=G0)
    m.parent("body", inertia=inertia.cylinder(BODY_MASS, BODY_RADIUS, BODY_LENGTH, axis="x"),
             twist=None if kind == "mixed" else zero_momentum_twist())
    for add, (side, s) in zip(kinds[kind], SIDES):
        add(m, side, s)
    m.testbed(free=() if kind == "mixed" else ph.TESTBED_DOFS)
    m.compensate_gravity()
    return m


def wing_efforts(res: ph.Result, side: str) -> np.ndarray:
    """(N, 2) the (flap, sweep) efforts of a wing, whichever joints carry it."""
    if f"link_{side}" in res.joints:
        return np.stack([res.effort(f"link_{side}"), res.effort(f"wing_{side}")], axis=1)
    return res.effort(f"wing_{side}")


def mirror_differences(res: ph.Result) -> dict:
    """How far the left wing is from the mirror image of the right (poses, twists and joint
    wrenches in the wing frames, efforts); the mirror of a twist or wrench in a mirrored
    frame is ``(-M w, M v)``, M = diag(1, -1, 1)."""
    M3 = np.diag([1.0, -1.0, 1.0])
    mir = np.block([[-M3, np.zeros((3, 3))], [np.zeros((3, 3)), M3]])
    HL, HR = res.pose("wing_L"), res.pose("wing_R")
    return {
        "pose_max_diff": float(np.max(np.abs(MIRROR @ HL @ MIRROR - HR))),
        "twist_max_diff": float(np.max(np.abs(res.twist("wing_L") @ mir.T - res.twist("wing_R")))),
        "wrench_max_diff": float(np.max(np.abs(res["wrench/wing_L"] @ mir.T - res["wrench/wing_R"]))),
        "effort_max_diff": float(np.max(np.abs(wing_efforts(res, "L") + wing_efforts(res, "R")))),
        "effort_max_abs": float(np.max(np.abs(wing_efforts(res, "R")))),
    }


def cost(kind: str, t_final: float, repeat: int = REPEAT) -> tuple[dict, ph.Result]:
    """Assembly and simulation wall times (median of ``repeat``) and the model's sizes."""
    ta, ts = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        sys = ph.assemble(build(kind))
        ta.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        res = ph.simulate(sys, t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
        ts.append(time.perf_counter() - t0)
    return {"assemble_s": float(np.median(ta)), "simulate_s": float(np.median(ts)),
            "bodies": len(sys.model.bodies), "links": len(sys.links), "joints": len(sys.joints),
            "states": len(sys.x_names), "algebraic_unknowns": len(sys.z_names),
            "outputs": int(sys.outputs.size1_out(0)),
            "energy_balance_max_rel": float(np.max(np.abs(res.energy_balance()))
                                            / np.max(res.kinetic()))}, res


def headline(m: dict) -> str:
    u, c = m["cost"]["universal"], m["cost"]["chain"]
    return (f"universal joint vs two revolutes and a massless link: mirror difference "
            f"{max(m['mixed_pose_max_diff'], m['mixed_effort_max_diff']):.0e} (poses, efforts; body held), "
            f"free-flight pose difference {m['free_pose_max_diff']:.0e}; the chain costs "
            f"{c['links']} links and {c['states']} states against {u['links']} and {u['states']}")


def main(argv=None) -> dict:
    args = report.parse_args("joint_types", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    with report.Timer() as timer:
        mixed = ph.simulate(build("mixed"), t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
        costs, runs = {}, {}
        for kind in ("universal", "chain"):
            costs[kind], runs[kind] = cost(kind, t_final, 1 if args.quick else REPEAT)
    a, b = runs["universal"], runs["chain"]
    free_diff = max(float(np.max(np.abs(a.pose(n) - b.pose(n)))) for n in ("body", "wing_L", "wing_R"))
    md = mirror_differences(mixed)
    metrics = {
        "energy_balance_max_rel": max(float(np.max(np.abs(mixed.energy_balance())) / np.max(mixed.kinetic())),
                                      costs["universal"]["energy_balance_max_rel"],
                                      costs["chain"]["energy_balance_max_rel"]),
        **{f"mixed_{k}": v for k, v in md.items()},
        "free_pose_max_diff": free_diff,
        "free_twist_max_diff": max(float(np.max(np.abs(a.twist(n) - b.twist(n))))
                                   for n in ("body", "wing_L", "wing_R")),
        "free_body_displacement_max_m": float(np.max(np.linalg.norm(a.position("body"), axis=1))),
        "cost": costs,
        "wall_time_s": timer.s,
    }
    report.write_summary(args, metrics, {
        "body": f"cylinder {BODY_MASS} kg r {BODY_RADIUS} m L {BODY_LENGTH} m (x), table 5.7",
        "wings": f"plates {WING_MASS} kg span {WING_SPAN} m chord {WING_CHORD} m, "
                 f"joints at y = +-{BODY_RADIUS}",
        "flap": f"{FLAP[0]} sin(2 pi {FLAP[1]} t) rad", "sweep": f"{SWEEP[0]} sin(2 pi {SWEEP[1]} t) rad",
        "mixed": "left: revolute x + massless link + revolute z; right: Universal(x, z); body held",
        "free": "both wings universal / both chains; body free, gravity compensated per body",
        "g": G0}, {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL, "repeat": REPEAT,
                   "method": mixed.meta["method"]})
    report.save_motion(args, mixed)
    t = mixed.t
    eL, eR = wing_efforts(mixed, "L"), wing_efforts(mixed, "R")
    viz.save(viz.time_plots(t, [
        ("flap effort [N m]", {"left (chain)": eL[:, 0], "right (universal), negated": -eR[:, 0]}),
        ("sweep effort [N m]", {"left (chain)": eL[:, 1], "right (universal), negated": -eR[:, 1]}),
        ("|mirror difference|", {"pose": np.max(np.abs(
            np.einsum("ij,njk,kl->nil", MIRROR, mixed.pose("wing_L"), MIRROR) - mixed.pose("wing_R")),
            axis=(1, 2))}),
    ], "Joint types: chain (left) and universal joint (right), body held"), args.out / "mixed.png")
    viz.save(viz.time_plots(a.t, [
        ("body x [m]", {"universal": a.position("body")[:, 0], "chain": b.position("body")[:, 0]}),
        ("body z [m]", {"universal": a.position("body")[:, 2], "chain": b.position("body")[:, 2]}),
        ("|pose difference|", {"body": np.max(np.abs(a.pose("body") - b.pose("body")), axis=(1, 2))}),
    ], "Joint types: body flying free, both wings universal vs both chains"), args.out / "free.png")
    print(f"mixed model: mirror pose difference {md['pose_max_diff']:.1e}, "
          f"efforts {md['effort_max_diff']:.1e} N m")
    print(f"free body: universal vs chain pose difference {free_diff:.1e}")
    for kind, c in costs.items():
        print(f"{kind:>9}: assemble {c['assemble_s'] * 1e3:.1f} ms, simulate {c['simulate_s'] * 1e3:.1f} ms, "
              f"{c['links']} links, {c['states']} states, {c['algebraic_unknowns']} unknowns")
    viz.show()
    return metrics


if __name__ == "__main__":
    main()
