"""Blade-element momentum inflow (aero.Inflow) on a one-blade rotor in hover: radius R =
0.5 m, chord 0.04 m (solidity c / (pi R) = 0.025), root cut at 0.2 R, untwisted at 8 deg
pitch, 100 rad/s, 2D thin-airfoil sections (slope 2 pi, no drag), 24 strips.

- Its steady start (the momentum and blade-element thrusts equal in every annulus) is an
  independent blade-element momentum solution (each annulus solved by root finding here,
  with the exact inflow angle): every strip's induced velocity to 1e-6, the thrust to 1e-6.
- Its thrust coefficient is within 5 % of Leishman's closed form for an untwisted blade in
  hover (Principles of Helicopter Aerodynamics, 2nd ed. 2006, ch. 3: lambda(r) = (sigma a
  / 16)(sqrt(1 + 32 theta r / (sigma a)) - 1), C_T = int 4 lambda^2 r dr; small angles):
  measured 0.3 %; without inflow it is 54 % higher.
- Simulated it stays there and its energy balance closes; the OCP's Jacobian is its finite
  difference; bad settings are refused by name.
What each would catch: the induced velocity added with the wrong sign (the thrust would
rise), an annulus of the wrong area (swept angle or radius), the thrust taken along the
wrong axis."""
import numpy as np
import pytest
from scipy.optimize import brentq

import phocp as ph
from phocp import aero, inertia, ocp, profiles
from test_air_angles import assert_jacobian_is_finite_difference

RHO, R, C, OMEGA, THETA, ROOT, N = 1.2, 0.5, 0.04, 100.0, np.radians(8.0), 0.2, 24


def rotor(inflow=True, drive=None, swept=2 * np.pi):
    m = ph.Model("rotor", gravity=0.0)
    m.parent("hub", inertia=inertia.sphere(1.0, 0.05))
    m.testbed(free=())
    m.child("blade", "hub", ph.Revolute((0, 0, 1)), inertia.box(0.05, (C, R, 0.002)),
            drive=drive or ph.Velocity(profiles.constant(OMEGA)))
    m.air(aero.Air(density=RHO, wind=(0.0, 0.0, 0.0)))
    # the blade along +y turns toward -x: its leading edge; the pitch raises it toward +z
    m.aero("blade", aero.Surface((1 - ROOT) * R, C, "y", "z", root=(0.0, ROOT * R, 0.0), strips=N,
                                 chord_axis="-x", twist=THETA),
           aero.ThinAirfoil(None, cd0=0.0), inflow=aero.Inflow(swept) if inflow else None)
    return m


def ct(thrust):
    return thrust / (RHO * np.pi * R ** 2 * (OMEGA * R) ** 2)


def independent_bem():
    """Each annulus: 1/2 rho c dr (U_t^2 + v^2) C_L(theta - phi) cos phi = 4 pi rho r dr v^2."""
    ds = (1 - ROOT) * R / N
    r = ROOT * R + (np.arange(N) + 0.5) * ds
    cl = lambda a: float(aero.ThinAirfoil(None, cd0=0.0).evaluate(np.array([a]))[0][0])  # noqa: E731
    def residual(v, rk):
        phi = np.arctan2(v, OMEGA * rk)
        return 0.5 * RHO * C * ds * ((OMEGA * rk) ** 2 + v ** 2) * cl(THETA - phi) * np.cos(phi) - 4 * np.pi * RHO * rk * ds * v ** 2
    v = np.array([brentq(residual, 1e-6, 20.0, args=(rk,), xtol=1e-14) for rk in r])
    thrust = sum(4 * np.pi * RHO * rk * ds * vk ** 2 for rk, vk in zip(r, v))
    return v, thrust


def test_a_hovering_rotor_is_blade_element_momentum_and_leishmans():
    system = ph.assemble(rotor())
    res = ph.simulate(system, 0.05, 0.01, rtol=1e-10)
    v = res["x"][0][[system.x_names.index(f"inflow:blade[{k}]") for k in range(N)]]
    v_ref, T_ref = independent_bem()
    assert np.allclose(v, v_ref, rtol=1e-6), np.abs(v / v_ref - 1).max()
    T = res["air_force/blade"][:, 2]
    assert np.allclose(T, T_ref, rtol=1e-6) and np.ptp(T) < 1e-9 * T[0]           # steady, from the start
    sigma, a, rr = C / (np.pi * R), 2 * np.pi, np.linspace(ROOT, 1, 20001)
    lam = sigma * a / 16 * (np.sqrt(1 + 32 * THETA * rr / (sigma * a)) - 1)
    closed = float(np.sum(0.5 * (4 * lam[1:] ** 2 * rr[1:] + 4 * lam[:-1] ** 2 * rr[:-1]) * np.diff(rr)))
    assert abs(ct(T[0]) / closed - 1) < 0.05
    bare = ph.simulate(rotor(inflow=False), 0.02, 0.01)["air_force/blade"][0, 2]
    assert ct(bare) > 1.3 * ct(T[0])                                               # inflow unloads it
    E = np.abs(res.energy()["total"]).max() + np.abs(res["work"]).max()
    assert np.abs(res.energy_balance()).max() < 1e-8 * E


def test_bad_inflow_is_refused_by_name():
    for swept, words in ((0.0, "swept must be an angle"), (7.0, "swept must be an angle")):
        with pytest.raises(ph.ModelError) as err:
            ph.assemble(rotor(swept=swept))
        assert "'blade'" in str(err.value) and words in str(err.value)


def test_the_ocp_gradient_with_inflow_is_its_finite_difference():
    m = rotor(drive=ph.Velocity(profiles.constant(20.0)))
    problem = ocp.Problem(m, controls=["blade"], horizon=0.1)
    problem.minimize(ocp.EffortSquared())
    assert_jacobian_is_finite_difference(problem.transcribe(ocp.DirectCollocation(N=2, degree=2)))
