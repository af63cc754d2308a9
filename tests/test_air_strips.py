"""The air port (phocp.aero) against the formulas it claims, exact flows and conservation.

Tolerances: a single force evaluation is exact to round-off (1e-12 relative); a lift slope
from a 1e-4 rad angle is off by (2/3) a^2 = 7e-9 and by the stall blend's 2e-9 (1e-6
stated); Wagner and Theodorsen responses are integrated at rtol 1e-10, far below the 1e-3
and 0.013 stated; energy balances close to the integrator's tolerance (1e-7 of the energy
at rtol 1e-9 over a few seconds).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import phocp as ph
from momentum_balance import assert_momentum_balance
from phocp import aero, inertia, lie, profiles

SETS = {"Wang": aero.Wang(), "Dickinson": aero.Dickinson(), "ThinAirfoil": aero.ThinAirfoil(6.0),
        "2D thin airfoil": aero.ThinAirfoil(None),
        "user": aero.Coefficients(cl=lambda a: 1.5 * ca.sin(2 * a), cd=lambda a: 0.1 + ca.sin(a) ** 2)}
RHO, SPAN, CHORD = 1.2, 0.5, 0.12


def _held_plate(R, wind, coefficients, strips=4, eps=0.0, **options):
    m = ph.Model("plate", gravity=0.0)
    m.parent("p", inertia=inertia.plate(0.1, SPAN, CHORD, span_axis="y"), pose=lie.homogeneous(R, np.zeros(3)))
    m.testbed(free=())
    m.air(aero.Air(RHO, wind=wind, eps=eps))
    m.aero("p", aero.Surface(SPAN, CHORD, "y", "z", root=(0.0, -SPAN / 2, 0.0), strips=strips),
           coefficients=coefficients, **options)
    return m


def _wrench(m, t=0.0):
    return ph.simulate(m, 1e-3, dt=1e-3).aero_wrench("p")[0]


@pytest.mark.parametrize("name", sorted(SETS))
def test_a_plate_in_a_uniform_wind_feels_the_coefficient_sets_forces(name):
    """Random orientations, wind directions and strip counts: the force along the relative
    wind is 1/2 rho U^2 S C_D(a), across it 1/2 rho U^2 S |C_L(a)|, U the wind's speed in
    the chord-normal plane; the normal force pushes the plate the way the air crosses it;
    the moment is the force at the quarter chord. Exact to round-off."""
    rng = np.random.default_rng(7)
    coeffs = SETS[name]
    for _ in range(4):
        R = lie.rpy_to_R(rng.uniform(-np.pi, np.pi, 3))
        wind = rng.normal(size=3) * 4.0
        W = _wrench(_held_plate(R, tuple(wind), coeffs, strips=int(rng.integers(1, 9))))
        u = R.T @ wind
        u2 = np.array([u[0], 0.0, u[2]])            # chord x, normal z: the span part dropped
        U = np.linalg.norm(u2)
        alpha = np.arctan2(u[2], u[0])
        cl, cd = coeffs.evaluate(alpha)
        dyn = 0.5 * RHO * U ** 2 * SPAN * CHORD
        f = W[3:]
        along, across = u2 / U, np.cross([0.0, 1.0, 0.0], u2 / U)
        assert abs(f @ along - dyn * cd) < 1e-12 * dyn
        assert abs(abs(f @ across) - dyn * abs(cl)) < 1e-12 * dyn
        assert abs(f[1]) < 1e-12 * dyn                # nothing along the span
        if cl * np.cos(alpha) + cd * abs(np.sin(alpha)) > 0:
            assert np.sign(f[2]) == np.sign(u[2])
        assert np.allclose(W[:3], np.cross([CHORD / 4, 0.0, 0.0], f), rtol=0, atol=1e-12 * dyn)


def test_the_sets_follow_their_published_formulas():
    deg = np.array([15.0, 30.0, 45.0, 60.0, 90.0])
    cl, cd = aero.Wang().evaluate(np.radians(deg))
    assert np.allclose(cl, 1.2 * np.sin(np.radians(2 * deg)), rtol=0, atol=1e-14)
    assert np.allclose(cd, 1.4 - np.cos(np.radians(2 * deg)), rtol=0, atol=1e-14)
    # Dickinson, Lehmann & Sane 1999, within the stated fit error over 5-85 deg ...
    d = np.linspace(5.0, 85.0, 81)
    cl, cd = aero.Dickinson().evaluate(np.radians(d))
    assert np.abs(cl - (0.225 + 1.58 * np.sin(np.radians(2.13 * d - 7.20)))).max() < 0.023
    assert np.abs(cd - (1.92 - 1.55 * np.cos(np.radians(2.04 * d - 9.82)))).max() < 0.0092
    # ... and odd, 180-degree periodic (a plate has no front or back)
    a = np.radians(np.linspace(-180, 180, 37))
    for s in SETS.values():
        cl, cd = s.evaluate(a)
        cl_m, cd_m = s.evaluate(-a)
        assert np.allclose(cl, -cl_m, atol=1e-12) and np.allclose(cd, cd_m, atol=1e-12)


def test_a_plate_moving_through_still_air_equals_a_still_plate_in_the_opposite_wind():
    rng = np.random.default_rng(3)
    for _ in range(3):
        R = lie.rpy_to_R(rng.uniform(-np.pi, np.pi, 3))
        v = rng.normal(size=3) * 3.0                  # body-frame velocity of the plate
        held = _wrench(_held_plate(R, tuple(-R @ v), aero.Dickinson(), eps=1e-3))
        m = ph.Model("moving", gravity=0.0)
        m.parent("p", inertia=inertia.plate(0.1, SPAN, CHORD, span_axis="y"),
                 pose=lie.homogeneous(R, np.zeros(3)), twist=np.r_[0.0, 0.0, 0.0, v])
        m.air(aero.Air(RHO, eps=1e-3))
        m.aero("p", aero.Surface(SPAN, CHORD, "y", "z", root=(0.0, -SPAN / 2, 0.0), strips=4),
               coefficients=aero.Dickinson())
        moving = ph.simulate(m, 1e-3, dt=1e-3).aero_wrench("p")[0]
        assert np.allclose(moving, held, rtol=0, atol=1e-12 * np.abs(held).max())


@pytest.mark.parametrize("AR", [None, 6.0])
def test_small_angle_lift_slope(AR):
    a = 1e-4
    u = np.array([-np.cos(a), 0.0, np.sin(a)])
    W = _wrench(_held_plate(np.eye(3), tuple(10.0 * u), aero.ThinAirfoil(AR)))
    lift = W[3:] @ np.cross([0.0, 1.0, 0.0], u)         # across the relative wind
    slope = lift / (0.5 * RHO * 100.0 * SPAN * CHORD * a)
    expected = 2 * np.pi if AR is None else 2 * np.pi * AR / (AR + 2)
    assert abs(slope / expected - 1) < 1e-6


def _plunging(k, coefficients, t_final, h0=0.005, U=1.0, unsteady=True):
    """A 2D plate (one strip, so no spanwise variation) in a wind U along -x, plunging
    h(t) = h0 sin(w t) on a prismatic joint, w = 2 U k / c."""
    c = 0.2
    w = 2 * U * k / c
    m = ph.Model("plunge", gravity=0.0)
    m.parent("stand", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    m.child("plate", parent="stand", joint=ph.Prismatic((0, 0, 1)),
            inertia=inertia.plate(0.01, 1.0, c, span_axis="y"),
            drive=ph.Velocity(profiles.sine(h0, w / (2 * np.pi), quantity="angle")))
    m.air(aero.Air(RHO, wind=(-U, 0.0, 0.0), eps=0.0))
    m.aero("plate", aero.Surface(1.0, c, "y", "z", root=(0.0, -0.5, 0.0), strips=1),
           coefficients=coefficients, unsteady=unsteady)
    return m, w, c


def test_lift_after_a_step_in_angle_follows_wagners_function():
    """An impulsive start at a fixed small angle (lag states at rest): lift over its steady
    value is Jones' Phi(s) = 0.594, 0.666, 0.762, 0.879, 0.933 at s = 2 U t / c = 1, 2, 4, 10, 20."""
    U, c, a = 2.0, 0.2, np.radians(2.0)
    m = ph.Model("step", gravity=0.0)
    m.parent("p", inertia=inertia.plate(0.1, 1.0, c, span_axis="y"))
    m.testbed(free=())
    m.air(aero.Air(RHO, wind=(-U * np.cos(a), 0.0, U * np.sin(a)), eps=0.0))
    m.aero("p", aero.Surface(1.0, c, "y", "z", root=(0.0, -0.5, 0.0), strips=2),
           coefficients=aero.ThinAirfoil(None, cd0=0.0), unsteady=True)
    sys = ph.assemble(m)
    lag = [i for i, n in enumerate(sys.x_names) if n.startswith("lag:")]
    assert len(lag) == 4 and np.all(np.abs(sys.x0[lag]) > 0)   # a steady start by default
    x0 = sys.x0.copy()
    x0[lag] = 0.0
    s = np.array([1.0, 2.0, 4.0, 10.0, 20.0])
    res = ph.simulate(sys, 20 * c / (2 * U), dt=c / (2 * U), x0=x0, rtol=1e-10, atol=1e-12)
    f = res.aero_wrench("p")[:, 3:]
    steady = ph.simulate(sys, 1e-3, dt=1e-3).aero_wrench("p")[0, 3:]
    lift_dir = np.cross([0, 1.0, 0], [-np.cos(a), 0, np.sin(a)])
    phi = (f @ lift_dir) / (steady @ lift_dir)
    got = np.interp(s, 2 * U * res.t / c, phi)
    assert np.abs(got - [0.594, 0.666, 0.762, 0.879, 0.933]).max() < 1e-3


@pytest.mark.parametrize("k, F, G", [(0.1, 0.8319, -0.1723), (0.2, 0.7276, -0.1886), (0.5, 0.5979, -0.1507)])
def test_a_plunging_plates_lift_follows_theodorsen(k, F, G):
    """The circulatory lift of a harmonically plunging plate over its quasi-steady value is
    Theodorsen's C(k) = F + iG, within the 0.013 of Jones' approximation (phasors fitted
    over the last two periods, after the lag's transient has decayed)."""
    m, w, c = _plunging(k, aero.ThinAirfoil(None, cd0=0.0), 0.0)
    T = 2 * np.pi / w
    t_final = max(30.0, 6 * T)
    res = ph.simulate(m, t_final, dt=T / 40, rtol=1e-10, atol=1e-12)
    qs = ph.simulate(_plunging(k, aero.ThinAirfoil(None, cd0=0.0), 0.0, unsteady=False)[0], t_final,
                     dt=T / 40, rtol=1e-10, atol=1e-12)
    keep = res.t >= t_final - 2 * T
    basis = np.c_[np.cos(w * res.t[keep]), np.sin(w * res.t[keep])]

    def phasor(y):
        a, b = np.linalg.lstsq(basis, y[keep], rcond=None)[0]
        return a - 1j * b
    C = phasor(res.aero_wrench("plate")[:, 5]) / phasor(qs.aero_wrench("plate")[:, 5])
    assert abs(C.real - F) < 0.013 and abs(C.imag - G) < 0.013


def _falling_plate(free, coefficients=aero.Wang(), **options):
    m = ph.Model("fall", gravity=9.81)
    m.parent("p", inertia=inertia.plate(0.02, 0.3, 0.2, span_axis="y"),
             pose=ph.pose(rpy=(0.2, 0.3, 0.0)) if len(free) == 6 else np.eye(4),
             twist=np.r_[0.0, 0.0, 0.0, 1.0, 0.0, -0.5] if len(free) == 6 else None)
    m.testbed(free=free)
    m.air(aero.Air(RHO))
    m.aero("p", aero.Surface(0.3, 0.2, "y", "z", root=(0.0, -0.15, 0.0), strips=6),
           coefficients=coefficients, **options)
    return m


def test_a_plate_falling_flat_reaches_its_terminal_speed():
    """Translation only (z free): drag equals weight at V = sqrt(2 m g / (rho S C_D(90 deg)))."""
    m = _falling_plate(("z",))
    res = ph.simulate(m, 8.0, dt=0.05, rtol=1e-10, atol=1e-12)
    v_t = np.sqrt(2 * 0.02 * 9.81 / (RHO * 0.3 * 0.2 * 2.4))
    assert abs(-res.qdot("testbed.z")[-1] / v_t - 1) < 1e-6
    # the air only takes energy out, and the balance closes with its work
    assert res.aero_power("p").max() <= 0
    E = np.abs(res.energy()["total"]).max()
    assert np.abs(res.energy_balance()).max() < 1e-9 * E     # 10 rtol, as below; measured 2e-12
    assert_momentum_balance(res, m, 1e-9)  # the stand, gravity and the air's wrench


@pytest.mark.parametrize("options", [{}, {"added_mass": True}, {"unsteady": True}, {"rotational": True}])
def test_a_free_falling_plate_closes_its_energy_balance_with_the_airs_work(options):
    m = _falling_plate(ph.TESTBED_DOFS, aero.Dickinson(), **options)
    res = ph.simulate(m, 1.5, dt=0.01, rtol=1e-10, atol=1e-12)
    E = max(np.abs(res.kinetic()).max(), np.abs(res.potential()).max())
    # 10 rtol: energy quadratic in the twists (2 rtol), the work a state of its own (rtol),
    # accumulated over the steps; measured 1.5e-11 to 7.6e-11 at rtol 1e-10
    assert np.abs(res.energy_balance()).max() < 1e-9 * E
    assert_momentum_balance(res, m, 1e-9)  # tumbling: the air's moment about the centre of mass
    if "rotational" not in options:   # lift and lagged lift do no work, drag takes energy out
        booked = res["power_air/p"]
        assert booked.max() <= 1e-12 * np.abs(booked).max()
    assert res.position("p")[-1, 2] < -0.5                           # it fell


def test_added_mass_is_the_plates_fluid_inertia():
    """With no strip forces, a plate on a vertical slide falls at g m / (m + pi/4 rho c^2 b)
    (the fluid it carries, no buoyancy), and its added mass leaves the energy balance closed."""
    none = aero.Coefficients(cl=lambda a: 0 * a, cd=lambda a: 0 * a)
    m = _falling_plate(("z",), none, added_mass=True)
    res = ph.simulate(m, 1.0, dt=0.01, rtol=1e-10, atol=1e-12)
    m_a = np.pi / 4 * RHO * 0.2 ** 2 * 0.3
    assert abs(res.qddot("testbed.z")[-1] / (-9.81 * 0.02 / (0.02 + m_a)) - 1) < 1e-12
    assert np.abs(res.energy_balance()).max() < 1e-9 * np.abs(res.potential()).max()
    assert_momentum_balance(res, m, 1e-9)


def test_a_body_drifting_with_a_steady_wind_feels_no_air():
    wind = np.array([3.0, -1.0, 0.5])
    m = ph.Model("drift", gravity=0.0)
    R = lie.rpy_to_R(np.array([0.3, -0.2, 1.0]))
    m.parent("p", inertia=inertia.plate(0.02, 0.3, 0.2, span_axis="y"), pose=lie.homogeneous(R, np.zeros(3)),
             twist=np.r_[0.0, 0.0, 0.0, R.T @ wind])
    m.air(aero.Air(RHO, wind=tuple(wind)))
    m.aero("p", aero.Surface(0.3, 0.2, "y", "z", strips=3), coefficients=aero.Dickinson(), added_mass=True)
    res = ph.simulate(m, 1.0, dt=0.1)
    assert np.abs(res.aero_wrench("p")).max() < 1e-14
    assert np.allclose(res.position("p")[-1], wind * 1.0, rtol=0, atol=1e-10)


def test_rotational_circulation_is_pi_rho_u_c2_omega_over_2():
    """A plate pitching nose-up (about -y, leading edge +x) in a wind from ahead gains the
    normal force C_rot rho U omega c^2 b, C_rot = pi/2 (the angle taken at the quarter chord)."""
    U, omega = 5.0, 2.0

    def normal_force(rotational):
        m = ph.Model("pitch", gravity=0.0)
        m.parent("stand", inertia=inertia.sphere(1.0, 0.1))
        m.testbed(free=())
        m.child("plate", parent="stand", joint=ph.Revolute((0, -1, 0), (0, 0, 0)),
                inertia=inertia.plate(0.01, SPAN, CHORD, span_axis="y"),
                drive=ph.Velocity(profiles.constant(omega)))
        m.air(aero.Air(RHO, wind=(-U, 0.0, 0.0), eps=0.0))
        m.aero("plate", aero.Surface(SPAN, CHORD, "y", "z", root=(CHORD / 4, -SPAN / 2, 0.0), strips=3),
               coefficients=aero.Wang(), rotational=rotational)
        return ph.simulate(m, 1e-3, dt=1e-3).aero_wrench("plate")[0, 5]
    gain = normal_force(True) - normal_force(False)
    assert abs(gain / (np.pi / 2 * RHO * U * omega * CHORD ** 2 * SPAN) - 1) < 1e-12


def test_a_mirror_symmetric_flapper_in_air_never_rolls_or_yaws():
    """Two wings mirrored about the body's x-z plane, flapping in still air with a forward
    speed: the body's roll, yaw and sideways motion stay at round-off."""
    m = _flapper()
    res = ph.simulate(m, 1.0, dt=0.01, rtol=1e-10, atol=1e-12)
    R, T = res.pose("body")[:, :3, :3], res.twist("body")
    assert np.abs(R[:, [1, 1, 0, 2], [0, 2, 1, 1]]).max() < 1e-12   # turned about y alone
    assert np.abs(T[:, [0, 2, 4]]).max() < 1e-12                    # no roll, yaw or side rates
    assert np.abs(res.position("body")[:, 1]).max() < 1e-12
    assert np.abs(res.aero_wrench("wing_L")[:, 5]).max() > 1e-2  # the air acts


def test_a_rigid_motion_of_the_start_moves_the_flight_with_it():
    """Coordinate freedom with air: the start moved by X and the wind turned by X's rotation
    give poses X H(t) and the same body twists and air wrenches."""
    X = lie.homogeneous(lie.rpy_to_R(np.array([0.4, -0.3, 1.1])), np.array([0.5, -1.0, 2.0]))
    wind = np.array([0.5, 0.3, -0.2])
    a = ph.simulate(_flapper(wind=wind, gravity=0.0), 0.5, dt=0.01, rtol=1e-10, atol=1e-12)
    b = ph.simulate(_flapper(wind=X[:3, :3] @ wind, start=X, gravity=0.0), 0.5, dt=0.01, rtol=1e-10, atol=1e-12)
    assert np.abs(b.pose("wing_L") - X @ a.pose("wing_L")).max() < 1e-8
    assert np.abs(b.aero_wrench("wing_R") - a.aero_wrench("wing_R")).max() < 1e-8


def _flapper(wind=np.zeros(3), start=np.eye(4), gravity=9.81):
    m = ph.Model("flapper", gravity=gravity)
    m.parent("body", inertia=inertia.cylinder(0.3, 0.04, 0.3, axis="x"), pose=start,
             twist=np.r_[0.0, 0.0, 0.0, 4.0, 0.0, 0.0])
    for side, s in (("L", 1.0), ("R", -1.0)):
        m.child(f"wing_{side}", parent="body", joint=ph.Revolute((s, 0, 0), (0, s * 0.04, 0)),
                inertia=inertia.plate(0.01, 0.3, 0.1, span_axis="y"), pose=ph.pose(xyz=(0, s * 0.19, 0)),
                drive=ph.Velocity(profiles.sine(0.6, 3.0, quantity="angle")))
        m.aero(f"wing_{side}", aero.Surface(0.3, 0.1, "y" if s > 0 else "-y", "z", root=(0, -s * 0.15, 0),
                                            strips=4), coefficients=aero.ThinAirfoil(6.0))
    m.air(aero.Air(RHO, wind=tuple(wind)))
    return m


def test_the_same_model_without_air_is_the_vacuum_model():
    """without_air() flies as the same model in air of zero density (every strip force is
    proportional to rho) to round-off, and the model in real air flies differently."""
    m = _flapper()
    vac = m.without_air()
    assert vac.atmosphere is None and m.atmosphere is not None
    thin = _flapper()
    thin.air(aero.Air(density=0.0))
    run = lambda model: ph.simulate(model, 0.3, dt=0.01, rtol=1e-10, atol=1e-12)  # noqa: E731
    a, b, c = run(vac), run(thin), run(m)
    assert "aero_wrench/wing_L" not in a.data and np.abs(b.aero_wrench("wing_L")).max() == 0.0
    assert np.abs(a.pose("body") - b.pose("body")).max() < 1e-12
    assert np.abs(c.pose("body") - a.pose("body")).max() > 1e-3


@pytest.mark.parametrize("surface, coefficients, message", [
    (aero.Surface(0.5, -0.1), aero.Wang(), "chord must be a positive length"),
    (aero.Surface(0.5, 0.1, span_axis="y", normal_axis="y"), aero.Wang(), "must be perpendicular"),
    (aero.Surface(0.5, 0.1, span_axis="w"), aero.Wang(), "axis must be 'x', 'y', 'z'"),
    (aero.Surface(0.5, 0.1, strips=0), aero.Wang(), "strips must be a positive integer"),
    (aero.Surface(0.5, 0.1), "wang", "coefficients must be a phocp.aero coefficient set"),
    (aero.Surface(0.5, 0.1), aero.ThinAirfoil(-2.0), "ThinAirfoil: needs aspect_ratio > 0")])
def test_bad_surfaces_are_refused_naming_the_body(surface, coefficients, message):
    m = ph.Model("bad")
    m.parent("body", inertia=inertia.sphere(1.0, 0.1))
    m.air(aero.Air())
    m.aero("body", surface, coefficients=coefficients)
    with pytest.raises(ph.ModelError, match=message) as err:
        ph.assemble(m)
    assert "aero surface on 'body'" in str(err.value)


def test_bad_air_is_refused():
    m = ph.Model("bad")
    m.parent("body", inertia=inertia.sphere(1.0, 0.1))
    m.air(aero.Air(density=-1.0, wind=(1.0, 2.0)))
    m.aero("nobody", aero.Surface(0.5, 0.1), coefficients=aero.Wang())
    with pytest.raises(ph.ModelError) as err:
        ph.assemble(m)
    text = str(err.value)
    assert "density must be" in text and "3 components" in text and "unknown body 'nobody'" in text
