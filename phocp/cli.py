"""The ``phocp`` command: ``phocp list``, ``phocp run NAME [options]``, ``phocp run --all``,
``phocp animate RESULT_DIR``."""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

__all__ = ["main", "problems", "gallery"]


def problems() -> dict[str, str]:
    """Problem name -> first line of its docstring, for every script in problems/."""
    import phocp.problems as pkg
    out = {}
    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"phocp.problems.{info.name}")
        if hasattr(mod, "main"):
            out[info.name] = (mod.__doc__ or "").strip().split("\n")[0]
    return out


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="phocp", description="phocp: morphing-wing robots on CasADi")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the problems")
    run = sub.add_parser("run", help="run a problem (its own options follow its name)")
    run.add_argument("name", nargs="?", help="problem name (see phocp list)")
    run.add_argument("--all", action="store_true", help="run every problem (regenerates results/)")
    sub.add_parser("gallery", help="print the README's gallery table from results/*/summary.json")
    anim = sub.add_parser("animate", help="re-render RESULT_DIR/animation.gif from its saved result")
    anim.add_argument("result_dir")
    anim.add_argument("--frames", type=int, default=60)
    args, rest = parser.parse_known_args(argv)
    if args.command == "animate":
        return _animate(args.result_dir, args.frames)
    if args.command == "gallery":
        print(gallery())
        return 0
    known = problems()
    if args.command == "list":
        width = max(map(len, known), default=0)
        for name, line in known.items():
            print(f"{name:<{width}}  {line}")
        return 0
    names = list(known) if args.all else [args.name]
    if not args.all and args.name is None:
        parser.error("run: give a problem name or --all")
    unknown = [n for n in names if n not in known]
    if unknown:
        print(f"phocp run: unknown problem {unknown[0]!r}; known problems: {', '.join(known)}",
              file=sys.stderr)
        return 2
    failed = []
    for name in names:
        if args.all:
            print(f"== {name}", flush=True)
        try:
            importlib.import_module(f"phocp.problems.{name}").main(rest)
        except (Exception, KeyboardInterrupt) as exc:
            if getattr(exc, "result", None) is None:  # not a run that failed with what it had
                raise
            kept = _keep_partial(exc, name, rest)
            print(f"phocp run {name}: {exc}\n  what was computed is saved in {kept}", file=sys.stderr)
            if isinstance(exc, KeyboardInterrupt):
                return 130
            failed.append(name)
    return 1 if failed else 0


def _keep_partial(exc, name: str, rest: list[str]):
    """Save the result a failed or interrupted run kept, next to where the run writes."""
    from pathlib import Path
    out = Path(rest[rest.index("--out") + 1]) if "--out" in rest[:-1] else Path("results") / name
    return exc.result.save(out / "partial")


def gallery(results="results", names=None) -> str:
    """The README's gallery: a row per problem with its animation, thesis section and the
    headline figure of its committed summary (each script's ``THESIS`` and ``headline``)."""
    import json
    from pathlib import Path
    rows = ["| problem | | thesis | headline (from `results/NAME/summary.json`) |", "|---|---|---|---|"]
    for name in (problems() if names is None else names):
        mod = importlib.import_module(f"phocp.problems.{name}")
        path = Path(results) / name
        summary = path / "summary.json"
        headline = getattr(mod, "headline", lambda m: "")
        line = headline(json.loads(summary.read_text())["metrics"]) if summary.exists() else "not run yet"
        thumb = (f'<img src="{path.as_posix()}/animation.gif" width="110">'
                 if (path / "animation.gif").exists() else "")
        rows.append(f"| [`{name}`]({path.as_posix()}/) | {thumb} | {getattr(mod, 'THESIS', '')} | {line} |")
    return "\n".join(rows)


def _animate(result_dir: str, frames: int) -> int:
    from pathlib import Path

    from . import viz
    from .result import load_result
    try:
        res = load_result(result_dir)
    except (FileNotFoundError, ValueError) as exc:
        print(f"phocp animate: {exc}", file=sys.stderr)
        return 2
    viz.use_backend(False)
    out = viz.animate(res, Path(result_dir) / "animation.gif", frames=frames)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
