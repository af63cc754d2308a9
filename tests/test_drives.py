"""Drives and external wrenches: exact answers where they exist, failures that keep results."""
import casadi as ca
import numpy as np
import pytest

import phocp as ph
from momentum_balance import assert_momentum_balance
from phocp import inertia, lie, profiles


def hinge(drive, free=()):
    m = ph.Model("hinge", gravity=0.0)
    m.parent("base", inertia=inertia.sphere(2.0, 0.1))
    m.testbed(free=free)
    m.child("arm", parent="base", joint=ph.Revolute(axis=(0, 0, 1)), inertia=inertia.rod(0.3, 0.4, "x"),
            pose=ph.pose((0.2, 0, 0)), drive=drive)
    return m


def test_constant_torque_gives_uniform_acceleration():
    """tau = 0.01 N m on a rod about its end: q = tau t^2 / (2 I), I = m L^2 / 3."""
    res = ph.simulate(hinge(ph.Effort(profiles.constant(0.01, "effort"))), 1.0, 0.1, rtol=1e-12, atol=1e-14)
    I = 0.3 * 0.4 ** 2 / 3
    assert np.allclose(res.q("arm"), 0.01 * res.t ** 2 / (2 * I), rtol=1e-9, atol=1e-14)
    assert np.allclose(res.work(), 0.01 * res.q("arm"), rtol=1e-9, atol=1e-14)


def test_spring_damper_oscillates_at_its_natural_frequency():
    k, I = 0.02, 0.3 * 0.4 ** 2 / 3
    m = hinge(ph.SpringDamper(k=k, c=0.0, rest=0.1))
    res = ph.simulate(m, 2.0, 0.01, rtol=1e-12, atol=1e-14)
    assert np.allclose(res.q("arm"), 0.1 * (1 - np.cos(np.sqrt(k / I) * res.t)), atol=1e-9)
    assert np.max(np.abs(res.energy_balance())) < 1e-11  # the spring's energy is in E
    assert_momentum_balance(res, m, 1e-9)  # the held base's reaction turns the rod


def test_world_and_body_wrenches_agree():
    """A force given in world coordinates (about the world origin) and the same force given
    in the body frame move the free body the same way; momentum grows by F t."""
    F = np.array([0.0, 0.0, 0.0, 0.3, -0.2, 0.1])

    def build(frame):
        m = ph.Model("pushed", gravity=0.0)
        m.parent("body", inertia=inertia.box(1.5, (0.2, 0.3, 0.1)), pose=ph.pose((0, 0, 0), (0.2, 0.1, 0.3)))
        if frame == "world":  # force through the body origin: moment o x f about the world origin
            m.wrench("body", lambda t, H, T: ca.vertcat(ca.cross(H[0:3, 3], F[3:]), F[3:]), frame="world")
        else:
            m.wrench("body", lambda t, H, T: ca.vertcat(ca.DM.zeros(3), H[0:3, 0:3].T @ F[3:]))
        return m
    a, b = ph.simulate(build("world"), 1.0, 0.1, rtol=1e-12, atol=1e-14), ph.simulate(build("body"), 1.0, 0.1, rtol=1e-12, atol=1e-14)
    assert np.allclose(a.pose("body"), b.pose("body"), atol=1e-10)
    assert np.allclose(a.momentum("body", "world")[:, 3:], np.outer(a.t, F[3:]), atol=1e-10)
    assert np.max(np.abs(a.energy_balance())) < 1e-10
    for res, frame in ((a, "world"), (b, "body")):  # the force's moment about the centre of mass too
        assert_momentum_balance(res, build(frame), 1e-10)


def test_initial_twist_on_a_stand():
    """A parent given an initial twist on a yaw stand spins at that rate (nothing acts)."""
    m = ph.Model("spin", gravity=0.0)
    m.parent("body", inertia=inertia.box(1.0, (0.3, 0.2, 0.1)), twist=(0, 0, 2.0, 0, 0, 0))
    m.testbed(free=("rz",))
    res = ph.simulate(m, 1.0, 0.1, rtol=1e-12, atol=1e-14)
    assert np.allclose(res.rpy("body")[:, 2], 2.0 * res.t, atol=1e-10)
    bad = ph.Model("spin", gravity=0.0)
    bad.parent("body", inertia=inertia.box(1.0, (0.3, 0.2, 0.1)), twist=(1.0, 0, 0, 0, 0, 0))
    bad.testbed(free=("rz",))
    with pytest.raises(ph.ModelError, match="test bed holds"):
        ph.assemble(bad)


def test_failed_run_keeps_what_it_had():
    """An effort that turns NaN after t = 0.55 stops the run with a SimulationError that says
    where, and keeps every sample before it (the failing segment is retried in pieces)."""
    drive = ph.Effort(lambda t, q, qd: ca.sqrt(0.55 - t) * 1e-3)
    with pytest.raises(ph.SimulationError) as e:
        ph.simulate(hinge(drive), 1.0, 0.05)
    assert e.value.t_reached == pytest.approx(0.55)  # the last output sample it could reach
    assert e.value.result.t[-1] == pytest.approx(e.value.t_reached)
    assert "failed between t = 0.55 and 0.6" in str(e.value) and "hinge" in str(e.value)
    assert "not finite: qdot:arm" in str(e.value)
    assert np.all(np.isfinite(e.value.result.q("arm")))


def test_dc_motor_reaches_its_no_load_speed():
    """A motor on a flywheel at constant voltage: the speed settles at
    w = V Kt / (Kt Ke + R b) (rotor speed), and the joint turns at w / gear."""
    R, Kt, Ke, b, gear, V = 2.0, 0.05, 0.05, 1e-4, 10.0, 3.0
    motor = ph.DCMotor(R=R, L=0.0, Kt=Kt, Ke=Ke, J_rotor=1e-5, b=b, gear=gear,
                       source=ph.VoltageSource(profiles.constant(V, "effort")))
    m = ph.Model("flywheel", gravity=0.0)
    m.parent("base", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    m.child("wheel", parent="base", joint=ph.Revolute(axis=(0, 0, 1)), inertia=inertia.cylinder(0.1, 0.05, 0.01, "z"),
            drive=motor)
    res = ph.simulate(m, 30.0, 0.1, rtol=1e-10, atol=1e-12)
    w_inf = V * Kt / (Kt * Ke + R * b)
    assert res["motor/wheel/speed"][-1] == pytest.approx(w_inf, rel=1e-6)
    assert res.qdot("wheel")[-1] == pytest.approx(w_inf / gear, rel=1e-6)


def test_crank_rod_power_continuity():
    """One motor flaps both wings through a crank-rod: electrical energy in = mechanical
    energy out + resistive and friction losses + what the motor stores, to the integrator
    tolerance, and the whole model's energy balance closes."""
    motor = ph.DCMotor(R=1.0, L=1e-3, Kt=0.02, Ke=0.02, J_rotor=1e-6, b=1e-6, gear=20.0,
                       source=ph.VoltageSource(profiles.smooth_step(0, 0.5, 0, 6.0, "effort")))
    crank = ph.CrankRod(motor, crank=0.01, rod=0.05, lever=0.02, offset=(0.0, -0.05))
    m = ph.Model("crank", gravity=0.0)
    m.parent("body", inertia=inertia.cylinder(0.73, 0.15, 0.7, "x"))
    for side, s in (("L", 1), ("R", -1)):
        m.child(f"wing_{side}", parent="body", joint=ph.Revolute(axis=(-s, 0, 0), point=(0, s * 0.15, 0)),
                inertia=inertia.plate(0.018, 1.0, 0.2, "y"), pose=ph.pose((0, s * 0.65, 0)), drive=crank)
    # Adams resolves the electrical mode (R/L = 1000/s) that makes "auto" pick BDF, whose
    # global error per tolerance is larger
    res = ph.simulate(m, 3.0, 0.01, rtol=1e-10, atol=1e-13, method="cvodes")
    E_in = res["motor/wing_L/electrical_work"]
    assert np.max(np.abs(res["motor/wing_L/continuity"])) < 1e-8 * E_in[-1]
    assert np.max(np.abs(res.energy_balance())) < 1e-8 * np.max(res.energy()["total"])
    assert_momentum_balance(res, m, 1e-8)  # free, no gravity: conserved, the rotor's included
    assert np.ptp(res.q("wing_L")) > 0.5 and np.array_equal(res.q("wing_L"), res.q("wing_R"))
    assert res["motor/wing_L/losses"][-1] > 0
    assert res.names("motor") == [k for k in res.names("motor") if k.startswith("wing_L/")]  # one rotor


def _two_motors(name_a=None, name_b=None):
    """Two flywheels on a fixed base, each turned by its own motor at its own voltage."""
    m = ph.Model("two motors", gravity=0.0)
    m.parent("base", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    for wheel, V, name in (("wheel_a", 3.0, name_a), ("wheel_b", 1.0, name_b)):
        motor = ph.DCMotor(R=2.0, L=1e-3, Kt=0.05, Ke=0.05, J_rotor=1e-5, b=1e-4, gear=10.0, name=name,
                           source=ph.VoltageSource(profiles.smooth_step(0, 0.2, 0, V, "effort")))
        m.child(wheel, parent="base", joint=ph.Revolute(axis=(0, 0, 1)),
                inertia=inertia.cylinder(0.1, 0.05, 0.01, "z"), drive=motor)
    return m


def test_two_unnamed_motors_are_named_after_their_joints_and_the_energy_closes():
    """Each motor keeps its own outputs (named after the joint it drives), each reaches its
    own no-load speed, and the model's energy balance closes to the integrator's tolerance
    (with both motors under one name it read 2.3 of the energy)."""
    res = ph.simulate(_two_motors(), 3.0, 0.01, rtol=1e-10, atol=1e-13, method="cvodes")
    assert sorted({k.split("/")[0] for k in res.names("motor")}) == ["wheel_a", "wheel_b"]
    for wheel, V in (("wheel_a", 3.0), ("wheel_b", 1.0)):
        assert res[f"motor/{wheel}/speed"][-1] == pytest.approx(V * 0.05 / (0.05 ** 2 + 2.0 * 1e-4), rel=1e-4)
        assert np.max(np.abs(res[f"motor/{wheel}/continuity"])) < 1e-8 * res[f"motor/{wheel}/electrical_work"][-1]
    assert np.max(np.abs(res.energy_balance())) < 1e-8 * np.max(res.energy()["total"])
    assert_momentum_balance(res, _two_motors(), 1e-8)


def test_two_motors_under_one_name_are_refused():
    with pytest.raises(ph.ModelError, match=r"motor 'm': 2 different motors share the name "
                                            r"\(driving wheel_a; wheel_b\)"):
        ph.assemble(_two_motors("m", "m"))


def test_crank_that_cannot_close_is_refused():
    motor = ph.DCMotor(R=1.0, L=0.0, Kt=0.02, Ke=0.02, J_rotor=1e-6, source=ph.VoltageSource(profiles.constant(1.0)))
    bad = ph.CrankRod(motor, crank=0.04, rod=0.01, lever=0.01, offset=(0.0, -0.05))
    with pytest.raises(ph.ModelError, match="does not close"):
        ph.assemble(hinge(bad))


def test_interrupted_run_keeps_what_it_had(monkeypatch, tmp_path):
    """Ctrl-C between two segments raises SimulationInterrupted (a KeyboardInterrupt) that
    carries the samples computed so far: still the exact q = tau t^2 / (2 I) to the
    integrator's tolerance, and the same after saving and loading."""
    import importlib
    sim = importlib.import_module("phocp.simulation.simulate")
    calls = []

    def progress(*args):
        calls.append(args)
        if len(calls) == 2:
            raise KeyboardInterrupt
    monkeypatch.setattr(sim, "_progress", progress)
    with pytest.raises(ph.SimulationInterrupted) as e:
        ph.simulate(hinge(ph.Effort(profiles.constant(0.01, "effort"))), 1.0, 0.05, segment=0.25,
                    rtol=1e-12, atol=1e-14)
    res = e.value.result
    assert res.t[-1] == pytest.approx(0.5) and len(res.t) == 11
    I = 0.3 * 0.4 ** 2 / 3
    assert np.allclose(res.q("arm"), 0.01 * res.t ** 2 / (2 * I), rtol=1e-9, atol=1e-14)
    assert res.meta["status"] == "interrupted at t = 0.5"
    res.save(tmp_path / "partial")
    assert np.array_equal(ph.load_result(tmp_path / "partial").q("arm"), res.q("arm"))
