"""The lifting line (phocp.aero.inflow) against vortex-lattice figures and Prandtl's ideal.
The lattice figures (4.04-4.07, 4.3-4.5, -0.41) are those measured with vortex-lattice and
unsteady-lattice codes when issue 25 was filed; they were not rerun here and come from no
paper: unverified. Prandtl's elliptic e = 1 is exact.

A wing of 2D thin-airfoil sections (ThinAirfoil(None): slope 2 pi, no drag) held in a
10 m/s stream, with unsteady=True and inflow=LiftingLine(), starts at the steady lifting
line (its lag states at the fixed point), so one evaluation gives its steady loads.

- A rectangular wing of aspect ratio 5.2: lift slope within 5 % of 4.04/rad (vortex
  lattice; Helmbold's formula gives 4.32, strip theory 2 pi); at aspect ratio 6 within 5 %
  of 4.3 (unsteady lattice) to 4.5 (lattice). Weissinger's method converges to them with
  the strips: 4.13, 4.08, 4.04 at 16, 24, 40 strips (AR 5.2).
- An elliptic planform: span efficiency e = L^2 / (q pi b^2 D_i) within 2 % of 1 (Prandtl:
  exactly 1). Equal strips resolve the elliptic tips slowly: 1.062, 1.042, 1.027, 1.019 at
  16, 24, 40, 64 strips; 64 are used.
- The AR 5.2 wing rolling at p: C_lp within 15 % of -0.41 (vortex lattice; strip theory
  gives -2 pi / 6 = -1.05, and phocp's strips with the finite-wing slope -0.754).
- In a simulation the wing started at the steady lifting line stays there, and the energy
  balance closes with the air's work; the OCP's Jacobian is its finite difference.

What each would catch: a trailing leg of the wrong sign or direction (the lift would rise
above 2 pi), the own bound vortex counted twice or not removed (slope off by tens of per
cent), the induced velocity left out of the force's direction (no induced drag: e infinite)."""
import numpy as np
import pytest

import phocp as ph
from phocp import aero, inertia, ocp, profiles
from test_air_angles import assert_jacobian_is_finite_difference, energy_moved

RHO, U = 1.2, 10.0


def wing(span, chord, strips, alpha_deg=3.0, roll_rate=None, **inflow):
    """A wing (one surface across the whole span) in a stream at ``alpha_deg``; rolling about
    the stream's axis at ``roll_rate`` if given."""
    m = ph.Model("wing", gravity=0.0)
    m.parent("frame", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    body = "frame"
    if roll_rate is not None:
        m.child("wing", "frame", ph.Revolute((1, 0, 0)), inertia.box(0.1, (0.2, span, 0.01)),
                drive=ph.Velocity(profiles.constant(roll_rate)))
        body = "wing"
    a = np.radians(alpha_deg)
    m.air(aero.Air(density=RHO, wind=(-U * np.cos(a), 0.0, U * np.sin(a)), eps=0.0))
    m.aero(body, aero.Surface(span, chord, "y", "z", root=(0.0, -span / 2, 0.0), strips=strips),
           aero.ThinAirfoil(None, cd0=0.0), unsteady=True, inflow=aero.LiftingLine(**inflow))
    return m


def steady(m, alpha_deg=3.0):
    """(lift, induced drag, area, span) of the wing's steady start."""
    res = ph.simulate(m, 0.01, 0.01)
    a = np.radians(alpha_deg)
    F = res["air_force"][0]
    s = m.surfaces[0].surface
    return F[2] * np.cos(a) + F[0] * np.sin(a), F[2] * np.sin(a) - F[0] * np.cos(a), s.area, s.span


@pytest.mark.parametrize("aspect_ratio, low, high", [(5.2, 4.04, 4.04), (6.0, 4.3, 4.5)])
def test_lift_slope_of_a_rectangular_wing(aspect_ratio, low, high):
    L, _, S, _ = steady(wing(aspect_ratio * 0.2, 0.2, 40))
    slope = L / (0.5 * RHO * U ** 2 * S) / np.radians(3.0)
    assert 0.95 * low <= slope <= 1.05 * high, slope
    assert slope < 2 * np.pi * aspect_ratio / (aspect_ratio + 2) + 0.05   # below Helmbold's and the AR fix's


def test_an_elliptic_wing_has_span_efficiency_one():
    b, c0 = 1.2, 0.25
    L, D, _, _ = steady(wing(b, lambda eta: c0 * np.sqrt(1 - (2 * eta - 1) ** 2), 64))
    e = L ** 2 / (np.pi * 0.5 * RHO * U ** 2 * b ** 2 * D)
    assert abs(e - 1) < 0.02, e


def test_roll_damping_of_the_aspect_ratio_5_wing_and_its_energy():
    b, c, p = 1.04, 0.2, 0.5
    res = ph.simulate(wing(b, c, 24, alpha_deg=0.0, roll_rate=p), 0.5, 0.05, rtol=1e-9)
    C_l = res["aero_wrench/wing"][:, 0] / (0.5 * RHO * U ** 2 * b * c * b)
    C_lp = C_l / (p * b / (2 * U))
    assert np.allclose(C_lp, C_lp[0], rtol=1e-6)                           # it starts steady and stays
    assert abs(C_lp[0] / -0.41 - 1) < 0.15, C_lp[0]
    P = res.aero_power("wing")
    moved = energy_moved(res, P)
    assert np.abs(res.energy_balance()).max() < 1e-8 * moved and P.max() < 0   # rolling works the air


def test_bad_lifting_lines_are_refused_by_name():
    cases = [(dict(unsteady=False), "needs unsteady=True"), (dict(strips=1), "needs at least 2 strips"),
             (dict(core=-1.0), "core must be a positive")]
    for case, words in cases:
        m = ph.Model("wing", gravity=0.0)
        m.parent("frame", inertia=inertia.sphere(1.0, 0.1))
        m.testbed(free=())
        m.air(aero.Air())
        m.aero("frame", aero.Surface(1.0, 0.2, strips=case.get("strips", 4)), aero.ThinAirfoil(None),
               unsteady=case.get("unsteady", True), inflow=aero.LiftingLine(case.get("core", 0.01)))
        with pytest.raises(ph.ModelError) as err:
            ph.assemble(m)
        assert "'frame'" in str(err.value) and words in str(err.value), str(err.value)


def test_the_ocp_gradient_with_a_lifting_line_is_its_finite_difference():
    m = ph.Model("wing", gravity=0.0)
    m.parent("frame", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    m.child("wing", "frame", ph.Revolute((0, -1, 0)), inertia.box(0.1, (0.2, 0.8, 0.01)),
            drive=ph.Velocity(profiles.constant(0.0)))
    m.air(aero.Air(density=RHO, wind=(-U, 0.0, 0.0)))
    m.aero("wing", aero.Surface(0.8, 0.2, "y", "z", root=(0.0, -0.4, 0.0), strips=4),
           aero.ThinAirfoil(None), unsteady=True, inflow=aero.LiftingLine())
    problem = ocp.Problem(m, controls=["wing"], horizon=0.3)
    problem.bounds("wing", q=(-0.5, 0.5)).minimize(ocp.EffortSquared())
    assert_jacobian_is_finite_difference(problem.transcribe(ocp.DirectCollocation(N=3, degree=2)))


def test_a_file_keeps_the_lifting_line(tmp_path):
    """A surface on the lifting line goes into a URDF with its core and comes back on it."""
    m0 = wing(1.04, 0.2, 6, core=0.02)
    m1 = ph.from_urdf(m0.to_urdf(tmp_path / "wing.urdf"))
    assert m1.surfaces[0].inflow == aero.LiftingLine(0.02) and m1.surfaces == m0.surfaces
