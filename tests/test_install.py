"""How phocp is installed: a folder named phocp in the working directory (the folder that
holds a clone) must not shadow the package, and a wheel carries the problem scripts."""
import importlib.util
import os
import shutil
import subprocess
import sys
import warnings
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROBE = "import phocp, phocp.problems.pendulum as p; print(phocp.__file__); print(p.__file__); phocp.load_result"


def _python(cwd, code=PROBE):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONSAFEPATH"}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=120)


def test_a_clone_in_the_working_directory_does_not_shadow_the_package(tmp_path):
    """``python -c`` puts the working directory first on sys.path, as the REPL does: with a
    copy of the checkout in ``phocp/`` there (no __init__.py at its top), ``import phocp``
    must still give the installed package, with ``phocp.problems``. An editable install
    through an import hook (setuptools' finder, sitting after the path finder) loses to the
    folder, which Python imports as a namespace package with nothing in it."""
    if _python(tmp_path).returncode != 0:
        pytest.skip("phocp is not importable from outside the checkout (not installed)")
    clone = tmp_path / "phocp"
    for part in ("phocp", "problems"):
        shutil.copytree(ROOT / part, clone / part, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", clone)
    run = _python(tmp_path)
    assert run.returncode == 0, run.stderr
    package, problem = run.stdout.split()
    assert not Path(package).is_relative_to(tmp_path) and Path(package).name == "__init__.py"
    assert Path(problem).name == "pendulum.py"


def test_an_editable_install_is_a_plain_path_entry():
    """The cause, checked directly: the editable install's .pth names a folder (the
    checkout's root), not an import hook to run."""
    files = [f for d in metadata.distributions(name="phocp") for f in d.files or []]
    pth = [f for f in files if f.name.endswith(".pth") and "__editable__" in f.name]
    if not pth:
        pytest.skip("phocp is not installed in editable mode")
    lines = [ln for ln in Path(pth[0].locate()).read_text().splitlines() if ln.strip()]
    assert lines and not any(ln.startswith("import") for ln in lines), lines
    assert (Path(lines[0]) / "phocp" / "__init__.py").is_file()


def test_a_wheel_carries_the_problems_and_an_editable_install_does_not_map_them():
    """setup.py's build step: a wheel's build_py adds problems/ as phocp.problems; in editable
    mode it adds nothing (pyproject.toml keeps every package where its name says). Either
    way the viewer's assets go with the package."""
    setuptools = pytest.importorskip("setuptools")
    from setuptools.config.pyprojecttoml import apply_configuration
    from setuptools.dist import Distribution
    spec = importlib.util.spec_from_file_location("phocp_setup", ROOT / "setup.py")
    setup = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(setup)
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        for editable in (False, True):
            with warnings.catch_warnings():   # setuptools calls [tool.setuptools] beta
                warnings.simplefilter("ignore")
                dist = apply_configuration(Distribution(), ROOT / "pyproject.toml")
            dist.script_name = str(ROOT / "setup.py")
            cmd = setup.BuildPy(dist)
            cmd.editable_mode = editable
            cmd.ensure_finalized()
            modules = {(pkg, mod) for pkg, mod, _ in cmd.find_all_modules()}
            assert (("phocp.problems", "bat_turn") in modules) is not editable
            tree = {(".".join(f.parent.relative_to(ROOT).parts), f.stem) for f in (ROOT / "phocp").rglob("*.py")}
            assert tree <= modules, f"modules left out of the build (pyproject's packages): {sorted(tree - modules)}"
        assert dist.package_dir == {"": "."} and "phocp.problems" not in dist.packages
        # the 3D view's page, script and three.js (and its licence) go with the package
        shipped = {f for f in dist.package_data.get("phocp.outputs.assets", ()) if (ROOT / "phocp" / "outputs" / "assets" / f).is_file()}
        assert "phocp.outputs.assets" in dist.packages and shipped == {"viewer.html", "viewer.js", "three.min.js", "three.LICENSE"}
    finally:
        os.chdir(cwd)
    assert setuptools
