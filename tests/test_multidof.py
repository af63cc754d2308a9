"""Multi-DOF joints are kinematically exact and equal chains of one-DOF joints; inputs."""
import numpy as np
import pytest

import phocp as ph
from momentum_balance import assert_momentum_balance
from phocp import inertia, lie, profiles

POINT = (0.05, 0.12, -0.02)
RATES = [profiles.sine(3.0, 1.5), profiles.sine(6.0, 3.0, phase=0.4)]  # wz = 2 wx: a figure eight


def body(m, free=ph.TESTBED_DOFS):
    m.parent("body", inertia=inertia.from_parts(0.4, np.diag([0.002, 0.004, 0.005]), (0.01, 0, 0)))
    m.testbed(free=free)
    return m


def wing_inertia():
    return inertia.from_parts(0.05, np.diag([0.001, 0.0002, 0.0011]), (0.0, 0.1, 0.01))


def universal(drive, dofs=("rx", "rz")):
    m = body(ph.Model("universal", gravity=0.0))
    m.child("wing", parent="body", joint=ph.MultiDof(POINT, dofs), inertia=wing_inertia(),
            pose=ph.pose((0.05, 0.25, 0), (0.1, 0.2, 0.3)), drive=drive)
    return m


def chain(drives, dofs=("rx", "rz")):
    """The same joint as one-DOF joints in series, with massless links between them (each
    link's frame at the joint point): exp(S1 q1) exp(S2 q2) H0 either way."""
    m = body(ph.Model("chain", gravity=0.0))
    axes = {"rx": (1, 0, 0), "ry": (0, 1, 0), "rz": (0, 0, 1)}
    P = lie.homogeneous(np.eye(3), POINT)
    parent = "body"
    for k, (d, drive) in enumerate(zip(dofs, drives)):
        last = k == len(dofs) - 1
        name, point = ("wing" if last else f"link{k}"), (POINT if k == 0 else (0, 0, 0))
        pose = (lie.H_inv(P) if k else np.eye(4)) @ (ph.pose((0.05, 0.25, 0), (0.1, 0.2, 0.3)) if last else P)
        m.child(name, parent=parent, joint=ph.Revolute(axis=axes[d], point=point), drive=drive,
                inertia=wing_inertia() if last else inertia.massless(), pose=pose)
        parent = name
    return m


def test_universal_equals_chain_of_revolutes():
    a = ph.simulate(universal(ph.Velocity(RATES)), 2.0, 0.01, rtol=1e-11, atol=1e-14)
    b = ph.simulate(chain([ph.Velocity(p) for p in RATES]), 2.0, 0.01, rtol=1e-11, atol=1e-14)
    for name in ("body", "wing"):
        assert np.allclose(a.pose(name), b.pose(name), atol=1e-9)
        assert np.allclose(a.twist(name), b.twist(name), atol=1e-8)
    assert np.max(np.abs(a.position("body"))) > 1e-3  # the body does react


def test_passive_multidof_equals_passive_chain():
    """Spring-damper DOFs: the multi-DOF joint and the chain with massless links agree."""
    k, c = (0.02, 0.05), (0.001, 0.0)
    a = ph.simulate(universal(ph.SpringDamper(k, c, rest=(0.3, -0.2))), 2.0, 0.01, rtol=1e-11, atol=1e-14)
    b = ph.simulate(chain([ph.SpringDamper(ki, ci, rest=r) for ki, ci, r in zip(k, c, (0.3, -0.2))]),
                    2.0, 0.01, rtol=1e-11, atol=1e-14)
    assert np.max(np.abs(a.q("wing"))) > 0.1
    assert np.allclose(a.pose("wing"), b.pose("wing"), atol=1e-9)
    assert np.allclose(a.q("wing")[:, 1], b.q("wing"), atol=1e-9)


@pytest.mark.parametrize("joint, drive", [
    (ph.Spherical(POINT), ph.Velocity([profiles.sine(2.0, 1.0), profiles.sine(3.0, 1.3), profiles.sine(4.0, 0.7)])),
    (ph.Free6(POINT), ph.SpringDamper(0.05, 0.001, rest=(0.02, -0.01, 0.03, 0.3, -0.2, 0.4))),
    (ph.Cylindrical("y", POINT), ph.Velocity([profiles.sine(0.1, 1.0), profiles.sine(3.0, 2.0)])),
])
def test_twist_is_the_derivative_of_the_pose(joint, drive):
    """With every rotation moving at once, H^-1 dH/dt of the simulated pose (fourth-order
    differences, h = 2.5e-4) equals the recorded twist to 1e-7."""
    m = body(ph.Model("md", gravity=0.0))
    m.child("wing", parent="body", joint=joint, inertia=wing_inertia(),
            pose=ph.pose((0.05, 0.25, 0), (0.1, 0.2, 0.3)), drive=drive)
    h = 2.5e-4
    res = ph.simulate(m, 0.5, h, rtol=1e-12, atol=1e-15)
    H, T = res.pose("wing"), res.twist("wing")
    for k in range(40, len(H) - 2, 111):
        dH = (H[k - 2] - 8 * H[k - 1] + 8 * H[k + 1] - H[k + 2]) / (12 * h)
        Tfd = lie.H_inv(H[k]) @ dH
        est = np.concatenate([lie.unskew(Tfd[:3, :3]), Tfd[:3, 3]])
        assert np.allclose(est, T[k], atol=1e-7 * max(1, np.abs(T).max()))
    assert np.max(np.abs(res.energy_balance())) < 1e-9 * np.max(res.kinetic())
    assert_momentum_balance(res, m, 1e-9)


def test_input_acceleration_reproduces_the_prescribed_motion():
    """Driving the joint's acceleration by an input equal to d/dt of a rate profile gives the
    same motion and the same effort as prescribing the rate (both start at rest)."""
    rates = [profiles.sine(3.0, 1.5), profiles.sine(6.0, 3.0)]
    a = ph.simulate(universal(ph.Velocity(rates)), 1.0, 0.01, rtol=1e-11, atol=1e-14)
    acc = [p.derivative() for p in rates]
    b = ph.simulate(universal(ph.Input("acceleration")), 1.0, 0.01, rtol=1e-11, atol=1e-14,
                    inputs={"wing": acc})
    assert np.allclose(a.pose("wing"), b.pose("wing"), atol=1e-8)
    assert np.allclose(a.effort("wing"), b.effort("wing"), atol=1e-7)
    with pytest.raises(ValueError, match="missing"):
        ph.simulate(universal(ph.Input("acceleration")), 1.0)


def test_drive_size_must_match_the_joint():
    with pytest.raises(ph.ModelError, match="has 1 component"):
        ph.assemble(universal(ph.Velocity(profiles.sine(1.0, 1.0))))
