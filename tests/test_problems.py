"""Every problem script runs headless, and results/ still comes out of the code as committed:
summaries, saved motions and the 3D views."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from phocp import cli

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = sorted(cli.problems())


@pytest.mark.parametrize("name", PROBLEMS)
def test_problem_runs_quick(name, tmp_path):
    animate = name == "base_flapping"  # one problem renders its animation and view; the rest skip them
    flags = [] if animate else ["--no-animation", "--no-view"]
    assert cli.main(["run", name, "--quick", "--no-show", "--out", str(tmp_path), *flags]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["problem"] == name and summary["quick"] is True
    assert list(tmp_path.glob("*.png")), "a problem writes its figures"
    assert (tmp_path / "animation.gif").exists() == animate
    assert (tmp_path / "view.html").exists() == animate


# Which committed results are regenerated and compared, derived from the registry: every
# problem is, at full length; the expensive ones carry the ``slow`` marker (run them with
# ``python -m pytest -m slow tests/test_problems.py``). A problem left out entirely must be
# named here with the reason.
SLOW = {"bat_turn_map": "nine warm-started optima, ~45 s of IPOPT on a quiet machine",
        "min_time_yaw": "free-time optima on three grids (N = 25, 50, 100), ~20 s of IPOPT"}
NOT_COMPARED: dict[str, str] = {}
STALENESS = [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n
             for n in PROBLEMS if n not in NOT_COMPARED]

# Wall times, the only numbers a re-run may change at will: matched on the key's own name.
WALL_TIME = re.compile(r"(sim_)?wall_time(_\w+)?_s|solve_times?_s|build_time_s|assemble_s|simulate_s")
# Defects whose exact value is round-off or integration error (energy balance, drift, power
# residual, mirror mismatch, re-simulation mismatch): a re-run must keep each within a
# factor DEFECT_FACTOR of the committed size (so a 1e-15 stays about 1e-15, not merely
# below 1e-6), and an exact zero stays zero. Named physics values that look like defects
# are compared as values.
DEFECT = re.compile(r"diff|drift|balance|residual|continuity|mismatch|verify|error|out_of_plane|max_abs")
NOT_DEFECT = {"achieved_verified_deg", "constant_S_twist_error_max", "constant_S_angular_error_max",
              "constant_S_pose_drift_m", "mixed_effort_max_abs", "roll_angle_max_abs_rad",
              "thesis_drift_rel_at_157_s",
              "verify_worst",               # (state, time) of the worst re-simulation error
              "pitch_drift_deg_per_beat",   # robird_flight's pitch drift in flight
              "com_drift_per_wingbeat_m"}   # sweeping_wing_air: how far the air moves the robot
# Defects that are not small: an optimum's re-simulation error, the collocation's (robird_flight's
# coarse grid: 6e-2 in the motor's speed). Any other number past 1e-3 named like a defect is
# taken for a physics value that must be listed in NOT_DEFECT (test_defects_are_small).
LARGE_DEFECTS = {"verify_max_abs"}
DEFECT_FACTOR = 10.0
# Every other number: the same code and settings reproduce the committed run to the digit
# on one machine; elsewhere the integrators' tolerances (rtol 1e-8 or tighter) and IPOPT's
# (1e-8) bound the change, so 1e-6 relative with no absolute floor.
VALUE_RTOL = 1e-6
# Saved motions (result.npz): each array to VALUE_RTOL of its own largest entry.
# The 3D view (view.html) rounds solids, tips and camera to 6 decimals: one unit of that apart.
ROUNDED = 1e-6


def _compare(new, old, path="metrics", key="", floor=0.0, steps=None):
    """Same keys, the committed value of every number kept (see WALL_TIME, DEFECT, VALUE_RTOL;
    ``floor`` an absolute tolerance beside VALUE_RTOL). ``steps``: ``{key: width}`` of lists
    of integer steps, ``width`` per frame, compared to one step; a width of 7 marks frame
    differences (view.html's motion), compared as their sums."""
    if steps and key in steps and isinstance(old, list):
        x, y = np.reshape(new, (-1, steps[key])), np.reshape(old, (-1, steps[key]))
        if steps[key] == 7:
            x, y = np.cumsum(x, axis=0), np.cumsum(y, axis=0)
        assert x.shape == y.shape and np.abs(x - y).max(initial=0) <= 1, f"{path}: off by more than a step"
    elif isinstance(old, dict):
        assert set(new) == set(old), f"{path}: keys {sorted(set(new) ^ set(old))} added or lost"
        for k in old:
            if not WALL_TIME.fullmatch(k):
                _compare(new[k], old[k], f"{path}.{k}", k, floor, steps)
    elif isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), f"{path}: length {len(new)} against {len(old)}"
        for i, (a, b) in enumerate(zip(new, old)):
            _compare(a, b, f"{path}[{i}]", key, floor, steps)
    elif isinstance(old, float) and not isinstance(old, bool):
        if DEFECT.search(key) and key not in NOT_DEFECT:
            assert abs(new) <= DEFECT_FACTOR * abs(old), f"{path}: {new:.3g} against committed {old:.3g}"
        else:
            assert abs(new - old) <= VALUE_RTOL * abs(old) + floor, f"{path}: {new!r} != committed {old!r}"
    else:
        assert new == old, f"{path}: {new!r} != committed {old!r}"


def _compare_arrays(fresh: Path, committed: Path):
    with np.load(fresh, allow_pickle=False) as a, np.load(committed, allow_pickle=False) as b:
        assert sorted(a.files) == sorted(b.files), f"{committed}: arrays {sorted(set(a.files) ^ set(b.files))}"
        for k in b.files:
            x, y = a[k], b[k]
            assert x.shape == y.shape and x.dtype == y.dtype, f"{committed}[{k}]: {x.shape} vs {y.shape}"
            if y.dtype.kind in "fc":
                err = np.abs(x - y).max(initial=0.0)
                assert err <= VALUE_RTOL * np.abs(y).max(initial=0.0), f"{committed}[{k}]: off by {err:.3g}"
            else:
                assert np.array_equal(x, y), f"{committed}[{k}]"


def _scene(page: Path) -> tuple[dict, str]:
    """The scene a view.html page embeds, and the page without it (three.js, viewer.js)."""
    text = page.read_text(encoding="utf-8")
    m = re.search(r'(<script type="application/json" id="phocp-data">)(.*?)(</script>)', text, re.S)
    return json.loads(m.group(2).replace("<\\/", "</")), text[:m.start(2)] + text[m.end(2):]


def _compare_views(fresh: Path, committed: Path):
    """The same page around the data; the same scene, its integer motion (7 per frame, as
    differences) and arrows (3) to one quantisation step (a value a round-off from a step's
    half may round either way), every other number to VALUE_RTOL and ROUNDED."""
    (new, new_page), (old, old_page) = _scene(fresh), _scene(committed)
    assert new_page == old_page, f"{committed}: the page around the scene differs (viewer.js, three.js)"
    _compare(new, old, committed.name, floor=ROUNDED, steps={"motion": 7, "v": 3})


@pytest.mark.parametrize("name", STALENESS)
def test_committed_results_are_current(name, tmp_path):
    committed = json.loads((ROOT / "results" / name / "summary.json").read_text())
    assert committed["command"] == f"phocp run {name}" and not committed["quick"]
    assert cli.main(["run", name, "--no-show", "--no-animation", "--out", str(tmp_path)]) == 0
    fresh = json.loads((tmp_path / "summary.json").read_text())
    _compare(fresh["metrics"], committed["metrics"])
    assert fresh["parameters"] == committed["parameters"]
    assert fresh["settings"] == committed["settings"]
    saved = sorted(p.relative_to(ROOT / "results" / name) for p in (ROOT / "results" / name).rglob("*.npz"))
    assert saved == sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*.npz"))
    for rel in saved:
        _compare_arrays(tmp_path / rel, ROOT / "results" / name / rel)
    view = ROOT / "results" / name / "view.html"
    assert view.exists() == (tmp_path / "view.html").exists(), f"{name}: view.html written or not as committed"
    if view.exists():
        _compare_views(tmp_path / "view.html", view)


def test_the_staleness_check_covers_every_problem():
    assert set(PROBLEMS) == {p if isinstance(p, str) else p.values[0] for p in STALENESS} | set(NOT_COMPARED)
    assert set(SLOW) <= set(PROBLEMS) and set(NOT_COMPARED) <= set(PROBLEMS)


def _numbers(d, key=""):
    """(key, value) of every float in a summary's metrics, nested dicts and lists included."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _numbers(v, k)
    elif isinstance(d, list):
        for v in d:
            yield from _numbers(v, key)
    elif isinstance(d, float):
        yield key, d


def test_defects_are_small():
    """A number compared as a defect (allowed to shrink at will and to grow tenfold) is
    round-off or integration error: below 1e-3 in every committed summary, or listed in
    LARGE_DEFECTS; one past it is a physics value named like a defect (a drift the robot
    really makes), which must be in NOT_DEFECT to be compared as a value."""
    large = set()
    for name in PROBLEMS:
        metrics = json.loads((ROOT / "results" / name / "summary.json").read_text())["metrics"]
        large |= {(name, k) for k, v in _numbers(metrics) if DEFECT.search(k) and k not in NOT_DEFECT
                  and not WALL_TIME.fullmatch(k) and k not in LARGE_DEFECTS and abs(v) > 1e-3}
    assert not large, f"named like defects but not small: {sorted(large)}"


def test_the_comparison_catches_a_change():
    """The comparison is not vacuous: it rejects a value off by more than VALUE_RTOL, a
    defect grown past DEFECT_FACTOR, an exact zero that is no longer zero; it ignores wall
    times only."""
    ok = {"yaw_deg": 1.0, "energy_balance_max_rel": 1e-9, "sides_max_diff": 0.0, "wall_time_s": 3.0,
          "roll_rate_at_end_rad_s": -1.3}
    _compare(dict(ok, yaw_deg=1.0 + 0.5e-6, energy_balance_max_rel=5e-9, wall_time_s=9.0), ok)
    for bad in ({"yaw_deg": 1.0 + 2e-6}, {"energy_balance_max_rel": 2e-8}, {"sides_max_diff": 1e-300},
                {"roll_rate_at_end_rad_s": -1.31}):
        with pytest.raises(AssertionError):
            _compare(dict(ok, **bad), ok)


def test_every_problem_has_committed_results():
    """Each problem has its summary and an animation under 1 MB; every simulation closes its
    energy balance (the optimal-control problems verify by re-simulation instead)."""
    for name in PROBLEMS:
        out = ROOT / "results" / name
        metrics = json.loads((out / "summary.json").read_text())["metrics"]
        assert (out / "animation.gif").stat().st_size < 2 ** 20, name
        assert not (out / "view.html").exists() or (out / "view.html").stat().st_size < 2e6, name
        if "ipopt_status" not in metrics:
            assert metrics["energy_balance_max_rel"] < 1e-7, name


def test_a_bad_option_leaves_nothing_behind(tmp_path, capsys):
    with pytest.raises(SystemExit):
        cli.main(["run", "pendulum", "--out", str(tmp_path / "p"), "--bogus"])
    assert "unrecognized arguments: --bogus" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_unknown_problem_is_refused(capsys):
    assert cli.main(["run", "no_such_problem"]) == 2
    err = capsys.readouterr().err
    assert "no_such_problem" in err and "pendulum" in err


def test_readme_gallery_is_current(monkeypatch):
    """The README's gallery is what ``phocp gallery`` makes of the committed summaries."""
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"<!-- gallery -->\n(.*)\n<!-- /gallery -->", readme, re.S).group(1)
    monkeypatch.chdir(ROOT)
    assert block == cli.gallery()


def test_failed_run_keeps_its_result_and_exits_non_zero(tmp_path, monkeypatch, capsys):
    """A problem whose simulation fails: phocp run says why, saves what was computed in
    OUT.failed/partial beside the good results in OUT, which it leaves as they were, and
    exits 1; a complete run then replaces OUT as a whole."""
    import types

    import phocp as ph
    from phocp import inertia

    def main(argv):
        m = ph.Model("breaks", gravity=0.0)
        m.parent("base", inertia=inertia.sphere(1.0, 0.1))
        m.testbed(free=())
        m.child("arm", parent="base", joint=ph.Revolute(axis=(0, 0, 1)), inertia=inertia.rod(0.3, 0.4, "x"),
                pose=ph.pose((0.2, 0, 0)), drive=ph.Effort(lambda t, q, qd: ph.profiles.ca.sqrt(0.3 - t)))
        ph.simulate(m, 1.0, 0.05)

    monkeypatch.setattr(cli, "problems", lambda: {"breaks": "a run that fails"})
    monkeypatch.setitem(__import__("sys").modules, "phocp.problems.breaks", types.SimpleNamespace(main=main))
    out = tmp_path / "breaks"
    out.mkdir()
    (out / "summary.json").write_text("good")
    assert cli.main(["run", "breaks", "--out", str(out)]) == 1
    assert "failed between t = 0.3" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert (out / "summary.json").read_text() == "good"
    kept = ph.load_result(tmp_path / "breaks.failed" / "partial")
    assert kept.t[-1] == pytest.approx(0.3) and kept.meta["status"].startswith("failed")

    def main(argv):  # a complete run: its directory replaces the old one whole
        out = argv[argv.index("--out") + 1]
        (__import__("pathlib").Path(out) / "new.txt").write_text("new")

    monkeypatch.setitem(__import__("sys").modules, "phocp.problems.breaks", types.SimpleNamespace(main=main))
    assert cli.main(["run", "breaks", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["breaks", "breaks.failed"]
