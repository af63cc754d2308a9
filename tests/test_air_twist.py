"""Twisted surfaces (Surface(twist=...)): each strip's chord turned about the quarter-chord
line by its twist, positive raising the leading edge toward the normal.

- A constant twist is the same plate turned by that angle: the same wrench and added mass
  (to round-off) as the untwisted plate given the turned chord and normal axes, at random
  motions and winds. This would catch a twist about the wrong axis or point, or of the
  wrong sign.
- In a uniform stream each strip meets the air at the plate's angle plus its own twist: a
  linear washout lowers the angle strip by strip, exactly.
- In the optimiser: the NLP's constraint Jacobian is its finite difference on a twisted
  pitching plate; a file keeps a twist of numbers, and says it drops a twist function."""
import casadi as ca
import numpy as np
import pytest

import phocp as ph
from phocp import aero, ocp, profiles
from test_air_angles import assert_jacobian_is_finite_difference, pitching_plate

RHO, CHORD, SPAN = 1.2, 0.2, 0.8


def wrench(surface, coefficients, T, wind, R=np.eye(3), options=None):
    air = aero.Air(density=RHO, wind=tuple(wind), eps=1e-3)
    part = aero.Part("wing", surface, coefficients, **(options or {}))
    W = aero.strip_wrench(air, part, 0.0, ca.DM(R), ca.DM(T))["wrench"]
    return np.array(ca.evalf(W), float).ravel(), aero.added_mass(air, part)


@pytest.mark.parametrize("theta", [0.3, -0.2])
@pytest.mark.parametrize("coefficients", [aero.Wang(), aero.ThinAirfoil(aspect_ratio=6.0),
                                          aero.Coefficients(cl=lambda a: 2 * np.pi * (a + 0.05) * ca.cos(a) ** 2,
                                                            cd=lambda a: 0.05 + 0 * a, cm=lambda a: -0.05 * ca.sin(a))],
                         ids=["Wang", "ThinAirfoil", "cambered"])
def test_a_constant_twist_is_the_plate_turned(theta, coefficients):
    root = np.array([0.02, -0.1, 0.01])
    e_c, e_n = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    quarter = root + 0.25 * CHORD * e_c
    c2, n2 = np.cos(theta) * e_c + np.sin(theta) * e_n, np.cos(theta) * e_n - np.sin(theta) * e_c
    twisted = aero.Surface(SPAN, CHORD, "y", "z", root=tuple(root), strips=5, twist=theta)
    turned = aero.Surface(SPAN, CHORD, "y", tuple(n2), root=tuple(quarter - 0.25 * CHORD * c2), strips=5,
                          chord_axis=tuple(c2))
    rng = np.random.default_rng(7)
    for _ in range(6):
        T, wind = rng.normal(0, 2, 6), rng.normal(0, 6, 3)
        for options in ({}, {"rotational": True}):
            (W1, M1), (W2, M2) = (wrench(s, coefficients, T, wind, options=options) for s in (twisted, turned))
            assert np.allclose(W1, W2, rtol=1e-12, atol=1e-12 * np.abs(W2).max()), (W1, W2)
    assert np.allclose(M1, M2, rtol=1e-12, atol=1e-15) and np.abs(M1).max() > 0


def test_washout_lowers_each_strips_angle_by_its_twist():
    """A plate at 6 deg in a uniform stream, washed out linearly from 0 at the root to -4 deg
    at the tip: strip k meets the air at 6 deg plus its twist at its middle."""
    a = np.radians(6.0)
    m = pitching_plate(aero.Wang(), wind=(-8 * np.cos(a), 0.0, 8 * np.sin(a)))   # the air from ahead and below
    twist = (0.0, np.radians(-4.0))
    part = m.surfaces[0]
    m.surfaces[0] = aero.Part(part.body, aero.Surface(part.surface.span, part.surface.chord, "y", "z",
                                                      root=part.surface.root, strips=6, twist=twist), part.coefficients)
    m.testbed(free=())
    res = ph.simulate(m, 0.02, 0.01)
    eta = (np.arange(6) + 0.5) / 6
    assert np.allclose(np.degrees(res["aero_angle/plate"][0]), 6.0 - 4.0 * eta, atol=1e-6)


def test_the_ocp_gradient_with_a_twist_is_its_finite_difference():
    m = pitching_plate(aero.Wang(), drive=ph.Velocity(profiles.constant(0.0)))
    part = m.surfaces[0]
    m.surfaces[0] = aero.Part(part.body, aero.Surface(part.surface.span, part.surface.chord, "y", "z",
                                                      root=part.surface.root, strips=4,
                                                      twist=lambda eta: 0.2 * eta ** 2), part.coefficients)
    m.testbed(free=())
    problem = ocp.Problem(m, controls=["plate"], horizon=0.4)
    problem.bounds("plate", q=(-1.0, 1.0)).minimize(ocp.EffortSquared())
    assert_jacobian_is_finite_difference(problem.transcribe(ocp.DirectCollocation(N=3, degree=2)))


def test_bad_twists_are_refused_by_name():
    for twist, words in (("steep", "twist must be an angle"), ((0.1, 0.2, 0.3), "twist must be an angle"),
                         (lambda eta: 1 / 0, "twist must give a finite angle"), (float("nan"), "finite angle")):
        m = pitching_plate(aero.Wang())
        part = m.surfaces[0]
        m.surfaces[0] = aero.Part(part.body, aero.Surface(0.5, 0.1, twist=twist), part.coefficients)
        with pytest.raises(ph.ModelError) as err:
            ph.assemble(m)
        assert "'plate'" in str(err.value) and words in str(err.value), str(err.value)


def test_a_file_keeps_a_twist_of_numbers_and_says_it_drops_a_function(tmp_path):
    from test_urdf import flyer
    m0 = flyer()
    p = m0.surfaces[0]
    m0.surfaces[0] = aero.Part(p.body, aero.Surface(p.surface.span, p.surface.chord, p.surface.span_axis,
                                                    p.surface.normal_axis, root=p.surface.root,
                                                    strips=p.surface.strips, twist=(0.05, -0.1)), p.coefficients)
    m1 = ph.from_urdf(m0.to_urdf(tmp_path / "a.urdf"))
    assert m1.surfaces[0].surface.twist == (0.05, -0.1)
    m0.surfaces[0] = aero.Part(p.body, aero.Surface(p.surface.span, p.surface.chord, twist=lambda eta: eta),
                               p.coefficients)
    with pytest.warns(UserWarning, match=r"surfaces\[0\].*its twist is a function"):
        m0.to_urdf(tmp_path / "b.urdf")
