"""The observations of problems multichild_flaps, gull_wing, transformer and fully_adaptive
(thesis A.2.1, 5.3, 5.4 with B.2, 5.5), each asserted with a number on a short horizon.

The scripts are imported from problems/ (on sys.path, see conftest.py). What is exact in the
equations (the tree's wrench recursion, mirror symmetry, momentum conservation) is asserted
a few orders above the integrators' tolerance (rtol 1e-10), physical observations by their
size and sign.
"""
import numpy as np
import pytest

import fully_adaptive
import gull_wing
import multichild_flaps
import phocp as ph
import transformer
from momentum_balance import assert_momentum_balance

MIRROR = np.diag([1.0, -1.0, 1.0, 1.0])


# -- multichild_flaps (thesis A.2.1) ----------------------------------------------------------

@pytest.fixture(scope="module")
def flaps():
    return multichild_flaps.run(1.0)


def test_a_child_that_is_also_a_parent(flaps):
    """The wing's joint wrench is its own inertial wrench plus its two flaps' reactions,
    carried over their joints, to round-off; every joint's ports balance; energy closes."""
    m, res, _ = flaps
    assert m["tree_identity_max_rel"] < 1e-12
    assert m["power_balance_max_abs"] < 1e-14
    assert m["energy_balance_max_rel"] < 1e-8
    model = multichild_flaps.build()
    assert_momentum_balance(res, model, 1e-8)  # free, compensated: momentum is conserved
    assert m["sides_max_diff"] < 1e-12
    assert [b.name for b in model.bodies if b.parent == "wing_L"] == ["flap1_L", "flap2_L"]


def test_antiphase_flaps_leave_a_couple_on_the_wing(flaps):
    """What the flaps' motion adds to their reaction on the wing: in antiphase the vertical
    forces cancel (to 0.24 % of one flap's) and so do the hinge moments, and a couple about
    the wing's chord axis is left, twice one flap's moment about it; the shoulder feels it."""
    m, res, held = flaps
    d1, d2 = multichild_flaps.flap_motion_reactions(res, held)
    assert m["flap_force_z_max_N"] > 0.01
    assert m["flaps_net_over_single_force"] < 0.01
    assert m["flaps_net_hinge_moment_y_max_Nm"] < 0.1 * m["flap_hinge_moment_y_max_Nm"]
    assert m["flaps_couple_x_max_Nm"] > 1.5 * np.max(np.abs(d1[:, 0]))
    assert m["shoulder_effort_change_from_flaps_max_Nm"] == pytest.approx(m["flaps_couple_x_max_Nm"], rel=0.1)


# -- gull_wing (thesis 5.3) -------------------------------------------------------------------

@pytest.fixture(scope="module")
def gull():
    res = ph.simulate(gull_wing.build(), gull_wing.T_FINAL, gull_wing.DT, rtol=1e-10, atol=1e-12)
    bare = ph.simulate(gull_wing.build(thrust_on=False, gravity=0.0), gull_wing.T_FINAL, gull_wing.DT,
                       rtol=1e-10, atol=1e-12)
    return res, bare


def test_the_roll_rate_changes_sign_during_the_asymmetric_morph(gull):
    """Right wing gulled: the body rolls right (positive roll rate); once the gull has
    switched to the left wing the roll rate decreases through zero (at 1.27 s) and turns
    negative."""
    res, _ = gull
    r = gull_wing.roll_response(res)
    assert r["roll_rate_at_switch_rad_s"] > 0.1
    assert r["roll_rate_after_morph_rad_s"] > 0.1
    assert gull_wing.SWITCH + gull_wing.MORPH < r["roll_rate_sign_change_t_s"] < gull_wing.T_FINAL - 0.5
    assert r["roll_rate_at_end_rad_s"] < -0.5
    p = res.twist("body")[:, 0]
    late = res.t > r["roll_rate_sign_change_t_s"]
    assert np.all(p[late] < 0)
    assert np.max(np.abs(res.energy_balance())) < 1e-8 * np.max(res.kinetic())
    # the stand's moment, gravity's and the thrust's against the angular momentum's change
    assert_momentum_balance(res, gull_wing.build(), 1e-8)


def test_without_thrust_the_morph_only_kicks_the_roll(gull):
    """No thrust, g = 0: the roll's angular momentum is conserved (zero), so the body rolls
    only while the wings move and is at rest once they stop."""
    _, bare = gull
    p = bare.twist("body")[:, 0]
    moving = (bare.t < gull_wing.SWITCH + gull_wing.MORPH + 0.01)
    assert np.max(np.abs(p[moving])) > 0.1
    assert np.max(np.abs(p[~moving])) < 1e-7
    assert np.max(np.abs(bare.reaction()[:, 0])) < 1e-9  # the test bed never holds the roll


def test_thrust_is_normal_to_each_section(gull):
    """Each section's thrust, THRUST_RATIO times its weight, is a force along the section's
    own +z at its centre of mass, whatever the section's attitude: the power phocp books for
    it is that force times the section's own z velocity at its centre, to round-off, while
    the sections turn through the gull (by radians)."""
    res, _ = gull
    model = gull_wing.build()
    for side, _ in gull_wing.SIDES:
        for name, part in ((f"wing_{side}", gull_wing.WING), (f"subwing_{side}", gull_wing.SUBWING)):
            assert np.abs(ph.inertia.com(model.body(name).inertia)).max() < 1e-15  # the frame is at the centre
            f = gull_wing.THRUST_RATIO * part["mass"] * gull_wing.G0
            v_z = res.twist(name)[:, 5]
            assert np.ptp(res.rpy(name)[:, 0]) > 0.1 or np.ptp(res.rpy(name)[:, 1]) > 0.1
            assert np.abs(res[f"power_ext/{name}"] - f * v_z).max() <= 1e-12 * f * np.abs(v_z).max(), name


# -- transformer (thesis 5.4, B.2) ------------------------------------------------------------

@pytest.mark.parametrize("variant", ["5.4", "B.2"])
def test_no_height_drift(variant):
    """The per-wingbeat mean height stays where it started to the integrator's level
    (below 1e-7 of the motion's amplitude after 20 s; the full 200 s run gives 1.3e-7); the
    thesis saw 3.7 % at 100 s and 18 % at 157 s."""
    model = transformer.build(variant)
    res = ph.simulate(model, 20.0, transformer.DT, rtol=transformer.RTOL, atol=transformer.ATOL)
    d = transformer.drift(res)
    assert d["z_amplitude_m"] > 5e-3
    assert d["z_drift_rel"] < 1e-7
    assert d["energy_balance_max_rel"] < 1e-8
    assert_momentum_balance(res, model, 1e-8)
    z = res.q("subwing_L")
    assert np.ptp(z) == pytest.approx(transformer.EXT, rel=1e-9)
    if variant == "B.2":
        com = transformer.centre_of_mass(res, model)
        assert np.max(np.linalg.norm(com - com[0], axis=1)) < 1e-9
        assert np.max(np.abs(res.position("body")[:, 1])) < 1e-12
    else:
        # the stand holds all but z, and nothing outside pushes vertically (gravity is
        # compensated): the centre of mass keeps its height while the body heaves
        com = transformer.centre_of_mass(res, model)
        assert np.ptp(res.position("body")[:, 2]) > 1e-3
        assert np.max(np.abs(com[:, 2] - com[0, 2])) < 1e-9


def test_prismatic_at_twice_the_flap_frequency():
    res = ph.simulate(transformer.build("5.4"), 2.0, transformer.DT, rtol=1e-10, atol=1e-12)
    ext, flap = res.q("subwing_L"), res.q("wing_L")
    # fully out at mid-stroke, in at the stroke's ends, where the flap angle is the profile's
    # from t = 0 (+-FLAP_AMP: once it ran as FLAP_AMP (cos wt - 1), between 0 and -2 FLAP_AMP)
    for t_out in (0.25, 0.75, 1.25, 1.75):
        assert np.interp(t_out, res.t, ext) == pytest.approx(transformer.EXT, abs=1e-12)
    for t_end, angle in ((0.0, 1.0), (0.5, -1.0), (1.0, 1.0)):
        assert np.interp(t_end, res.t, ext) == pytest.approx(0.0, abs=1e-12)
        assert np.interp(t_end, res.t, flap) == pytest.approx(angle * transformer.FLAP_AMP, abs=1e-12)


def test_committed_transformer_summary():
    """The committed 200 s run: drift below 1e-6 of the amplitude, both variants."""
    import json
    from pathlib import Path
    s = json.loads((Path(__file__).resolve().parents[1] / "results/transformer/summary.json").read_text())
    m = s["metrics"]
    assert not s["quick"] and m["t_final_s"] == 200.0
    assert m["z_drift_rel"] < 1e-6 and m["b2_z_drift_rel"] < 1e-6


# -- fully_adaptive (thesis 5.5) --------------------------------------------------------------

@pytest.fixture(scope="module")
def adaptive():
    model = fully_adaptive.build()
    return model, ph.simulate(model, 2.0, fully_adaptive.DT, rtol=1e-10, atol=1e-12)


def test_sweep_moves_the_body_fore_and_aft(adaptive):
    """Wings swept back and subwings out at t = 1 s: the body is forward by 11.5 mm; back at
    the start at t = 2 s; y and z do not move."""
    _, res = adaptive
    x = res.position("body")[:, 0]
    assert np.interp(1.0, res.t, x) == pytest.approx(x.max()) and x.max() > 0.01
    assert abs(x[-1] - x[0]) < 1e-9
    assert np.max(np.abs(res.position("body")[:, 1:])) < 1e-12
    assert np.max(np.abs(MIRROR @ res.pose("wing_L") @ MIRROR - res.pose("wing_R"))) < 1e-12


def test_the_tree_handles_the_cg_shift(adaptive):
    """The robot's centre of mass stays put, so the body's displacement is exactly minus the
    shift of the centre of mass in the body frame, with no bookkeeping of it in the model."""
    model, res = adaptive
    com = fully_adaptive.centre_of_mass(res, model)
    com_b = fully_adaptive.centre_of_mass(res, model, "body")
    p = res.position("body")
    assert np.max(np.linalg.norm(com - com[0], axis=1)) < 1e-9
    assert np.max(np.abs((p - p[0]) + (com_b - com_b[0]))) < 1e-9
    assert np.ptp(com_b[:, 0]) > 0.01
    assert np.max(np.abs(res.reaction()[:, 3:])) < 1e-12  # the test bed pushes on no translation
    assert np.max(np.abs(res.energy_balance())) < 1e-7 * np.max(res.kinetic())
    assert_momentum_balance(res, model, 1e-7)  # the stand's moment against the angular momentum's change
