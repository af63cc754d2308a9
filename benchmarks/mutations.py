"""Mutation check: does the test suite catch a wrong line of physics?

Copies the repository to a temporary directory, applies one deliberate error at a time to
the copy of the library (each a plausible slip: a sign, a factor, an order, a point of
application) and runs the tests against it, counting the tests that fail. A mutation that
fails no test names a physics claim that nothing checks.

    python benchmarks/mutations.py                  # every mutation, the default fast subset
    python benchmarks/mutations.py --only gyroscopic_sign lumped_at_minus_com
    python benchmarks/mutations.py --tests tests    # the whole suite (slow: minutes per mutation)
    python benchmarks/mutations.py --list

Not collected by pytest (it lives in benchmarks/). It is CPU-heavy: run it ``nice``d. The
copy imports its own ``phocp`` (it is put first on PYTHONPATH; the check below makes sure).
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutation:
    """Replace ``pattern`` (a regular expression) by ``replacement`` in ``path``, exactly
    ``count`` times (so a mutation that no longer matches the code says so, rather than
    silently testing the unmutated library)."""
    name: str
    path: str
    pattern: str
    replacement: str
    what: str
    count: int = 1


MUTATIONS = [
    Mutation("gyroscopic_sign", "phocp/system/assemble.py",
             r"Wi = -lie\.ad\(T\[i\]\)\.T @ \(G @ T\[i\]\)", "Wi = lie.ad(T[i]).T @ (G @ T[i])",
             "the gyroscopic term -ad(T)^T G T with the wrong sign (a workless term)"),
    Mutation("children_weightless", "phocp/system/assemble.py",
             r"if g and not L\.stand and L\.name not in model\.compensated:",
             "if g and not L.stand and L.name not in model.compensated and L.name == root.name:",
             "gravity acts on the parent only, not on the children"),
    Mutation("product_of_exponentials_reversed", "phocp/system/assemble.py",
             r"P = P @ lie\.exp_twist\(Sj, q\[i\]\[j\]\)", "P = lie.exp_twist(Sj, q[i][j]) @ P",
             "a multi-DOF joint's exponentials multiplied innermost first"),
    Mutation("lumped_at_minus_com", "phocp/system/assemble.py",
             r"ca\.cross\(ca\.DM\(_inertia\.com\(L\.G\)\), f\)", "ca.cross(-ca.DM(_inertia.com(L.G)), f)",
             "the lumped gravity compensation applied at minus the parent's centre of mass"),
    Mutation("parent_reaction_sign", "phocp/system/assemble.py",
             r"Wi \+= A\[c\]\.T @ W\[c\]", "Wi -= A[c].T @ W[c]",
             "the parent receives +A^T W from each child instead of -A^T W (DAE and outputs; "
             "the articulated-body recursion is left right)"),
    Mutation("kinetic_energy_factor", "phocp/system/assemble.py",
             r"kin = 0\.5 \* ca\.dot\(T\[i\], P\)", "kin = ca.dot(T[i], P)",
             "kinetic energy T.G.T instead of half of it"),
    Mutation("twist_rate_coriolis_sign", "phocp/system/assemble.py",
             r"- ?lie\.ad\(V\) @ Tp", "+ lie.ad(V) @ Tp",
             "the velocity-product term -ad(V) T_p of the child's twist rate with the wrong sign "
             "(in the DAE and the articulated-body bias)", count=2),
    Mutation("gravity_upwards", "phocp/system/assemble.py",
             r"A_grv = ca\.DM\(\[0, 0, 0, 0, 0, -g\]\)", "A_grv = ca.DM([0, 0, 0, 0, 0, g])",
             "gravity pointing up (the potential energy still counts it down)"),
]

# Left out of the default run: minutes each (every problem at full length, the optimal
# control solves) or nothing the mutations touch (plots, the notebook).
SLOW = {"tests/test_problems.py", "tests/test_ocp.py", "tests/test_notebook.py", "tests/test_viz.py"}


def default_tests(ref: str | None = None) -> list[str]:
    """Every test file (of the working tree or of ``ref``) but the slow ones: together they
    exercise each line mutated."""
    if ref is None:
        files = [str(p.relative_to(ROOT)) for p in (ROOT / "tests").glob("test_*.py")]
    else:
        files = subprocess.run(["git", "-C", str(ROOT), "ls-tree", "--name-only", ref, "tests/"],
                               capture_output=True, text=True, check=True).stdout.split()
    return sorted(f for f in files if re.fullmatch(r"tests/test_\w+\.py", f) and f not in SLOW)


def copy_repository(dest: Path, ref: str | None = None) -> None:
    """The working tree (or the commit ``ref``) without .git, caches and failed runs
    (results/ is kept: the staleness tests read it). ``phocp.problems`` is linked inside the
    copied package so the copy's problem scripts are imported too."""
    if ref is None:
        ignore = shutil.ignore_patterns(".git", "__pycache__", "*.egg-info", ".pytest_cache",
                                        ".hypothesis", "*.failed")
        shutil.copytree(ROOT, dest, ignore=ignore, symlinks=True)
    else:
        dest.mkdir(parents=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", str(dest)], input=archive.stdout, check=True)
    (dest / "phocp" / "problems").symlink_to(dest / "problems", target_is_directory=True)
    # a failing hypothesis test would spend minutes shrinking its example: only count it
    with open(dest / "tests" / "conftest.py", "a") as f:
        f.write("\n\nfrom hypothesis import Phase, settings as _settings\n"
                "_settings.register_profile('mutants', phases=[Phase.explicit, Phase.generate])\n"
                "_settings.load_profile('mutants')\n")


def apply(mutation: Mutation, root: Path) -> None:
    path = root / mutation.path
    text = path.read_text()
    new, n = re.subn(mutation.pattern, mutation.replacement, text)
    if n != mutation.count:
        raise SystemExit(f"mutation {mutation.name!r}: pattern {mutation.pattern!r} matches {n} "
                         f"time(s) in {mutation.path}, expected {mutation.count}; update it to the code")
    path.write_text(new)


def run_tests(root: Path, tests: list[str], timeout: float) -> dict:
    """Run pytest in ``root`` on ``tests``; returns counts and the names of failed tests."""
    env = dict(os.environ, PYTHONPATH=str(root), MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    check = subprocess.run([sys.executable, "-c", "import phocp, phocp.problems; print(phocp.__file__)"],
                           cwd=root, env=env, capture_output=True, text=True)
    if not check.stdout.strip().startswith(str(root)):
        raise SystemExit(f"the copy does not import its own phocp: {check.stdout}{check.stderr}")
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rfE",
           "--no-header", *tests]
    try:
        proc = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, timeout=timeout)
        out = proc.stdout
    except subprocess.TimeoutExpired as e:
        out = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        out += "\nTIMEOUT"
    counts = {k: 0 for k in ("passed", "failed", "error", "skipped")}
    summary = out.strip().splitlines()[-1] if out.strip() else ""
    for n, k in re.findall(r"(\d+) (passed|failed|errors?|skipped)", summary):
        counts["error" if k.startswith("error") else k] = int(n)
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", out, re.M)
    return {**counts, "names": failed, "wall_s": time.perf_counter() - t0,
            "timeout": out.endswith("TIMEOUT"), "summary": summary}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--only", nargs="*", help="mutation names (default: all)")
    p.add_argument("--tests", nargs="*", default=None, help="test files or node ids (default: a fast subset)")
    p.add_argument("--timeout", type=float, default=3600.0, help="seconds per mutation run")
    p.add_argument("--no-baseline", action="store_true", help="skip the run of the unmutated copy")
    p.add_argument("--ref", help="test this commit (git archive) instead of the working tree")
    p.add_argument("--list", action="store_true")
    p.add_argument("-v", "--verbose", action="store_true", help="list the failed tests")
    args = p.parse_args(argv)
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name:34s} {m.what}")
        return 0
    chosen = [m for m in MUTATIONS if not args.only or m.name in args.only]
    unknown = set(args.only or ()) - {m.name for m in MUTATIONS}
    if unknown:
        raise SystemExit(f"unknown mutation(s): {', '.join(sorted(unknown))}")
    if args.ref is not None:  # one commit for every run, even if the branch moves meanwhile
        args.ref = subprocess.run(["git", "-C", str(ROOT), "rev-parse", args.ref], capture_output=True,
                                  text=True, check=True).stdout.strip()
    tests = args.tests if args.tests else default_tests(args.ref)
    rows = []
    runs = ([None] if not args.no_baseline else []) + chosen
    for m in runs:
        with tempfile.TemporaryDirectory(prefix="phocp-mutant-") as tmp:
            root = Path(tmp) / "repo"
            copy_repository(root, args.ref)
            if m is not None:
                apply(m, root)
            r = run_tests(root, tests, args.timeout)
        name = "(none: the code as it is)" if m is None else m.name
        rows.append((name, r))
        total = r["passed"] + r["failed"] + r["error"]
        print(f"{name:34s} {r['failed'] + r['error']:4d} of {total:4d} fail  ({r['wall_s']:.0f} s)"
              + ("  TIMEOUT" if r["timeout"] else ""), flush=True)
        if args.verbose or (m is None and r["failed"] + r["error"]):
            for n in r["names"]:
                print(f"    {n}", flush=True)
    print("\n| mutation | tests failing |\n|---|---|")
    for name, r in rows:
        total = r["passed"] + r["failed"] + r["error"]
        print(f"| {name} | {r['failed'] + r['error']} of {total} |")
    missed = [name for name, r in rows[0 if args.no_baseline else 1:] if r["failed"] + r["error"] == 0]
    if missed:
        print(f"\nnot caught by any test: {', '.join(missed)}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
