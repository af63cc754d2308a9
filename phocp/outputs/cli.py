"""The ``phocp`` command: ``phocp list``, ``phocp run NAME [options]``, ``phocp run --all``,
``phocp animate RESULT_DIR``, ``phocp view RESULT_DIR``, ``phocp urdf NAME [--out FILE]``."""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import shutil
import sys
from pathlib import Path

from . import report

__all__ = ["main", "problems", "gallery", "inertia_or_air"]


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
    run = sub.add_parser("run", help="run a problem (its own options follow its name)",
                         formatter_class=argparse.RawDescriptionHelpFormatter,
                         epilog=_common_help())
    run.add_argument("name", nargs="?", help="problem name (see phocp list)")
    run.add_argument("--all", action="store_true", help="run every problem (regenerates results/)")
    gal = sub.add_parser("gallery", help="print the README's gallery table from results/*/summary.json")
    gal.add_argument("--air", action="store_true", help="the README's 'Inertia or air?' table instead")
    anim = sub.add_parser("animate", help="re-render RESULT_DIR/animation.gif from its saved result",
                          description="Render RESULT_DIR/animation.gif (or --out) from RESULT_DIR/result, "
                                      "with the options of phocp.viz.animate.")
    anim.add_argument("result_dir")
    report.add_animation_options(anim)
    anim.add_argument("--out", default=None, help="GIF to write (default RESULT_DIR/animation.gif)")
    view = sub.add_parser("view", help="write RESULT_DIR/view.html, an interactive 3D view in the browser")
    view.add_argument("result_dir")
    view.add_argument("--out", default=None, help="the HTML file to write (default RESULT_DIR/view.html)")
    urdf = sub.add_parser("urdf", help="write a problem's model as a URDF file (phocp.urdf)")
    urdf.add_argument("name", help="problem name (see phocp list)")
    urdf.add_argument("--out", default=None, help="file to write (default NAME.urdf)")
    args, rest = parser.parse_known_args(argv)
    if args.command == "animate":
        return _animate(args)
    if args.command == "view":
        return _view(args.result_dir, args.out)
    if args.command == "gallery":
        print(inertia_or_air() if args.air else gallery())
        return 0
    known = problems()
    if args.command == "list":
        width = max(map(len, known), default=0)
        for name, line in known.items():
            print(f"{name:<{width}}  {line}")
        return 0
    if args.command == "urdf":
        if rest:
            parser.error(f"urdf: unrecognized arguments: {' '.join(rest)}")
        return _urdf(args.name, args.out, known)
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
            out = _run(name, rest)
        except (Exception, KeyboardInterrupt) as exc:
            if getattr(exc, "result", None) is None:  # not a run that failed with what it had
                raise
            print(f"phocp run {name}: {exc}\n  what was computed is saved in {exc.kept}",
                  file=sys.stderr)
            if isinstance(exc, KeyboardInterrupt):
                return 130
            failed.append(name)
            continue
        _report(name, out)
    return 1 if failed else 0


def _common_help() -> str:
    """The options every problem takes, for ``phocp run --help``."""
    common = report.common_options(argparse.ArgumentParser(add_help=False, usage=argparse.SUPPRESS))
    text = common.format_help().strip("\n")
    return ("every problem takes these options after its name (phocp run NAME --help shows "
            "its own):\n" + text)


def _report(name: str, out: Path) -> None:
    """Where a run wrote, and its headline in words."""
    import json
    files = sorted(p.name for p in out.iterdir() if p.is_file())
    print(f"phocp run {name}: wrote {out}/ ({', '.join(files)})")
    mod = importlib.import_module(f"phocp.problems.{name}")
    summary = out / "summary.json"
    if hasattr(mod, "headline") and summary.exists():
        try:
            print(f"  {mod.headline(json.loads(summary.read_text())['metrics'])}")
        except (KeyError, TypeError, ValueError, IndexError):  # a short (--quick) run lacks a figure
            pass


def _run(name: str, rest: list[str]) -> Path:
    """Run problem ``name`` into a fresh directory beside its output directory and put it in
    place only when the run is complete, so a failed or interrupted run never leaves a
    half-written ``results/NAME/``: what it wrote, and the result it kept, go to
    ``NAME.failed/`` instead (the exception's ``kept``). The points a stopped map had
    finished (``NAME.failed/map/``) are carried into the next run, which computes only the
    rest."""
    given = argparse.ArgumentParser(add_help=False)
    given.add_argument("--out", default=None)
    given, rest = given.parse_known_args(rest)
    out = Path(given.out) if given.out is not None else Path("results") / name
    stage, old, failed = (out.with_name(f"{p}{out.name}{s}") for p, s in
                          ((".", ".incoming"), (".", ".old"), ("", ".failed")))
    for d in (stage, old):
        shutil.rmtree(d, ignore_errors=True)
    stage.mkdir(parents=True)
    if (failed / "map").is_dir():  # the map of a stopped run goes on where it was (phocp.sweep)
        (failed / "map").rename(stage / "map")
    try:
        importlib.import_module(f"phocp.problems.{name}").main([*rest, "--out", str(stage)])
    except SystemExit:  # --help or a bad option: nothing ran
        shutil.rmtree(stage, ignore_errors=True)
        raise
    except (Exception, KeyboardInterrupt) as exc:
        if getattr(exc, "result", None) is not None:
            exc.result.save(stage / "partial")
        shutil.rmtree(failed, ignore_errors=True)
        stage.rename(failed)
        exc.kept = failed
        raise
    if out.exists():
        out.rename(old)
    stage.rename(out)
    shutil.rmtree(old, ignore_errors=True)
    return out


def gallery(results="results", names=None) -> str:
    """The README's gallery: a row per problem with its animation, thesis section and the
    headline figure of its committed summary (each script's ``THESIS`` and ``headline``)."""
    import json
    rows = ["| problem | | thesis | headline (from `results/NAME/summary.json`) |", "|---|---|---|---|"]
    for name in (problems() if names is None else names):
        mod = importlib.import_module(f"phocp.problems.{name}")
        path = Path(results) / name
        summary = path / "summary.json"
        headline = getattr(mod, "headline", lambda m: "")
        line = headline(json.loads(summary.read_text())["metrics"]) if summary.exists() else "not run yet"
        thumb = (f'<img src="{path.as_posix()}/animation.gif" width="110">'
                 if (path / "animation.gif").exists() else "")
        if (path / "view.html").exists():
            thumb += f' [3D view]({path.as_posix()}/view.html)'

        rows.append(f"| [`{name}`]({path.as_posix()}/) | {thumb} | {getattr(mod, 'THESIS', '')} | {line} |")
    return "\n".join(rows)


def inertia_or_air(results="results") -> str:
    """The README's "Inertia or air?" table: the morphing problems with air, each motion's
    effect split into its inertial, aerodynamic and gravitational parts (``phocp.split``),
    beside the same joint motion in vacuum, from the committed summaries."""
    import json

    def metrics(name):
        return json.loads((Path(results) / name / "summary.json").read_text())["metrics"]

    rows = ["| problem | effect | with air | from inertia | from air | from gravity | same motion in vacuum |",
            "|---|---|---|---|---|---|---|"]
    m = metrics("sweeping_wing_air")
    rows.append(f"| `sweeping_wing_air` | yaw per wingbeat, still air [deg] | {m['yaw_per_wingbeat_deg']:+.2f} | "
                f"{m['yaw_inertial_deg']:+.2f} | {m['yaw_aero_deg']:+.2f} | 0 (compensated) | "
                f"{m['yaw_per_wingbeat_vacuum_deg']:+.2f} |")
    m = metrics("gull_wing_air")
    for label, at in ((f"roll after the first morph, {m['speed_m_s']:.0f} m/s [deg]", "_at_switch_deg"),
                      (f"roll at {m['t_final_s']:.0f} s, {m['speed_m_s']:.0f} m/s [deg]", "_deg")):
        a = m["air"]
        rows.append(f"| `gull_wing_air` | {label} | {a['roll' + at]:+.2f} | {a['roll_inertial' + at]:+.2f} | "
                    f"{a['roll_aero' + at]:+.2f} | {a['roll_gravity' + at]:+.2f} | {m['vacuum']['roll' + at]:+.2f} |")
    m = metrics("bat_up_forward_air")
    r = m["runs"][m["pitches_deg"].index(10.0)]
    rows.append(f"| `bat_up_forward_air` | climb per wingbeat at 10 deg pitch, {m['speed_m_s']:.0f} m/s [mm] | "
                f"{1e3 * r['climb_per_beat_m']:+.1f} | {1e3 * r['climb_inertial_per_beat_m']:+.0e} | "
                f"{1e3 * r['climb_air_per_beat_m']:+.1f} | 0 (compensated) | "
                f"{1e3 * m['vacuum_climb_per_beat_max_abs_m']:.0e} |")
    m = metrics("bat_turn_air")
    for speed, r in m["by_speed"].items():
        rows.append(f"| `bat_turn_air` | least-work turn per wingbeat, {float(speed):.0f} m/s [deg] | "
                    f"{r['yaw_verified_deg']:+.2f} | {r['yaw_inertial_deg']:+.2f} ({100 * r['yaw_inertial_share']:.0f} %) | "
                    f"{r['yaw_aero_deg']:+.2f} | 0 (compensated) | {r['yaw_same_motion_vacuum_deg']:+.2f} |")
    m = metrics("gull_roll_air")
    rows.append(f"| `gull_roll_air` | least-effort roll in {m['horizon_s']:g} s, {m['speed_m_s']:.0f} m/s [deg] | "
                f"{m['roll_verified_deg']:+.2f} | {m['roll_inertial_deg']:+.2f} ({100 * m['roll_inertial_share']:.0f} %) | "
                f"{m['roll_aero_deg']:+.2f} | 0 (compensated) | {m['roll_same_motion_vacuum_deg']:+.2f} |")
    return "\n".join(rows)


def _urdf(name: str, out: str | None, known) -> int:
    """Write problem ``name``'s model (what its ``build()`` returns first) as URDF."""
    if name not in known:
        print(f"phocp urdf: unknown problem {name!r}; known problems: {', '.join(known)}", file=sys.stderr)
        return 2
    built = importlib.import_module(f"phocp.problems.{name}").build()
    model = built[0] if isinstance(built, tuple) else built
    print(f"wrote {model.to_urdf(out or f'{name}.urdf')}")
    return 0


def _animate(args: argparse.Namespace) -> int:
    from . import viz
    from ..results.result import load_result
    viz.use_backend(False)
    out = Path(args.out) if args.out else Path(args.result_dir) / "animation.gif"
    try:
        out = viz.animate(load_result(args.result_dir), out, **report.animation_options(args))
    except (FileNotFoundError, ValueError) as exc:
        print(f"phocp animate: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


def _view(result_dir: str, out: str | None) -> int:
    from . import viewer
    from ..results.result import load_result
    try:
        res = load_result(result_dir)
        path = viewer.write(res, Path(out) if out is not None else Path(result_dir) / "view.html")
    except (FileNotFoundError, ValueError) as exc:
        print(f"phocp view: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
