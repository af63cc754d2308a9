"""phocp.split: the momentum change split into inertia, air and gravity, and the parent's
motion split into the joint motion's part and the air's.

The split's change comes from the recorded momenta (``momentum_world``), its parts from the
recorded wrenches (``aero_wrench``, the stand's ``reaction``, gravity from the masses)
integrated by Simpson's rule on the samples: they agree to the quadrature's O(dt^4) error
plus the integrator's (rtol 1e-10), which is what the tolerances below state.
"""
from __future__ import annotations

import numpy as np
import pytest

import phocp as ph
from phocp import aero, inertia, profiles, split

G0 = 9.80665


def flapper(air: bool = True, gravity: float = G0, wind=(-3.0, 0.0, 0.5)) -> ph.Model:
    """A box body and two plate wings flapping about x (mirrored), in a
    wind: a free flyer whose every body feels the air."""
    m = ph.Model("flapper", gravity=gravity)
    m.parent("body", inertia=inertia.box(0.2, (0.20, 0.06, 0.06)), twist=np.r_[0.1, -0.2, 0.3, 1.0, 0.0, 0.2])
    for side, s in (("L", 1.0), ("R", -1.0)):
        flap = profiles.harmonics([s * 0.6], 3.0, quantity="angle")
        m.child(f"wing_{side}", parent="body", joint=ph.Revolute((1, 0, 0), (0.0, s * 0.03, 0.0)),
                inertia=inertia.plate(0.01, 0.25, 0.08, span_axis="y"),
                pose=ph.pose(xyz=(0.0, s * 0.155, 0.0)), drive=ph.Velocity(flap))
        m.aero(f"wing_{side}", aero.Surface(0.25, 0.08, "y" if s > 0 else "-y", "z",
                                            root=(0.0, -s * 0.125, 0.0), strips=4), coefficients=aero.Wang())
    m.aero("body", aero.Surface(0.20, 0.06, "x", "z", root=(-0.1, 0.0, 0.0), strips=2), coefficients=aero.Wang())
    m.air(aero.Air(1.225, wind=wind))
    return m if air else m.without_air()


def _sim(model, t_final=0.5, dt=1e-3):
    return ph.simulate(model, t_final, dt=dt, rtol=1e-10, atol=1e-12)


@pytest.fixture(scope="module")
def flight():
    m = flapper()
    return m, _sim(m), _sim(m, dt=2e-3)


@pytest.mark.parametrize("about", ["com", "origin"])
@pytest.mark.parametrize("bodies", [None, "body", ["wing_L", "body"]])
def test_the_parts_add_up_to_the_recorded_momentum_change(flight, about, bodies):
    m, res, coarse = flight
    s = split.momentum_split(res, m, bodies, about)
    assert np.abs(s.air).max() > 1e-2 * np.abs(s.change).max()     # the air matters here
    assert s.relative_residual() < 1e-8
    # the residual is the quadrature's: halving the sampling step cuts it by about 2^4
    assert split.momentum_split(coarse, m, bodies, about).relative_residual() > 8 * s.relative_residual()


def test_the_parents_free_rates_are_the_sum_of_their_causes(flight):
    """The residual is the momentum balance's (1e-8 of the momentum, the quadrature's),
    mapped by the inverse locked inertia, whose angular part is small: 1e-7 of the rates."""
    m, res, coarse = flight
    ms = split.motion_split(res, m)
    H = res.pose("body")
    omega_world = np.einsum("nij,nj->ni", H[:, :3, :3], res.twist("body")[:, :3])
    assert np.allclose(ms.nu[:, :3], omega_world, atol=1e-12)
    assert np.abs(ms.residual).max() < 1e-7 * np.abs(ms.nu).max()
    assert np.abs(split.motion_split(coarse, m).residual).max() > 8 * np.abs(ms.residual).max()
    assert np.abs(ms.inertial).max() > 1e-2 * np.abs(ms.nu).max()       # the flapping turns it


def test_in_vacuum_the_air_part_is_zero_and_momentum_is_conserved():
    m = flapper(air=False, gravity=0.0)
    res = _sim(m)
    whole, parent = split.momentum_split(res, m, about="origin"), split.momentum_split(res, m, "body")
    assert not np.any(whole.air) and not np.any(parent.air)
    P = res.total_momentum()
    assert np.abs(whole.change).max() < 1e-8 * np.abs(P).max()           # conservation
    assert np.allclose(parent.change, parent.inertial, atol=1e-8 * np.abs(P).max())


def test_gravity_alone_changes_the_linear_momentum_by_minus_m_g_t():
    m = flapper(air=False)
    res = _sim(m)
    s = split.momentum_split(res, m)
    M = sum(inertia.mass(b.inertia) for b in m.bodies)
    assert np.allclose(s.gravity[:, 5], -M * G0 * res.t, rtol=0, atol=1e-12)
    assert np.allclose(s.change[:, 5], -M * G0 * res.t, rtol=0, atol=1e-8)
    assert np.abs(s.gravity[:, :3]).max() < 1e-10                       # no moment about the com


def test_a_rigid_glider_in_air_has_no_inertial_part():
    from phocp.problems import glider
    sys = ph.assemble(glider.build())
    x0 = glider.trim(sys, 9.0)["x"]
    x0[sys.x_names.index("twist:body[5]")] += 0.5                        # a gust from below: it pitches
    res = ph.simulate(sys, 0.6, dt=2e-3, x0=x0, inputs={"tail": lambda t: 0 * t}, rtol=1e-10, atol=1e-12)
    ms = split.motion_split(res, sys.model)
    assert np.abs(ms.air).max() > 0.1                                   # the air turns and slows it
    assert np.abs(ms.inertial).max() < 1e-10 * np.abs(ms.nu).max()       # nothing but the air and gravity
    s = split.momentum_split(res, sys.model)                            # body drag: an external wrench
    assert np.abs(s.external).max() > 1e-3
    assert s.relative_residual() < 1e-8


def test_bad_arguments_are_refused_naming_them(flight):
    m, res, _ = flight
    with pytest.raises(ValueError, match="wing_X"):
        split.momentum_split(res, m, "wing_X")
    with pytest.raises(ValueError, match="about"):
        split.momentum_split(res, m, about="tip")
    m2 = flapper().testbed(free=("rx", "rz"))
    with pytest.raises(ValueError, match="rx"):
        split.motion_split(res, m2)


def test_an_external_wrench_given_in_parts_is_booked_as_external():
    """A constant world force given as ``(tau, f)`` on a wing: the robot's linear momentum
    grows by ``f t`` and the split books all of it as external."""
    m = flapper(air=False, gravity=0.0)
    f = np.array([0.3, -0.1, 0.2])
    m.wrench("wing_L", lambda t, H, T: ([0.0, 0.0, 0.0], list(f)), frame="world")
    res = _sim(m, t_final=0.2)
    s = split.momentum_split(res, m, about="origin")
    assert np.allclose(s.external[:, 3:], np.outer(res.t, f), rtol=0, atol=1e-13)
    assert np.allclose(s.change[:, 3:], np.outer(res.t, f), rtol=0, atol=1e-8)
    assert s.relative_residual() < 1e-8
