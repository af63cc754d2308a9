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

:func:`_assemble` runs these as passes of their own: :func:`_forward` (1), :func:`_backward` (2,
with gravity, external wrenches and the air port), :func:`_joint_ports` and :func:`_motors` (the
residuals, and the power each drive books), :func:`_work` (the work state), then the DAE
(:func:`_dae`, or :func:`_sparse_dae`) and :func:`_outputs`.

The same passes, run once more, give the sparse form (:meth:`System.sparse`): each moving
link's twist, twist rate and wrench (and pose, where gravity, wrenches or the air act) an
unknown of its own, defined by its line of the passes as a residual, so that each residual
couples a link with its parent and children only and the Newton matrix is block-sparse.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .. import aero as _aero
from ..maths import inertia as _inertia
from ..maths import lie
from .compile import compiled, evaluate
from ..model.drives import Drive, Input, SpringDamper
from ..model.tree import Model, ModelError

__all__ = ["assemble", "System", "Link"]

_STAND = {"x": (0, 0, 0, 1, 0, 0), "y": (0, 0, 0, 0, 1, 0), "z": (0, 0, 0, 0, 0, 1),
          "rz": (0, 0, 1, 0, 0, 0), "ry": (0, 1, 0, 0, 0, 0), "rx": (1, 0, 0, 0, 0, 0)}
_STAND_ORDER = ("x", "y", "z", "rz", "ry", "rx")


@dataclass(frozen=True)
class Link:
    """A resolved node of the tree: ``S`` (6 x dof unit twists, parent frame), ``H0`` the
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
    def prescribed(self) -> bool:
        return self.S.shape[1] > 0 and self.drive is not None and self.drive.prescribed


def _links(model: Model) -> list[Link]:
    order = model.ordered()
    root = order[0]
    G_root, H_root = np.asarray(root.inertia, float), np.asarray(root.pose, float)
    links: list[Link] = []
    if len(model.free) == 6:
        links.append(Link(root.name, -1, np.zeros((6, 0)), H_root, G_root, free_flyer=True))
    else:
        chain = [d for d in _STAND_ORDER if d in model.free or d in model.compliant]
        for k, d in enumerate(chain):
            H0 = lie.homogeneous(np.eye(3), H_root[:3, 3]) if k == 0 else np.eye(4)
            drive = SpringDamper(*model.compliant[d]) if d in model.compliant else None
            # the first link's axis in world coordinates, through the parent's start (a
            # gimbal with no carriage below it turns about the parent's origin)
            S = lie.Ad(H0) @ np.array(_STAND[d], float) if k == 0 else np.array(_STAND[d], float)
            links.append(Link(f"testbed.{d}", k - 1, S.reshape(6, 1), H0, np.zeros((6, 6)), drive,
                              stand=True))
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
    - ``u``: inputs of :class:`phocp.Input` drives (empty otherwise), labelled ``u_names``.
    - ``x_names``/``z_names``: one label per entry. ``outputs``: ``Function(t, x, z, u) -> y``,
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
    u_names: list[str] = field(default_factory=list)
    z_explicit: ca.SX | None = field(default=None, repr=False)
    _explicit: dict | None = field(default=None, repr=False)
    _local: list = field(default_factory=list, repr=False)  # (label, expression): System.sparse's z
    _cache: dict = field(default_factory=dict, repr=False)  # built functions, by use

    @property
    def name(self) -> str:
        """The model's name."""
        return self.model.name

    def explicit(self) -> dict:
        """The same dynamics as an ODE: ``z`` solved from the linear residual in closed form,
        ``{"t", "x", "ode", "z"}`` (``z`` as an expression of t and x). Built once, cached."""
        if self._explicit is None:
            d = self.dae
            M = ca.jacobian(d["alg"], d["z"])
            b = ca.substitute(d["alg"], d["z"], ca.DM.zeros(d["z"].shape))
            z = self.z_explicit if self.z_explicit is not None else (
                ca.solve(M, -b) if d["z"].numel() else ca.SX(0, 1))
            self._explicit = {"t": d["t"], "x": d["x"], "u": d["u"], "z": z,
                              "ode": ca.substitute(d["ode"], d["z"], z),
                              "z_of": ca.Function("z_of", [d["t"], d["x"], d["u"]], [z],
                                                  ["t", "x", "u"], ["z"])}
        return self._explicit

    def sparse(self) -> dict:
        """The same dynamics as a larger DAE whose Jacobian is sparse (block-tridiagonal for a
        chain): besides ``z``'s unknowns, every moving link's twist, twist rate and the wrench
        its joint transmits (and its pose, when gravity, external wrenches or the air act) are
        algebraic unknowns, each defined by one residual of the two passes, which couples
        only a link, its parent and its children. ``{"t", "x", "z", "u", "ode", "alg",
        "z_names", "z_of"}``, ``x`` as in :attr:`dae`; ``z_of(t, x, z, u)`` maps the dense
        form's unknowns to these. Index one as the dense form: eliminating the new unknowns
        link by link leaves the dense form's residuals. Built once, cached."""
        if "sparse" not in self._cache:
            d = _assemble(self.model, sparse=True)
            if d["x_names"] != self.x_names:   # both forms make their states in the same order
                raise RuntimeError(f"{self.name}: the sparse form's states differ from the dense form's")
            e, local = self.dae, dict(self._local)
            values = _vcat([ca.vec(local[label]) for label in d.pop("z_blocks")])
            d["z_of"] = ca.Function("z_sparse", [e["t"], e["x"], e["z"], e["u"]], [values],
                                    ["t", "x", "z", "u"], ["z_sparse"])
            if d["z_of"].size1_out(0) != len(d["z_names"]):
                raise RuntimeError(f"{self.name}: the sparse form's unknowns differ from the dense form's")
            self._cache["sparse"] = d
        return self._cache["sparse"]

    def z_of(self) -> ca.Function:
        """``Function(t, x, u) -> z`` of the explicit form."""
        return self.explicit()["z_of"]

    def dense(self, name: str) -> ca.Function:
        """``outputs``, ``z_of`` or ``residual_jac`` with dense results; built once."""
        key = ("dense", name)
        if key not in self._cache:
            f = self.z_of() if name == "z_of" else getattr(self, name)
            self._cache[key] = ca.Function(name, f.sx_in(), [ca.densify(y) for y in f.call(f.sx_in())],
                                           f.name_in(), f.name_out())
        return self._cache[key]

    def sampled(self) -> list[str]:
        """The functions :meth:`sample` evaluates (by name, as :meth:`dense` takes them)."""
        if not self.z_names:
            return ["outputs"]
        return ["z_of" if self.z_explicit is not None else "residual_jac", "outputs"]

    def mapped(self, name: str, n: int, compile: bool = False) -> ca.Function:
        """:meth:`dense` mapped over ``n`` samples (compiled to C when ``compile``); built
        once per (name, n, compile)."""
        key = (name, n, compile)
        if key not in self._cache:
            f = self.dense(name)
            self._cache[key] = (compiled(f, False) if compile else f).map(n)
        return self._cache[key]

    def solve_z(self, t, X, U, compile: bool = False) -> np.ndarray:
        """:meth:`consistent_z` at many samples at once: t (N,), X (N, nx), U (N, nu) -> Z
        (N, nz), by the articulated-body recursion where the model has it, else batched solves."""
        t = np.asarray(t, float).reshape(-1)
        N, nz = len(t), len(self.z_names)
        if nz == 0:
            return np.zeros((N, 0))
        if self.z_explicit is not None:
            return evaluate(self.mapped("z_of", N, compile), t, X, U)[0]
        M, b = evaluate(self.mapped("residual_jac", N, compile), t, X, U)
        return np.linalg.solve(M.reshape(N, nz, nz).transpose(0, 2, 1), -b[:, :, None])[:, :, 0]

    def sample(self, t, X, U, Z=None, compile: bool = False) -> dict:
        """Everything at the samples ``t`` (N,) of states ``X`` (N, nx) and inputs ``U``
        (N, nu): ``{"x", "z", "u"}`` and every output of ``layout``, shaped (N, ...). The
        algebraic unknowns ``Z`` (N, nz), when not given, are solved afresh from each sample
        (to round-off, not to an integrator's tolerance)."""
        t = np.asarray(t, float).reshape(-1)
        N = len(t)
        Z = self.solve_z(t, X, U, compile) if Z is None else Z
        Y = evaluate(self.mapped("outputs", N, compile), t, X, Z, U)[0]
        data = {"x": np.asarray(X, float), "z": Z, "u": np.asarray(U, float)}
        for key, (s, (r, c)) in self.layout.items():
            block = Y[:, s:s + r * c]
            data[key] = block[:, 0] if r * c == 1 else block.reshape(N, c, r).transpose(0, 2, 1) \
                if c > 1 else block
        return data

    def consistent_z(self, t: float, x, u=None) -> np.ndarray:
        """The algebraic unknowns that satisfy ``alg = 0`` at (t, x, u): one linear solve."""
        u = np.zeros(len(self.u_names)) if u is None else u
        M, b = (np.array(v, dtype=float) for v in self.residual_jac(t, x, u))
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


class _Vars:
    """Collects the DAE's named symbols: states (with start values and rates), algebraic
    unknowns and inputs, in the order they are made. ``sparse``: each link's quantities
    passed to :meth:`link` become unknowns (:meth:`System.sparse`)."""

    def __init__(self, sparse: bool = False):
        self.x, self.x_names, self.x0, self.rates = [], [], [], {}
        self.z, self.z_names, self.u, self.u_names = [], [], [], []
        self.z_blocks, self.motors = [], {}
        self.sparse, self.local, self.defined = sparse, [], {}

    @staticmethod
    def _labels(label, size):
        return [label] if size == 1 else [f"{label}[{i}]" for i in range(size)]

    def state(self, label, size, init, rate=None):
        s = ca.SX.sym(label, size)
        self.x.append((label, s))
        self.x_names += self._labels(label, size)
        self.x0 += np.broadcast_to(np.asarray(init, dtype=float), (size,)).tolist()
        if rate is not None:
            self.rates[label] = rate
        return s

    def unknown(self, label, size, register=True):
        """An algebraic unknown; ``register=False`` defers its place in z to :meth:`register`
        (z is kept in the order of the residual rows, so the Jacobian is symmetric)."""
        s = ca.SX.sym(label, size)
        if register:
            self.register(label, s)
        return s

    def register(self, label, s):
        self.z.append(s)
        self.z_blocks.append(label)
        self.z_names += self._labels(label, s.numel())
        self.local.append((label, s))

    def link(self, label, expr):
        """A link's pose, twist, twist rate or wrench from its recursion. Dense form: ``expr``
        itself, recorded (so the sparse form's unknowns follow from the dense form's). Sparse
        form: a new unknown ``s``, with ``s - expr`` among the residuals."""
        if not self.sparse:
            self.local.append((label, expr))
            return expr
        s = self.unknown(label, expr.numel())
        self.defined[label] = s - ca.vec(expr)
        return ca.reshape(s, expr.shape)

    def pose(self, label, H):
        """:meth:`link` for a 4 x 4 pose: its top three rows."""
        if not self.sparse:
            self.local.append((label, H[0:3, :]))
            return H
        return ca.vertcat(self.link(label, H[0:3, :]), ca.DM([[0, 0, 0, 1]]))

    def input(self, label, size):
        s = ca.SX.sym(label, size)
        self.u.append(s)
        self.u_names += self._labels(label, size)
        return s


def _vcat(parts):
    return ca.vertcat(*parts) if parts else ca.SX(0, 1)


def assemble(model: Model) -> System:
    """Build the model's DAE and output functions (the one place CasADi symbols are made)."""
    return _assemble(model, sparse=False)


def _assemble(model: Model, sparse: bool):
    """:func:`assemble`; with ``sparse``, only the sparse DAE (:meth:`System.sparse`)."""
    model.validate()
    links = _links(model)
    t = ca.SX.sym("t")
    v = _Vars(sparse)
    motion = _forward(model, links, t, v)
    loads = _backward(model, links, t, motion, v)
    ports = _joint_ports(model, links, t, motion, loads, v)
    _motors(links, t, ports, v)
    z_explicit = None if v.motors or sparse else _articulated(
        links, loads.G_dyn, motion.A, motion.J, motion.bias, loads.own, ports.effort, motion.dynamic, v)
    powers, work = _work(links, loads, ports, v)
    x = ca.vertcat(*[s for _, s in v.x])
    if sparse:
        return _sparse_dae(links, t, x, _vcat(v.u), [v.rates[label] for label, _ in v.x], ports.alg, v)
    dae = _dae(t, x, v, ports.alg, loads.air["lag"])
    outputs, layout = _outputs(model, links, dae, motion, loads, ports, powers, work)
    return System(model, links, dae, v.x_names, v.z_names, np.array(v.x0, float), outputs, layout,
                  _residual_jac(dae), [L.name for L in links if not L.stand],
                  [links[i].name for i in motion.q], v.u_names, z_explicit, _local=v.local)


@dataclass
class _Motion:
    """The forward pass's results, by link index: the pose in the world ``H0w``, the twist
    ``T`` and twist rate ``Td`` (own frame), ``A = Ad(H_p_c^-1)`` (None for a free parent),
    ``bias``: ``Td`` with the parent at rest and no unknown acceleration (for the
    articulated-body recursion); for each moving joint its ``q``, ``qd``, ``qdd`` and
    Jacobian ``J`` (parent frame); ``dynamic``: the joints whose acceleration is unknown."""
    H0w: list
    T: list
    Td: list
    A: list
    bias: dict = field(default_factory=dict)
    q: dict = field(default_factory=dict)
    qd: dict = field(default_factory=dict)
    qdd: dict = field(default_factory=dict)
    J: dict = field(default_factory=dict)
    dynamic: set = field(default_factory=set)

    def of_parent(self, L: Link) -> tuple:
        """The pose, twist and twist rate of ``L``'s parent (the world's: identity, zero, zero)."""
        if L.parent < 0:
            return ca.DM.eye(4), ca.DM.zeros(6), ca.DM.zeros(6)
        return self.H0w[L.parent], self.T[L.parent], self.Td[L.parent]


def _forward(model: Model, links: list[Link], t, v: _Vars) -> _Motion:
    """The forward pass, parents first: each link's pose, twist and twist rate (4.1, 4.3, 4.9)."""
    n = len(links)
    motion = _Motion([None] * n, [None] * n, [None] * n, [None] * n)
    # the sparse form's poses are unknowns only where the wrenches need them
    poses = bool(float(model.gravity) or model.wrenches or (model.atmosphere is not None and model.surfaces))
    stand_rates = _stand_rates(model, links)
    for i, L in enumerate(links):
        if L.free_flyer:
            _free_parent(motion, i, L, model.root.twist, v)
        elif L.S.shape[1] == 0:
            _fixed_child(motion, i, L)
        else:
            _moving_child(motion, i, L, t, v, stand_rates.get(L.name, 0.0), poses)
    return motion


def _free_parent(motion: _Motion, i: int, L: Link, twist, v: _Vars) -> None:
    """A free parent (4.1): quaternion, position and body twist are states, the twist rate an unknown."""
    quat = v.state(f"quat:{L.name}", 4, lie.R_to_quat(L.H0[:3, :3]))
    pos = v.state(f"pos:{L.name}", 3, L.H0[:3, 3])
    motion.T[i] = v.state(f"twist:{L.name}", 6, 0.0 if twist is None else twist)
    motion.Td[i] = v.unknown(f"twist_rate:{L.name}", 6)
    R = lie.quat_to_R(quat)
    motion.H0w[i] = lie.homogeneous(R, pos)
    v.rates.update({f"quat:{L.name}": lie.quat_rate(quat, motion.T[i][0:3]),
                    f"pos:{L.name}": R @ motion.T[i][3:6], f"twist:{L.name}": motion.Td[i]})


def _fixed_child(motion: _Motion, i: int, L: Link) -> None:
    """A link on a joint without DOFs, a fixed child or the parent atop the stand (4.9 with no ``q``)."""
    Hp, Tp, Tdp = motion.of_parent(L)
    A = motion.A[i] = ca.DM(lie.Ad(lie.H_inv(L.H0)))
    motion.T[i], motion.Td[i] = A @ Tp, A @ Tdp
    motion.bias[i] = ca.DM.zeros(6)
    motion.H0w[i] = Hp @ ca.DM(L.H0)


def _moving_child(motion: _Motion, i: int, L: Link, t, v: _Vars, stand_rate: float, poses: bool) -> None:
    """A child on a moving joint (4.3, 4.9): its joint's motion, pose, twist and twist rate."""
    Hp, Tp, Tdp = motion.of_parent(L)
    n_z = len(v.z)
    q, qd, qdd = _joint_motion(L, t, v, stand_rate)
    motion.q[i], motion.qd[i], motion.qdd[i] = q, qd, qdd
    if len(v.z) > n_z:
        motion.dynamic.add(i)
    P, J, V, Jdot_qd = _product_of_exponentials(L.S, q, qd)
    H_pc = P @ ca.DM(L.H0)
    A = lie.Ad(lie.H_inv(H_pc))
    motion.J[i], motion.A[i] = J, A
    motion.T[i] = v.link(f"twist:{L.name}", A @ (Tp + V))
    motion.Td[i] = v.link(f"twist_rate:{L.name}", A @ (Tdp - lie.ad(V) @ Tp + Jdot_qd + J @ qdd))
    # what Td would be with the parent at rest and no unknown acceleration (for the ABA)
    motion.bias[i] = A @ (-lie.ad(V) @ Tp + Jdot_qd + (0 if i in motion.dynamic else J @ qdd))
    motion.H0w[i] = v.pose(f"pose:{L.name}", Hp @ H_pc) if poses else Hp @ H_pc


def _product_of_exponentials(S: np.ndarray, q, qd) -> tuple:
    """``P = exp(S_1 q_1) ... exp(S_k q_k)``, its Jacobian J, ``J qdot``, ``Jdot qdot`` (joints module)."""
    P, V, Jdot_qd, cols = ca.DM.eye(4), ca.DM.zeros(6), ca.DM.zeros(6), []
    for j in range(S.shape[1]):
        Sj = ca.DM(S[:, j])
        Jj = lie.Ad(P) @ Sj if j else Sj
        Jdot_qd = Jdot_qd + lie.ad(V) @ Jj * qd[j]
        V = V + Jj * qd[j]
        cols.append(Jj)
        P = P @ lie.exp_twist(Sj, q[j])
    return P, ca.horzcat(*cols), V, Jdot_qd


@dataclass
class _Loads:
    """The backward pass's results, by link index: the wrench ``W`` each joint supplies to its
    child (child frame), the body's own wrench terms but ``G Tdot`` (``own``), its inertia
    with the air's added mass ``G_dyn`` and its surfaces ``parts``; the air port's records
    ``air`` (outputs, powers, stored energy, lag states) and the powers of the external
    wrenches and the lumped compensation, by body (``ext_power``)."""
    W: list
    own: list
    G_dyn: list
    parts: dict
    air: dict = field(default_factory=lambda: {"outputs": {}, "powers": {}, "stored": ca.SX(0), "lag": [],
                                                "lag_of": {}, "induced": {}})
    ext_power: dict = field(default_factory=dict)


def _backward(model: Model, links: list[Link], t, motion: _Motion, v: _Vars) -> _Loads:
    """The backward pass, children first: ``W_c = G Tdot_c + own_c + sum_k A_k.T W_k`` (4.3, 4.4)."""
    n = len(links)
    parts = {i: [p for p in model.surfaces if p.body == L.name] for i, L in enumerate(links)
             if model.atmosphere is not None and any(p.body == L.name for p in model.surfaces)}
    G_dyn = [np.asarray(L.G, float) + sum((_aero.added_mass(model.atmosphere, p) for p in parts.get(i, ())
                                if p.added_mass), np.zeros((6, 6))) for i, L in enumerate(links)]
    loads = _Loads([None] * n, [None] * n, G_dyn, parts)
    _lifting_line(links, motion, parts, v, loads.air)
    children = {i: [k for k, C in enumerate(links) if C.parent == i] for i in range(n)}
    for i in reversed(range(n)):
        L = links[i]
        loads.own[i] = _own_wrench(model, links, i, t, motion, loads, v)
        Wi = ca.DM(G_dyn[i]) @ motion.Td[i] + loads.own[i]
        for c in children[i]:
            Wi += motion.A[c].T @ loads.W[c]
        loads.W[i] = v.link(f"wrench:{L.name}", Wi) if i in motion.q else Wi
    return loads


def _lifting_line(links: list[Link], motion: _Motion, parts: dict, v: _Vars, air: dict) -> None:
    """Weissinger's lifting line over every surface with an inflow (:mod:`phocp.aero.inflow`),
    before the bodies' ports: their lag states, made here (the horseshoes' strengths), and each
    strip's induced velocities in its body's frame, kept in ``air`` for :func:`_air_port`."""
    wings, keys = [], []
    for i, plist in parts.items():
        R, p = motion.H0w[i][0:3, 0:3], motion.H0w[i][0:3, 3]
        for k, part in enumerate(plist):
            if not isinstance(part.inflow, _aero.LiftingLine):
                continue
            name = links[i].name
            label = f"lag:{name}.{k}" if len(plist) > 1 else f"lag:{name}"   # as _air_port names it
            s, n = part.surface, part.surface.strips
            lag = air["lag_of"][(name, k)] = v.state(label, 2 * n, 0.0)
            y = ca.reshape(lag, n, 2)
            (A1, _), (A2, _) = _aero.WAGNER
            E_c, E_n = s.strip_axes()
            c, qc = s.chords(), s.points(0.25).T
            half = 0.5 * s.span / n * np.cross(E_c, E_n)                 # half a bound segment
            world = lambda P: [R @ ca.DM(P[j]) + p for j in range(n)]  # noqa: E731
            wings.append({"A": world(qc - half), "B": world(qc + half), "Q": world(qc),
                          "X": world(qc - 0.5 * c[:, None] * E_c), "d": [-(R @ ca.DM(e)) for e in E_c],
                          "n": [R @ ca.DM(e) for e in E_n], "chord": c, "core": part.inflow.core * c.mean(),
                          "gamma": (A1 * y[:, 0] + A2 * y[:, 1]) / (A1 + A2)})
            keys.append(((name, k), R))
    for (key, R), (w_q, w_x) in zip(keys, _aero.induced_velocities(wings)):
        air["induced"][key] = (w_q @ R, w_x @ R)    # rows: (R^T w)^T, the body frame


def _own_wrench(model: Model, links: list[Link], i: int, t, motion: _Motion, loads: _Loads, v: _Vars):
    """A body's wrench terms but ``G Tdot`` (4.3): ``-ad(T).T G T``, gravity (4.2, 4.4), wrenches, air."""
    L, H0w, T = links[i], motion.H0w[i], motion.T[i]
    g = float(model.gravity)
    G = ca.DM(L.G)
    Wi = -lie.ad(T).T @ (G @ T)
    if g and not L.stand and L.name not in model.compensated:
        Wi -= G @ lie.Ad(lie.H_inv(H0w)) @ ca.DM([0, 0, 0, 0, 0, -g])  # (4.2), (4.4); compensated: weightless
    if g and model.lumped_compensation and L.name == model.root.name:
        total_mass = sum(_inertia.mass(C.G) for C in links)
        f = H0w[0:3, 0:3].T @ ca.DM([0, 0, total_mass * g])  # world-vertical, body frame
        W_lift = ca.vertcat(ca.cross(ca.DM(_inertia.com(L.G)), f), f)
        Wi -= W_lift
        loads.ext_power.setdefault(L.name, []).append(ca.dot(W_lift, T))
    for w in (w for w in model.wrenches if w.body == L.name):
        We = _as_wrench(w.fn(t, H0w, T), f"wrench on {L.name!r}")
        if w.frame == "world":
            We = lie.Ad(H0w).T @ We
        Wi -= We
        loads.ext_power.setdefault(L.name, []).append(ca.dot(We, T))
    if i in loads.parts:
        Wi -= _air_port(model.atmosphere, loads.parts[i], L.name, t, H0w, T, motion.Td[i],
                        loads.G_dyn[i] - L.G, v, loads.air)
    return Wi


@dataclass
class _Ports:
    """The joints' pass: the residuals ``alg`` (in the order of z's blocks), each moving
    joint's ``effort``, the power each drive books as work (``drive_power``, by link index,
    a motor's by its name), the drives' potentials (``potential``, by link index) and each
    motor's outputs (``motors``, by name)."""
    alg: list = field(default_factory=list)
    effort: dict = field(default_factory=dict)
    drive_power: dict = field(default_factory=dict)
    potential: dict = field(default_factory=dict)
    motors: dict = field(default_factory=dict)


def _joint_ports(model: Model, links: list[Link], t, motion: _Motion, loads: _Loads, v: _Vars) -> _Ports:
    """The residuals: a free parent's ``W = 0`` (4.1), each joint's ``S_c.T W_c`` by its drive (4.5-4.12)."""
    ports = _Ports()
    for i, L in enumerate(links):
        if L.free_flyer:
            ports.alg.append(loads.W[i])
        if i in motion.q:
            transmitted = (motion.A[i] @ motion.J[i]).T @ loads.W[i]  # tau_j = S_c,j^T W_c (4.5)
            _drive_port(model, L, i, t, motion, transmitted, ports, v)
    return ports


def _drive_port(model: Model, L: Link, i: int, t, motion: _Motion, transmitted, ports: _Ports,
                v: _Vars) -> None:
    """A joint's actuator port (4.5, 5.2): its effort, its residual if the drive sets it, the power booked."""
    q, qd = motion.q[i], motion.qd[i]
    drive = L.drive if L.drive is not None else Drive()
    if drive.coupled:  # the motor's rotor balance takes the effort (_motors)
        ports.effort[i] = transmitted
        return
    if L.prescribed:
        ports.effort[i] = transmitted
        ports.drive_power[i] = ca.dot(transmitted, qd)
        return
    if drive.input == "acceleration":  # the actuator's part; a passive one in parallel
        ports.effort[i] = transmitted - drive.effort(t, q, qd)
        ports.potential[i] = drive.potential(q)
        ports.drive_power[i] = ca.dot(transmitted + ca.gradient(ports.potential[i], q), qd)
        return
    if drive.input == "effort":
        effort = v.input(f"u:{L.name}", L.S.shape[1])
    else:
        effort = drive.effort(t, q, qd)
        if effort.numel() != L.S.shape[1]:
            raise ModelError(model.name, [f"drive of {L.name!r}: effort has {effort.numel()} "
                                          f"component(s), its joint {L.S.shape[1]}"])
    ports.effort[i] = effort
    ports.alg.append(transmitted - effort)
    if L.drive is not None:  # booked: the drive's power less what its potential stores
        ports.potential[i] = drive.potential(q)
        ports.drive_power[i] = ca.dot(effort + ca.gradient(ports.potential[i], q), qd)


def _motors(links: list[Link], t, ports: _Ports, v: _Vars) -> None:
    """The DC motors (5.9): each one's rotor balance among the residuals, its booked power and its outputs."""
    index = {L.name: i for i, L in enumerate(links)}
    for mv in v.motors.values():
        name = mv["motor"].name
        residual, booked, ports.motors[name] = _motor_equations(mv, t, ports.effort, index, v)
        ports.alg.append(residual)
        v.register(f"omega_rate:{name}", mv["omega_rate"])
        ports.drive_power[name] = booked


def _work(links: list[Link], loads: _Loads, ports: _Ports, v: _Vars) -> tuple:
    """The power each drive, external wrench and the air books (4.5-4.12), by key, and their work's state."""
    powers = {f"power/{i if isinstance(i, str) else links[i].name}": P for i, P in ports.drive_power.items()}
    powers.update({f"power_ext/{b}": sum(Ps) for b, Ps in loads.ext_power.items()})
    powers.update(loads.air["powers"])
    # one state, integrated under error control (a state per drive costs steps and vector length)
    rate = ca.SX(0)
    for key, P in powers.items():   # partial sums: in the sparse form, each couples one power
        rate = v.link(f"power_sum:{key}", rate + P)
    return powers, v.state("work:total", 1, 0.0, rate) if powers else ca.SX(0)


def _dae(t, x, v: _Vars, alg: list, lag: list) -> dict:
    """The implicit DAE of index one (module docstring), the air's lag states starting steady."""
    if lag:  # a steady start: each lag state at the circulation of the start state
        circulation = ca.vertcat(*[c for _, c in lag])
        start = ca.Function("circulation", [t, x], [circulation])
        values = np.array(start(0.0, np.array(v.x0, float)), float).ravel()
        first = {label: v.x_names.index(f"{label}[0]" if f"{label}[0]" in v.x_names else label) for label, _ in lag}
        idx = [i for label, c in lag for i in range(first[label], first[label] + c.numel())]
        if ca.depends_on(circulation, x[idx]):   # a lifting line: its circulation and its wake's, together
            y = ca.SX.sym("y", len(idx))
            X = ca.SX(ca.DM(v.x0))
            X[idx] = y
            steady = ca.rootfinder("steady_circulation", "newton", ca.Function("r", [y], [start(0.0, X) - y]),
                                   {"abstol": 1e-12})
            values = np.array(steady(values), float).ravel()
        for (label, c), value in zip(lag, np.split(values, np.cumsum([c.numel() for _, c in lag])[:-1])):
            k = first[label]
            v.x0[k:k + value.size] = value.tolist()
    return {"t": t, "x": x, "z": _vcat(v.z), "u": _vcat(v.u),
            "ode": ca.vertcat(*[v.rates[label] for label, _ in v.x]), "alg": _vcat(alg)}


def _residual_jac(dae: dict) -> ca.Function:
    """``(t, x, u) -> (M, b)``, ``alg = M z + b``: the residuals are affine in ``z`` (module docstring)."""
    M = ca.jacobian(dae["alg"], dae["z"])
    b = ca.substitute(dae["alg"], dae["z"], ca.DM.zeros(dae["z"].shape))
    return ca.Function("residual_jac", [dae["t"], dae["x"], dae["u"]], [M, b], ["t", "x", "u"], ["M", "b"])


def _outputs(model: Model, links: list[Link], dae: dict, motion: _Motion, loads: _Loads, ports: _Ports,
             powers: dict, work) -> tuple:
    """``outputs(t, x, z, u) -> y`` and its layout: bodies, joints, stand, powers, air, motors, energies."""
    items, kinetic, potential = _body_outputs(model, links, motion, loads, ports)
    items += _joint_outputs(links, motion, loads, ports)
    i_root = next(i for i, L in enumerate(links) if L.name == model.root.name)
    if not links[i_root].free_flyer:  # the stand's wrench on the parent, parent frame
        items.append(("reaction", loads.W[i_root]))
    items += powers.items()
    items += {**loads.air["outputs"], **_air_world(links, motion.H0w, loads.air["outputs"])}.items()
    items += [(f"motor/{name}/{key}", expr) for name, outs in ports.motors.items()
              for key, expr in outs.items()]
    items += [("stored", sum((outs["stored"] for outs in ports.motors.values()), loads.air["stored"])),
              ("kinetic", kinetic),
              ("potential", potential + sum((ports.potential[i] for i in ports.potential if links[i].stand),
                                            ca.SX(0))),
              ("work", work)]
    ys, layout, size = [], {}, 0  # size: the entries so far
    for key, expr in items:   # one flat vector sliced by layout
        expr = ca.SX(expr)
        layout[key] = (size, expr.shape)
        size += expr.numel()
        ys.append(ca.vec(expr))
    return ca.Function("outputs", [dae[k] for k in ("t", "x", "z", "u")], [ca.vertcat(*ys)],
                       ["t", "x", "z", "u"], ["y"]), layout


def _body_outputs(model: Model, links: list[Link], motion: _Motion, loads: _Loads, ports: _Ports) -> tuple:
    """Each body's pose, twist, twist rate, momenta, wrench and energies; the kinetic and potential totals."""
    g = float(model.gravity)
    items, kin_total, pot_total = [], 0, 0
    for i, L in enumerate(links):
        if L.stand:
            continue
        H0w, T = motion.H0w[i], motion.T[i]
        P = ca.DM(L.G) @ T
        weight = 0 if L.name in model.compensated else _inertia.mass(L.G) * g
        r = _inertia.com(L.G)
        kin = 0.5 * ca.dot(T, P)
        pot = weight * (H0w @ ca.DM([r[0], r[1], r[2], 1]))[2] + ports.potential.get(i, 0)
        items += [(f"{key}/{L.name}", expr) for key, expr in (
            ("pose", H0w), ("twist", T), ("twist_rate", motion.Td[i]), ("momentum", P),
            ("momentum_world", lie.Ad(lie.H_inv(H0w)).T @ P), ("wrench", loads.W[i]), ("kinetic", kin),
            ("potential", pot))]
        kin_total, pot_total = kin_total + kin, pot_total + pot
    return items, kin_total, pot_total


def _joint_outputs(links: list[Link], motion: _Motion, loads: _Loads, ports: _Ports) -> list:
    """Each moving joint's q, qdot, qddot, effort and power balance over its three ports (4.5-4.12)."""
    items = []
    for i in motion.q:
        L, W = links[i], loads.W[i]
        _, Tp, _ = motion.of_parent(L)
        # power into the joint from its actuator, parent and child ports: zero (4.5-4.12)
        residual = (ca.dot(ports.effort[i], motion.qd[i]) + ca.dot(Tp, motion.A[i].T @ W)
                    - ca.dot(motion.T[i], W))
        items += [(f"{key}/{L.name}", expr) for key, expr in (
            ("q", motion.q[i]), ("qdot", motion.qd[i]), ("qddot", motion.qdd[i]), ("effort", ports.effort[i]),
            ("power_residual", residual))]
    return items


_SPARSE_RANK = {"wrench": 0, "twist_rate": 1, "twist": 2, "pose": 3, "qddot": 4}


def _sparse_dae(links, t, x, u, rates, alg, v: _Vars) -> dict:
    """The sparse form's DAE: each unknown beside the residual that defines it (a link's
    recursion, a joint's or the free parent's balance, a motor's), ordered so that Gaussian
    elimination in that order fills in nothing beyond a link's parent: the power sums (the
    last first), then the links, children first (each link's wrench, twist rate, twist, pose,
    acceleration), then the motors."""
    defined = dict(zip([label for label in v.z_blocks if label not in v.defined], alg))
    if len(defined) + len(v.defined) != len(v.z_blocks):
        raise RuntimeError(f"sparse form: {len(defined) + len(v.defined)} residuals for "
                           f"{len(v.z_blocks)} unknowns")
    defined.update(v.defined)
    index = {L.name: i for i, L in enumerate(links)}

    def key(k):
        kind, name = v.z_blocks[k].split(":", 1)
        if kind == "power_sum":
            return (0, -k, 0)
        if kind in _SPARSE_RANK and name in index:
            return (1, -index[name], _SPARSE_RANK[kind])
        return (2, k, 0)
    order = sorted(range(len(v.z_blocks)), key=key)
    names = [v._labels(v.z_blocks[k], v.z[k].numel()) for k in order]
    return {"t": t, "x": x, "z": _vcat([v.z[k] for k in order]), "u": u, "ode": ca.vertcat(*rates),
            "alg": _vcat([defined[v.z_blocks[k]] for k in order]), "x_names": v.x_names,
            "z_names": [n for block in names for n in block], "z_blocks": [v.z_blocks[k] for k in order]}


def _articulated(links, G_dyn, A, J, bias, own, effort, dynamic, v: _Vars):
    """The algebraic unknowns in closed form by the articulated-body recursion (O(n) in the
    number of bodies): inward, each body's articulated inertia ``IA`` and bias wrench ``pA``
    (``W = IA Tdot + pA``), a free joint's DOFs eliminated by ``D = S.T IA S``; outward, the
    accelerations. It solves exactly the residuals of :func:`assemble`."""
    n = len(links)
    IA = [ca.DM(G) for G in G_dyn]
    pA = [own[i] for i in range(n)]
    U, Dinv, u = {}, {}, {}
    for c in reversed(range(n)):  # children (higher indices) are done when c is reached
        if links[c].free_flyer:
            continue
        if c in dynamic:
            S = A[c] @ J[c]
            U[c] = IA[c] @ S
            Dinv[c] = ca.inv(S.T @ U[c])
            u[c] = effort[c] - S.T @ pA[c]
            Ia = IA[c] - U[c] @ Dinv[c] @ U[c].T
            pa = pA[c] + Ia @ bias[c] + U[c] @ (Dinv[c] @ u[c])
        else:
            Ia, pa = IA[c], pA[c] + IA[c] @ bias[c]
        p = links[c].parent
        if p >= 0:
            IA[p] = IA[p] + A[c].T @ Ia @ A[c]
            pA[p] = pA[p] + A[c].T @ pa
    acc, z = [None] * n, {}
    for i, L in enumerate(links):
        if L.free_flyer:
            acc[i] = -ca.solve(IA[i], pA[i])
            z[f"twist_rate:{L.name}"] = acc[i]
            continue
        a = bias[i] + (A[i] @ acc[L.parent] if L.parent >= 0 else 0)
        if i in dynamic:
            z[f"qddot:{L.name}"] = Dinv[i] @ (u[i] - U[i].T @ a)
            a = a + A[i] @ J[i] @ z[f"qddot:{L.name}"]
        acc[i] = a
    return ca.vertcat(*[z[label] for label in v.z_blocks]) if z else ca.SX(0, 1)


def _air_port(atmosphere, parts, body: str, t, H_0_c, T_c, Td_c, M_a, v: _Vars, air: dict):
    """The air's wrench on ``body`` from its surfaces (:mod:`phocp.aero`), all but the
    added-mass term ``-M_a Tdot``, which enters as inertia: the strips' forces, and with
    added mass the fluid's response on the twist relative to the air,
    ``W_am = -M_a (Tdot - Tdot_air) + ad(T_r).T M_a T_r``. Records the outputs, the booked
    power (the air's power on the body plus the rate of the fluid's stored energy
    ``1/2 T_r M_a T_r``) and the lag states' start in ``air``."""
    R = H_0_c[0:3, 0:3]
    W, angles = ca.SX.zeros(6), []
    for k, part in enumerate(parts):
        # the part's own states (lag, stall, inflow), made here unless the lifting line made its lag
        name = f"{body}.{k}" if len(parts) > 1 else body
        states = {kind: air["lag_of"][(body, k)] if kind == "lag" and (body, k) in air["lag_of"]
                  else v.state(f"{kind}:{name}", size, 0.0) for kind, size in part.states().items()}
        port = _aero.strip_wrench(atmosphere, part, t, R, T_c, states, air["induced"].get((body, k)), Td_c)
        for kind in states:   # each starts steady: at its rate's zero for the start state
            v.rates[f"{kind}:{name}"] = port["rates"][kind]
            air["lag"].append((f"{kind}:{name}", port["starts"][kind]))
        W += port["wrench"]
        angles.append(port["angle"])
    total = W
    booked = ca.dot(T_c, W)
    if np.any(M_a):
        wind = atmosphere.velocity(t)
        w_b = R.T @ wind
        T_r = T_c - ca.vertcat(ca.DM.zeros(3), w_b)
        Td_air = ca.vertcat(ca.DM.zeros(3), R.T @ ca.jacobian(wind, t) - ca.cross(T_c[0:3], w_b))
        Ma = ca.DM(M_a)
        W = W + Ma @ Td_air + lie.ad(T_r).T @ (Ma @ T_r)
        total = W - Ma @ Td_c
        air["stored"] += 0.5 * ca.dot(T_r, Ma @ T_r)
        booked = ca.dot(T_c, total) + ca.dot(T_r, Ma @ (Td_c - Td_air))
    air["outputs"][f"aero_wrench/{body}"] = total
    air["outputs"][f"aero_power/{body}"] = ca.dot(T_c, total)
    air["outputs"][f"aero_angle/{body}"] = ca.vertcat(*angles)   # rad, the body's strips in order
    air["powers"][f"power_air/{body}"] = booked
    return W


def _air_world(links, H0w, outputs: dict) -> dict:
    """The air's force and moment in the world frame, the moment about the whole model's
    centre of mass: ``air_force/<body>``, ``air_moment/<body>`` for each body with surfaces
    and ``air_force``, ``air_moment`` for the model (world frame, N and N m)."""
    if not outputs:
        return {}
    mass = [_inertia.mass(L.G) for L in links]
    com = sum(m * (H0w[i] @ ca.DM([*_inertia.com(L.G), 1]))[0:3] for i, (L, m) in enumerate(zip(links, mass))
              if m > 0) / sum(mass)
    out, force, moment = {}, ca.SX.zeros(3), ca.SX.zeros(3)
    for i, L in enumerate(links):
        W = outputs.get(f"aero_wrench/{L.name}")
        if W is None:
            continue
        R, p = H0w[i][0:3, 0:3], H0w[i][0:3, 3]
        f = R @ W[3:6]
        m = R @ W[0:3] + ca.cross(p - com, f)
        out[f"air_force/{L.name}"], out[f"air_moment/{L.name}"] = f, m
        force, moment = force + f, moment + m
    return {**out, "air_force": force, "air_moment": moment}


def _motor_vars(motor, v: _Vars) -> dict:
    """The rotor angle and speed (states), its acceleration (unknown) and the current (a
    state, or algebraic when L = 0) of a motor, made once however many joints it drives."""
    if id(motor) not in v.motors:
        n = motor.name
        mv = {"motor": motor, "joints": [],
              "theta": v.state(f"theta:{n}", 1, 0.0), "omega": v.state(f"omega:{n}", 1, motor.speed),
              "omega_rate": v.unknown(f"omega_rate:{n}", 1, register=False),
              "current": v.state(f"current:{n}", 1, 0.0) if motor.L > 0 else None}
        v.rates[f"theta:{n}"], v.rates[f"omega:{n}"] = mv["omega"], mv["omega_rate"]
        v.motors[id(motor)] = mv
    return v.motors[id(motor)]


def _motor_equations(mv: dict, t, effort: dict, index: dict, v: _Vars):
    """A motor's residual (rotor balance), its electrical state equation, and the work it
    books; returns (residual, booked power, outputs)."""
    mo = mv["motor"]
    w = mv["omega"]
    V = v.input(f"u:{mo.name}", 1) if isinstance(mo.source, Input) else mo.source(t)
    i = mv["current"] if mv["current"] is not None else (V - mo.Ke * w) / mo.R
    if mv["current"] is not None:
        v.rates[f"current:{mo.name}"] = (V - mo.R * i - mo.Ke * w) / mo.L
    load = sum((effort[index[L.name]] * dq for L, dq in mv["joints"]), ca.SX(0))
    residual = mo.J_rotor * mv["omega_rate"] + mo.b * w - mo.Kt * i + load
    P_elec, P_loss, P_mech = V * i, mo.R * i * i + mo.b * w * w, load * w
    stored = 0.5 * mo.J_rotor * w * w + 0.5 * mo.L * i * i
    works = {k: v.state(f"{k}:{mo.name}", 1, 0.0, P) for k, P in
             (("electrical_work", P_elec), ("losses", P_loss), ("mechanical_work", P_mech))}
    outs = {"current": i, "speed": w, "voltage": V, "stored": stored, **works,
            "continuity": works["electrical_work"] - works["losses"] - works["mechanical_work"] - stored}
    return residual, P_elec - P_loss, outs


def _joint_motion(L: Link, t, v: _Vars, stand_rate: float):
    """q, qdot, qddot of a moving joint as expressions, making the states, unknowns and
    inputs its drive needs: prescribed (closed form where the profile has one), input
    acceleration, or dynamic (acceleration an algebraic unknown)."""
    k = L.S.shape[1]
    if L.drive is not None and L.drive.coupled:
        mv = _motor_vars(L.drive.motor, v)
        q = L.drive.transmission(mv["theta"])
        dq = ca.jacobian(q, mv["theta"])
        mv["joints"].append((L, dq))
        return q, dq * mv["omega"], ca.jacobian(dq, mv["theta"]) * mv["omega"] ** 2 + dq * mv["omega_rate"]
    if L.prescribed:
        exact = L.drive.angle(t)
        qd = L.drive.rate(t)
        q = exact if exact is not None else v.state(f"q:{L.name}", k, L.drive.start(), qd)
        return q, qd, ca.jacobian(qd, t)
    q = v.state(f"q:{L.name}", k, 0.0)
    qd = v.state(f"qdot:{L.name}", k, stand_rate, None)
    v.rates[f"q:{L.name}"] = qd
    if L.drive is not None and L.drive.input == "acceleration":
        qdd = v.input(f"u:{L.name}", k)
    else:
        qdd = v.unknown(f"qddot:{L.name}", k)
    v.rates[f"qdot:{L.name}"] = qdd
    return q, qd, qdd
