"""Dynamic stall (aero.DynamicStall, after Goman & Khrabrov 1994, J Aircraft 31(5):1109): a
2D plate pitching about its quarter chord through the static stall (12 +- 8 deg, the
ThinAirfoil's C_L peaking at 1.41 near 13.7 deg) in a 10 m/s stream.

- At low reduced frequency the static curve returns: the largest gap between the dynamic
  and the static C_L shrinks in proportion to k (the lag is tau c / U of a slow motion).
- At k = 0.1 the lift overshoots the static maximum on the upstroke and the C_L-alpha loop
  encloses an area (hysteresis), as measured loops of pitching airfoils do (McAlister,
  Carr & McCroskey 1978, NASA TP 1100; the model's papers).
- The energy balance closes with the air's work (to ten times the integrator's rtol of the
  energy moved, and ten times its atol: the work moved is only 6e-5 J); the OCP's Jacobian is its finite
  difference (the separation's rate reads the accelerations).
What each would catch: a separation that does not lag (no loop), one that lags the wrong way
(C_L below the static curve on the upstroke), a rate without the angle's derivative."""
import numpy as np
import pytest

import phocp as ph
from phocp import aero, inertia, ocp, profiles
from test_air_angles import assert_jacobian_is_finite_difference, energy_moved

RHO, U, C, SPAN = 1.2, 10.0, 0.2, 1.0
STATIC = aero.ThinAirfoil(None, cd0=0.01, stall_deg=15.0)


def plate(k, coefficients, mean_deg=12.0, amp_deg=8.0, drive=None):
    f = k * U / (C / 2) / (2 * np.pi)
    m = ph.Model("pitching", gravity=0.0)
    m.parent("frame", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    m.child("plate", "frame", ph.Revolute((0, -1, 0)), inertia.shift(inertia.box(0.01, (C, SPAN, 0.001)), (-0.25 * C, 0, 0)),
            pose=ph.pose(rpy=(0, -np.radians(mean_deg), 0)),
            drive=drive or ph.Velocity(profiles.sine(np.radians(amp_deg), f, quantity="angle")))
    m.air(aero.Air(density=RHO, wind=(-U, 0.0, 0.0), eps=0.0))
    m.aero("plate", aero.Surface(SPAN, C, "y", "z", root=(-0.25 * C, -SPAN / 2, 0.0), strips=1), coefficients)
    return m


def loop(k, periods=2):
    """(alpha deg, C_L, result) over the last period."""
    T = 2 * np.pi / (k * U / (C / 2))
    res = ph.simulate(plate(k, aero.DynamicStall(STATIC)), periods * T, dt=T / 200, rtol=1e-9, atol=1e-11)
    last = res.t >= (periods - 1) * T - 1e-12
    alpha = np.degrees(np.asarray(res["aero_angle/plate"]).reshape(len(res.t), -1)[last, 0])
    return alpha, res["air_force/plate"][last, 2] / (0.5 * RHO * U ** 2 * C * SPAN), res


def test_slowly_the_static_curve_returns():
    gaps = []
    for k in (0.001, 0.0005):
        alpha, CL, _ = loop(k)
        gaps.append(np.abs(CL - STATIC.evaluate(np.radians(alpha))[0]).max())
    assert gaps[0] < 0.05 and 0.4 < gaps[1] / gaps[0] < 0.6, gaps


def test_at_k_0_1_the_lift_overshoots_and_loops():
    alpha, CL, res = loop(0.1)
    static_max = STATIC.evaluate(np.radians(np.linspace(0, 30, 3001)))[0].max()
    assert CL.max() > 1.1 * static_max
    area = abs(np.sum(0.5 * (CL[1:] + CL[:-1]) * np.diff(alpha)))      # the loop's, in deg
    assert area > 1.0
    P = res.aero_power("plate")
    moved = energy_moved(res, P)
    assert np.abs(res.energy_balance()).max() < 1e-8 * moved + 10 * 1e-11    # 10 rtol and 10 atol


def test_bad_dynamic_stall_is_refused_by_name():
    for cset, words in ((aero.DynamicStall(aero.Wang()), "static must be a ThinAirfoil"),
                        (aero.DynamicStall(STATIC, tau1=0.0), "tau1 must be > 0")):
        with pytest.raises(ph.ModelError) as err:
            ph.assemble(plate(0.1, cset))
        assert "'plate'" in str(err.value) and words in str(err.value), str(err.value)


def test_the_ocp_gradient_with_dynamic_stall_is_its_finite_difference():
    m = plate(0.1, aero.DynamicStall(STATIC), drive=ph.Velocity(profiles.constant(0.0)))
    problem = ocp.Problem(m, controls=["plate"], horizon=0.3)
    problem.bounds("plate", q=(-0.5, 0.5)).minimize(ocp.EffortSquared())
    assert_jacobian_is_finite_difference(problem.transcribe(ocp.DirectCollocation(N=3, degree=2)))
