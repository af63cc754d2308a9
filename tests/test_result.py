"""Results: read by name, saved and loaded without loss, bad files refused."""
import numpy as np
import pytest

import base_flapping
import phocp as ph


def test_save_load_round_trip(tmp_path):
    res = ph.simulate(base_flapping.build(), 0.5, 0.01)
    path = res.save(tmp_path / "run")
    back = ph.load_result(path)
    assert np.array_equal(back.t, res.t)
    for k in res.data:
        assert np.array_equal(back.data[k], res.data[k])
    assert back.meta["model"] == "base_flapping" and back.meta["rtol"] == 1e-8
    assert back.meta["phocp_version"] == ph.__version__
    described = back.meta["model_description"]
    assert [b["name"] for b in described["bodies"]] == ["body", "wing_L", "wing_R"]
    assert described["bodies"][1]["drive"]["profile"].startswith("sine")
    assert "base_flapping" in back.summary()
    c = res.meta["counters"]    # what the integrator did, in words
    ran = res.meta["method"] + (" (C)" if res.meta["compiled"] else "")
    assert f"{ran}: {c['nsteps']} steps, {c['nfevals']} evaluations" in back.summary()


def test_names_are_checked(tmp_path):
    res = ph.simulate(base_flapping.build(), 0.1, 0.01)
    with pytest.raises(KeyError, match="wing_L"):
        res.q("elbow")
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(ValueError, match="not an .npz archive"):
        ph.load_result(tmp_path / "bad")
    (tmp_path / "bad.json").write_text("{truncated")
    with pytest.raises(ValueError, match="as JSON"):
        ph.load_result(tmp_path / "bad")
    with pytest.raises(FileNotFoundError):
        ph.load_result(tmp_path / "missing")
