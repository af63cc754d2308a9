"""Issue 12's problems (inertia or air?) at short horizons, each observation checked against
a computation that does not go through the split.

- The inertial part of the split is the joint motion's alone: it equals the motion of the
  same model in vacuum, simulated separately and read from its poses (gull: the vacuum run
  with g = 0, whose roll is pure inertia by conservation; sweep: sweeping_wing's vacuum run).
- The air part is what the air adds: the yaw with air less the vacuum's, from the poses.
- The bat's least-work turn in air: its inertial part is the yaw of the same accelerations
  re-simulated in vacuum (the split's Simpson error on the verification's samples with
  the collocation's jumps in acceleration at interval ends: 1e-4 deg at N = 16).
- The bat's climb is the air's: the centre of mass rises by the double time integral of the
  air's vertical force over the mass (poses against aero_wrench).
Tolerances: the split's parts are integrated by Simpson's rule on the samples (1-2 ms):
1e-4 deg on angles of degrees; the integrator runs at rtol 1e-10.
"""
from __future__ import annotations

import numpy as np
import pytest

import phocp as ph
from phocp import split
from momentum_balance import assert_momentum_balance
from phocp import ocp
from phocp.problems import bat_turn_air as bta
from phocp.problems import bat_up_forward_air as bufa
from phocp.problems import gull_roll_air as gra
from phocp.problems import gull_wing, gull_wing_air
from phocp.problems import sweeping_wing as sw
from phocp.problems import sweeping_wing_air as swa


def test_gull_in_air_its_inertial_roll_is_the_vacuum_morphs_roll():
    t_final = 0.8                                            # past the switch and the second morph
    out, res, parts, _ = gull_wing_air.run(True, t_final)
    bare = ph.simulate(gull_wing.build(thrust_on=False, gravity=0.0), t_final, dt=gull_wing_air.DT,
                       rtol=gull_wing_air.RTOL, atol=gull_wing_air.ATOL)
    roll_bare = np.degrees(bare.rpy("body")[:, 0])
    assert np.abs(parts["inertial"] - roll_bare).max() < 1e-4
    assert out["split_roll_residual_max_deg"] < 1e-4
    # the air's part is no small correction: at the switch it is as large as the inertia's
    assert out["roll_aero_at_switch_deg"] > 0.5 * out["roll_inertial_at_switch_deg"] > 0.5
    assert out["energy_balance_max_rel"] < 1e-7
    assert_momentum_balance(res, gull_wing_air.build(True), 1e-7)


def test_sweep_in_air_inertia_is_the_vacuum_yaw_and_air_the_rest():
    t_final = 1.5                                            # the ramp and two whole wingbeats
    air, res, angles, _ = swa.run("asymmetric", True, t_final)
    vac, res_v = sw.run("asymmetric", t_final)
    assert abs(air["yaw_inertial_deg"] - vac["yaw_per_wingbeat_deg"]) < 1e-4
    assert abs(air["yaw_per_wingbeat_deg"] - vac["yaw_per_wingbeat_deg"] - air["yaw_aero_deg"]) < 1e-4
    # the observation: in still air the air turns the body the same way as the inertia does
    assert air["yaw_aero_deg"] * air["yaw_inertial_deg"] > 0 and abs(air["yaw_aero_deg"]) > 1.0
    assert air["energy_balance_max_rel"] < 1e-7
    assert_momentum_balance(res, swa.build("asymmetric", True), 1e-7)
    mirror, _, _, _ = swa.run("symmetric", True, 1.0)
    assert abs(mirror["yaw_final_deg"]) < 1e-9                # the mirror-symmetric sweep cannot yaw


@pytest.mark.parametrize("pitch_deg, climbs", [(-5.0, False), (10.0, True)])
def test_bat_in_air_climbs_by_the_airs_vertical_impulse(pitch_deg, climbs):
    out, res = bufa.run(pitch_deg, beats=2)
    model = bufa.build(pitch_deg)
    M = sum(ph.inertia.mass(np.asarray(b.inertia, float)) for b in model.bodies)
    F_z = sum(split.world_wrenches(res, model)["air"].values())[:, 5]
    v = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(res.t) * (F_z[1:] + F_z[:-1]))]) / M
    z = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(res.t) * (v[1:] + v[:-1]))])
    com = res.centre_of_mass(model)[:, 2]
    assert np.abs(com - com[0] - z).max() < 1e-6 * max(np.abs(z).max(), 1e-3)
    assert (out["climb_per_beat_m"] > 0) == climbs
    assert (out["mean_vertical_air_force_N"] > 0) == climbs
    assert out["energy_balance_max_rel"] < 1e-7
    assert_momentum_balance(res, model, 1e-7)


def test_bat_turn_in_air_at_3_m_s_is_mostly_inertia():
    model, sol = bta.solve(bta.SPEED, ocp.DirectCollocation(N=bta.QUICK_N, degree=bta.DEGREE, scheme=bta.SCHEME))
    m, v, ms = bta.measure(model, sol)
    assert sol.stats.success and abs(m["achieved"] - bta.TARGET_DEG) < 1e-6
    assert abs(m["yaw_inertial_deg"] - m["yaw_same_motion_vacuum_deg"]) < 1e-4
    assert m["split_yaw_residual_deg"] < 1e-4 and m["energy_balance_max_rel"] < 1e-7
    # the observation (Bergou et al.: inertia at low speed): most of the turn is inertial,
    # yet the air's part is a real one, far above the split's error
    assert 0.6 < m["yaw_inertial_share"] < 1.0 and m["yaw_aero_deg"] > 0.5


def test_gull_roll_in_air_is_mostly_air():
    m, problem = gra.build()
    sol = problem.solve(ocp.DirectCollocation(N=gra.QUICK_N, degree=gra.DEGREE, scheme=gra.SCHEME),
                        guess=gra.gull_roll.guess(), solver=ocp.Ipopt())
    out, v, ms = gra.measure(m, sol)
    assert sol.stats.success and abs(out["achieved"] - gra.ROLL_DEG) < 1e-6
    assert abs(out["roll_inertial_deg"] - out["roll_same_motion_vacuum_deg"]) < 1e-4
    assert out["split_roll_residual_deg"] < 1e-3 and out["energy_balance_max_rel"] < 1e-7
    assert out["roll_aero_deg"] > 0.8 * gra.ROLL_DEG          # the observation: the air rolls it


def test_readme_inertia_or_air_table_is_current(monkeypatch):
    """The README's "Inertia or air?" table is what ``phocp gallery --air`` makes of the
    committed summaries."""
    import re
    from pathlib import Path

    from phocp.outputs import cli
    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    block = re.search(r"<!-- inertia-or-air -->\n(.*)\n<!-- /inertia-or-air -->", readme, re.S).group(1)
    monkeypatch.chdir(root)
    assert block == cli.inertia_or_air()


def test_gull_wing_airs_committed_results_are_current(tmp_path):
    """The cheapest of these problems at full length reproduces its committed summary
    (as tests/test_problems.py does for the cheap vacuum problems)."""
    import json
    from pathlib import Path

    from test_problems import _compare

    from phocp.outputs import cli
    committed = json.loads((Path(__file__).resolve().parents[1] / "results" / "gull_wing_air" / "summary.json").read_text())
    cli.main(["run", "gull_wing_air", "--no-show", "--no-animation", "--no-view", "--out", str(tmp_path)])
    fresh = json.loads((tmp_path / "summary.json").read_text())
    _compare(fresh["metrics"], committed["metrics"])
    assert fresh["parameters"] == committed["parameters"] and fresh["settings"] == committed["settings"]
