"""The benchmark's models, described once and built three times: phocp, Pinocchio, MuJoCo.

A :class:`Spec` is a tree of rigid bodies in plain numbers: a free-flying root and children
on revolute joints, each joint either prescribed or a passive spring-damper
(``tau = -k q - c qdot``). A prescribed joint follows a sine, of its *rate*
(``qdot = A sin(2 pi f t + phi)``) or of its *angle* (``q = A sin(2 pi f t + phi) - A sin(phi)``),
angle, rate and acceleration in closed form (:func:`rate_sine`: every tool but phocp is
driven by the rate form, which both kinds share). Zero gravity; everything starts at rest
except the prescribed joints, which start at their prescribed rate.

Models (see :func:`catalogue`):

- ``base_flapping``: ``problems/base_flapping.py`` with gravity off and nothing compensated
  (body a cylinder 0.73 kg, r 0.15 m, L 0.70 m along x; two plate wings 0.01 kg, span 0.5 m,
  chord 0.2 m, hinged about x at y = +-0.15 m, rate 0.5 sin(2 pi 2 t) rad/s). The body bobs.
- ``base_flapping_roll``: the same with the right wing 90 degrees behind (phase -pi/2), so
  the body rolls (and pitches and yaws a little) as well.
- ``large_flapping``: the hard variant (issue 16): body a solid sphere 0.73 kg, r 0.15 m
  (inertia 2/5 m r^2), base_flapping's wings, both joint *angles* 0.5 sin(2 pi 2 t)
  (rate 2 pi rad/s at peak, 12 times base_flapping's), outputs every 0.02 s. The body heaves
  (the wings are mirror images: it neither turns nor sways) and drifts, since the wings start
  at full rate from a body at rest. Its error (:attr:`Spec.scales`) is the energy balance
  over the peak kinetic energy and the drifts of total linear and angular momentum (about the
  centre of mass) over what the wings exchange at peak rate: ``2 m_w d A w`` and
  ``2 (I_xx + m_w d^2) A w`` (d = 0.25 m, hinge to wing centre; I_xx the wing's own).
- ``flex_N``: the wings made flexible. Each side is a chain of thin plates (chord 0.2 m) on
  revolute joints about x: a prescribed root section (span 0.1 m, 0.002 kg, the same rate
  as base_flapping) and N passive spring-damper sections sharing the remaining 0.4 m and
  0.008 kg; the total wing is base_flapping's. Joint stiffnesses
  ``k_j = w0^2 / (M^-1)_jj`` and dampings ``c_j = 2 zeta w0 / (M^-1)_jj`` (M: the
  clamped chain's mass matrix at rest, w0 = 2 pi 4 Hz, zeta = 0.1) give each joint the
  local frequency w0 with its neighbours free: every natural frequency of the clamped
  chain stays below 7.3 Hz for every N (under 4x the 2 Hz flapping), so the chain is not
  stiff; its lowest modes get softer as N grows, like 1/N^2 (:func:`chain_frequencies`:
  0.016 Hz at N = 16, 0.001 Hz at N = 64), so each N is a limper wing, not a finer one.
- ``beam_N`` (:func:`beam`, in ``flex_scaling.py`` only): the same chain as a lumped
  cantilever beam, whose modes converge as N grows and whose highest grows like N^2 (stiff).

Builders: :func:`phocp_model`, :func:`pinocchio_model` (free flyer and
``JointModelRevoluteUnaligned``, the construction of ``tests/test_pinocchio.py``) and
:func:`mujoco_xml` (a free joint, hinges with joint stiffness/damping, RK4, no contacts or
constraints, no armature, plus two integrator actuators of zero gain whose activations
integrate the drive and damper work inside RK4).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import phocp as ph
from phocp import inertia, lie

AMPLITUDE, FREQUENCY = 0.5, 2.0          # rad/s, Hz: base_flapping's wing rate
BODY = dict(m=0.73, radius=0.15, length=0.70)
WING = dict(m=0.01, span=0.5, chord=0.2, hinge=0.15)
ROOT_SPAN = 0.1                           # flexible wing: prescribed root section
F_LOCAL, ZETA = 4.0, 0.1                  # flexible wing: joint frequency (Hz) and damping ratio


@dataclass
class BodySpec:
    name: str
    parent: int                 # index in Spec.bodies, -1 for the root
    G: np.ndarray               # 6x6 generalised inertia about the body frame (phocp's)
    H0: np.ndarray              # root: H_0_p(0); child: H_p_c(0) in the parent frame
    axis: np.ndarray | None = None   # revolute axis, parent frame
    point: np.ndarray | None = None  # a point on it, parent frame
    drive: tuple = ()           # ("sine", A, f, phase) rate | ("sine_angle", A, f, phase)
                                # angle | ("spring", k, c)

    @property
    def mass(self) -> float:
        return inertia.mass(self.G)

    @property
    def com(self) -> np.ndarray:
        return inertia.com(self.G)

    @property
    def J_c(self) -> np.ndarray:
        return inertia.rotational(self.G)

    @property
    def prescribed(self) -> bool:
        return bool(self.drive) and self.drive[0] in SINES


SINES = ("sine", "sine_angle")


def rate_sine(drive: tuple) -> tuple[float, float, float]:
    """A prescribed drive as the sine of its rate, ``(a, w, psi)``: ``qdot = a sin(w t + psi)``,
    ``q = -a/w (cos(w t + psi) - cos psi)``, ``qddot = a w cos(w t + psi)``. An angle sine
    ``A sin(w t + phi)`` is the rate sine ``a = A w``, ``psi = phi + pi/2``."""
    kind, A, f, phi = drive
    w = 2 * np.pi * f
    if kind == "sine_angle":
        return A * w, w, phi + np.pi / 2
    return A, w, phi


@dataclass
class Spec:
    name: str
    bodies: list
    info: dict = field(default_factory=dict)
    dt: float = 0.01            # output interval (s)
    scales: dict | None = None  # the error's fixed scales (``large_flapping``); None: the
                                # benchmark's own (compare.py), momentum about the origin

    @property
    def children(self):
        return self.bodies[1:]

    @property
    def prescribed(self) -> list[int]:
        """Indices (into children, i.e. joint order) of the prescribed joints."""
        return [k for k, b in enumerate(self.children) if b.prescribed]

    @property
    def passive(self) -> list[int]:
        return [k for k, b in enumerate(self.children) if not b.prescribed]

    def motion(self, t):
        """Closed-form (q, qdot, qddot) of the prescribed joints at time t (arrays)."""
        q, qd, qdd = [], [], []
        for k in self.prescribed:
            a, w, psi = rate_sine(self.children[k].drive)
            q.append(-a / w * (np.cos(w * t + psi) - np.cos(psi)))
            qd.append(a * np.sin(w * t + psi))
            qdd.append(a * w * np.cos(w * t + psi))
        return np.array(q), np.array(qd), np.array(qdd)

    def sines(self):
        """``(a, w, psi)`` arrays of the prescribed joints' rate sines (:func:`rate_sine`)."""
        return np.array([rate_sine(self.children[k].drive) for k in self.prescribed],
                        float).reshape(-1, 3).T

    def springs(self):
        """(k, c) arrays of the passive joints, in ``passive`` order."""
        ks = np.array([self.children[k].drive[1] for k in self.passive])
        cs = np.array([self.children[k].drive[2] for k in self.passive])
        return ks, cs


# ---------------------------------------------------------------------------------------
# the models
# ---------------------------------------------------------------------------------------
def _body():
    return BodySpec("body", -1, inertia.cylinder(BODY["m"], radius=BODY["radius"],
                                                 length=BODY["length"], axis="x"), np.eye(4))


def base_flapping(phase_R: float = 0.0, name: str = "base_flapping") -> Spec:
    bodies = [_body()]
    for side, s, phase in (("L", 1.0, 0.0), ("R", -1.0, phase_R)):
        bodies.append(BodySpec(
            f"wing_{side}", 0, inertia.plate(WING["m"], span=WING["span"], chord=WING["chord"],
                                             span_axis="y"),
            ph.pose(xyz=(0, s * (WING["hinge"] + WING["span"] / 2), 0)),
            np.array([-s, 0.0, 0.0]), np.array([0.0, s * WING["hinge"], 0.0]),
            ("sine", AMPLITUDE, FREQUENCY, phase)))
    return Spec(name, bodies, {"phase_R_rad": phase_R, "dof": 8})


LARGE_AMPLITUDE, WING_ARM = 0.5, 0.25   # rad (angle); m, hinge to wing centre


def large_flapping(name: str = "large_flapping") -> Spec:
    """A sphere with base_flapping's wings, flapping at joint angles 0.5 sin(2 pi 2 t)."""
    body = BodySpec("body", -1, inertia.sphere(BODY["m"], BODY["radius"]), np.eye(4))
    bodies = [body]
    for side, s in (("L", 1.0), ("R", -1.0)):
        bodies.append(BodySpec(
            f"wing_{side}", 0, inertia.plate(WING["m"], span=WING["span"], chord=WING["chord"],
                                             span_axis="y"),
            ph.pose(xyz=(0, s * (WING["hinge"] + WING_ARM), 0)),
            np.array([-s, 0.0, 0.0]), np.array([0.0, s * WING["hinge"], 0.0]),
            ("sine_angle", LARGE_AMPLITUDE, FREQUENCY, 0.0)))
    Aw = LARGE_AMPLITUDE * 2 * np.pi * FREQUENCY
    m_w, I_xx = WING["m"], float(inertia.rotational(bodies[1].G)[0, 0])
    scales = {"linear": 2 * m_w * WING_ARM * Aw, "angular": 2 * (I_xx + m_w * WING_ARM ** 2) * Aw}
    return Spec(name, bodies, {"dof": 8, "angle_amplitude_rad": LARGE_AMPLITUDE,
                               "peak_rate_rad_s": Aw}, dt=0.02, scales=scales)


def chain_mass_matrix(n: int, span: float, mass: float) -> np.ndarray:
    """Mass matrix, in relative joint angles at rest, of n equal thin plates (rods for this
    motion) in a chain clamped at its first joint, rotating in their plane."""
    h, ms = span / n, mass / n
    yc, yj = (np.arange(n) + 0.5) * h, np.arange(n) * h
    lower = np.tril(np.ones((n, n)))
    Jz = lower * (yc[:, None] - yj[None, :])   # d(com_i height)/d(q_j), small angles
    return ms * Jz.T @ Jz + ms * h * h / 12 * lower.T @ lower


def chain_gains(n: int):
    M = chain_mass_matrix(n, WING["span"] - ROOT_SPAN, WING["m"] * (1 - ROOT_SPAN / WING["span"]))
    local = 1.0 / np.diag(np.linalg.inv(M))
    w0 = 2 * np.pi * F_LOCAL
    return w0 ** 2 * local, 2 * ZETA * w0 * local, M


def chain_frequencies(n: int) -> np.ndarray:
    """Natural frequencies (Hz) of one clamped passive chain, undamped, at rest."""
    import scipy.linalg
    k, _, M = chain_gains(n)
    return np.sqrt(scipy.linalg.eigh(np.diag(k), M, eigvals_only=True)) / (2 * np.pi)


def flexible(n: int) -> Spec:
    """Root section prescribed + n passive sections per side (module docstring)."""
    k, c, _ = chain_gains(n)
    flex_span = WING["span"] - ROOT_SPAN
    m_per_span = WING["m"] / WING["span"]
    bodies = [_body()]
    for side, s in (("L", 1.0), ("R", -1.0)):
        spans = [ROOT_SPAN] + [flex_span / n] * n
        parent, y_edge, prev = 0, WING["hinge"], None  # y_edge: inner edge, body frame
        for j, h in enumerate(spans):
            name = f"wing_{side}" if j == 0 else f"wing_{side}{j}"
            if prev is None:   # root section: frame in the body, joint at the hinge
                H0 = ph.pose(xyz=(0, s * (y_edge + h / 2), 0))
                point = np.array([0.0, s * y_edge, 0.0])
                drive = ("sine", AMPLITUDE, FREQUENCY, 0.0)
            else:              # in the previous section's frame, joint at its outer edge
                H0 = ph.pose(xyz=(0, s * (prev / 2 + h / 2), 0))
                point = np.array([0.0, s * prev / 2, 0.0])
                drive = ("spring", float(k[j - 1]), float(c[j - 1]))
            bodies.append(BodySpec(name, parent, inertia.plate(m_per_span * h, span=h,
                                                               chord=WING["chord"], span_axis="y"),
                                   H0, np.array([-s, 0.0, 0.0]), point, drive))
            parent, y_edge, prev = len(bodies) - 1, y_edge + h, h
    f = chain_frequencies(n)
    return Spec(f"flex_{n}", bodies, {"N": n, "dof": 6 + 2 * (n + 1),
                                      "chain_freq_hz": [float(f.min()), float(f.max())],
                                      "k_range": [float(k.min()), float(k.max())]})


def beam(n: int, f1: float = F_LOCAL, zeta: float = ZETA) -> Spec:
    """``flexible(n)`` with the passive joints of a lumped cantilever beam instead: every
    joint ``k = EI / h`` (h the section's span), EI set so that the continuous beam's first
    bending frequency is ``f1`` (Euler-Bernoulli, clamped-free: ``w1 = (beta_1 L)^2
    sqrt(EI / (mu L^4))``, beta_1 L = 1.87510), and stiffness-proportional damping
    ``c = 2 zeta / w1 k``. As N grows the low modes converge to the beam's and the highest
    grows like N^2: a stiff chain, the case for BDF and its Newton systems (``flexible``
    keeps every mode below 7.3 Hz)."""
    spec = flexible(n)
    span = WING["span"] - ROOT_SPAN
    mu = WING["m"] / WING["span"]
    w1 = 2 * np.pi * f1
    EI = (w1 / 1.87510407 ** 2) ** 2 * mu * span ** 4
    k = EI / (span / n)
    for b in spec.children:
        if not b.prescribed:
            b.drive = ("spring", k, 2 * zeta / w1 * k)
    return Spec(f"beam_{n}", spec.bodies, {"N": n, "dof": spec.info["dof"], "EI": EI, "k": k})


def catalogue(ns=(1, 2, 4, 8, 16, 32, 64)) -> list[Spec]:
    return [base_flapping(), base_flapping(-np.pi / 2, "base_flapping_roll"), large_flapping()] + \
        [flexible(n) for n in ns]


# ---------------------------------------------------------------------------------------
# phocp
# ---------------------------------------------------------------------------------------
def phocp_model(spec: Spec) -> ph.Model:
    m = ph.Model(spec.name, gravity=0.0)
    root = spec.bodies[0]
    m.parent(root.name, inertia=root.G, pose=root.H0)
    for b in spec.children:
        if b.prescribed:   # as a user would write it: the sine of the rate, or of the angle
            kind, A, f, phi = b.drive
            drive = ph.Velocity(ph.profiles.sine(amplitude=A, frequency=f, phase=phi,
                                                 quantity="angle" if kind == "sine_angle"
                                                 else "rate"))
        else:
            drive = ph.SpringDamper(b.drive[1], b.drive[2])
        m.child(b.name, parent=spec.bodies[b.parent].name,
                joint=ph.Revolute(axis=tuple(b.axis), point=tuple(b.point)),
                inertia=b.G, pose=b.H0, drive=drive)
    return m


# ---------------------------------------------------------------------------------------
# Pinocchio
# ---------------------------------------------------------------------------------------
def _trans(p):
    return lie.homogeneous(np.eye(3), p)


def pinocchio_model(spec: Spec):
    """(model, joint ids, E): E[k] is body k's frame in its Pinocchio joint frame.

    Pinocchio's joint axis passes through its joint frame's origin, so child c's joint
    frame is its parent's body frame moved to the joint point p, and c's body frame sits at
    ``E_c = Trans(-p) H_p_c(0)`` in it (as in tests/test_pinocchio.py)."""
    import pinocchio as pin
    model = pin.Model()
    model.gravity.linear = np.zeros(3)
    jid, E = [], []
    for k, b in enumerate(spec.bodies):
        if b.parent < 0:
            j = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3(b.H0), b.name)
            E.append(np.eye(4))
        else:
            placement = E[b.parent] @ _trans(b.point)
            j = model.addJoint(jid[b.parent], pin.JointModelRevoluteUnaligned(b.axis),
                               pin.SE3(placement), b.name)
            E.append(_trans(-b.point) @ b.H0)
        model.appendBodyToJoint(j, pin.Inertia(b.mass, b.com, b.J_c), pin.SE3(E[k]))
        jid.append(j)
    assert [model.joints[j].idx_v for j in jid[1:]] == list(range(6, model.nv))
    return model, jid, E


# ---------------------------------------------------------------------------------------
# MuJoCo
# ---------------------------------------------------------------------------------------
def _v(x):
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


def mujoco_xml(spec: Spec, timestep: float = 1e-3) -> str:
    """MJCF of the spec. Body frames are phocp's body frames; a hinge's pos and axis are in
    its own body's frame, ``H0^-1 point`` and ``R0^T axis``. Joint springs rest at 0."""
    kids = {i: [k for k, b in enumerate(spec.bodies) if b.parent == i]
            for i in range(len(spec.bodies))}
    lines = []

    def body(i, depth):
        b = spec.bodies[i]
        pad = "  " * depth
        quat = lie.R_to_quat(b.H0[:3, :3])
        lines.append(f'{pad}<body name="{b.name}" pos="{_v(b.H0[:3, 3])}" quat="{_v(quat)}">')
        if b.parent < 0:
            lines.append(f'{pad}  <freejoint name="{b.name}"/>')
        else:
            Hinv = lie.H_inv(b.H0)
            pos = Hinv[:3, :3] @ b.point + Hinv[:3, 3]
            axis = b.H0[:3, :3].T @ b.axis
            extra = f' stiffness="{b.drive[1]:.17g}" damping="{b.drive[2]:.17g}"' \
                if not b.prescribed else ""
            lines.append(f'{pad}  <joint name="{b.name}" type="hinge" pos="{_v(pos)}" '
                         f'axis="{_v(axis)}" springref="0" armature="0"{extra}/>')
        J = b.J_c
        if np.abs(J - np.diag(np.diag(J))).max() <= 1e-15 * np.abs(J).max():
            # principal axes = body axes; a thin plate has I3 = I1 + I2 exactly, which
            # MuJoCo's triangle check must see exactly (not one ulp over)
            d = np.diag(J).copy()
            k = int(np.argmax(d))
            d[k] = min(d[k], d.sum() - d[k])
            spec_inertia = f'diaginertia="{_v(d)}"'
        else:
            spec_inertia = f'fullinertia="{_v([J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]])}"'
        lines.append(f'{pad}  <inertial pos="{_v(b.com)}" mass="{b.mass:.17g}" {spec_inertia}/>')
        for k in kids[i]:
            body(k, depth + 1)
        lines.append(f"{pad}</body>")

    body(0, 2)
    first_joint = spec.children[0].name
    return "\n".join([
        f'<mujoco model="{spec.name}">',
        '  <compiler angle="radian" autolimits="true" balanceinertia="false" boundmass="0" '
        'boundinertia="0"/>',
        f'  <option timestep="{timestep:.17g}" integrator="RK4" gravity="0 0 0">',
        '    <flag contact="disable" constraint="disable" equality="disable" limit="disable" '
        'frictionloss="disable" energy="enable" autoreset="disable"/>',
        '  </option>',
        '  <worldbody>', *lines, '  </worldbody>',
        '  <actuator>',
        # activations integrate the drive and damper power (ctrl) within RK4; zero gain: no force
        f'    <general name="work_drive" joint="{first_joint}" dyntype="integrator" '
        'gaintype="fixed" gainprm="0" biastype="none" ctrllimited="false" actlimited="false"/>',
        f'    <general name="work_damper" joint="{first_joint}" dyntype="integrator" '
        'gaintype="fixed" gainprm="0" biastype="none" ctrllimited="false" actlimited="false"/>',
        '  </actuator>',
        '</mujoco>'])
