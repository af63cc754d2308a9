"""Compiled functions equal the originals, are cached, and fall back cleanly."""
import casadi as ca
import numpy as np

from phocp.system import compile as pc


def small():
    x = ca.SX.sym("x", 3)
    return ca.Function("small", [x], [ca.vertcat(ca.sin(x[0]) * x[1], x[2] ** 3)], ["x"], ["y"])


def test_compiled_equals_original_and_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("PHOCP_CACHE", str(tmp_path))
    f = small()
    g = pc.compiled(f)
    if pc.compiler() is None:  # no compiler here: the fallback is the function itself
        assert g is f
        return
    x = np.array([0.3, -1.2, 2.0])
    assert np.allclose(np.array(g(x)), np.array(f(x)), rtol=1e-15, atol=0)
    assert np.allclose(np.array(g.jacobian()(x, 0)), np.array(f.jacobian()(x, 0)), rtol=1e-14)
    libs = list(tmp_path.glob("small_*.so"))
    assert len(libs) == 1
    stamp = libs[0].stat().st_mtime_ns
    pc.compiled(small())  # the same function again: found in the cache, not rebuilt
    assert libs[0].stat().st_mtime_ns == stamp


def test_no_compiler_falls_back_with_a_message(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PHOCP_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "no-such-compiler")
    monkeypatch.setenv("PATH", str(tmp_path))
    pc._WARNED.clear()
    f = small()
    assert pc.compiled(f) is f
    assert "no C compiler" in capsys.readouterr().err
