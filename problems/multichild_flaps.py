"""Multichild flaps: a wing that is a child of the body and the parent of two flaps (thesis A.2.1, fig A.10).

Objective: the thesis's branched tree: a parent (the body) with two children (the wings),
each of which is in turn the parent of two children (an inner and an outer flap), the two
flaps of a wing moving in antiphase (fig. A.10b, c: flaps 1 up, flaps 2 down). Show that a
child that is also a parent works: (1) the wing's joint wrench is its own inertial wrench
plus the flaps' reactions carried over their joints, to round-off (``tree_identity_max_rel``);
(2) what the flaps' motion does to the wing: the change of their reaction wrenches on it
from a run with the flaps held (same masses). In antiphase their vertical forces and their
hinge moments cancel (``flaps_net_over_single_force``), and what is left is a couple about
the wing's chord (x) axis, the two opposite forces 0.2 m apart (``flaps_couple_x_max_Nm``):
the shoulder feels it (``shoulder_effort_change_from_flaps_max_Nm``); (3) power and energy
balances close.

Setup (the thesis gives no numbers for this model; those of base_flapping, the README
example, plus chosen flaps):
- body: cylinder along x, 0.73 kg, radius 0.15 m, length 0.70 m, frame at its centre;
- wings: plates 0.01 kg, span 0.5 m (y), chord 0.2 m, hinged about x at the body surface
  (0, +-0.15, 0), centred 0.40 m out; flap angle ``0.5 cos(2 pi 2 t)`` rad about the hinge
  (the wing starts at the bottom of the stroke, at rest), positive down on both sides;
- flaps (chosen): plates 0.002 kg, span 0.2 m, chord 0.08 m, on the wing's trailing edge
  (hinge along the wing's y at x = -0.10 m), flap 1 centred 0.10 m inboard and flap 2
  0.10 m outboard of the wing's centre; flap 1 angle ``+0.3 sin(2 pi 4 t)`` rad, flap 2
  ``-0.3 sin(2 pi 4 t)`` rad (antiphase), positive trailing edge up;
- the parent flies free; gravity compensated on every body (thesis A.2.3); 10 s,
  rtol 1e-10, atol 1e-14.

Notes: phocp records ``wrench/NAME``, the wrench the joint supplies to body NAME in NAME's
frame (the thesis's ``W_joint`` of (4.3)); the flap's reaction on the wing is
``-Ad(H_w_f^-1)^T W_flap`` in the wing's frame. The flaps start with a non-zero rate, so the
robot starts with a small momentum and drifts slowly; nothing here depends on that.
"""
from __future__ import annotations

import numpy as np

import phocp as ph
from phocp import inertia, lie, profiles
from phocp.outputs import report, viz

THESIS = "A.2.1, fig A.10"
G0 = 9.80665
BODY = dict(mass=0.73, radius=0.15, length=0.70)
WING = dict(mass=0.01, span=0.5, chord=0.2)
FLAP = dict(mass=0.002, span=0.2, chord=0.08)
WING_AMP, WING_FREQ = 0.5, 2.0
FLAP_AMP, FLAP_FREQ = 0.3, 4.0
FLAP_OFFSETS = {"1": -0.10, "2": 0.10}  # along the wing's span, outward positive
T_FINAL, T_QUICK, DT = 10.0, 1.0, 0.0025
RTOL, ATOL = 1e-10, 1e-14
SIDES = (("L", 1.0), ("R", -1.0))


def build(flaps_move: bool = True) -> ph.Model:
    """The tree body - wings - flaps; ``flaps_move=False`` holds the flaps (same masses)."""
    m = ph.Model("multichild_flaps", gravity=G0)
    m.parent("body", inertia=inertia.cylinder(BODY["mass"], BODY["radius"], BODY["length"], axis="x"))
    for side, s in SIDES:
        r = BODY["radius"]
        c0 = r + WING["span"] / 2
        # the pose at angle 0 (level); the profile starts the wing at WING_AMP
        m.child(f"wing_{side}", parent="body", joint=ph.Revolute(axis=(-s, 0, 0), point=(0, s * r, 0)),
                inertia=inertia.plate(WING["mass"], WING["span"], WING["chord"], "y"), pose=ph.pose((0, s * c0, 0)),
                drive=ph.Velocity(profiles.cosine(WING_AMP, WING_FREQ, quantity="angle")))
        for k, dy in FLAP_OFFSETS.items():
            sign = 1.0 if k == "1" else -1.0
            hinge = (-WING["chord"] / 2, s * dy, 0.0)
            # trailing edge up for a positive angle: rotation about +y on both sides
            drive = ph.Velocity(profiles.sine(sign * FLAP_AMP, FLAP_FREQ, quantity="angle")) \
                if flaps_move else None
            m.child(f"flap{k}_{side}", parent=f"wing_{side}",
                    joint=ph.Revolute(axis=(0, 1.0, 0), point=hinge) if flaps_move else ph.Fixed(),
                    inertia=inertia.plate(FLAP["mass"], FLAP["span"], FLAP["chord"], "y"),
                    pose=ph.pose((-WING["chord"] / 2 - FLAP["chord"] / 2, s * dy, 0)), drive=drive)
    m.compensate_gravity()
    return m


def relative(res: ph.Result, parent: str, child: str) -> np.ndarray:
    """(N, 4, 4) ``H_p_c``: the child's pose in the parent's frame."""
    return np.einsum("nij,njk->nik", np.linalg.inv(res.pose(parent)), res.pose(child))


def reaction_on_parent(res: ph.Result, parent: str, child: str) -> np.ndarray:
    """(N, 6) the child's reaction wrench on its parent, in the parent's frame:
    ``-Ad(H_p_c^-1)^T W_child`` (moment about the parent's origin)."""
    H = relative(res, parent, child)
    W = res["wrench/" + child]
    return -np.array([lie.Ad(lie.H_inv(h)).T @ w for h, w in zip(H, W)])


def tree_identity(res: ph.Result, model: ph.Model, wing: str) -> float:
    """max |W_wing - (G Tdot - ad(T)^T G T) + sum of the flaps' reactions| / max |W_wing|:
    the wing's joint wrench is its own inertial wrench plus what its children take (4.3);
    gravity is compensated, so the wing's own wrench is inertial only."""
    G = model.body(wing).inertia
    T, Td, W = res.twist(wing), res["twist_rate/" + wing], res["wrench/" + wing]
    own = np.array([G @ a - lie.ad(b).T @ (G @ b) for a, b in zip(Td, T)])
    kids = [b.name for b in model.bodies if b.parent == wing]
    err = W - own + sum(reaction_on_parent(res, wing, c) for c in kids)
    return float(np.max(np.abs(err)) / np.max(np.abs(W)))


def flap_motion_reactions(res: ph.Result, held: ph.Result, side: str = "L"):
    """(N, 6) each flap's reaction on its wing (wing frame) minus the same with the flaps
    held: what the flaps' own motion adds, for flap 1 and flap 2."""
    w = f"wing_{side}"
    return tuple(reaction_on_parent(res, w, f"flap{k}_{side}") - reaction_on_parent(held, w, f"flap{k}_{side}")
                 for k in ("1", "2"))


def run(t_final: float) -> tuple[dict, ph.Result, ph.Result]:
    model = build()
    res = ph.simulate(model, t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    held = ph.simulate(build(flaps_move=False), t_final=t_final, dt=DT, rtol=RTOL, atol=ATOL)
    d1, d2 = flap_motion_reactions(res, held)
    tau = res.effort("wing_L")
    metrics = {
        "energy_balance_max_rel": float(np.max(np.abs(res.energy_balance())) / np.max(res.kinetic())),
        "power_balance_max_abs": float(np.max(res.power_balance())),
        "tree_identity_max_rel": max(tree_identity(res, model, w) for w in ("wing_L", "wing_R")),
        "flap_force_z_max_N": float(np.max(np.abs(d1[:, 5]))),
        "flaps_net_force_z_max_N": float(np.max(np.abs(d1[:, 5] + d2[:, 5]))),
        "flaps_net_over_single_force": float(np.max(np.abs(d1[:, 5] + d2[:, 5])) / np.max(np.abs(d1[:, 5]))),
        "flap_hinge_moment_y_max_Nm": float(np.max(np.abs(d1[:, 1]))),
        "flaps_net_hinge_moment_y_max_Nm": float(np.max(np.abs(d1[:, 1] + d2[:, 1]))),
        "flaps_couple_x_max_Nm": float(np.max(np.abs(d1[:, 0] + d2[:, 0]))),
        "shoulder_effort_max_Nm": float(np.max(np.abs(tau))),
        "shoulder_effort_flaps_held_max_Nm": float(np.max(np.abs(held.effort("wing_L")))),
        "shoulder_effort_change_from_flaps_max_Nm": float(np.max(np.abs(tau - held.effort("wing_L")))),
        "sides_max_diff": float(np.max(np.abs(np.diag([1, -1, 1, 1]) @ res.pose("wing_L")
                                              @ np.diag([1, -1, 1, 1]) - res.pose("wing_R")))),
        "wall_time_s": res.meta["wall_time_s"],
    }
    return metrics, res, held


def headline(m: dict) -> str:
    return (f"wings as children and parents: joint wrench = own inertia + flaps' reactions to "
            f"{m['tree_identity_max_rel']:.0e}; antiphase flaps cancel their vertical pull on the wing "
            f"to {m['flaps_net_over_single_force']:.1%} of one flap's, leaving a "
            f"{m['flaps_couple_x_max_Nm'] * 1e3:.1f} mN m couple; energy balance "
            f"{m['energy_balance_max_rel']:.0e}")


def main(argv=None) -> dict:
    args = report.parse_args("multichild_flaps", argv, __doc__)
    viz.use_backend(not args.no_show)
    t_final = T_QUICK if args.quick else T_FINAL
    with report.Timer() as timer:
        metrics, res, held = run(t_final)
    metrics["wall_time_s"] = timer.s
    report.write_summary(args, metrics, {
        "body": f"cylinder {BODY['mass']} kg r {BODY['radius']} L {BODY['length']} (x) (base_flapping's; thesis gives none)",
        "wings": f"plates {WING['mass']} kg span {WING['span']} chord {WING['chord']}, hinge at y = +-{BODY['radius']}",
        "wing_angle": f"{WING_AMP} cos(2 pi {WING_FREQ} t) rad",
        "flaps": f"plates {FLAP['mass']} kg span {FLAP['span']} chord {FLAP['chord']} on the trailing edge, "
                 f"centred {FLAP_OFFSETS} m along the wing from its centre (chosen)",
        "flap_angles": f"flap1 +{FLAP_AMP} sin(2 pi {FLAP_FREQ} t), flap2 -{FLAP_AMP} sin(2 pi {FLAP_FREQ} t) rad",
        "testbed": "free, gravity compensated per body", "g": G0},
        {"t_final": t_final, "dt": DT, "rtol": RTOL, "atol": ATOL, "method": res.meta["method"]})
    report.save_motion(args, res)
    t = res.t
    R1, R2 = flap_motion_reactions(res, held)
    n = min(len(t), int(round(1.0 / DT)) + 1)
    viz.save(viz.time_plots(t[:n], [
        ("joint angles [rad]", {"wing_L": res.q("wing_L")[:n], "flap1_L": res.q("flap1_L")[:n],
                                "flap2_L": res.q("flap2_L")[:n]}),
        ("flap force z on wing, motion part [N]", {"flap1": R1[:n, 5], "flap2": R2[:n, 5], "sum": R1[:n, 5] + R2[:n, 5]}),
        ("flap moment y on wing, motion part [N m]", {"flap1": R1[:n, 1], "flap2": R2[:n, 1], "sum": R1[:n, 1] + R2[:n, 1]}),
        ("flap moment x on wing, motion part [N m]", {"flap1": R1[:n, 0], "flap2": R2[:n, 0], "sum": R1[:n, 0] + R2[:n, 0]}),
        ("shoulder effort [N m]", {"flaps moving": res.effort("wing_L")[:n],
                                   "flaps held": held.effort("wing_L")[:n]}),
    ], "Multichild flaps: what the flaps do to their parent wing (first second)"), args.out / "reactions.png")
    viz.save(viz.time_plots(t, [
        ("power balance [W]", {"max over joints": res.power_balance()}),
        ("energy balance [J]", {"E - E0 - work": res.energy_balance()}),
        ("body z [m]", {"z": res.position("body")[:, 2]}),
    ], "Multichild flaps: power and energy balance"), args.out / "balance.png")
    return report.finish(metrics)


if __name__ == "__main__":
    main()
