"""One :class:`~models.Spec`, four simulators, one output: a :class:`Run`.

Every runner integrates the spec from t = 0 to ``t_final`` and samples it every ``dt``.
``wall_s`` times only that (phocp: the ``phocp.simulate`` call, which also evaluates all of
phocp's outputs; MuJoCo: the stepping loop, copying the state at each sample; Pinocchio:
``solve_ivp``; hand-written CasADi: the CVODES integrator's call and its states as numpy,
no outputs). Building the model (``setup_s``), compiling it (phocp's first call, the
hand-written model's ``compile_s``) and turning the samples into energies and momenta
(:meth:`Run.finish`, not timed) are separate.

- phocp: ``phocp.simulate(system, t_final, dt, rtol, atol=rtol*1e-4, method, compile=True)``:
  the integrators run C compiled from the model (``phocp.compile``, cached on disk; the
  first call, which compiles, is :meth:`PhocpSim.warm`, reported apart). Method "default":
  ``phocp.simulate(system, t_final, dt, rtol)``, everything else as a user gets it. phocp keeps an
  integrator per System and setting, so only a setting's first run builds one.
- MuJoCo (``mujoco``): RK4 at a fixed timestep. The prescribed joints follow their closed-form
  acceleration through the torque computed in the control callback (called at every RK4
  stage), from the full equations with the base and passive rows unactuated:
  with ``a0 = M^-1 (qfrc_passive - qfrc_bias)`` and ``Y = M^-1 B`` (B the prescribed
  columns), ``tau = (B^T Y)^-1 (qdd_des - B^T a0)``, applied as ``qfrc_applied``. Two
  integrator actuators of zero gain carry the drive power ``tau . qdot`` and the damper
  power ``-sum c qdot^2`` as ``ctrl``, so their activations are the work, integrated by
  RK4 with the state.
- Pinocchio (``pin``) + scipy: state = base quaternion (w, x, y, z), position, local base
  velocity (v, omega), passive q and qdot, and the work; prescribed joints in closed form.
  The right-hand side: ``b = rnea(q, v, [0, qdd_P, 0])``, ``M = crba(q)``; the base and
  passive accelerations solve ``M_UU a_U = tau_U - b_U`` (Cholesky), the prescribed torque
  is ``M_PU a_U + b_P``. ``solve_ivp`` DOP853 at rtol, atol = rtol*1e-4.
- casadi (hand-written, base_flapping and base_flapping_roll only): the equations written
  out in CasADi SX (``handwritten.py``: quaternion, position, body twist and drive work;
  the body's twist rate from the composite inertia), C generated and compiled once
  (``compile_s``), ``casadi.integrator("cvodes")`` Adams at rtol, atol = rtol*1e-4 on the
  output grid, with a fixed-point or a Newton corrector (the setting's ``method``). Like
  phocp it keeps its integrator per setting.

Energy: kinetic + spring potential; work: drives plus dampers. Momentum: the tree's total
spatial momentum in the world frame (angular about the world origin, linear).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

import phocp as ph

from models import Spec, mujoco_xml, phocp_model, pinocchio_model

T_FINAL = 20.0   # s simulated; the output interval is the spec's dt


@dataclass
class Run:
    tool: str
    model: str
    setting: dict
    wall_s: float
    t: np.ndarray
    E: np.ndarray = None          # kinetic + potential
    K: np.ndarray = None          # kinetic
    W: np.ndarray = None          # work of drives and dampers since t = 0
    P: np.ndarray = None          # (N, 6) total world momentum (angular about origin, linear)
    P_body: np.ndarray = None     # (N, 6) the root body's own world momentum
    H_body: np.ndarray = None     # (N, 4, 4) root pose
    H_final: dict = field(default_factory=dict)   # every body's pose at the last sample
    com: np.ndarray = None        # (N, 3) the tree's centre of mass, world
    ok: bool = True
    message: str = ""
    raw: object = None

    def errors(self, peak_kinetic: float, exchanged: float, fixed: dict | None = None) -> dict:
        """Energy residual / peak kinetic energy, momentum drift / exchanged momentum, and
        their worst (the benchmark's error). ``fixed`` (a spec's ``scales``): the linear
        momentum's drift over ``fixed["linear"]`` and the angular momentum's about the centre
        of mass over ``fixed["angular"]`` instead (``exchanged`` unused)."""
        if not self.ok:
            return {"energy": np.inf, "momentum": np.inf, "error": np.inf}
        eb = float(np.max(np.abs(self.E - self.E[0] - self.W)) / peak_kinetic)
        if fixed is None:
            md = float(np.max(np.abs(self.P - self.P[0])) / exchanged)
            return {"energy": eb, "momentum": md, "error": max(eb, md)}
        p = self.P[:, 3:]
        L_c = self.P[:, :3] - np.cross(self.com, p)          # about the centre of mass
        lin = float(np.max(np.abs(p - p[0])) / fixed["linear"])
        ang = float(np.max(np.abs(L_c - L_c[0])) / fixed["angular"])
        return {"energy": eb, "momentum": max(lin, ang), "linear": lin, "angular": ang,
                "error": max(eb, lin, ang)}


# ---------------------------------------------------------------------------------------
# phocp
# ---------------------------------------------------------------------------------------
class PhocpSim:
    tool = "phocp"

    def __init__(self, spec: Spec, compile_idas: bool = True):
        self.spec = spec
        self.compile_idas = compile_idas
        t0 = time.perf_counter()
        self.system = ph.assemble(phocp_model(spec))
        self.setup_s = time.perf_counter() - t0
        self.nz = len(self.system.z_names)

    def warm(self, method: str) -> float:
        """Build what phocp caches on first use (the explicit form for CVODES) and compile
        the method's dynamics and the output functions to C (unless phocp's disk cache has
        them); seconds."""
        kw = {} if method == "default" else {"atol": 1e-10, "method": method,
                                             "compile": self.compiles(method)}
        t0 = time.perf_counter()
        res = ph.simulate(self.system, 0.02, 0.01, rtol=1e-6, **kw)
        res.data  # the outputs are computed (and compiled) when first read: here, not in a run
        return time.perf_counter() - t0

    def compiles(self, method: str) -> bool:
        """CVODES always runs compiled C (its dynamics alone); IDAS, whose C holds the DAE's
        Jacobian too, only where ``compile_idas``."""
        return method != "idas" or self.compile_idas

    def run(self, rtol: float, method: str = "auto", t_final=T_FINAL, dt=None) -> Run:
        """That method at atol = rtol*1e-4, compiled as :meth:`compiles` says; or
        ``method="default"``: what a user gets who gives only rtol (phocp's default atol,
        method and compile)."""
        dt = self.spec.dt if dt is None else dt
        kw = {} if method == "default" else {"atol": rtol * 1e-4, "method": method,
                                             "compile": self.compiles(method)}
        setting = {"method": method, "rtol": rtol, **kw}
        t0 = time.perf_counter()
        try:
            res = ph.simulate(self.system, t_final, dt, rtol=rtol, progress=False, **kw)
        except ph.SimulationError as exc:
            wall = time.perf_counter() - t0
            return Run(self.tool, self.spec.name, setting, wall, np.zeros(0), ok=False,
                       message=str(exc).split("(")[0].strip() + f" at t = {exc.t_reached:g}")
        wall = time.perf_counter() - t0
        setting.update(ran=res.meta["method"], compiled=res.meta["compiled"], atol=res.meta["atol"])
        return Run(self.tool, self.spec.name, setting, wall, res.t, raw=res)

    def finish(self, r: Run) -> Run:
        res = r.raw
        if res is None or not r.ok:
            return r
        root = self.spec.bodies[0].name
        r.K = res.kinetic()
        r.E = r.K + res.potential()
        r.W = res.work()
        r.P = res.total_momentum()
        r.P_body = res.momentum(root, "world")
        r.H_body = res.pose(root)
        r.H_final = {b.name: res.pose(b.name)[-1] for b in self.spec.bodies}
        r.com = res.centre_of_mass()
        r.raw = None
        return r


# ---------------------------------------------------------------------------------------
# MuJoCo
# ---------------------------------------------------------------------------------------
class MujocoSim:
    tool = "mujoco"

    def __init__(self, spec: Spec):
        import mujoco
        self.mj = mujoco
        self.spec = spec
        t0 = time.perf_counter()
        self.m = mujoco.MjModel.from_xml_string(mujoco_xml(spec))
        self.d = mujoco.MjData(self.m)
        self.setup_s = time.perf_counter() - t0
        m = self.m
        jnt = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, b.name) for b in spec.children]
        self.dof = np.array([m.jnt_dofadr[j] for j in jnt])
        self.qadr = np.array([m.jnt_qposadr[j] for j in jnt])
        self.bid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b.name) for b in spec.bodies]
        self.P = self.dof[spec.prescribed]
        self.Pq = self.qadr[spec.prescribed]
        self.U = self.dof[spec.passive]
        _, self.c = spec.springs() if spec.passive else (None, np.zeros(0))
        self.A, self.w, self.phi = spec.sines()       # qdot = A sin(w t + phi)
        self.Aw = self.A * self.w
        nP = len(self.P)
        self.Y = np.zeros((1 + nP, m.nv))
        self.Y[1 + np.arange(nP), self.P] = 1.0
        self.X = np.zeros_like(self.Y)

    def _control(self, m, d):
        qdd = self.Aw * np.cos(self.w * d.time + self.phi)
        Y, X, P = self.Y, self.X, self.P
        np.subtract(d.qfrc_passive, d.qfrc_bias, out=Y[0])
        self.mj.mj_solveM(m, d, X, Y)              # X = M^-1 [f, e_P...] (MuJoCo's own LDL)
        rhs = qdd - X[0, P]
        if len(P) == 2:                            # (B^T M^-1 B) tau = qdd - B^T a0, 2x2
            a, b, c, e = X[1, P[0]], X[1, P[1]], X[2, P[0]], X[2, P[1]]
            det = a * e - b * c
            tau = np.array([(e * rhs[0] - c * rhs[1]) / det, (a * rhs[1] - b * rhs[0]) / det])
        else:
            tau = np.linalg.solve(X[1:, P].T, rhs)
        d.qfrc_applied[P] = tau
        qv = d.qvel
        d.ctrl[0] = tau @ qv[P]
        if len(self.U):
            vU = qv[self.U]
            d.ctrl[1] = -np.dot(self.c, vU * vU)

    def reset(self, timestep: float):
        m, d = self.m, self.d
        m.opt.timestep = timestep
        self.mj.mj_resetData(m, d)
        d.qvel[self.P] = self.A * np.sin(self.phi)      # prescribed rates at t = 0
        return d

    def run(self, timestep: float, t_final=T_FINAL, dt=None) -> Run:
        mj, m = self.mj, self.m
        dt = self.spec.dt if dt is None else dt
        n_sub = int(round(dt / timestep))
        assert abs(n_sub * timestep - dt) < 1e-12 * dt, "dt must be a multiple of the timestep"
        n = int(round(t_final / dt))
        setting = {"integrator": "RK4", "timestep": timestep}
        t0 = time.perf_counter()
        d = self.reset(timestep)
        mj.set_mjcb_control(self._control)
        try:
            Q = np.empty((n + 1, m.nq))
            V = np.empty((n + 1, m.nv))
            A = np.empty((n + 1, m.na))
            Q[0], V[0], A[0] = d.qpos, d.qvel, d.act
            bad = d.warning[mj.mjtWarning.mjWARN_BADQACC]
            for k in range(1, n + 1):
                mj.mj_step(m, d, n_sub)
                Q[k], V[k], A[k] = d.qpos, d.qvel, d.act
                if k % 100 == 0 and bad.number:      # RK4 went unstable (no auto-reset)
                    break
        finally:
            mj.set_mjcb_control(None)
        wall = time.perf_counter() - t0
        ok = bool(not bad.number and np.all(np.isfinite(Q)) and np.all(np.isfinite(V)))
        return Run(self.tool, self.spec.name, setting, wall, np.linspace(0, n * dt, n + 1),
                   ok=ok, message="" if ok else f"unstable at t = {d.time:.3g} s", raw=(Q, V, A))

    def finish(self, r: Run) -> Run:
        if not r.ok:
            return r
        mj, m = self.mj, self.m
        Q, V, A = r.raw
        d = mj.MjData(m)
        N = len(r.t)
        E, K, P, H = np.empty(N), np.empty(N), np.empty((N, 6)), np.empty((N, 4, 4))
        Pb, Tb, C = np.empty((N, 6)), np.empty(6), np.empty((N, 3))
        root = self.bid[0]
        G = self.spec.bodies[0].G
        for k in range(N):
            d.qpos[:], d.qvel[:] = Q[k], V[k]
            mj.mj_forward(m, d)          # no control callback here: energies need q, v only
            mj.mj_subtreeVel(m, d)
            E[k], K[k] = d.energy[0] + d.energy[1], d.energy[1]
            p = m.body_subtreemass[0] * d.subtree_linvel[0]
            P[k, 3:] = p
            P[k, :3] = d.subtree_angmom[0] + np.cross(d.subtree_com[0], p)
            C[k] = d.subtree_com[0]
            H[k] = np.eye(4)
            H[k, :3, :3] = d.xmat[root].reshape(3, 3)
            H[k, :3, 3] = d.xpos[root]
            mj.mj_objectVelocity(m, d, mj.mjtObj.mjOBJ_XBODY, root, Tb, 1)  # (omega, v) local
            Pb[k] = _world_momentum(H[k], G, Tb)
        r.E, r.K, r.W, r.P, r.P_body, r.H_body, r.com = E, K, A.sum(axis=1), P, Pb, H, C
        r.H_final = {}
        for b, i in zip(self.spec.bodies, self.bid):
            Hb = np.eye(4)
            Hb[:3, :3], Hb[:3, 3] = d.xmat[i].reshape(3, 3), d.xpos[i]
            r.H_final[b.name] = Hb
        r.raw = None
        return r


# ---------------------------------------------------------------------------------------
# Pinocchio + scipy
# ---------------------------------------------------------------------------------------
def _world_momentum(H, G, T):
    """A body's momentum (angular about the world origin, linear) in world axes, from its
    pose H, inertia G and body twist T = (omega, v): ``Ad(H^-1)^T G T`` (phocp's)."""
    from phocp import lie
    return lie.Ad(lie.H_inv(H)).T @ (G @ T)


def _quat_R(qt):
    w, x, y, z = qt / np.linalg.norm(qt)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


class PinocchioSim:
    tool = "pinocchio"

    def __init__(self, spec: Spec):
        import pinocchio as pin
        import scipy.integrate
        import scipy.linalg
        self.pin, self.solve_ivp, self.sl = pin, scipy.integrate.solve_ivp, scipy.linalg
        self.spec = spec
        t0 = time.perf_counter()
        self.model, self.jid, self.E = pinocchio_model(spec)
        self.data = self.model.createData()
        self.setup_s = time.perf_counter() - t0
        nv = self.model.nv
        self.Pv = 6 + np.array(spec.prescribed, dtype=int)
        self.Uv = np.concatenate([np.arange(6), 6 + np.array(spec.passive, dtype=int)]).astype(int)
        self.k, self.c = spec.springs() if spec.passive else (np.zeros(0), np.zeros(0))
        self.nU = len(spec.passive)
        self.nv = nv
        self.Pq = 7 + np.array(spec.prescribed, dtype=int)    # revolute: idx_q = idx_v + 1
        self.Uq = 7 + np.array(spec.passive, dtype=int)
        self.A, self.w, self.phi = spec.sines()       # qdot = A sin(w t + phi)
        self._q, self._v, self._a = np.zeros(self.model.nq), np.zeros(nv), np.zeros(nv)
        self._tauU = np.zeros(len(self.Uv))
        self._dy = np.zeros(13 + 2 * self.nU + 1)
        Mt = pin.crba(self.model, self.data, pin.neutral(self.model))
        self._upper_only = not np.allclose(Mt, Mt.T)
        H0 = spec.bodies[0].H0
        from phocp import lie
        self.y0 = np.concatenate([lie.R_to_quat(H0[:3, :3]), H0[:3, 3], np.zeros(6),
                                  np.zeros(2 * self.nU), [0.0]])

    def config(self, t, y):
        """Pinocchio (q, v) at (t, y), and the prescribed rates and accelerations."""
        nU = self.nU
        wt = self.w * t + self.phi
        qt = y[:4] / np.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2 + y[3] ** 2)
        q, v = self._q, self._v
        q[:3] = y[4:7]
        q[3:6], q[6] = qt[1:], qt[0]                    # Pinocchio: (x, y, z, w)
        q[self.Pq] = -self.A / self.w * (np.cos(wt) - np.cos(self.phi))
        q[self.Uq] = y[13:13 + nU]
        v[:6] = y[7:13]
        vP = self.A * np.sin(wt)
        v[self.Pv] = vP
        v[self.Uv[6:]] = y[13 + nU:13 + 2 * nU]
        return q, v, vP, self.A * self.w * np.cos(wt)

    def rhs(self, t, y):
        pin, model, data = self.pin, self.model, self.data
        q, v, vP, aP = self.config(t, y)
        nU = self.nU
        qU, vU = y[13:13 + nU], y[13 + nU:13 + 2 * nU]
        a = self._a
        a[self.Pv] = aP
        b = pin.rnea(model, data, q, v, a)
        M = pin.crba(model, data, q)
        if self._upper_only:           # older Pinocchio fills the upper triangle only
            M = np.triu(M) + np.triu(M, 1).T
        U, P = self.Uv, self.Pv
        tauU = self._tauU
        tauU[6:] = -self.k * qU - self.c * vU
        MUU = M[U[:, None], U]
        if len(U) <= 16:
            aU = np.linalg.solve(MUU, tauU - b[U])
        else:
            aU = self.sl.cho_solve(self.sl.cho_factor(MUU, check_finite=False), tauU - b[U],
                                   check_finite=False)
        tauP = M[P[:, None], U] @ aU + b[P]
        out = self._dy
        w, x, yq, z = y[0], y[1], y[2], y[3]
        ox, oy, oz = y[10], y[11], y[12]
        out[0] = 0.5 * (-x * ox - yq * oy - z * oz)
        out[1] = 0.5 * (w * ox + yq * oz - z * oy)
        out[2] = 0.5 * (w * oy - x * oz + z * ox)
        out[3] = 0.5 * (w * oz + x * oy - yq * ox)
        out[4:7] = _quat_R(y[:4]) @ y[7:10]
        out[7:13] = aU[:6]
        out[13:13 + nU] = vU
        out[13 + nU:13 + 2 * nU] = aU[6:]
        out[-1] = tauP @ vP - np.dot(self.c, vU * vU)
        return out.copy()

    def run(self, rtol: float, t_final=T_FINAL, dt=None) -> Run:
        dt = self.spec.dt if dt is None else dt
        n = int(round(t_final / dt))
        grid = np.linspace(0, n * dt, n + 1)
        setting = {"method": "DOP853", "rtol": rtol, "atol": rtol * 1e-4}
        t0 = time.perf_counter()
        sol = self.solve_ivp(self.rhs, (0.0, grid[-1]), self.y0, method="DOP853", t_eval=grid,
                             rtol=rtol, atol=rtol * 1e-4)
        wall = time.perf_counter() - t0
        setting["nfev"] = int(sol.nfev)
        return Run(self.tool, self.spec.name, setting, wall, grid, ok=bool(sol.success),
                   message="" if sol.success else sol.message, raw=sol.y.T)

    def finish(self, r: Run) -> Run:
        if not r.ok:
            return r
        pin, model, data = self.pin, self.model, self.data
        Y = r.raw
        N = len(r.t)
        E, K, P, H = np.empty(N), np.empty(N), np.empty((N, 6)), np.empty((N, 4, 4))
        Pb, C = np.empty((N, 6)), np.empty((N, 3))
        G = self.spec.bodies[0].G
        for i in range(N):
            q, v, _, _ = self.config(r.t[i], Y[i])
            qU = Y[i, 13:13 + self.nU]
            K[i] = pin.computeKineticEnergy(model, data, q, v)
            E[i] = K[i] + 0.5 * np.dot(self.k, qU * qU)
            hg = pin.computeCentroidalMomentum(model, data, q, v)
            P[i, 3:] = hg.linear
            P[i, :3] = hg.angular + np.cross(data.com[0], hg.linear)
            C[i] = data.com[0]
            H[i] = data.oMi[self.jid[0]].homogeneous
            Pb[i] = _world_momentum(H[i], G, np.concatenate([Y[i, 10:13], Y[i, 7:10]]))
        q, v, _, _ = self.config(r.t[-1], Y[-1])
        pin.forwardKinematics(model, data, q, v)
        r.H_final = {b.name: (data.oMi[j] * pin.SE3(Ek)).homogeneous
                     for b, j, Ek in zip(self.spec.bodies, self.jid, self.E)}
        r.E, r.K, r.W, r.P, r.P_body, r.H_body, r.com = E, K, Y[:, -1], P, Pb, H, C
        r.raw = None
        return r


# ---------------------------------------------------------------------------------------
# hand-written CasADi + CVODES
# ---------------------------------------------------------------------------------------
class CasadiSim:
    tool = "casadi"
    METHODS = {"adams-functional": "functional", "adams-newton": "newton"}

    @staticmethod
    def supports(spec: Spec) -> bool:
        """Written by hand for a body with prescribed wings (the two base_flapping models)."""
        from handwritten import check
        try:
            check(spec)
        except ValueError:
            return False
        return True

    def __init__(self, spec: Spec, codegen: bool = True):
        from handwritten import Handwritten
        self.spec, self.codegen = spec, codegen
        t0 = time.perf_counter()
        self.model = Handwritten(spec)
        self.setup_s = time.perf_counter() - t0
        self.compile_s = self.model.compile() if codegen else 0.0
        self._integrators = {}

    def run(self, rtol: float, method: str = "adams-functional", t_final=T_FINAL,
            dt=None) -> Run:
        dt = self.spec.dt if dt is None else dt
        n = int(round(t_final / dt))
        grid = np.linspace(0, n * dt, n + 1)
        setting = {"method": method, "rtol": rtol, "atol": rtol * 1e-4, "codegen": self.codegen}
        t0 = time.perf_counter()
        key = (method, rtol, n, float(grid[-1]))
        try:
            if key not in self._integrators:
                self._integrators[key] = self.model.integrator(
                    grid, rtol, rtol * 1e-4, self.codegen, self.METHODS[method])
            xf = self._integrators[key](x0=self.model.x0)["xf"].full()   # numbers, as phocp's
        except RuntimeError as exc:
            return Run(self.tool, self.spec.name, setting, time.perf_counter() - t0,
                       np.zeros(0), ok=False, message=str(exc).strip().splitlines()[-1][:200])
        wall = time.perf_counter() - t0
        X = np.vstack([self.model.x0, xf.T])
        return Run(self.tool, self.spec.name, setting, wall, grid, raw=X)

    def finish(self, r: Run) -> Run:
        if not r.ok:
            return r
        s = self.model.sample(r.t, r.raw)
        root = self.spec.bodies[0].name
        r.K, r.W, r.P, r.P_body, r.com = s["K"], s["W"], s["P"], s["P_body"], s["com"]
        r.E = r.K                       # zero gravity, no springs
        r.H_body = s[f"H:{root}"]
        r.H_final = {b.name: s[f"H:{b.name}"][-1] for b in self.spec.bodies}
        r.raw = None
        return r


TOOLS = {"phocp": PhocpSim, "mujoco": MujocoSim, "pinocchio": PinocchioSim,
         "casadi": CasadiSim}
