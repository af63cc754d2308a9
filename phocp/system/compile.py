"""Compiled CasADi functions: C code from CasADi's code generator, built by the system's C
compiler into a shared library, cached on disk by a hash of the function.

The cache lives in ``$PHOCP_CACHE`` (default ``~/.cache/phocp``); a second run of the same
model finds its library there and compiles nothing. Without a compiler (``$CC``, ``cc`` or
``gcc`` on the PATH) or when compiling fails, :func:`compiled` says so once and returns the
function as it was, so everything still runs, only slower.

:func:`library_path` says where a function's library is kept, and :func:`compile_seconds`
what building it is expected to cost: ``simulate(compile="auto")``
weighs the two against the time the model has spent in CasADi's virtual machine.
"""
from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["compiled", "cache_dir", "compiler", "evaluate", "library_path", "compile_seconds",
           "build_library"]

_WARNED: set = set()
FLAGS = ("-O2", "-shared", "-fPIC")
# what gcc -O2 takes per library: a fixed start-up and a share per CasADi instruction
# (measured on 2 cores: 0.3 s for a flapping model's 873-instruction dynamics, 0.7 s for its
# 1100-instruction outputs with their mapped wrapper)
COMPILE_START_S, COMPILE_PER_INSTRUCTION_S = 0.25, 2e-4


def cache_dir() -> Path:
    """Where compiled libraries are kept."""
    return Path(os.environ.get("PHOCP_CACHE", Path.home() / ".cache" / "phocp"))


def compiler() -> str | None:
    """The C compiler to use (``$CC``, else ``cc`` or ``gcc`` on the PATH), or None."""
    return _find_compiler(os.environ.get("CC"), os.environ.get("PATH"))


@functools.lru_cache(maxsize=8)
def _find_compiler(cc: str | None, path: str | None) -> str | None:
    """Searched once per ``$CC`` and ``$PATH``: every simulate() asks (0.15 ms a search)."""
    for name in (cc, "cc", "gcc"):
        if name and shutil.which(name, path=path):
            return shutil.which(name, path=path)
    return None


def _note(message: str) -> None:
    if message not in _WARNED:
        _WARNED.add(message)
        print(f"phocp: {message}", file=sys.stderr)


def compiled(f: ca.Function, derivatives: bool = True, stand_in: bool = False) -> ca.Function:
    """``f`` as a compiled external function (with its Jacobian when ``derivatives``, which
    integrators and Newton iterations ask for), from the cache when it is there.

    ``stand_in``: compile ``f`` alone and let finite differences stand in for derivatives
    that are asked for but never evaluated (CVODES's fixed-point corrector builds a
    Jacobian function at set-up and never calls it). The Jacobian of a large tree's
    dynamics is dense, and compiling it dominates (minutes for 64 bodies)."""
    if compiler() is None:
        _note("no C compiler found ($CC, cc, gcc): running CasADi's virtual machine instead")
        return f
    lib = library_path(f, derivatives, stand_in)
    if not lib.exists():
        error = build_library(lib, [f, f.jacobian()] if derivatives and not stand_in else [f])
        if error:
            _note(f"compiling {f.name()} failed ({error[:200]}); running CasADi's virtual machine instead")
            return f
    return ca.external(f.name(), str(lib), {"enable_fd": True} if stand_in else {})


def build_library(lib: Path, fns, flags=FLAGS) -> str | None:
    """Generate C for the CasADi functions ``fns`` and compile it with ``flags`` into the
    shared library ``lib`` (written whole, by a rename); the compiler's error, or None."""
    cc = compiler()
    if cc is None:
        return "no C compiler found ($CC, cc, gcc)"
    cg = ca.CodeGenerator(f"{lib.stem}.c", {"with_header": False})
    for f in fns:
        cg.add(f)
    lib.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        c_file, so_file = Path(tmp) / "f.c", Path(tmp) / "f.so"
        c_file.write_text(cg.dump())
        run = subprocess.run([cc, *flags, str(c_file), "-o", str(so_file), "-lm"], capture_output=True, text=True)
        if run.returncode != 0:
            return run.stderr.strip() or f"{cc} exited with {run.returncode}"
        os.replace(so_file, lib)
    return None


def library_path(f: ca.Function, derivatives: bool = True, stand_in: bool = False) -> Path:
    """Where :func:`compiled` (same arguments) keeps ``f``'s library: named by a hash of the
    function, the derivatives compiled with it, CasADi's version and the compiler flags."""
    derivatives = derivatives and not stand_in
    key = hashlib.sha256("|".join([f.serialize(), str(derivatives), ca.__version__, *FLAGS])
                         .encode()).hexdigest()[:20]
    return cache_dir() / f"{f.name()}_{key}.so"


def compile_seconds(f: ca.Function, derivatives: bool = False) -> float:
    """What compiling ``f`` is expected to take, from its size (``COMPILE_*``); with its
    Jacobian (``derivatives``) up to one more copy per input entry, as a dense one costs."""
    copies = 1 + (sum(f.nnz_in(i) for i in range(f.n_in())) if derivatives else 0)
    return COMPILE_START_S + COMPILE_PER_INSTRUCTION_S * f.n_instructions() * copies


def evaluate(f: ca.Function, *args, stats: dict | None = None) -> list[np.ndarray]:
    """``f`` (dense inputs and outputs) on numpy arrays through CasADi's buffer interface,
    which writes the results straight into numpy memory. Each argument and result is the
    transpose of CasADi's column-major matrix: a C-ordered ``(columns, rows)`` array, so a
    function mapped over N samples takes and returns ``(N, size)`` arrays. ``stats``: a dict
    to update with the call's statistics (an integrator's steps, say)."""
    buf, trigger = f.buffer()
    keep = [np.ascontiguousarray(np.reshape(a, f.size_in(i)[::-1]), dtype=float)
            for i, a in enumerate(args)]
    outs = [np.zeros(f.size_out(i)[::-1]) for i in range(f.n_out())]
    for i, a in enumerate(keep):
        if a.size:  # an unset argument reads as zeros
            buf.set_arg(i, memoryview(a))
    for i, o in enumerate(outs):
        if o.size:
            buf.set_res(i, memoryview(o))
    trigger()
    if stats is not None:
        stats.update(buf.stats())
    return outs
