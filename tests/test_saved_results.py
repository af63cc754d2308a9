"""Every committed result loads and draws every generic figure it holds the data for; a
figure whose data are absent says which."""
import json
from pathlib import Path

import numpy as np
import pytest

import phocp as ph
from phocp.outputs import report, viz

RESULTS = Path(__file__).resolve().parents[1] / "results"
SAVED = sorted(p.with_suffix("") for p in RESULTS.glob("*/*.npz"))
#: What a result saved by other means than report.save_motion can draw.
KINDS = {"base_flapping/result_zero_gravity": ["joints", "body", "momentum"]}


def _lines(fig):
    return [line for ax in fig.axes for line in ax.get_lines()]


def test_there_are_committed_results():
    assert len([p for p in SAVED if p.name == "result"]) >= 19


@pytest.mark.parametrize("path", SAVED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_committed_result_draws_every_kind_it_has_data_for(path):
    import matplotlib.pyplot as plt
    res = ph.load_result(path)
    key = f"{path.parent.name}/{path.name}"
    desc = res.meta["model_description"]
    in_air = bool(desc.get("air") and desc.get("surfaces"))   # an air model's result draws its air
    expected = KINDS.get(key, [k for k in viz.PLOT_NEEDS if k != "air" or in_air])
    assert res.plot_kinds() == expected
    for kind in viz.PLOT_NEEDS:
        if kind in expected:
            fig = res.plot(kind)
            lines = _lines(fig)
            assert lines and all(len(line.get_xdata()) == len(res.t) for line in lines)
            assert all(np.isfinite(line.get_ydata()).all() for line in lines)
            assert all(ax.get_ylabel().endswith("]") for ax in fig.axes)   # units on every axis
            plt.close(fig)
        else:
            with pytest.raises(KeyError, match="holds no"):
                res.plot(kind)
    if "energy" in expected:   # what phocp run saves closes the energy balance it draws
        peak = np.abs(res.kinetic()).max() + np.abs(res.potential()).max()
        assert np.abs(res.energy_balance()).max() <= 1e-3 * peak


def test_a_kind_reads_only_what_it_shows():
    res = ph.load_result(RESULTS / "bat_turn" / "result")
    q_only = res.subset(("pose", "q"))
    fig = q_only.plot("joints")
    assert [ax.get_ylabel() for ax in fig.axes] == ["joint coordinate [rad; m if sliding]"]
    drawn = [j for j in res.joints if not j.startswith("testbed.")]
    lines = fig.axes[0].get_lines()
    assert sorted({line.get_label().split("[")[0] for line in lines}) == sorted(drawn)
    first = np.asarray(res.q(drawn[0])).reshape(len(res.t), -1)[:, 0]
    assert np.array_equal(lines[0].get_ydata(), first)
    assert q_only.plot_kinds() == ["joints", "body"]
    with pytest.raises(KeyError, match=r"no kinetic, potential, work, stored"):
        q_only.plot("energy")
    with pytest.raises(KeyError, match=r"no momentum"):
        q_only.plot("momentum")
    with pytest.raises(ValueError, match="what must be one of"):
        res.plot("wings")


def test_momentum_draws_angular_and_linear_apart():
    res = ph.load_result(RESULTS / "base_flapping" / "result")
    fig = res.plot("momentum")
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["angular momentum of body [kg m^2/s]", "linear momentum of body [kg m/s]"]
    h = res.momentum("body")
    assert np.allclose(fig.axes[1].get_lines()[2].get_ydata(), h[:, 5])


def test_saved_kinds_cover_every_figure():
    needed = {n for kinds in viz.PLOT_NEEDS.values() for n in kinds}
    assert needed <= set(report.SAVED_KINDS)


def test_committed_animations_are_readable_and_small():
    from PIL import Image
    gifs = sorted(RESULTS.glob("*/animation.gif"))
    assert len(gifs) >= 19
    for gif in gifs:
        with Image.open(gif) as im:
            assert im.size == (640, 640) and im.n_frames >= 10, gif
        assert gif.stat().st_size < 1_000_000, gif


def test_saved_results_name_functions_by_label_not_address():
    """A model's description names its profiles and functions (a multi-DOF joint's list of
    profiles too) by label: an object's memory address would make every regeneration of a
    result differ from the committed one."""
    from phocp.problems import bat_turn
    desc = bat_turn.build()[0].describe()
    assert " at 0x" not in json.dumps(desc, default=repr)
    stale = [str(p.relative_to(RESULTS)) for p in RESULTS.rglob("result.json") if " at 0x" in p.read_text()]
    assert not stale, stale
