"""base_flapping written by hand in CasADi and integrated with CVODES: the baseline phocp
is measured against ("the same dynamics written by hand", issue 6).

What a careful researcher would write without phocp, reading every number from the
:class:`~models.Spec` of ``models.base_flapping`` (or ``base_flapping_roll``,
``large_flapping``): a
free-floating body and two plate wings on revolute joints whose angles are prescribed in
closed form. Conventions (the same as phocp's, so the outputs compare directly): a twist is
``T = (omega, v)``, a wrench ``(tau, f)``; ``H_a_b`` is the pose of b in a; ``T_c`` is c's
twist in its own frame; ``G_c`` its 6x6 inertia about its frame, so its momentum is
``G_c T_c``.

State (14): body quaternion ``(w, x, y, z)``, body position in the world, body twist
``T_b``, and the drive work ``W``. For wing i, with the joint's unit twist ``S_i`` in the
body frame (axis ``a`` through point ``c``: ``S_i = (a, c x a)``) and its prescribed
angle ``q_i(t)`` (and rate, acceleration):

    H_b_i   = exp(S_i q_i) H_b_i(0)         (a rotation about the hinge line)
    A_i     = Ad(H_b_i^-1),  X_i = Ad(H_b_i(0)^-1) S_i      (X_i: the axis in the wing frame)
    T_i     = A_i T_b + X_i qd_i
    dT_i/dt = A_i dT_b/dt + c_i,   c_i = X_i qdd_i + ad(T_i) X_i qd_i

Newton-Euler for the body with the wings' inertial wrenches brought to its frame,
``G_b dT_b/dt - ad(T_b)^T G_b T_b = -sum_i A_i^T (G_i dT_i/dt - ad(T_i)^T G_i T_i)``, gives
the body's twist rate from the composite inertia (a 6x6 solve, an unrolled LDL^T here):

    (G_b + sum_i A_i^T G_i A_i) dT_b/dt = ad(T_b)^T G_b T_b
                                          + sum_i A_i^T (ad(T_i)^T G_i T_i - G_i c_i)

The drive torque is the hinge's share of wing i's wrench,
``tau_i = X_i^T (G_i dT_i/dt - ad(T_i)^T G_i T_i)``, and ``dW/dt = sum_i tau_i qd_i``, so
the energy balance ``K(t) - K(0) = W(t)`` is integrated under error control, as the other
tools do. Zero gravity, no springs: E = K. Outputs (evaluated after the run, not timed):
kinetic energy, the tree's world momentum ``Ad(H_0_b^-1)^T (G_b T_b + sum A_i^T G_i T_i)``
(angular about the world origin, linear), the body's own, the tree's centre of mass and
every pose.

Integration: ``casadi.integrator("cvodes", ...)`` on the output grid, Adams with a
fixed-point corrector (no Jacobian; faster than Newton on these non-stiff dynamics),
rtol with atol = rtol*1e-4 as for the other tools. The right-hand side is SX throughout;
with ``codegen`` it is turned into C by CasADi's code generator, compiled with the system C
compiler (``-O2``, as phocp's) into a shared library (in a temporary directory, so each
process compiles afresh) and loaded with ``casadi.external``.

    python benchmarks/handwritten.py     # the right-hand side's size and a few timings
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from models import Spec, rate_sine

FLAGS = ("-O2", "-shared", "-fPIC")


# ---------------------------------------------------------------------------------------
# a few SE(3) helpers, written out (SX or numbers)
# ---------------------------------------------------------------------------------------
def skew(w):
    return ca.vertcat(ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]),
                      ca.horzcat(-w[1], w[0], 0))


def Ad_inv(R, o):
    """Adjoint of the inverse pose, ``[[R^T, 0], [-R^T o~, R^T]]``."""
    Rt = R.T
    return ca.vertcat(ca.horzcat(Rt, ca.SX.zeros(3, 3)), ca.horzcat(-Rt @ skew(o), Rt))


def ad(T):
    w, v = T[:3], T[3:]
    return ca.vertcat(ca.horzcat(skew(w), ca.SX.zeros(3, 3)), ca.horzcat(skew(v), skew(w)))


def rodrigues(a, q):
    """Rotation by angle q about the unit axis a."""
    A = skew(a)
    return ca.SX.eye(3) + ca.sin(q) * A + (1 - ca.cos(q)) * (A @ A)


def quat_R(qt):
    """Rotation of a quaternion (w, x, y, z), normalised on the way."""
    w, x, y, z = qt[0], qt[1], qt[2], qt[3]
    s = 2 / (w * w + x * x + y * y + z * z)
    return ca.vertcat(
        ca.horzcat(1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)),
        ca.horzcat(s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x)),
        ca.horzcat(s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y)))


def quat_rate(qt, w):
    """``dq/dt = 1/2 q (x) (0, w)``, w the body angular velocity."""
    return 0.5 * ca.vertcat(-qt[1] * w[0] - qt[2] * w[1] - qt[3] * w[2],
                            qt[0] * w[0] + qt[2] * w[2] - qt[3] * w[1],
                            qt[0] * w[1] - qt[1] * w[2] + qt[3] * w[0],
                            qt[0] * w[2] + qt[1] * w[1] - qt[2] * w[0])


def R_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (numbers)."""
    w = np.sqrt(max(0.0, 1 + np.trace(R))) / 2
    if w > 1e-3:
        q = np.array([w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                      (R[1, 0] - R[0, 1]) / (4 * w)])
    else:  # a half turn: from the largest diagonal entry
        k = int(np.argmax(np.diag(R)))
        i, j = (k + 1) % 3, (k + 2) % 3
        s = np.sqrt(1 + R[k, k] - R[i, i] - R[j, j]) * 2
        q = np.zeros(4)
        q[0], q[1 + k] = (R[j, i] - R[i, j]) / s, s / 4
        q[1 + i], q[1 + j] = (R[i, k] + R[k, i]) / s, (R[j, k] + R[k, j]) / s
    return q if q[0] >= 0 else -q


def ldl_solve(M, b):
    """``M^-1 b`` for a symmetric positive definite M, by an unrolled LDL^T (SX)."""
    n = M.shape[0]
    L = [[None] * n for _ in range(n)]
    D = [None] * n
    for j in range(n):
        D[j] = M[j, j] - sum(L[j][k] * L[j][k] * D[k] for k in range(j))
        for i in range(j + 1, n):
            L[i][j] = (M[i, j] - sum(L[i][k] * L[j][k] * D[k] for k in range(j))) / D[j]
    y = [None] * n
    for i in range(n):
        y[i] = b[i] - sum(L[i][k] * y[k] for k in range(i))
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = y[i] / D[i] - sum(L[k][i] * x[k] for k in range(i + 1, n))
    return ca.vertcat(*x)


# ---------------------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------------------
def check(spec: Spec) -> None:
    """The hand-written model covers a body with prescribed revolute wings only."""
    if spec.bodies[0].parent != -1 or any(b.parent != 0 or not b.prescribed
                                          for b in spec.children):
        raise ValueError(f"handwritten: {spec.name} is not a body with prescribed wings "
                         f"(base_flapping, base_flapping_roll and large_flapping are)")


def build(spec: Spec) -> dict:
    """SX expressions of the dynamics: ``{"t", "x", "ode", "outputs", "x0", "layout"}``."""
    check(spec)
    t = ca.SX.sym("t")
    quat, p_0_b, T_b, W = ca.SX.sym("quat", 4), ca.SX.sym("p_0_b", 3), ca.SX.sym("T_b", 6), \
        ca.SX.sym("W")
    x = ca.vertcat(quat, p_0_b, T_b, W)
    body = spec.bodies[0]
    G_b = ca.DM(body.G)

    # the wings: pose, twist and the acceleration terms that do not depend on dT_b/dt
    M = G_b
    rhs = ad(T_b).T @ (G_b @ T_b)
    h_b = G_b @ T_b                        # the tree's momentum in the body frame
    mass, first = body.mass, body.mass * ca.DM(body.com)   # first moment of mass, body frame
    K = 0.5 * ca.dot(T_b, G_b @ T_b)
    wings, poses = [], {}
    for i in spec.prescribed:
        wing = spec.children[i]
        amp, omega, phase = rate_sine(wing.drive)      # qdot = amp sin(omega t + phase)
        q = -amp / omega * (ca.cos(omega * t + phase) - np.cos(phase))
        qd = amp * ca.sin(omega * t + phase)
        qdd = amp * omega * ca.cos(omega * t + phase)
        a, c = np.asarray(wing.axis, float), np.asarray(wing.point, float)
        S_b = np.concatenate([a, np.cross(c, a)])
        R0, o0 = wing.H0[:3, :3], wing.H0[:3, 3]
        R_q = rodrigues(ca.DM(a), q)
        R_b_i = R_q @ ca.DM(R0)
        o_b_i = R_q @ ca.DM(o0) + ca.DM(c) - R_q @ ca.DM(c)
        X_i = Ad_inv(ca.DM(R0), ca.DM(o0)) @ ca.DM(S_b)   # constant: S_b is fixed by its exp
        A_i = Ad_inv(R_b_i, o_b_i)
        G_i = ca.DM(wing.G)
        T_i = A_i @ T_b + X_i * qd
        c_i = X_i * qdd + ad(T_i) @ (X_i * qd)
        bias_i = ad(T_i).T @ (G_i @ T_i)
        AG = A_i.T @ G_i
        M = M + AG @ A_i
        rhs = rhs + A_i.T @ bias_i - AG @ c_i
        h_b = h_b + AG @ T_i
        K = K + 0.5 * ca.dot(T_i, G_i @ T_i)
        mass, first = mass + wing.mass, first + wing.mass * (R_b_i @ ca.DM(wing.com) + o_b_i)
        wings.append((A_i, G_i, X_i, T_i, c_i, bias_i, qd))
        poses[wing.name] = (R_b_i, o_b_i)

    dT_b = ldl_solve(M, rhs)
    power = 0
    for A_i, G_i, X_i, T_i, c_i, bias_i, qd in wings:
        wrench_i = G_i @ (A_i @ dT_b + c_i) - bias_i
        power = power + ca.dot(X_i, wrench_i) * qd
    R_0_b = quat_R(quat)
    ode = ca.vertcat(quat_rate(quat, T_b[:3]), R_0_b @ T_b[3:], dT_b, power)

    # outputs: kinetic energy, work, world momenta (tree, body), every pose (row-major 4x4)
    A_0 = Ad_inv(R_0_b, p_0_b).T           # wrenches in the body frame -> world
    H = {body.name: (R_0_b, p_0_b)}
    for name, (R, o) in poses.items():
        H[name] = (R_0_b @ R, R_0_b @ o + p_0_b)
    out = [K, W, A_0 @ h_b, A_0 @ (G_b @ T_b), R_0_b @ first / mass + p_0_b]
    layout = {"K": 1, "W": 1, "P": 6, "P_body": 6, "com": 3}
    for name, (R, o) in H.items():
        out.append(ca.reshape(ca.horzcat(R, o).T, 12, 1))
        layout[f"H:{name}"] = 12
    x0 = np.concatenate([R_to_quat(body.H0[:3, :3]), body.H0[:3, 3], np.zeros(7)])
    return {"t": t, "x": x, "ode": ode, "outputs": ca.vertcat(*out), "layout": layout, "x0": x0}


def compile_c(f: ca.Function, directory: Path) -> ca.Function:
    """``f`` as C (with its Jacobian), built by the system compiler and loaded back."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise RuntimeError("handwritten: no C compiler for codegen")
    key = hashlib.sha256((f.serialize() + ca.__version__).encode()).hexdigest()[:16]
    name = f"{f.name()}_{key}"
    lib = directory / f"{name}.so"
    if not lib.exists():
        cg = ca.CodeGenerator(f"{name}.c")
        cg.add(f)
        cg.add(f.jacobian())
        cg.generate(str(directory) + os.sep)
        subprocess.run([cc, *FLAGS, str(directory / f"{name}.c"), "-o", str(lib), "-lm"],
                       check=True, capture_output=True)
    return ca.external(f.name(), str(lib))


class Handwritten:
    """The model's functions and integrators over a fixed output grid."""

    def __init__(self, spec: Spec):
        d = build(spec)
        self.spec, self.x0, self.layout = spec, d["x0"], d["layout"]
        zero = ca.SX(0, 1)
        self.dae = ca.Function("flapping_ode", [d["t"], d["x"], zero, zero, zero],
                               [d["ode"], zero, zero, zero], ca.dyn_in(), ca.dyn_out())
        self.outputs = ca.Function("flapping_outputs", [d["t"], d["x"]], [d["outputs"]])
        self._compiled = None
        self._dir = None      # the C and the library, removed when the process ends

    def compile(self) -> float:
        """Generate and build the right-hand side's C; seconds taken."""
        t0 = time.perf_counter()
        if self._compiled is None:
            self._dir = tempfile.TemporaryDirectory(prefix="handwritten-cvodes-")
            self._compiled = compile_c(self.dae, Path(self._dir.name))
        return time.perf_counter() - t0

    def integrator(self, grid: np.ndarray, rtol: float, atol: float, codegen: bool,
                   iteration: str = "functional", max_steps: int = 100000) -> ca.Function:
        """CVODES (Adams) from 0 with outputs at ``grid[1:]``."""
        f = self._compiled if codegen else self.dae
        if f is None:
            raise RuntimeError("handwritten: call compile() before codegen=True")
        opts = {"abstol": atol, "reltol": rtol, "max_num_steps": max_steps,
                "linear_multistep_method": "adams", "nonlinear_solver_iteration": iteration,
                "show_eval_warnings": False, "disable_internal_warnings": True}
        return ca.integrator("flapping", "cvodes", f, 0.0, grid[1:], opts)

    def sample(self, t: np.ndarray, X: np.ndarray) -> dict:
        """Outputs at the samples: ``{"K", "W", "P", "P_body", "com", "H:<body>"}``, shaped (N, ...)."""
        Y = np.array(self.outputs.map(len(t))(t[None, :], X.T)).T
        out, s = {}, 0
        for key, n in self.layout.items():
            block = Y[:, s:s + n]
            if key.startswith("H:"):
                H = np.zeros((len(t), 4, 4))
                H[:, :3, :] = block.reshape(-1, 3, 4)
                H[:, 3, 3] = 1.0
                block = H
            out[key] = block[:, 0] if n == 1 else block
            s += n
        return out


def main() -> None:
    import models
    spec = models.base_flapping()
    hw = Handwritten(spec)
    print(f"right-hand side: {hw.dae.n_instructions()} instructions; "
          f"compile {hw.compile():.2f} s")
    grid = np.linspace(0, 20, 2001)
    for codegen in (False, True):
        for iteration in ("functional", "newton"):
            for rtol in (1e-7, 1e-10):
                F = hw.integrator(grid, rtol, rtol * 1e-4, codegen, iteration)
                walls = []
                for _ in range(5):
                    t0 = time.perf_counter()
                    F(x0=hw.x0)
                    walls.append(time.perf_counter() - t0)
                print(f"codegen {codegen!s:5} {iteration:10s} rtol {rtol:.0e}: "
                      f"median {np.median(walls) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
