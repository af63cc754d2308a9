"""Model -> System: the parent (4.1), children (4.3) and joints (4.5-4.12) as one implicit DAE.

The tree is first resolved into *links*: the user's bodies plus, when the test bed holds
some of the parent's DOFs, a chain of massless stand links from the world to the parent
(one per free DOF: carriage x, y, z, then gimbal z, y, x). A parent that flies free is the
root link itself, with its body twist as state.

Two passes over the links give every residual (DESIGN_NOTES, "the two passes"):

1. forward, parents first: pose ``H_p_c = exp(S q) H_p_c(0)``, twist
   ``T_c = A (T_p + S qdot)`` and twist rate
   ``Tdot_c = ad(T_c) S_c qdot + A Tdot_p + S_c qddot``, with ``A = Ad(H_p_c^-1)`` (4.9);
2. backward, children first: the wrench each joint supplies to its child,
   ``W_c = G Tdot_c - ad(T_c).T G T_c - W_grav - W_ext + sum_k A_k.T W_k`` (4.3); the
   parent receives ``-A_c.T W_c``.

Residuals (``alg``): a free root's ``W_root = 0`` (that is 4.1), and for every joint whose
motion is not prescribed ``S_c.T W_c - tau_drive = 0``. They are affine in the algebraic
unknowns ``z`` (the root's twist rate, the unprescribed joints' accelerations) with the
composite inertia as Jacobian, symmetric positive definite when every unknown DOF moves
mass: the DAE has index one. No derivative is taken numerically: prescribed rates are
differentiated symbolically, and the twist rates are algebraic unknowns.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import inertia as _inertia
from . import lie
from .drives import Drive
from .model import Model, ModelError

__all__ = ["assemble", "System", "Link"]

_STAND = {"x": (0, 0, 0, 1, 0, 0), "y": (0, 0, 0, 0, 1, 0), "z": (0, 0, 0, 0, 0, 1),
          "rz": (0, 0, 1, 0, 0, 0), "ry": (0, 1, 0, 0, 0, 0), "rx": (1, 0, 0, 0, 0, 0)}
_STAND_ORDER = ("x", "y", "z", "rz", "ry", "rx")


@dataclass(frozen=True)
class Link:
    """A resolved node of the tree: ``S`` (6 x dof, parent frame, dof 0 or 1), ``H0`` the
    pose in the parent link at q = 0, ``parent`` an index (-1 is the world)."""
    name: str
    parent: int
    S: np.ndarray
    H0: np.ndarray
    G: np.ndarray
    drive: Drive | None = None
    stand: bool = False
    free_flyer: bool = False

    @property
    def moves(self) -> bool:
        return self.S.shape[1] > 0

    @property
    def prescribed(self) -> bool:
        return self.moves and self.drive is not None and self.drive.prescribed


def _links(model: Model) -> list[Link]:
    order = model.ordered()
    root = order[0]
    G_root, H_root = np.asarray(root.inertia, float), np.asarray(root.pose, float)
    links: list[Link] = []
    if len(model.free) == 6:
        links.append(Link(root.name, -1, np.zeros((6, 0)), H_root, G_root, free_flyer=True))
    else:
        chain = [d for d in _STAND_ORDER if d in model.free]
        for k, d in enumerate(chain):
            H0 = lie.homogeneous(np.eye(3), H_root[:3, 3]) if k == 0 else np.eye(4)
            links.append(Link(f"testbed.{d}", k - 1, np.array(_STAND[d], float).reshape(6, 1),
                              H0, np.zeros((6, 6)), stand=True))
        H0 = lie.homogeneous(H_root[:3, :3], np.zeros(3)) if chain else H_root
        links.append(Link(root.name, len(chain) - 1, np.zeros((6, 0)), H0, G_root))
    index = {root.name: len(links) - 1}
    for b in order[1:]:
        S, _ = b.joint.twists(b.name)
        index[b.name] = len(links)
        links.append(Link(b.name, index[b.parent], S, np.asarray(b.pose, float),
                          np.asarray(b.inertia, float), b.drive))
    return links


def _stand_rates(model: Model, links: list[Link]) -> dict:
    """Initial rates of the stand's coordinates that give the parent its initial twist."""
    root, stand = model.root, [L for L in links if L.stand]
    if root.twist is None or not np.any(root.twist) or len(model.free) == 6:
        return {}
    # at q = 0 every stand frame is world-aligned at the parent's start, so the parent's
    # body twist is Ad(H_stand_parent^-1) @ sum_j S_j qdot_j
    H_sp = links[[L.name for L in links].index(root.name)].H0
    J = lie.Ad(lie.H_inv(H_sp)) @ np.hstack([L.S for L in stand]) if stand else np.zeros((6, 0))
    rates = np.linalg.lstsq(J, root.twist, rcond=None)[0] if stand else np.zeros(0)
    miss = np.abs(J @ rates - root.twist).max()
    if miss > 1e-12 * max(1.0, np.abs(root.twist).max()):
        raise ModelError(model.name, [
            f"parent {root.name!r}: initial twist {tuple(root.twist)} moves DOFs the test bed "
            f"holds (free: {model.free}); give a twist the stand allows"])
    return {L.name: float(r) for L, r in zip(stand, rates)}


def _as_wrench(w, what: str):
    w = ca.vertcat(*w) if isinstance(w, (list, tuple)) else ca.SX(w)
    if w.numel() != 6:
        raise ModelError(what, [f"{what}: must return a 6-vector (tau, f), got {w.numel()} entries"])
    return ca.reshape(w, 6, 1)


@dataclass
class System:
    """An assembled model: the semi-explicit index-1 DAE and its output map, as CasADi.

    - ``dae``: dict with ``t``, ``x``, ``z``, ``ode``, ``alg`` (SX), as ``casadi.integrator`` takes it.
      ``x`` holds the free parent's quaternion (w, x, y, z), world position and body twist,
      every moving joint's q, the unprescribed joints' qdot, and the work done on the model
      by drives and external wrenches (so the energy balance is integrated under error
      control). ``z`` holds the free parent's twist rate and the unprescribed joints'
      accelerations (see the module docstring).
    - ``x_names``/``z_names``: one label per entry. ``outputs``: ``Function(t, x, z) -> y``,
      with ``layout[key] = (start, shape)`` slicing y (poses, twists, momenta, joint
      quantities, energies, powers).
    """
    model: Model
    links: list[Link]
    dae: dict
    x_names: list[str]
    z_names: list[str]
    x0: np.ndarray
    outputs: ca.Function
    layout: dict
    residual_jac: ca.Function
    bodies: list[str] = field(default_factory=list)
    joints: list[str] = field(default_factory=list)
    _explicit: dict | None = field(default=None, repr=False)

    @property
    def name(self) -> str:
        return self.model.name

    def explicit(self) -> dict:
        """The same dynamics as an ODE: ``z`` solved from the linear residual in closed form,
        ``{"t", "x", "ode", "z"}`` (``z`` as an expression of t and x). Built once, cached."""
        if self._explicit is None:
            d = self.dae
            M = ca.jacobian(d["alg"], d["z"])
            b = ca.substitute(d["alg"], d["z"], ca.DM.zeros(d["z"].shape))
            z = ca.solve(M, -b) if d["z"].numel() else ca.SX(0, 1)
            self._explicit = {"t": d["t"], "x": d["x"], "z": z,
                              "ode": ca.substitute(d["ode"], d["z"], z),
                              "z_of": ca.Function("z_of", [d["t"], d["x"]], [z], ["t", "x"], ["z"])}
        return self._explicit

    def z_of(self) -> ca.Function:
        """``Function(t, x) -> z`` of the explicit form."""
        return self.explicit()["z_of"]

    def consistent_z(self, t: float, x) -> np.ndarray:
        """The algebraic unknowns that satisfy ``alg = 0`` at (t, x): one linear solve."""
        M, b = (np.array(v, dtype=float) for v in self.residual_jac(t, x))
        if M.size == 0:
            return np.zeros(0)
        ev = np.linalg.eigvalsh(0.5 * (M + M.T))
        if ev.min() <= 1e-12 * max(abs(ev).max(), 1e-300):
            weak = [self.z_names[i] for i in np.argsort(np.abs(np.diag(M)))[:1]]
            raise ModelError(self.name, [
                f"the composite inertia of the free DOFs is singular at t = {t:g} (smallest "
                f"eigenvalue {ev.min():.3g}); a free or effort-driven DOF moves no mass: look at "
                f"{weak[0]!r} and the bodies it carries"])
        return np.linalg.solve(M, -b).reshape(-1)


def assemble(model: Model) -> System:
    """Build the model's DAE and output functions (the one place CasADi symbols are made)."""
    model.validate()
    links = _links(model)
    g = float(model.gravity)
    A_grv = ca.DM([0, 0, 0, 0, 0, -g])
    t = ca.SX.sym("t")
    xs, x_names, x0, rates = [], [], [], {}
    zs, z_names = [], []

    def state(label, size, init):
        s = ca.SX.sym(label, size)
        xs.append((label, s))
        x_names.extend([label] if size == 1 else [f"{label}[{i}]" for i in range(size)])
        x0.extend(np.atleast_1d(init).tolist())
        return s

    def unknown(label, size):
        s = ca.SX.sym(label, size)
        zs.append(s)
        z_names.extend([label] if size == 1 else [f"{label}[{i}]" for i in range(size)])
        return s

    n = len(links)
    H0w, T, Td, A = [None] * n, [None] * n, [None] * n, [None] * n
    q, qd, qdd, Sc = {}, {}, {}, {}
    children = {i: [k for k, C in enumerate(links) if C.parent == i] for i in range(n)}
    root = model.root
    stand_rates = _stand_rates(model, links)
    for i, L in enumerate(links):
        Hp = ca.DM.eye(4) if L.parent < 0 else H0w[L.parent]
        Tp = ca.DM.zeros(6) if L.parent < 0 else T[L.parent]
        Tdp = ca.DM.zeros(6) if L.parent < 0 else Td[L.parent]
        if L.free_flyer:
            quat = state(f"quat:{L.name}", 4, lie.R_to_quat(L.H0[:3, :3]))
            pos = state(f"pos:{L.name}", 3, L.H0[:3, 3])
            T[i] = state(f"twist:{L.name}", 6, np.zeros(6) if root.twist is None else root.twist)
            Td[i] = unknown(f"twist_rate:{L.name}", 6)
            R = lie.quat_to_R(quat)
            H0w[i] = lie.homogeneous(R, pos)
            rates[f"quat:{L.name}"] = lie.quat_rate(quat, T[i][0:3])
            rates[f"pos:{L.name}"] = R @ T[i][3:6]
            rates[f"twist:{L.name}"] = Td[i]
            continue
        if not L.moves:
            H_pc = ca.DM(L.H0)
            A[i] = ca.DM(lie.Ad(lie.H_inv(L.H0)))
            T[i], Td[i] = A[i] @ Tp, A[i] @ Tdp
        else:
            S = ca.DM(L.S[:, 0])
            exact = L.drive.angle(t) if L.prescribed else None
            q[i] = exact if exact is not None else state(f"q:{L.name}", 1, 0.0)
            if L.prescribed:
                qd[i] = L.drive.rate(t)
                qdd[i] = ca.jacobian(qd[i], t)
            else:
                qd[i] = state(f"qdot:{L.name}", 1, stand_rates.get(L.name, 0.0))
                qdd[i] = unknown(f"qddot:{L.name}", 1)
                rates[f"qdot:{L.name}"] = qdd[i]
            if exact is None:
                rates[f"q:{L.name}"] = qd[i]
            H_pc = lie.exp_twist(S, q[i]) @ ca.DM(L.H0)
            A[i] = lie.Ad(lie.H_inv(H_pc))
            Sc[i] = ca.DM(lie.Ad(lie.H_inv(L.H0)) @ L.S[:, 0])  # S_c^{c,p} = A S (4.9)
            T[i] = A[i] @ (Tp + S * qd[i])
            Td[i] = lie.ad(T[i]) @ Sc[i] * qd[i] + A[i] @ Tdp + Sc[i] * qdd[i]
        H0w[i] = Hp @ H_pc

    # backward pass: the wrench each joint supplies to its child (4.3), children first
    W = [None] * n
    ext_power = {}
    wrench_of = {}
    for w in model.wrenches:
        wrench_of.setdefault(w.body, []).append(w)
    for i in reversed(range(n)):
        L = links[i]
        G = ca.DM(L.G)
        Wi = G @ Td[i] - lie.ad(T[i]).T @ (G @ T[i])
        if g and not L.stand:
            if L.name not in model.compensated:  # compensated: gravity and its opposite cancel
                Wi -= G @ lie.Ad(lie.H_inv(H0w[i])) @ A_grv  # (4.2), (4.4)
        for w in wrench_of.get(L.name, []):
            We = _as_wrench(w.fn(t, H0w[i], T[i]), f"wrench on {L.name!r}")
            if w.frame == "world":
                We = lie.Ad(H0w[i]).T @ We
            Wi -= We
            ext_power.setdefault(L.name, []).append(ca.dot(We, T[i]))
        for k in children[i]:
            Wi += A[k].T @ W[k]
        W[i] = Wi

    # residuals and joint efforts
    alg, effort, drive_power, potential_joint = [], {}, {}, {}
    for i, L in enumerate(links):
        if L.free_flyer:
            alg.append(W[i])
        if not L.moves:
            continue
        transmitted = ca.dot(Sc[i], W[i])
        if L.prescribed:
            effort[i] = transmitted
            drive_power[i] = effort[i] * qd[i]
        else:
            drive = L.drive if L.drive is not None else Drive()
            effort[i] = drive.effort(t, q[i], qd[i])
            alg.append(transmitted - effort[i])
            if L.drive is not None:  # booked: the drive's power less what its potential stores
                potential_joint[i] = drive.potential(q[i])
                drive_power[i] = (effort[i] + ca.jacobian(potential_joint[i], q[i])) * qd[i]

    # work done on the model: drives and external wrenches, integrated as states
    work_drive, work_ext = {}, {}
    for i, P in drive_power.items():
        work_drive[i] = state(f"work:{links[i].name}", 1, 0.0)
        rates[f"work:{links[i].name}"] = P
    for b, Ps in ext_power.items():
        work_ext[b] = state(f"work_ext:{b}", 1, 0.0)
        rates[f"work_ext:{b}"] = sum(Ps)

    x = ca.vertcat(*[s for _, s in xs])
    z = ca.vertcat(*zs) if zs else ca.SX(0, 1)
    ode = ca.vertcat(*[rates[label] for label, _ in xs])
    alg = ca.vertcat(*alg) if alg else ca.SX(0, 1)
    dae = {"t": t, "x": x, "z": z, "ode": ode, "alg": alg}

    # outputs
    ys, layout = [], {}

    def out(key, expr):
        expr = ca.SX(expr)
        layout[key] = (sum(int(y.numel()) for y in ys), expr.shape)
        ys.append(ca.vec(expr))

    user = [i for i, L in enumerate(links) if not L.stand]
    kin_total, pot_total = 0, 0
    for i in user:
        L = links[i]
        G = ca.DM(L.G)
        P = G @ T[i]
        out(f"pose/{L.name}", H0w[i])
        out(f"twist/{L.name}", T[i])
        out(f"twist_rate/{L.name}", Td[i])
        out(f"momentum/{L.name}", P)
        out(f"momentum_world/{L.name}", lie.Ad(lie.H_inv(H0w[i])).T @ P)
        out(f"wrench/{L.name}", W[i])
        kin = 0.5 * ca.dot(T[i], P)
        m = _inertia.mass(L.G)
        r = _inertia.com(L.G)
        weight = 0 if L.name in model.compensated else m * g
        pot = weight * (H0w[i] @ ca.DM([r[0], r[1], r[2], 1]))[2] + potential_joint.get(i, 0)
        out(f"kinetic/{L.name}", kin)
        out(f"potential/{L.name}", pot)
        kin_total, pot_total = kin_total + kin, pot_total + pot
    for i, L in enumerate(links):
        if not L.moves:
            continue
        out(f"q/{L.name}", q[i])
        out(f"qdot/{L.name}", qd[i])
        out(f"qddot/{L.name}", qdd[i])
        out(f"effort/{L.name}", effort[i])
        Tp = ca.DM.zeros(6) if L.parent < 0 else T[L.parent]
        # power into the joint from its actuator, parent and child ports: zero (4.5-4.12)
        out(f"power_residual/{L.name}",
            effort[i] * qd[i] + ca.dot(Tp, A[i].T @ W[i]) - ca.dot(T[i], W[i]))
    i_root = next(i for i, L in enumerate(links) if L.name == root.name)
    if not links[i_root].free_flyer:  # the stand's wrench on the parent, parent frame
        out("reaction", W[i_root])
    work_total = sum(work_drive.values(), ca.SX(0)) + sum(work_ext.values(), ca.SX(0))
    for i, s in work_drive.items():
        out(f"work/{links[i].name}", s)
    for b, s in work_ext.items():
        out(f"work_ext/{b}", s)
    out("kinetic", kin_total)
    out("potential", pot_total)
    out("work", work_total)
    outputs = ca.Function("outputs", [t, x, z], [ca.vertcat(*ys)], ["t", "x", "z"], ["y"])
    M = ca.jacobian(alg, z)
    b = ca.substitute(alg, z, ca.DM.zeros(z.shape))
    residual_jac = ca.Function("residual_jac", [t, x], [M, b], ["t", "x"], ["M", "b"])
    system = System(model, links, dae, x_names, z_names, np.array(x0, float), outputs, layout,
                    residual_jac, [links[i].name for i in user],
                    [L.name for L in links if L.moves])
    return system
