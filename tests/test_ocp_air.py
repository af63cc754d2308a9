"""Optimal control with air and its new statement parts: Custom objective terms, mean
constraints and flight orbits (a free, trimmed start)."""
import numpy as np
import pytest

import glider
import phocp as ph
from momentum_balance import assert_momentum_balance
from phocp import ocp
from test_ocp import GUESS, turn_problem

METHOD = ocp.DirectCollocation(N=10, degree=3)


def test_a_custom_term_is_the_integral_it_states():
    """Custom(effort^2 summed) is EffortSquared written by hand: the same optimum."""
    by_name = turn_problem(objective=[ocp.EffortSquared()]).solve(METHOD, guess=GUESS)
    custom = ocp.Custom(lambda s: s.effort("upper")[0] ** 2 + s.effort("fore")[0] ** 2, "effort^2")
    by_hand = turn_problem(objective=[custom]).solve(METHOD, guess=GUESS)
    assert by_hand.stats.success and abs(by_hand.objective / by_name.objective - 1) < 1e-8
    assert np.abs(by_hand.w - by_name.w).max() < 1e-6 * np.abs(by_name.w).max()
    assert abs((0.5 * custom).weight - 0.5) < 1e-15 and (0.5 * custom).fn is custom.fn


def test_a_mean_constraint_holds_on_the_verified_motion():
    """Bound the mean of the upper arm's squared rate from above, below its free optimum's:
    the constraint is active, and the re-simulated motion's mean (trapezoidal, 8 samples an
    interval) meets it to the collocation's accuracy."""
    free = turn_problem().solve(METHOD, guess=GUESS)
    r = free.verify().result
    mean_free = np.trapezoid(r.qdot("upper") ** 2, r.t) / r.t[-1]
    bound = 0.9 * mean_free
    p = turn_problem().mean(lambda s: s.qdot("upper")[0] ** 2, upper=bound, label="upper rate")
    sol = p.solve(METHOD, guess=GUESS)
    v = sol.verify()
    mean = np.trapezoid(v.result.qdot("upper") ** 2, v.result.t) / v.result.t[-1]
    assert sol.stats.success and abs(mean / bound - 1) < 1e-3
    assert sol.objective > free.objective        # the bound costs something


def test_a_glide_orbit_is_the_algebraic_trim():
    """The steady glide found by collocation (an orbit with free start and free speed, the
    glider sinking) equals the trim from the model's residuals with every acceleration zero
    (glider.trim, Newton to 1e-13), and re-simulates to the integrator's tolerance."""
    sys = ph.assemble(glider.build())
    point = glider.trim(sys, 12.0)
    sol, speed = glider.orbit_trim(point)
    assert sol.stats.success and abs(speed - 12.0) < 1e-9
    T = sol.result.twist("body")
    T_trim = point["x"][[sys.x_names.index(f"twist:body[{k}]") for k in range(6)]]
    assert np.abs(T - T_trim).max() < 1e-9
    assert sol.verify().max_abs < 1e-9


def test_the_glider_polar_against_its_parabolic_estimate():
    """The trimmed glider's best glide is the parabolic polar's 1/2 sqrt(pi e AR / C_D0)
    (C_D0 the wing's profile drag plus the body's, on the wing area) to within the tail's
    trim drag and the strip theory's span loading: 10 %."""
    sys = ph.assemble(glider.build())
    best = max(glider.polar(sys, np.linspace(7.0, 12.0, 11)), key=lambda q: q["lift_to_drag"])
    S = 2 * glider.WING["span"] * glider.WING["chord"]
    cd0 = glider.WING_AIRFOIL.cd0 + glider.BODY_DRAG_AREA / S
    estimate = 0.5 * np.sqrt(np.pi * glider.WING_AIRFOIL.efficiency * glider.AR / cd0)
    assert abs(best["lift_to_drag"] / estimate - 1) < 0.1
    assert max(abs(p["residual_max_abs"]) for p in glider.polar(sys, np.array([8.0, 14.0]))) < 1e-10


@pytest.mark.parametrize("orbit, message", [
    (dict(direction="w"), "direction and free axes must be"),
    (dict(advance={"no_such_state": 1.0}), "advance names no state"),
])
def test_bad_orbits_are_refused(orbit, message):
    p = ocp.Problem(glider.build(), controls=["tail"], horizon=0.2).orbit(**orbit)
    p.minimize(ocp.Custom(lambda s: 0 * s.t))
    with pytest.raises(ocp.ProblemError, match=message):
        p.transcribe(ocp.DirectCollocation(N=2))


def _motor_arm(source):
    """A base on a yaw turntable and a plate arm on a revolute joint driven through a 5:1
    gear by a DC motor on the base (its mechanical time constant 0.18 s): turning the arm
    turns the base the other way."""
    motor = ph.DCMotor(R=1.0, L=0.0, Kt=0.02, Ke=0.02, J_rotor=1e-5, b=1e-6, gear=5.0, name="motor",
                       source=source)
    m = ph.Model("motor_arm", gravity=0.0)
    m.parent("base", inertia=ph.inertia.cylinder(0.5, 0.1, 0.1, axis="z"))
    m.testbed(free=("rz",))
    m.child("arm", parent="base", joint=ph.Revolute((0, 0, 1), (0, 0, 0)),
            inertia=ph.inertia.shift(ph.inertia.plate(0.05, 0.3, 0.05, "y"), (0, 0.15, 0)), drive=motor)
    return m


def test_a_motors_voltage_as_the_control():
    """The motor's voltage handed to the optimiser (controls=["motor"]): the least int V^2 that
    turns the base by -0.1 rad in 1 s. The optimum re-simulates with the voltage as an input
    to the collocation's accuracy, the motor's power continuity holds on it, and the same
    objective as the control's Smoothness(order=2) (its square) gives the same optimum."""
    model = _motor_arm(ph.VoltageSource(ph.profiles.constant(0.5, "effort")))

    def solve(term):
        p = ocp.Problem(model, controls=["motor"], horizon=1.0).final(yaw=-0.1).minimize(term)
        return p.solve(ocp.DirectCollocation(N=20, degree=3))
    sol = solve(ocp.Custom(lambda s: s["motor/motor/voltage"] ** 2, "V^2"))
    v = sol.verify()
    r = v.result
    assert sol.stats.success and v.max_abs < 1e-6
    assert abs(ocp.turn(r) + 0.1) < 1e-6
    cont = r["motor/motor/continuity"]
    assert np.abs(cont).max() < 1e-8 * np.abs(r["motor/motor/electrical_work"]).max()
    other = solve(ocp.Smoothness())
    assert abs(other.objective / sol.objective - 1) < 1e-8


def test_an_input_voltage_needs_a_signal_or_a_control():
    model = _motor_arm(ph.Input("voltage"))
    res = ph.simulate(model, 0.1, dt=0.01, inputs={"motor": lambda t: 2.0 + 0 * t})
    assert np.allclose(res["motor/motor/voltage"], 2.0) and res.qdot("arm")[-1] > 0
    with pytest.raises(ValueError, match="missing \\['motor'\\]"):
        ph.simulate(model, 0.1, dt=0.01)
    p = ocp.Problem(model, controls=[], horizon=1.0).minimize(ocp.Custom(lambda s: 0 * s.t))
    with pytest.raises(ocp.ProblemError, match="motor 'motor' takes its voltage as an Input"):
        p.transcribe(ocp.DirectCollocation(N=2))


def test_a_passive_glider_only_loses_energy_to_the_air():
    """The glider started 1 m/s faster than a trim: in still air the air's power on every
    body is never positive (lift does no work, drag only takes), and the energy balance
    with the air's work closes to the integrator's tolerance (rtol 1e-10 over 1 s)."""
    sys = ph.assemble(glider.build())
    res = glider.perturbed(sys, glider.trim(sys, 9.0), 1.0)
    for body in res.names("aero_power"):
        P = res.aero_power(body)
        assert P.max() <= 1e-12 * np.abs(P).max(), body
    E = res.energy()["total"]
    assert np.abs(res.energy_balance()).max() < 1e-8 * np.abs(E - E[0]).max()
    assert_momentum_balance(res, sys.model, 1e-8)  # gravity's and the air's wrenches
    assert np.ptp(np.linalg.norm(res.twist("body")[:, 3:], axis=1)) > 0.5   # it did not stay trimmed
