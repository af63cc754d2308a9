"""Inputs that once gave a wrong answer without a word: an angle profile's start, a surface
added twice, surfaces with no air. Each is now right, or refused naming the body."""
import numpy as np
import pytest

import phocp as ph
from phocp import aero, inertia, lie, profiles

A, F = 0.4, 2.0
AXIS, POINT = (1.0, 0.0, 0.0), (0.0, 0.1, 0.0)


def hinge(*drive_profiles) -> ph.Model:
    """A wing on a fixed base: one revolute joint (a rate or angle profile), or a two-DOF
    joint at the same point (one profile per DOF)."""
    m = ph.Model("hinge", gravity=0.0)
    m.parent("base", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    joint = ph.Revolute(AXIS, POINT) if len(drive_profiles) == 1 else ph.MultiDof(POINT, dofs=("rx", "rz"))
    m.child("wing", "base", joint, inertia.plate(0.01, 0.3, 0.1, "y"), pose=ph.pose((0, 0.25, 0)),
            drive=ph.Velocity(list(drive_profiles) if len(drive_profiles) > 1 else drive_profiles[0]))
    return m


def test_an_angle_profile_is_the_joint_angle_from_the_start():
    """``cosine(A, f, quantity="angle")`` puts the joint at A at t = 0 (the pose given is
    angle 0) and at A cos(wt) after: it once ran as A (cos wt - 1), offset by -A."""
    res = ph.simulate(hinge(profiles.cosine(A, F, quantity="angle")), 0.5, dt=0.01, rtol=1e-10)
    w = 2 * np.pi * F
    assert np.allclose(res.q("wing"), A * np.cos(w * res.t), rtol=0, atol=1e-12)
    S = np.concatenate([AXIS, np.cross(POINT, AXIS)])
    H0 = lie.exp_twist(S, A) @ ph.pose((0, 0.25, 0))
    assert np.allclose(res.pose("wing")[0], H0, rtol=0, atol=1e-12)


def test_an_integrated_angle_starts_at_the_profiles_angle():
    """A joint whose coordinates are integrated (a rate profile with no closed-form
    integral beside an angle profile) starts its angle at the profile's value too."""
    rate = profiles.Profile(lambda t: 0.3 * np.pi * t, "rate", "ramp")  # no integral given
    res = ph.simulate(hinge(profiles.cosine(A, F, quantity="angle"), rate), 0.5, dt=0.01,
                      rtol=1e-10, atol=1e-12)
    q = res.q("wing")
    assert np.allclose(q[:, 0], A * np.cos(2 * np.pi * F * res.t), rtol=0, atol=1e-8)
    assert np.allclose(q[:, 1], 0.15 * np.pi * res.t ** 2, rtol=0, atol=1e-8)


def test_a_rate_profile_still_starts_at_the_pose_given():
    res = ph.simulate(hinge(profiles.cosine(A, F)), 0.5, dt=0.01, rtol=1e-10)
    w = 2 * np.pi * F
    assert np.allclose(res.q("wing"), A * np.sin(w * res.t) / w, rtol=0, atol=1e-12)


def flier(*surfaces, air=True) -> ph.Model:
    m = hinge(profiles.sine(A, F, quantity="angle"))
    if air:
        m.air(aero.Air())
    for s in surfaces:
        m.aero("wing", s, aero.Dickinson())
    return m


PLATE = aero.Surface(span=0.3, chord=0.1, span_axis="y", normal_axis="z", root=(0, -0.15, 0))


def test_the_same_surface_twice_on_one_body_is_refused():
    with pytest.raises(ph.ModelError, match=r"body 'wing' carries the same surface twice"):
        ph.assemble(flier(PLATE, PLATE))
    other = aero.Surface(span=0.3, chord=0.1, span_axis="y", normal_axis="z", root=(0, -0.15, 0), strips=8)
    with pytest.raises(ph.ModelError, match=r"the same surface twice"):  # equal, not the same object
        ph.assemble(flier(PLATE, other))


def test_two_surfaces_side_by_side_are_accepted():
    outer = aero.Surface(span=0.3, chord=0.1, span_axis="y", normal_axis="z", root=(0, 0.15, 0))
    ph.assemble(flier(PLATE, outer))


def test_surfaces_with_no_air_stated_are_refused():
    with pytest.raises(ph.ModelError, match=r"surfaces on \['wing'\] but no air"):
        ph.assemble(flier(PLATE, air=False))


def test_vacuum_said_out_loud_is_accepted():
    m = flier(PLATE, air=False).air(None)
    ph.assemble(m)
    ph.assemble(flier(PLATE).without_air())
