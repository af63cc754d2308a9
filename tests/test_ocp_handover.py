"""What handing a joint to the optimiser does to its drive: a spring-damper is kept in
parallel with the actuator, a prescribed motion is replaced (and said so), a motor is refused."""
import casadi as ca
import numpy as np
import pytest

import phocp as ph
from momentum_balance import assert_momentum_balance
from phocp import inertia, ocp, profiles
from phocp.ocp.handover import hand_over

M, L = 0.3, 0.4
I = M * L ** 2 / 3                       # a rod about its end
K, C, REST = 0.2, 0.01, 0.5


def hinge(drive) -> ph.Model:
    m = ph.Model("hinge", gravity=0.0)
    m.parent("base", inertia=inertia.sphere(2.0, 0.1))
    m.testbed(free=())
    m.child("arm", parent="base", joint=ph.Revolute(axis=(0, 0, 1)),
            inertia=inertia.shift(inertia.rod(M, L, "x"), (L / 2, 0, 0)), drive=drive)
    return m


def test_handed_over_spring_keeps_its_spring_beside_the_actuator():
    """Driving the handed-over joint at constant acceleration a from rest: q = a t^2 / 2,
    and the actuator's effort is what the rod needs less what the spring-damper gives,
    I a + K (q - REST) + C qdot; the spring's energy is stored, so the balance closes."""
    h, problems = hand_over(hinge(ph.SpringDamper(K, C, REST)), ["arm"])
    assert not problems
    assert h.notes == {"arm": "SpringDamper kept, in parallel with the optimiser's actuator "
                              "(effort = the actuator's part)"}
    a = 0.8
    res = ph.simulate(h.system, 1.0, 0.05, rtol=1e-12, atol=1e-14,
                      inputs={"arm": profiles.constant(a, "effort")})
    q, qd = a * res.t ** 2 / 2, a * res.t
    assert np.allclose(res.q("arm"), q, rtol=1e-9, atol=1e-13)
    assert np.allclose(res.effort("arm"), I * a + K * (q - REST) + C * qd, rtol=1e-8, atol=1e-12)
    assert np.allclose(res.potential(), 0.5 * K * (q - REST) ** 2, rtol=1e-9)
    t = res.t   # booked: the actuator's and the damper's work, int (I a + K (q - REST)) qdot dt
    assert np.allclose(res.work(), I * a ** 2 * t ** 2 / 2 + K * a ** 2 * t ** 4 / 8 - K * REST * a * t ** 2 / 2,
                       rtol=1e-8, atol=1e-13)
    scale = res.kinetic().max() + res.potential().max()
    assert np.abs(res.energy_balance()).max() < 1e-9 * scale
    assert_momentum_balance(res, h.system.model, 1e-9)  # the held base's reaction turns the rod


def test_effortless_swing_on_the_spring_is_the_optimum():
    """From rest at q = 0 the spring (rest angle REST, no damping) swings the rod to 2 REST
    in half a period, pi sqrt(I / K), by itself: the least actuator effort that gets there is
    zero, and the motion is REST (1 - cos(w t)). Without the spring the rod needs an
    actuator effort of order I 2 REST w^2 to get there."""
    w = np.sqrt(K / I)
    T = np.pi / w
    p = ocp.Problem(hinge(ph.SpringDamper(K, 0.0, REST)), controls=["arm"], horizon=T)
    p.final(q={"arm": 2 * REST}, qdot={"arm": 0.0}).minimize(ocp.EffortSquared())
    sol = p.solve(ocp.DirectCollocation(N=20, degree=3))
    res = sol.result
    assert sol.stats.status == "Solve_Succeeded"
    assert sol.objective < 1e-10
    assert np.abs(res.effort("arm")).max() < 1e-5
    assert np.allclose(res.q("arm"), REST * (1 - np.cos(w * res.t)), atol=1e-6)
    assert res.meta["handover"]["arm"].startswith("SpringDamper kept")
    assert "control arm: SpringDamper kept" in res.summary()


def test_velocity_control_is_replaced_and_says_so():
    h, problems = hand_over(hinge(ph.Velocity(profiles.sine(0.3, 2.0))), ["arm"])
    assert not problems
    assert h.notes["arm"] == "Velocity: prescribed motion replaced by the optimiser's"
    assert h.internal.body("arm").drive == ph.Input("acceleration")
    # the replaced motion no longer drives the joint: the input alone does
    res = ph.simulate(h.system, 0.5, 0.05, inputs={"arm": profiles.constant(0.0, "effort")})
    assert np.abs(res.q("arm")).max() == 0.0


def test_a_motor_driven_joint_hands_over_its_motors_voltage_or_is_refused():
    """A motor named after its joint (the default): the joint's name as a control hands the
    motor's voltage to the optimiser. A motor of another name: the joint is refused, and
    the message names the motor to hand over instead."""
    def motor(name=None):
        return ph.DCMotor(R=1.0, L=0.0, Kt=0.02, Ke=0.02, J_rotor=1e-6, name=name,
                          source=ph.VoltageSource(profiles.constant(1.0, "effort")))
    h, problems = hand_over(hinge(motor()), ["arm"])
    assert not problems and h.notes["arm"].startswith("motor: its voltage handed to the optimiser")
    assert h.system.u_names == ["u:arm"]
    h, problems = hand_over(hinge(motor("m")), ["arm"])
    assert h is None and any("driven by a motor (DCMotor)" in p and "controls=['m']" in p for p in problems)


def test_passive_beside_an_input_must_be_an_effort_source():
    bad = ph.Input("acceleration", passive=ph.Velocity(profiles.constant(0.0)))
    with pytest.raises(ph.ModelError, match="Input\\(passive=...\\) takes an effort source"):
        ph.assemble(hinge(bad))
