"""The API reference is generated from the docstrings: every public name has one, and the
Sphinx build (autodoc + napoleon, warnings as errors) passes where Sphinx is installed."""
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import phocp
from phocp import inertia, lie, ocp, profiles
from phocp.outputs import report, viz

ROOT = Path(__file__).resolve().parents[1]
MODULES = [phocp, ocp, inertia, lie, profiles, viz, report]


def _public(obj):
    """The public methods and properties a class defines itself (not inherited ones)."""
    for name, member in vars(obj).items():
        if name.startswith("_") or not (inspect.isfunction(member) or isinstance(member, (property, classmethod, staticmethod))):
            continue
        yield name, member


def test_every_public_name_has_a_docstring():
    missing = []
    for mod in MODULES:
        for name in mod.__all__:
            obj = getattr(mod, name)
            if not (inspect.isclass(obj) or inspect.isfunction(obj) or inspect.ismodule(obj)):
                continue
            where = f"{mod.__name__}.{name}"
            if not inspect.getdoc(obj):
                missing.append(where)
            if inspect.isclass(obj):
                missing += [f"{where}.{m}" for m, member in _public(obj)   # an override inherits its doc
                            if not inspect.getdoc(getattr(obj, m) if not isinstance(member, property) else member)]
    assert not missing, f"{len(missing)} public names without a docstring: {missing}"


def test_the_api_reference_builds_without_a_warning(tmp_path):
    pytest.importorskip("sphinx")
    run = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                          str(ROOT / "docs"), str(tmp_path / "html")], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-4000:]
    page = (tmp_path / "html" / "api.html").read_text()
    for name in ("phocp.Revolute", "phocp.Prismatic", "phocp.Screw", "phocp.Result.q", "phocp.Result.names",
                 "phocp.ocp.Problem.solve"):
        assert f'id="{name}"' in page, name
