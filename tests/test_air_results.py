"""The air in a result: world-frame force and moment channels per body and for the model,
their means in the summary, and the plot of them against the weight."""
import numpy as np
import pytest

import phocp as ph
from phocp import aero, inertia, profiles, split

RHO = 1.225


def flapper(gravity=0.0, added_mass=False):
    m = ph.Model("flapper", gravity=gravity)
    m.parent("body", inertia=inertia.cylinder(0.3, 0.04, 0.3, axis="x"),
             twist=np.r_[0.0, 0.0, 0.0, 4.0, 0.0, 0.0])
    for side, s in (("L", 1.0), ("R", -1.0)):
        m.child(f"wing_{side}", parent="body", joint=ph.Revolute((s, 0, 0), (0, s * 0.04, 0)),
                inertia=inertia.plate(0.01, 0.3, 0.1, span_axis="y"), pose=ph.pose(xyz=(0, s * 0.19, 0)),
                drive=ph.Velocity(profiles.sine(0.6, 3.0 + 0.5 * s, quantity="angle")))  # asymmetric: it turns
        m.aero(f"wing_{side}", aero.Surface(0.3, 0.1, "y" if s > 0 else "-y", "z", root=(0, -s * 0.15, 0),
                                            strips=4), coefficients=aero.ThinAirfoil(6.0), added_mass=added_mass)
    m.air(aero.Air(RHO))
    return m


@pytest.mark.parametrize("added_mass", [False, True])
def test_the_air_channels_are_the_rate_of_the_robots_momentum(added_mass):
    """No gravity, free flight: the robot's world linear momentum changes at the rate of
    the air's total force, its angular momentum about its centre of mass at the rate of the
    air's moment about that centre. The channels are integrated by Simpson's rule on the
    samples, whose error (O(dt^4)) is bounded by integrating again on every other sample
    (16 times the error; their difference 15 times), against the momenta the integrator
    kept to rtol 1e-10 (1e-8 of the scale allowed, as in tests/momentum_balance.py)."""
    res = ph.simulate(flapper(added_mass=added_mass), 0.5, dt=0.0005, rtol=1e-10, atol=1e-12)
    c = res.centre_of_mass()
    P = res.total_momentum()
    L_c, p = P[:, :3] - np.cross(c, P[:, 3:]), P[:, 3:]
    F, M = res["air_force"], res["air_moment"]
    assert np.allclose(F, sum(res[f"air_force/{b}"] for b in ("wing_L", "wing_R")), rtol=0, atol=1e-14)
    for change, rate in ((p - p[0], F), (L_c - L_c[0], M)):
        scale = np.abs(change).max()
        assert scale > 1e-3 * np.abs(P).max()                     # the air does act
        fine, coarse = split.integral(res.t, rate), split.integral(res.t[::2], rate[::2])
        quad = np.abs(coarse - fine[::2]).max()
        assert quad < 1e-3 * scale                                  # the samples resolve the air
        assert np.abs(fine - change).max() <= 1e-8 * scale + quad


def test_the_summary_names_the_mean_air_force_and_the_weight():
    res = ph.simulate(flapper(gravity=9.81), 0.3, dt=0.01)
    text = res.summary()
    F = res["air_force"].mean(axis=0)
    assert "mean air force (world)" in text and f"{F[2]:.4g}" in text
    assert "weight" in text


def test_the_air_plot_draws_every_body_the_total_and_the_weight(tmp_path):
    res = ph.simulate(flapper(gravity=9.81), 0.3, dt=0.01)
    assert "air" in res.plot_kinds()
    fig = res.plot("air")
    labels = {line.get_label() for ax in fig.axes for line in ax.get_lines()}
    assert {"wing_L", "wing_R", "total", "weight"} <= labels
    res.save(tmp_path / "r")
    again = ph.load_result(tmp_path / "r")
    assert "air" in again.plot_kinds()
    again.plot("air")
