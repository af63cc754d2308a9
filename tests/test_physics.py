"""Physics of the assembled DAE: exact solutions, conservation laws, symmetry, invariance."""
import numpy as np
import pytest

import base_flapping
import pendulum
import phocp as ph
from momentum_balance import assert_momentum_balance
from phocp import inertia, lie, profiles

RTOL, ATOL = 1e-10, 1e-14


def lopsided(gravity=0.0, pose=None, free=ph.TESTBED_DOFS):
    """A body with two wings flapping 90 degrees apart, one on a spring-damper tip: it rolls,
    pitches and yaws, so every momentum component is exercised."""
    m = ph.Model("lopsided", gravity=gravity)
    m.parent("body", inertia=inertia.from_parts(0.5, np.diag([0.002, 0.01, 0.011]), (0.01, 0, 0.02)),
             pose=pose)
    for side, s, ph0 in (("L", 1, 0.0), ("R", -1, np.pi / 2)):
        m.child(f"wing_{side}", parent="body", joint=ph.Revolute(axis=(1, 0.1 * s, 0), point=(0, s * 0.05, 0)),
                inertia=inertia.plate(0.03, span=0.3, chord=0.1, span_axis="y"), pose=ph.pose((0, s * 0.2, 0)),
                drive=ph.Velocity(profiles.sine(4.0, 2.0, phase=ph0)))
    m.child("tip", parent="wing_L", joint=ph.Screw(axis=(0, 1, 0.2), point=(0, 0.15, 0), pitch=0.01),
            inertia=inertia.box(0.01, (0.05, 0.1, 0.01)), pose=ph.pose((0, 0.2, 0)),
            drive=ph.SpringDamper(k=0.05, c=0.0))
    m.child("slider", parent="body", joint=ph.Prismatic(axis=(0, 0, 1)), inertia=inertia.sphere(0.02, 0.01),
            pose=ph.pose((0.1, 0, 0)), drive=ph.SpringDamper(k=5.0, c=0.0))
    m.testbed(free=free)
    return m


@pytest.mark.parametrize("body", ["rod", "point"])
@pytest.mark.parametrize("theta0", [0.1, 1.0])
def test_pendulum_period_is_the_elliptic_integral(body, theta0):
    """The period read from the rate's zeros (located to round-off from the recorded rate
    and acceleration) against the complete elliptic integral, at rtol 1e-12: the period is
    a time, so its error is of the order of rtol (the step errors of no one sign, they do
    not add up over a period's ~400 steps). The README claims 1e-12; the test holds the
    claim (measured 2.4e-13 to 4.9e-13 over one period, 9.7e-13 in the committed four)."""
    case, _ = pendulum.measure(body, theta0, periods=1.0)
    assert case["rel_error"] < 1e-12


def test_energy_balance_closes_at_integrator_tolerance():
    """20 s of base flapping at rtol 1e-10: E - E0 - work stays below 1e-8 of peak kinetic energy."""
    model = base_flapping.build()
    res = ph.simulate(model, 20.0, 0.01, rtol=RTOL, atol=ATOL)
    assert np.max(np.abs(res.energy_balance())) < 1e-8 * np.max(res.kinetic())
    assert_momentum_balance(res, model, 1e-8)
    assert np.max(res.power_balance()) < 1e-15


def test_momentum_is_conserved_in_zero_gravity():
    """A free tree with no external wrench keeps its world momentum (drift < 1e-9 of what the
    wings exchange with the body), for the symmetric model and the lopsided one."""
    for model in (base_flapping.build(gravity=0.0, compensate=False), lopsided()):
        res = ph.simulate(model, 20.0 if model.name == "base_flapping" else 5.0, 0.01, rtol=RTOL, atol=ATOL)
        P = res.total_momentum()
        assert np.max(np.abs(P - P[0])) < 1e-9 * np.max(np.abs(res.momentum("body", "world"))), model.name
        assert np.max(np.abs(res.energy_balance())) < 1e-8 * np.max(res.kinetic())


def test_symmetric_flapping_never_rolls_or_yaws():
    res = ph.simulate(base_flapping.build(), 20.0, 0.01, rtol=RTOL, atol=ATOL)
    rpy = res.rpy("body")
    assert np.max(np.abs(rpy[:, [0, 2]])) < 1e-12
    assert np.max(np.abs(res.position("body")[:, 2])) > 1e-4  # yet the body bobs


def test_a_tumbling_body_keeps_its_angular_momentum_over_100_s():
    """100 s of the lopsided model tumbling in zero gravity at rtol 1e-8: the world momentum,
    angular and linear, stays what it was (the gyroscopic terms only exchange momentum
    between the bodies' frames, never create it; a gyroscopic term of the wrong sign
    creates it). CVODES holds each step's error to about rtol of the state; over 100 s its
    ~1e4 steps' errors, of no one sign, add up like a random walk, to sqrt(1e4) rtol =
    1e-6 of the momentum scale: asserted (measured 1.7e-9, |L| alike)."""
    res = ph.simulate(lopsided(), 100.0, 0.05, rtol=1e-8, atol=1e-12)
    assert np.max(np.abs(res.rpy("body")[:, 0])) > 0.1  # it does tumble
    P = res.total_momentum()
    scale = np.max(np.abs(res.momentum("body", "world")))
    assert scale > 1e-3
    assert np.max(np.abs(P - P[0])) < 1e-6 * scale


def test_twist_is_the_derivative_of_the_pose():
    """H^-1 dH/dt from finite differences of the simulated pose equals the recorded twist."""
    h = 2.5e-4
    res = ph.simulate(lopsided(), 0.5, h, rtol=1e-12, atol=1e-15)
    for b in ("body", "tip", "slider"):
        H, T = res.pose(b), res.twist(b)
        for k in range(50, len(H) - 2, 97):  # fourth-order central differences, error ~ h^4
            dH = (H[k - 2] - 8 * H[k - 1] + 8 * H[k + 1] - H[k + 2]) / (12 * h)
            Tfd = lie.H_inv(H[k]) @ dH
            est = np.concatenate([lie.unskew(Tfd[:3, :3]), Tfd[:3, 3]])
            assert np.allclose(est, T[k], atol=1e-7 * max(1, np.abs(T).max())), b


def test_rigid_motion_of_the_start_moves_the_trajectory():
    """Coordinate freedom: start the same model displaced by X; every pose is X times the old one."""
    X = lie.homogeneous(lie.rpy_to_R((0.3, -0.5, 1.2)), (1.0, -2.0, 0.5))
    a = ph.simulate(lopsided(), 2.0, 0.01, rtol=RTOL, atol=ATOL)
    b = ph.simulate(lopsided(pose=X), 2.0, 0.01, rtol=RTOL, atol=ATOL)
    for body in a.bodies:
        assert np.allclose(b.pose(body), X @ a.pose(body), atol=1e-8)
        assert np.allclose(b.twist(body), a.twist(body), atol=1e-8)


def test_idas_and_cvodes_agree():
    """The implicit DAE (IDAS) and its explicit form (CVODES) reach the same motion."""
    m = lopsided(gravity=9.81, free=("rx", "rz", "x", "y"))
    a = ph.simulate(m, 2.0, 0.01, rtol=1e-10, atol=1e-13, method="idas")
    b = ph.simulate(m, 2.0, 0.01, rtol=1e-10, atol=1e-13, method="cvodes")
    for body in a.bodies:
        assert np.allclose(a.pose(body), b.pose(body), atol=1e-7)
    assert np.max(np.abs(a.energy_balance())) < 1e-8 * np.max(a.kinetic() + np.ptp(a.potential()))
    assert_momentum_balance(a, m, 1e-8)  # the stand's and gravity's moments


@pytest.mark.parametrize("free", [(), ("z",), ("rx",), ("rx", "rz"), ("rx", "ry", "rz"), ("rz", "x", "y", "z")])
def test_stand_does_no_work_and_reacts_only_where_it_holds(free):
    """On any stand, with gravity, the energy balance closes (the stand does no work) and the
    stand's reaction has no component along a free DOF."""
    model = lopsided(gravity=9.81, free=free)
    res = ph.simulate(model, 2.0, 0.01, rtol=RTOL, atol=ATOL)
    scale = np.max(res.kinetic()) + np.ptp(res.potential())
    assert np.max(np.abs(res.energy_balance())) < 1e-8 * scale
    assert_momentum_balance(res, model, 1e-8)  # the reaction and gravity: the momentum's rate
    W = res.reaction()
    H = res.pose("body")
    R, o = H[:, :3, :3], H[:, :3, 3]
    f_world = np.einsum("nij,nj->ni", R, W[:, 3:])
    tau_world = np.einsum("nij,nj->ni", R, W[:, :3])  # about the parent's origin: the gimbal centre
    for k, d in enumerate("xyz"):
        if d in free:
            assert np.max(np.abs(f_world[:, k])) < 1e-9 * np.max(np.abs(W))
    # the vertical reaction is the weight plus the rate of change of the vertical momentum,
    # here by 4th-order differences at dt = 0.01 s: their truncation error, about
    # dt^4 |P^(5)| / 30, is what limits the check (measured 7e-5 of the weight; the
    # exact statics, to round-off, are in test_gravity)
    if "z" not in free:
        Pz, dt = res.total_momentum()[:, 5], res.t[1] - res.t[0]
        dPz = (Pz[:-4] - 8 * Pz[1:-3] + 8 * Pz[3:-1] - Pz[4:]) / (12 * dt)
        weight = sum(inertia.mass(b.inertia) for b in lopsided().bodies) * 9.81
        assert np.max(np.abs(f_world[2:-2, 2] - weight - dPz)) < 1e-3 * weight
    # the energy balance cannot see a workless term: where the stand exerts no moment about
    # the vertical through the gimbal centre (its z axis free, the carriage holding x and y
    # alike), the vertical angular momentum about that line is conserved as well
    if "rz" in free and ("x" in free) == ("y" in free):
        P = res.total_momentum()
        assert np.max(np.abs(P[:, 2] - P[0, 2])) < 1e-9 * np.max(np.abs(P[:, :3])), "L_z"
    if free == ("rx",):
        assert np.max(np.abs(tau_world[:, 0])) < 1e-9 * np.max(np.abs(W))
    if "rz" in free:  # the outer gimbal axis is world z
        assert np.max(np.abs(tau_world[:, 2])) < 1e-9 * np.max(np.abs(W))


def test_compliant_stand_is_a_spring():
    """The parent on a vertical spring (thesis's R-C world attachment) under gravity:
    z(t) = -M g / k (1 - cos(sqrt(k / M) t)) for the rigid model; with damping the energy
    balance still closes."""
    m = ph.Model("sprung", gravity=9.81)
    m.parent("body", inertia=inertia.box(0.8, (0.3, 0.2, 0.1)))
    m.child("tail", parent="body", joint=ph.Fixed(), inertia=inertia.plate(0.2, 0.2, 0.1, "x"), pose=ph.pose((-0.3, 0, 0)))
    k, M = 50.0, 1.0
    m.testbed(free=(), compliant={"z": (k, 0.0)})
    res = ph.simulate(m, 2.0, 0.01, rtol=1e-11, atol=1e-14)
    z = res.position("body")[:, 2]
    assert np.allclose(z, -M * 9.81 / k * (1 - np.cos(np.sqrt(k / M) * res.t)), atol=1e-9)
    m.testbed(free=("rz",), compliant={"z": (k, 0.5), "rx": (3.0, 0.01)})
    res = ph.simulate(m, 2.0, 0.01, rtol=1e-11, atol=1e-14)
    scale = np.max(res.kinetic()) + np.ptp(res.potential())
    assert np.max(np.abs(res.energy_balance())) < 1e-8 * scale and res.work()[-1] < 0
    assert_momentum_balance(res, m, 1e-8)  # the spring's and damper's wrench is the stand's


def test_lumped_gravity_compensation_holds_the_weight_not_the_torque():
    """One upward force of the whole weight at the parent's centre of mass: the total vertical
    momentum stays constant, yet the wings' weight (off the centre) pitches the free body."""
    m = lopsided(gravity=9.81)
    m.compensate_gravity(lumped=True)
    res = ph.simulate(m, 1.0, 0.01, rtol=RTOL, atol=ATOL)
    P = res.total_momentum()
    assert np.max(np.abs(P[:, 5] - P[0, 5])) < 1e-9 * np.max(np.abs(res.momentum("body", "world")))
    scale = np.max(res.kinetic()) + np.ptp(res.potential())
    assert np.max(np.abs(res.energy_balance())) < 1e-8 * scale
    assert_momentum_balance(res, m, 1e-8)  # the lift's moment about the centre of mass included
    held = lopsided(gravity=0.0)
    free = ph.simulate(held, 1.0, 0.01, rtol=RTOL, atol=ATOL)
    assert np.max(np.abs(res.rpy("body") - free.rpy("body"))) > 1e-3  # the weight's torque acts
