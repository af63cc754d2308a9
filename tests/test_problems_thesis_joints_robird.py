"""The observations of problems sweep_infinite, joint_types, robird and robird_flexible
(thesis 5.6, A.2.2, 5.9, 5.10), each asserted with a number on a short horizon.

The scripts are imported from problems/ (on sys.path, see conftest.py). Tolerances follow
the integrators' (rtol 1e-10 to 1e-12): what is exact in the equations (mirror symmetry,
equal mechanisms, power continuity) is asserted a few orders above that, physical
observations by their size and sign.
"""
import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad, quad_vec, solve_ivp
from scipy.spatial.transform import Rotation

import joint_types
import phocp as ph
import robird
import robird_flexible
import sweep_infinite
from momentum_balance import assert_momentum_balance
from phocp import lie, profiles


# -- sweep_infinite (thesis 5.6) --------------------------------------------------------------

@pytest.fixture(scope="module")
def sweep_runs():
    out = {}
    for path in ("eight", "circle"):
        model = sweep_infinite.build(path)
        out[path] = (model, ph.simulate(model, 1.0, 0.0025, rtol=1e-10, atol=1e-12))
    return out


def test_figure_eight_and_circle(sweep_runs):
    """wz = 2 wx: the tip's fore-aft (x, driven by the sweep about z) motion has twice the
    frequency of its up-down (z, driven by the flap about x) motion: a figure eight;
    wz = wx: the same frequency, a closed loop (the circle)."""
    f = sweep_infinite.dominant_frequency
    for path, ratio in (("eight", 2.0), ("circle", 1.0)):
        _, res = sweep_runs[path]
        tip = sweep_infinite.tip_in_body(res, "L")
        fx, fz = f(res.t, tip[:, 0]), f(res.t, tip[:, 2])
        assert fz == pytest.approx(sweep_infinite.FLAP_FREQ) and fx == pytest.approx(ratio * fz)
        assert np.ptp(tip[:, 0]) > 0.4 and np.ptp(tip[:, 2]) > 0.9
    tip = sweep_infinite.tip_in_body(sweep_runs["eight"][1], "L")
    # the eight crosses itself at its centre, where the tip starts (flap and sweep both 0)
    near = np.linalg.norm(tip[:, [0, 2]] - tip[0, [0, 2]], axis=1) < 1e-9
    assert np.count_nonzero(near) == 5  # t = 0, 0.25, 0.5, 0.75, 1 s: twice a wingbeat


def test_constant_S_twist_is_not_the_pose_derivative_but_phocps_is():
    """H^-1-free check: the wing's pose relative to the body, differentiated in time
    (fourth-order differences), is the exact ``J(q) qdot`` and phocp's twist to 1e-7 of the
    twist; the thesis's constant ``S qdot`` misses it by more than 1e-2 (0.34 here)."""
    h = 2.5e-4
    res = ph.simulate(sweep_infinite.build("eight"), 0.5, h, rtol=1e-12, atol=1e-14)
    tw = sweep_infinite.twist_comparison(res, "L")
    H = np.einsum("nij,njk->nik", np.linalg.inv(res.pose("body")), res.pose("wing_L"))
    scale = np.max(np.linalg.norm(tw["exact"], axis=1))
    worst_exact = worst_phocp = worst_const = 0.0
    for k in range(2, len(H) - 2, 7):
        dH = (H[k - 2] - 8 * H[k - 1] + 8 * H[k + 1] - H[k + 2]) / (12 * h)
        X = dH @ lie.H_inv(H[k])  # hat of the relative twist, parent frame
        fd = np.concatenate([lie.unskew(X[:3, :3]), X[:3, 3]])
        worst_exact = max(worst_exact, np.linalg.norm(fd - tw["exact"][k]) / scale)
        worst_phocp = max(worst_phocp, np.linalg.norm(fd - tw["phocp"][k]) / scale)
        worst_const = max(worst_const, np.linalg.norm(fd - tw["constant_S"][k]) / scale)
    assert worst_exact < 1e-7 and worst_phocp < 1e-7
    assert worst_const > 1e-2
    assert tw["error_rel"] > 0.3 and tw["phocp_vs_exact_rel"] < 1e-12
    assert sweep_infinite.constant_S_pose_drift("eight") > 0.05  # metres, after one wingbeat


def test_sweep_body_response(sweep_runs):
    """The free body stays in its symmetry plane, its centre of mass stays put, its pitch
    returns every wingbeat on the eight and turns by the shape loop's geometric phase, about
    -2.1 rad a wingbeat, on the circle."""
    per = {}
    for path, (model, res) in sweep_runs.items():
        r = sweep_infinite.body_response(res, model)
        assert r["body_out_of_plane_max"] < 1e-9 and r["com_drift_max_m"] < 1e-7
        assert np.max(np.abs(res.energy_balance())) < 1e-7 * np.max(res.kinetic())
        assert_momentum_balance(res, model, 1e-7)  # free, compensated: momentum is conserved
        per[path] = r
    assert abs(per["eight"]["body_pitch_per_flap_period_rad"]) < 1e-7
    assert per["eight"]["body_pitch_range_rad"] > 0.5
    # the geometric phase of the circle, from the zero-momentum connection worked out here
    # with numpy and scipy alone (see _zero_momentum_pitch_rate): the body's pitch is a
    # state integrated at rtol 1e-10 over ~200 steps a period, so the two agree to 1e-8 rad
    # (measured 6e-11)
    phase = quad(lambda t: _zero_momentum_pitch_rate(t)[1], 0.0, 1.0 / sweep_infinite.FLAP_FREQ,
                 epsabs=1e-13, epsrel=1e-13, limit=200)[0]
    assert phase < -1.0  # a large phase: the comparison is not of two small numbers
    assert abs(per["circle"]["body_pitch_per_flap_period_rad"] - phase) < 1e-8


def _rot(axis, a):
    """Rotation by a about the x or z axis, and its derivative with respect to a."""
    c, s = np.cos(a), np.sin(a)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), np.array([[0, 0, 0], [0, -s, -c], [0, c, -s]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), np.array([[-s, -c, 0], [c, -s, 0], [0, 0, 0]])


def _zero_momentum_pitch_rate(t):
    """The body's angular velocity (body axes) on the circle at time t, from the robot's
    total angular momentum about its centre of mass being zero (it starts so, and nothing
    acts from outside): ``L = I(shape) Omega + h(shape, shape rate) = 0``. Built from first
    principles: a solid sphere (2/5 m r^2), thin plates (m/12 (span^2, chord^2, span^2 +
    chord^2) about span y, chord x, normal), each wing turned by ``Rx(qx) Rz(qz)`` about its
    joint on the sphere (the right wing the mirror image); phocp is not used."""
    si = sweep_infinite
    (qx, qz), (qxd, qzd) = (v[0] for v in si.angle_values("circle", t))
    J_w = si.WING_MASS / 12 * np.diag([si.WING_SPAN ** 2, si.WING_CHORD ** 2,
                                       si.WING_SPAN ** 2 + si.WING_CHORD ** 2])
    parts = [(si.BODY_MASS, np.zeros(3), np.zeros(3), 0.4 * si.BODY_MASS * si.BODY_RADIUS ** 2 * np.eye(3),
              np.zeros(3))]  # (mass, centre, its rate, rotational inertia, angular velocity rel. the body)
    for s in (1.0, -1.0):
        (Rx, dRx), (Rz, dRz) = _rot("x", s * qx), _rot("z", s * qz)
        R, Rd = Rx @ Rz, s * qxd * dRx @ Rz + s * qzd * Rx @ dRz
        a = np.array([0.0, s * si.WING_SPAN / 2, 0.0])
        W = Rd @ R.T
        parts.append((si.WING_MASS, np.array([0.0, s * si.BODY_RADIUS, 0.0]) + R @ a, Rd @ a,
                      R @ J_w @ R.T, np.array([W[2, 1], W[0, 2], W[1, 0]])))
    I, h = _momentum_about_centre(parts)
    return np.linalg.solve(I, -h)


def _momentum_about_centre(parts):
    """(I, h) with the robot's angular momentum about its centre of mass ``L = I Omega + h``
    (body axes, Omega the body's angular velocity), from its parts: (mass, centre, the
    centre's velocity relative to the body, rotational inertia about the centre, angular
    velocity relative to the body), all in body axes."""
    M = sum(p[0] for p in parts)
    c = sum(m * r for m, r, *_ in parts) / M
    cd = sum(m * rd for m, _, rd, *_ in parts) / M
    I, h = np.zeros((3, 3)), np.zeros(3)
    for m, r, rd, J, w in parts:
        d = r - c
        I += J + m * (d @ d * np.eye(3) - np.outer(d, d))
        h += J @ w + m * np.cross(d, rd - cd)
    return I, h


# -- joint_types (thesis A.2.2) ---------------------------------------------------------------

def test_universal_joint_and_chain_give_the_same_motion():
    """The thesis's model (one wing each way, body held): the chain-borne wing is the mirror
    image of the universal-joint wing, pose, twist, joint wrench and efforts, to round-off;
    two free-flying models, one all universal, one all chains, move the same to 1e-9."""
    mixed = ph.simulate(joint_types.build("mixed"), 1.0, 0.005, rtol=1e-12, atol=1e-14)
    d = joint_types.mirror_differences(mixed)
    assert d["pose_max_diff"] < 1e-12 and d["twist_max_diff"] < 1e-12
    assert d["wrench_max_diff"] < 1e-12 and d["effort_max_diff"] < 1e-12 * max(1.0, d["effort_max_abs"])
    assert d["effort_max_abs"] > 0.1
    a = ph.simulate(joint_types.build("universal"), 1.0, 0.005, rtol=1e-12, atol=1e-14)
    b = ph.simulate(joint_types.build("chain"), 1.0, 0.005, rtol=1e-12, atol=1e-14)
    for name in ("body", "wing_L", "wing_R"):
        assert np.max(np.abs(a.pose(name) - b.pose(name))) < 1e-9
    assert np.ptp(a.position("body")[:, 2]) > 1e-3  # the body does move


def test_joint_types_costs():
    """The chain costs two more links and two more joints, and no more states (the drives'
    work is one state) or algebraic unknowns."""
    ua, _ = joint_types.cost("universal", 0.2, repeat=1)
    ch, _ = joint_types.cost("chain", 0.2, repeat=1)
    assert (ch["links"] - ua["links"], ch["joints"] - ua["joints"], ch["states"] - ua["states"]) == (2, 2, 0)
    assert ch["algebraic_unknowns"] == ua["algebraic_unknowns"] == 6


# -- robird (thesis 5.9) ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def robird_flapping():
    model = robird.build("flapping")
    return model, ph.simulate(model, 2.0, 0.005, rtol=1e-12, atol=1e-13)


def test_robird_motor_power_continuity(robird_flapping):
    """Electrical energy in = mechanical energy out + losses + what the motor stores, to
    1e-8 of the electrical energy; the whole model's energy balance closes."""
    model, res = robird_flapping
    m = robird.flapping_metrics(res, model)
    assert m["power_continuity_max_rel"] < 1e-8
    assert m["energy_balance_max_rel"] < 1e-7
    assert_momentum_balance(res, model, 1e-7)  # the stand holds pitch: its moment closes it
    assert res["motor/motor/losses"][-1] > 0 and res["motor/motor/mechanical_work"][-1] != 0


def test_robird_flaps_both_wings_alike_at_a_few_hertz(robird_flapping):
    """One crank-rod, both wings: the same angle exactly, the sides mirror images to 1e-9,
    +-30.5 deg, the crank-rod's geometric range, at the motor's no-load speed of 4.05 Hz
    geared down, once the motor has run up."""
    model, res = robird_flapping
    m = robird.flapping_metrics(res, model)
    assert np.array_equal(res.q("wing_L"), res.q("wing_R"))
    assert m["sides_max_diff"] < 1e-9 and m["body_roll_yaw_y_max_abs"] < 1e-9
    # amplitude: pure geometry of the crank-rod. The lever's extremes are where crank and rod
    # are in line, its end at rod +- crank from the crank centre C: with the hinge at the
    # origin, |E - C|^2 = lever^2 + |C|^2 - 2 lever (C . e) fixes the lever's direction e.
    # Sampling every dt misses a turning point by at most max|qddot| (dt / 2)^2 / 2
    # (30.5145 deg against 30.5118 sampled, within the 0.0996 deg allowed).
    k = robird.CRANK
    C = np.array(k["offset"])
    ends = []
    for d in (k["rod"] + k["crank"], k["rod"] - k["crank"]):
        # C . e = |C| cos(angle between C and e): the lever's angle from C's direction
        ends.append(np.arccos((k["lever"] ** 2 + C @ C - d * d) / (2 * k["lever"] * np.linalg.norm(C))))
    amplitude = np.degrees(abs(ends[0] - ends[1])) / 2
    dt = res.t[1] - res.t[0]
    miss = np.degrees(np.abs(res.qddot("wing_L")).max() * (dt / 2) ** 2 / 2)
    assert abs(m["flapping_amplitude_deg"] - amplitude) <= miss + 1e-9, (m["flapping_amplitude_deg"], amplitude)
    # frequency: the motor's no-load speed Kt V / (R b + Kt Ke), geared down. The wings' load
    # is purely inertial, so over a crank turn it does no net work (no mean torque per crank
    # angle); its mean torque in time, and the shift of the mean speed, are of second order
    # in the speed's ripple: within ripple^2 of the no-load frequency (4.0458 Hz against
    # 4.0326, 0.33 %; ripple 11 %, ripple^2 1.2 %)
    mo = robird.MOTOR
    f0 = mo["Kt"] * robird.VOLTAGE / (mo["R"] * mo["b"] + mo["Kt"] * mo["Ke"]) / mo["gear"] / (2 * np.pi)
    assert abs(m["flapping_frequency_hz"] / f0 - 1) < m["crank_speed_ripple_rel"] ** 2, (m["flapping_frequency_hz"], f0)
    assert m["current_mean_A"] > 0


def test_robird_alternating_rudders():
    """Wings and flaps still, pitch held, rudders alternately: each stroke rolls and yaws the
    body by what the zero-momentum connection of the rudder angle gives (roll 3.3 times the
    yaw), the right stroke mirroring the left, and moves
    it sideways; but the sideways motion does not accumulate (no steady drift: the centre of
    mass cannot move, nothing pushes the robot sideways)."""
    model = robird.build("rudders")
    res = ph.simulate(model, 4.0, 0.005, rtol=1e-12, atol=1e-13)
    r = robird.rudder_metrics(res, model)
    left, right = r["left_stroke_peak"], r["right_stroke_peak"]
    assert abs(left["roll_rad"]) > 1e-3 and abs(left["yaw_rad"]) > 3e-4 and abs(left["y_m"]) > 5e-5
    # independently: with zero momentum and one shape variable the body's attitude is a
    # function of the rudder angle alone, d(roll, yaw)/dq = -I_xz^-1 h_xz(q) (the stand
    # holds pitch, so only the x and z rows of L = 0 hold), integrated over the stroke
    # 0 -> RUDDER_AMP with scipy. The body's angles are small (3e-3 rad): the gimbal angles
    # are its rotation vector to their square, 1e-5; the connection is taken at the start
    # attitude, which the stroke turns by 3e-3 rad, an error of that order of the roll and
    # so 3x that of the three times smaller yaw: 1e-2 allows it (measured 4.7e-4 in roll,
    # 2.4e-3 in yaw); the roll/yaw ratio, 3.3, follows
    expected = quad_vec(_rudder_connection(model), 0.0, robird.RUDDER_AMP, epsabs=1e-14, epsrel=1e-12)[0]
    assert abs(left["roll_rad"] / expected[0] - 1) < 1e-2 and abs(left["yaw_rad"] / expected[1] - 1) < 1e-2
    for k in ("roll_rad", "yaw_rad", "y_m"):
        assert np.sign(right[k]) == -np.sign(left[k])
        assert abs(right[k]) == pytest.approx(abs(left[k]), rel=0.05)
    assert abs(r["y_per_cycle_m"]) < 1e-3 * r["y_excursion_max_m"]
    assert r["com_drift_max_m"] < 1e-9
    # what limits the balance is atol: the motion's energy is only 1.6e-4 J, and the work
    # state is held to atol = 1e-13 J, so ~1e3 steps allow 1e3 * 1e-13 / 1.6e-4 = 6e-7 of
    # the peak kinetic energy (rtol's share, 2e-12, is far below): asserted 1e-6
    # (measured 5.9e-9)
    assert r["energy_balance_max_rel"] < 1e-6
    assert_momentum_balance(res, model, 1e-6)


def _rudder_connection(model):
    """d(roll, yaw)/dq of the left rudder's stroke at the start attitude: the robot's
    angular momentum about its centre of mass, from each body's mass, centre and rotational
    inertia in its own frame and the poses of the description (rudder turned by q about its
    hinge with scipy's rotation), set to zero in x and z. Not phocp's recursion."""
    def frame(name):  # pose of a body in the parent body's frame at q = 0
        b = model.body(name)
        return np.asarray(b.pose, float) if b.parent == "body" else frame(b.parent) @ np.asarray(b.pose, float)

    def rate(q):
        parts = []
        for b in model.bodies:
            G = np.asarray(b.inertia, float)
            m, c = ph.inertia.mass(G), ph.inertia.com(G)
            J = ph.inertia.rotational(G)
            H = np.eye(4) if b.parent is None else frame(b.name)
            w_rel, p, turn = np.zeros(3), np.zeros(3), np.eye(4)
            if b.name == "rudder_L":  # turned by q about its hinge (axis a through p, body axes)
                Ht = frame(b.parent)
                a = Ht[:3, :3] @ (np.asarray(b.joint.axis, float) / np.linalg.norm(b.joint.axis))
                p = Ht[:3, :3] @ np.asarray(b.joint.point, float) + Ht[:3, 3]
                R = Rotation.from_rotvec(q * a).as_matrix()
                turn[:3, :3], turn[:3, 3] = R, p - R @ p
                w_rel = a  # per unit rate of q
            H = turn @ H
            r = H[:3, :3] @ c + H[:3, 3]
            parts.append((m, r, np.cross(w_rel, r - p), H[:3, :3] @ J @ H[:3, :3].T, w_rel))
        I, h = _momentum_about_centre(parts)
        return -np.linalg.solve(I[np.ix_([0, 2], [0, 2])], h[[0, 2]])
    return rate


# -- robird_flexible (thesis 5.10) ------------------------------------------------------------

@pytest.fixture(scope="module")
def flexible():
    return robird_flexible.simulate("four", 3.0)


def test_flexible_sides_agree(flexible):
    """Both wings are mirror images of each other to 1e-9 (over 3 s: the symmetric motion
    is unstable in roll, see test_flexible_symmetry_is_unstable_in_roll)."""
    assert robird_flexible.sides_diff(flexible, 4).max() < 1e-9
    assert np.max(np.abs(flexible.q("testbed.rx"))) < 1e-9
    m = robird_flexible.measure(flexible, "four")
    assert m["power_continuity_max_rel"] < 1e-8 and m["energy_balance_max_rel"] < 1e-8
    assert_momentum_balance(flexible, robird_flexible.build("four"), 1e-8)


def test_flexible_sections_lag_and_momentum_grows(flexible):
    """Each section's flapping angle and z momentum lag the section before it, and the
    momentum's amplitude grows outwards (thesis fig. 5.42)."""
    m = robird_flexible.measure(flexible, "four")
    assert all(lag > 0.5 for lag in m["section_lag_deg"]), m["section_lag_deg"]
    assert all(lag > 0.5 for lag in m["momentum_z_lag_deg"]), m["momentum_z_lag_deg"]
    assert np.all(np.diff(m["momentum_z_amplitude"]) > 0)
    assert np.all(np.array(m["passive_deflection_amplitude_rad"]) > 0.05)
    assert min(m["natural_frequencies_hz"]) > 2 * m["flapping_frequency_hz"]


def test_motor_driven_chain_has_a_symmetric_composite_inertia():
    """A motor driving a shoulder with passive joints outboard: z follows the residual rows,
    so the residual Jacobian is the symmetric positive definite composite inertia."""
    sys = robird_flexible.assemble("single")
    M, _ = sys.residual_jac(0.3, sys.x0, np.zeros(0))
    M = np.array(M)
    assert np.abs(M - M.T).max() < 1e-12 * np.abs(M).max()
    assert np.linalg.eigvalsh(M).min() > 0
    sys.consistent_z(0.0, sys.x0)


def _planar_single(t_end, amp, freq, kick, t_eval):
    """An independent model of robird_flexible's one-passive-joint bird with prescribed
    shoulder angles ``amp sin(2 pi freq t)``: every rotation axis is parallel to x, so it is
    planar in (y, z): coordinates body z, roll phi, the two passive angles; Lagrange's
    equations from the kinetic energy of the body (sphere) and of the plates (rods about x)."""
    rf = robird_flexible
    (m1, L1), (m2, L2) = rf.sections("single")
    (k, c), = rf.spring_dampers("single")
    off = -rf.crank_mid(ph.CrankRod(rf.motor(), **rf.CRANK))
    Mb, rb = rf.BODY_MASS, rf.BODY_RADIUS

    def rot(a):
        return ca.vertcat(ca.horzcat(ca.cos(a), -ca.sin(a)), ca.horzcat(ca.sin(a), ca.cos(a)))
    Q, Qd, Qdd = ca.SX.sym("Q", 5), ca.SX.sym("Qd", 5), ca.SX.sym("Qdd", 5)  # z, phi, pL, pR, shoulder
    z, phi, qs = Q[0], Q[1], Q[4]
    T = 0.5 * Mb * Qd[0] ** 2 + 0.5 * 0.4 * Mb * rb ** 2 * Qd[1] ** 2
    for s, p in ((1, Q[2]), (-1, Q[3])):
        ps = ca.vertcat(0, z) + rot(phi) @ ca.vertcat(s * rb, 0)
        a1 = phi - s * (off + qs)
        a2 = a1 - s * p
        parts = ((m1, L1, ps + rot(a1) @ ca.vertcat(s * L1 / 2, 0), a1),
                 (m2, L2, ps + rot(a1) @ ca.vertcat(s * L1, 0) + rot(a2) @ ca.vertcat(s * L2 / 2, 0), a2))
        for m_, L_, cc, aa in parts:
            v, w = ca.jacobian(cc, Q) @ Qd, ca.jacobian(aa, Q) @ Qd
            T += 0.5 * m_ * ca.dot(v, v) + 0.5 * m_ * L_ ** 2 / 12 * w ** 2
    Lag = T - 0.5 * k * (Q[2] ** 2 + Q[3] ** 2)
    p_ = ca.gradient(Lag, Qd)
    eom = (ca.jacobian(p_, Qd) @ Qdd + ca.jacobian(p_, Q) @ Qd - ca.gradient(Lag, Q)
           + ca.vertcat(0, 0, c * Qd[2], c * Qd[3], 0))[0:4]
    Mff = ca.jacobian(eom, Qdd)[:, 0:4]
    acc = ca.Function("acc", [Q, Qd, Qdd], [ca.solve(Mff, -ca.substitute(eom, Qdd[0:4], ca.DM.zeros(4)))])
    w = 2 * np.pi * freq

    def ode(t, y):
        qs_, qsd, qsdd = amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t)
        a = np.array(acc(np.r_[y[:4], qs_], np.r_[y[4:], qsd], np.r_[0, 0, 0, 0, qsdd])).ravel()
        return np.r_[y[4:], a]
    y0 = np.zeros(8)
    y0[5] = kick
    return solve_ivp(ode, (0, t_end), y0, t_eval=t_eval, rtol=1e-12, atol=1e-14, method="DOP853")


def _kicked_single(kick, t_end, rigid=False, free=None):
    """robird_flexible's single-joint bird, shoulders on ``0.5 sin(2 pi 3 t)``, started with
    a roll rate ``kick``."""
    m = robird_flexible.build("single")
    for side in "LR":
        m.body(f"s1_{side}").drive = ph.Velocity(profiles.sine(0.5, 3.0, quantity="angle"))
        if rigid:
            m.body(f"s2_{side}").joint, m.body(f"s2_{side}").drive = ph.Fixed(), None
    if free is not None:
        m.testbed(free=free)
    m.root.twist = np.array([kick, 0, 0, 0, 0, 0])
    return ph.simulate(m, t_end, 0.01, rtol=1e-12, atol=1e-14)


def test_flexible_symmetry_is_unstable_in_roll():
    """On the thesis's test bed (rx and z free) a start roll rate of 1e-8 rad/s grows
    exponentially, in phocp and, the same, in an independent planar Lagrangian model; the
    rigid wing grows too (it is the test bed, not the flexibility); with y free as well the
    roll only drifts, linearly, with the kick's angular momentum."""
    kick, t_end = 1e-8, 6.0
    res = _kicked_single(kick, t_end)
    ref = _planar_single(t_end, 0.5, 3.0, kick, res.t)
    roll, t = res.q("testbed.rx"), res.t
    assert np.max(np.abs(res.position("body")[:, 2] - ref.y[0])) < 1e-8
    assert np.max(np.abs(res.q("s2_L") - ref.y[2])) < 1e-8
    # the roll starts at the kick's size (1e-8 rad) while both integrators hold it to atol
    # 1e-14 absolute: a relative error of 1e-6 a step early on, which the instability then
    # amplifies with the roll itself; over the first ~1e2 steps that is up to 1e-4 relative
    # (measured 6e-6)
    assert np.max(np.abs(roll - ref.y[1])) < 1e-4 * np.max(np.abs(roll))

    def growth(r):
        return np.max(np.abs(r[t >= t_end - 1])) / np.max(np.abs(r[t <= 1]))
    assert growth(roll) > 100
    assert growth(_kicked_single(kick, t_end, rigid=True).q("testbed.rx")) > 100
    loose = _kicked_single(kick, t_end, rigid=True, free=("rx", "y", "z")).q("testbed.rx")
    assert np.max(np.abs(loose)) < 2 * kick * t_end and growth(loose) < 10
