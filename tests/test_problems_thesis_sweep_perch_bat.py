"""The observations of problems sweeping_wing, perching, lishawk and bat_up_forward (thesis
5.6, 5.7, 5.8, 5.11 experiment 1), each asserted with a number: on a short horizon from the
model, and on the committed full-length summary.

The scripts are imported from problems/ (on sys.path, see conftest.py).
"""
import json
from pathlib import Path

import numpy as np
import pytest

import bat_up_forward
import lishawk
import perching
import phocp as ph
import sweeping_wing
from momentum_balance import assert_momentum_balance

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("sweeping_wing", "perching", "lishawk", "bat_up_forward")


def committed(name):
    return json.loads((ROOT / "results" / name / "summary.json").read_text())["metrics"]


@pytest.mark.parametrize("name", NAMES)
def test_summary_has_energy_balance(name):
    m = committed(name)
    assert m["energy_balance_max_rel"] < 1e-7


# -- sweeping_wing (thesis 5.6) ----------------------------------------------------------------

def test_sweeping_wing_yaws_monotonically():
    """Asymmetric flap + sweep: every wingbeat adds the same yaw, all of one sign (the yaw
    grows without bound, thesis fig. 5.22); the mirror-symmetric sweep yaws by round-off."""
    asym, res = sweeping_wing.run("asymmetric", 2.0)
    assert asym["yaw_monotonic_beats"]
    assert abs(asym["yaw_per_wingbeat_deg"]) > 1.0
    assert asym["yaw_increment_max_deg"] - asym["yaw_increment_min_deg"] < 1e-3 * abs(asym["yaw_per_wingbeat_deg"])
    assert asym["com_drift_max_m"] < 1e-8 and asym["energy_balance_max_rel"] < 1e-7
    assert_momentum_balance(res, sweeping_wing.build("asymmetric"), 1e-7)
    sym, _ = sweeping_wing.run("symmetric", 2.0)
    assert abs(sym["yaw_per_wingbeat_deg"]) < 1e-9
    # roll and pitch are held by the test bed, which therefore takes the couple the wings'
    # motion exerts about the horizontal axes: its reaction is a pure moment (the carriage
    # is free), none about the vertical (its z axis is free), and it is the rate of change
    # of the robot's angular momentum (4th-order differences: their truncation error,
    # dt^4 |L^(5)| / 30, bounds the agreement: measured 1.1e-4 of the 0.03 N m couple,
    # asserted 1e-3; the force and vertical moment are round-off, 7e-14 of it)
    W, R = res.reaction(), res.pose("body")[:, :3, :3]
    tau = np.einsum("nij,nj->ni", R, W[:, :3])
    assert np.abs(W[:, 3:]).max() < 1e-12 * np.abs(W).max() and np.abs(tau[:, 2]).max() < 1e-12 * np.abs(tau).max()
    L, dt = res.total_momentum()[:, :3], res.t[1] - res.t[0]
    dL = (L[:-4] - 8 * L[1:-3] + 8 * L[3:-1] - L[4:]) / (12 * dt)
    assert np.abs(tau).max() > 1e-3
    assert np.abs(tau[2:-2] - dL).max() < 1e-3 * np.abs(tau).max()


def test_sweeping_wing_committed():
    m = committed("sweeping_wing")
    assert m["yaw_monotonic_beats"] and m["wingbeats"] >= 15
    assert abs(m["yaw_per_wingbeat_deg"]) > 1.0 and abs(m["yaw_per_wingbeat_symmetric_deg"]) < 1e-9
    assert abs(m["yaw_final_deg"]) > 10 * abs(m["yaw_per_wingbeat_deg"])


# -- perching (thesis 5.7) ---------------------------------------------------------------------

def test_perching_moves_in_x_and_z_without_drift():
    """Flap + twist, rotations held: the body moves in x (mm) and z (cm) every wingbeat and
    back; the centre of mass stays put, no net displacement, no y by symmetry."""
    model = perching.build()
    res = ph.simulate(model, 2.0, perching.DT, rtol=perching.RTOL, atol=perching.ATOL)
    pos = res.position("body")
    ends = sweeping_wing.beat_ends(res)
    assert np.ptp(pos[ends[0]:, 0]) > 1e-3 and np.ptp(pos[ends[0]:, 2]) > 1e-2
    assert np.abs(pos[ends, :] - pos[ends[0], :]).max() < 1e-8
    assert np.abs(pos[:, 1]).max() < 1e-10
    com = sweeping_wing.centre_of_mass(res, model)
    assert np.abs(com - com[0]).max() < 1e-8
    assert sweeping_wing.energy_balance_rel(res) < 1e-7
    assert_momentum_balance(res, model, 1e-7)


def test_perching_committed():
    m = committed("perching")
    assert m["x_range_m"] > 1e-3 and m["z_range_m"] > 1e-2
    assert max(abs(m["x_per_wingbeat_m"]), abs(m["z_per_wingbeat_m"])) < 1e-8
    assert m["com_drift_max_m"] < 1e-8


# -- lishawk (thesis 5.8) ----------------------------------------------------------------------

def _lishawk_beats(res):
    pz = res.momentum("subwing_L", "world")[:, 5]
    amp = lishawk.per_beat(res, pz, lambda y: np.ptp(y) / 2)
    dist = lishawk.per_beat(res, lishawk.axis_distance(res, "subwing_L", 1.0), np.mean)
    wing = lishawk.per_beat(res, res.momentum("wing_L", "world")[:, 5], lambda y: np.ptp(y) / 2)
    return amp, dist, wing


def test_lishawk_subwing_momentum_grows_with_cg_distance():
    """As the subwing extends (its centre of mass moving out from 0.43 to 0.79 m of the flap
    axis) its z momentum amplitude grows with the distance; the wing's stays the same."""
    res = ph.simulate(lishawk.build(), 2.0, lishawk.DT, rtol=lishawk.RTOL, atol=lishawk.ATOL)
    amp, dist, wing = _lishawk_beats(res)
    order = np.argsort(dist)
    assert np.all(np.diff(amp[order]) > 0), "amplitude increases with the distance"
    assert np.corrcoef(dist, amp)[0, 1] > 0.99
    assert amp.max() / amp.min() > 1.3
    assert np.ptp(wing) / wing.mean() < 1e-3
    assert np.max(np.abs(res.energy_balance())) / np.max(res.kinetic()) < 1e-7
    assert_momentum_balance(res, lishawk.build(), 1e-7)  # all held: the reaction is the rate


def test_lishawk_committed():
    m = committed("lishawk")
    amp, dist = np.array(m["subwing_pz_amplitude"]), np.array(m["subwing_cg_distance_m"])
    assert m["subwing_pz_vs_distance_corr"] > 0.99 and m["subwing_pz_extended_over_tucked"] > 1.5
    # extended beats beat tucked beats: amplitude in the farthest third above the nearest third
    order = np.argsort(dist)
    k = len(order) // 3
    assert amp[order[-k:]].min() > amp[order[:k]].max()
    assert m["wing_pz_amplitude_spread_rel"] < 1e-3
    assert abs(m["subwing_pz_per_distance"] / m["subwing_pz_per_distance_m_w_A"] - 1) < 0.1


# -- bat_up_forward (thesis 5.11, experiment 1) ------------------------------------------------

def test_bat_climb_independent_of_inertia():
    """The climb per wingbeat is the centre of mass's start velocity times the period: the
    thesis's spherical inertias and correct ones give the same climb to round-off."""
    a, res = bat_up_forward.run(8.35, "correct", 2)
    b, _ = bat_up_forward.run(8.35, "thesis", 2)
    assert a["climb_per_beat_m"] > 0.05
    assert abs(a["climb_per_beat_m"] - b["climb_per_beat_m"]) < 1e-9
    v = bat_up_forward.start_velocity_body(0.0)
    expected = v[2] * np.cos(np.radians(8.35)) * bat_up_forward.PERIOD
    assert abs(a["climb_per_beat_m"] - expected) < 1e-8
    assert a["roll_yaw_max_rad"] < 1e-10 and a["energy_balance_max_rel"] < 1e-7
    assert_momentum_balance(res, bat_up_forward.build(8.35, "correct"), 1e-7)


def test_bat_smooth_start_does_not_climb():
    s, _ = bat_up_forward.run(20.0, "correct", 3, smooth=True)
    assert abs(s["climb_per_beat_m"]) < 1e-8 and abs(s["forward_per_beat_m"]) < 1e-8


def test_bat_threshold_is_the_start_phase():
    """The threshold pitch is set by the start phase of the circle: simulations started at
    the committed phase for the thesis's 8.35 deg neither climb nor dive at 8.35 deg, and
    climb on one side of it and dive on the other."""
    phase = np.radians(committed("bat_up_forward")["phase_for_8_35_deg_deg"])
    climbs = []
    for p in (8.35 - 3, 8.35, 8.35 + 3):
        res = ph.simulate(bat_up_forward.build(p, "correct", phase=phase), 2 * bat_up_forward.PERIOD,
                          bat_up_forward.PERIOD / 100, rtol=1e-10, atol=1e-12)
        climbs.append(res.position("body")[200, 2] - res.position("body")[0, 2])
    assert climbs[0] * climbs[2] < 0
    # simulated, not solved for: at 8.35 deg the climb is what is left of a sign change 3 deg
    # either side, the committed phase's 0.01 deg rounding (the climb is linear in the
    # pitch's sine and cosine here: 0.01 / 3 of the climb 3 deg away, asserted 1 %)
    assert abs(climbs[1]) < 0.01 * min(abs(climbs[0]), abs(climbs[2]))
    assert bat_up_forward.threshold([1, 2, 3], [-1.0, 1.0, 2.0]) == pytest.approx(1.5)
    assert bat_up_forward.threshold([1, 2], [1.0, 2.0]) is None


def test_bat_committed():
    m = committed("bat_up_forward")
    assert m["complete"] and len(m["pitches_deg"]) >= 8
    assert m["threshold_pitch_deg_thesis_inertia"] is None and m["threshold_pitch_deg_correct_inertia"] is None
    assert m["climbs_at_every_pitch"] and not m["moves_forward_at_every_pitch"]
    assert m["climb_thesis_vs_correct_max_m"] < 1e-9
    assert m["smooth_climb_per_beat_max_abs_m"] < 1e-8
    assert abs(bat_up_forward.threshold_for_phase(np.radians(m["phase_for_8_35_deg_deg"])) - 8.35) < 0.05


def test_bat_keeps_finished_pitches_when_interrupted(tmp_path, monkeypatch):
    """Issue 7: a KeyboardInterrupt during the sweep (here after the first pitch's two
    runs) writes the summary of the finished pitches, then propagates."""
    pytest.importorskip("dask.distributed")
    real = ph.sweep

    def interrupted(fn, grid, out, **kw):
        real(fn, grid[:2], out, **kw)
        raise KeyboardInterrupt
    monkeypatch.setattr(ph, "sweep", interrupted)
    with pytest.raises(KeyboardInterrupt):
        bat_up_forward.main(["--quick", "--no-show", "--out", str(tmp_path)])
    m = json.loads((tmp_path / "summary.json").read_text())["metrics"]
    assert m["complete"] is False and m["pitches_deg"] == [5.5]
    assert len(m["climb_per_beat_thesis_m"]) == 1
