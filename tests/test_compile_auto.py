"""simulate's defaults: compile="auto" compiles when it pays and falls back without a
compiler; atol follows a tight rtol (phocp/simulation/simulate.py, phocp/system/compile.py)."""
import importlib

import numpy as np
import pytest

import phocp as ph
from phocp.system import compile as pc
from phocp import inertia, profiles

sim_module = importlib.import_module("phocp.simulation.simulate")


def flapper(amplitude=0.5):
    """A free sphere with one plate wing whose angle is prescribed: heave, pitch and work."""
    m = ph.Model("flapper", gravity=0.0)
    m.parent("body", inertia=inertia.sphere(0.73, 0.15))
    m.child("wing", parent="body", joint=ph.Revolute(axis=(-1, 0, 0), point=(0, 0.15, 0)),
            inertia=inertia.plate(0.01, span=0.5, chord=0.2, span_axis="y"), pose=ph.pose((0, 0.4, 0)),
            drive=ph.Velocity(profiles.sine(amplitude, 2.0, quantity="angle")))
    return m


def libraries(path):
    return sorted(p.name for p in path.glob("*.so"))


def test_auto_compiles_once_the_virtual_machine_has_spent_the_compile_time(tmp_path, monkeypatch):
    """A first short run stays in the virtual machine (nothing cached, nothing spent); once the
    System has spent the compile time there (here made tiny), the next run compiles; the
    first System, and a new one, then find the libraries cached and run them with no VM time. The
    compiled run is the same integration: states equal the virtual machine's to round-off
    (measured: bit for bit)."""
    if pc.compiler() is None:
        pytest.skip("no C compiler: the fallback is tested below")
    monkeypatch.setenv("PHOCP_CACHE", str(tmp_path))
    sys_a = ph.assemble(flapper())
    vm = ph.simulate(sys_a, 0.5, 0.01, rtol=1e-10)
    assert vm.meta["compile"] == "auto" and vm.meta["compiled"] is False
    assert libraries(tmp_path) == []

    monkeypatch.setattr(sim_module, "compile_seconds", lambda f, derivatives=False: 1e-9)
    sys_b = ph.assemble(flapper())
    assert ph.simulate(sys_b, 0.5, 0.01, rtol=1e-10).meta["compiled"] is False  # nothing spent yet
    c = ph.simulate(sys_b, 0.5, 0.01, rtol=1e-10)
    assert c.meta["compiled"] is True
    c.data  # the outputs' libraries are built when the result is first read
    built = libraries(tmp_path)
    assert {n.split("_")[0] for n in built} == {"dynamics", "outputs", "z"}, built

    monkeypatch.undo()
    monkeypatch.setenv("PHOCP_CACHE", str(tmp_path))
    assert ph.simulate(sys_a, 0.5, 0.01, rtol=1e-10).meta["compiled"] is True  # found since
    cached = ph.simulate(ph.assemble(flapper()), 0.5, 0.01, rtol=1e-10)
    assert cached.meta["compiled"] is True
    cached.data
    assert libraries(tmp_path) == built     # found, not rebuilt
    np.testing.assert_allclose(cached.data["x"], vm.data["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(cached.work(), vm.work(), rtol=0, atol=1e-15)


def test_auto_without_a_compiler_runs_the_virtual_machine_and_says_so(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PHOCP_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "no-such-compiler")
    monkeypatch.setenv("PATH", str(tmp_path))
    pc._WARNED.clear()
    system = ph.assemble(flapper())
    system._cache[sim_module.VM_SECONDS] = 1e9   # long past paying: still nothing to compile with
    res = ph.simulate(system, 0.2, 0.01)
    assert res.meta["compiled"] is False and libraries(tmp_path) == []
    assert "no C compiler" in capsys.readouterr().err
    np.testing.assert_array_equal(res.data["x"], ph.simulate(system, 0.2, 0.01, compile=False).data["x"])


@pytest.mark.parametrize("bad", ["yes", 1, None])
def test_compile_takes_true_false_or_auto(bad):
    with pytest.raises(ValueError, match="compile must be True, False or 'auto'"):
        ph.simulate(flapper(), 0.1, 0.01, compile=bad)


def test_default_atol_follows_a_tight_rtol():
    """Without atol, atol = min(1e-10, rtol/100): unchanged at rtol 1e-8 and looser, and a
    tighter rtol is no longer capped by a fixed 1e-10 on states of a few centimetres per
    second and tens of millijoules. Measured on 2 s of the flapper at rtol 1e-12: the energy
    balance with atol 1e-10 stays at 1.3e-8 of the peak kinetic energy, with the default
    (1e-14) it reaches 8e-12; asserted: the default at least 100 times closer."""
    system = ph.assemble(flapper())
    assert ph.simulate(system, 0.1, 0.01).meta["atol"] == 1e-10
    assert ph.simulate(system, 0.1, 0.01, rtol=1e-6).meta["atol"] == 1e-10
    tight = ph.simulate(system, 2.0, 0.02, rtol=1e-12, compile=False)
    capped = ph.simulate(system, 2.0, 0.02, rtol=1e-12, atol=1e-10, compile=False)
    assert tight.meta["atol"] == pytest.approx(1e-14, rel=1e-12)
    peak = np.max(tight.kinetic())
    e_tight = np.max(np.abs(tight.energy_balance())) / peak
    e_capped = np.max(np.abs(capped.energy_balance())) / peak
    assert e_tight < 1e-10 and e_tight * 100 < e_capped, (e_tight, e_capped)
