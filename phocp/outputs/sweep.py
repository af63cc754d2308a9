"""Maps of simulations and optimal controls on Dask: ``sweep(fn, grid, out=DIR)``.

``fn(**point)`` is run at every point of ``grid`` (``{name: values}``, their product, or a
list of dicts) and returns a dict of metrics; under the key ``"result"`` it may return a
:class:`phocp.Result` (saved with :meth:`Result.save` beside the point's record) and under
``"state"`` anything the next point of a continuation chain should start from (a warm start).

Points run as tasks on ``dask.distributed``: by default on a local cluster of processes
that the call starts and closes, or on an existing cluster given its scheduler address.
``chains="axis"`` runs the points along that axis in order, each receiving
``previous=`` the prior point's returned dict (``None`` at the start of a chain and after a
failed point); the chains (the other axes' combinations) run in parallel.
``chains=("axis", value)`` starts each chain at that value instead and continues outward
to both ends, each side warm-started from its neighbour nearer the start: two strands per
chain that run in parallel once the start is solved (a map of few, unequal chains then
keeps more workers busy; the optima found may differ, as continuation is path-dependent).
By default every point is independent and ``fn`` gets no ``previous``.

Each finished point is written to ``out/KEY/`` (``record.json``, and ``result.npz/.json``
and ``state.pkl`` when returned), KEY a stable hash of the point: the directory is filled
under a temporary name and renamed, so it is there whole or not at all, and never written
twice (a task that finds its point done reads it back instead). A point whose ``fn`` raises
is recorded ``"failed"`` with the error, and the map goes on. Calling ``sweep`` again on the
same ``out`` runs only the points without a record (and, with ``retry_failed=True``, the
failed ones): a map stopped by Ctrl-C or a lost worker resumes where it was, a resumed chain
continuing from its last finished point's saved ``state``. The table of every point is
written to ``out/sweep.csv``. On a remote cluster ``out`` must be a directory the workers
share with the caller.
"""
from __future__ import annotations

import contextlib
import csv
import hashlib
import inspect
import io
import itertools
import json
import math
import os
import pickle
import shutil
import sys
import time
import traceback
import uuid
from pathlib import Path

import numpy as np

from ..results.result import _atomic, _jsonable, load_result

__all__ = ["sweep", "sweep_table", "SweepTable", "point_key", "local_cluster", "RESULT", "STATE", "PREVIOUS"]

RESULT, STATE, PREVIOUS = "result", "state", "previous"
RECORD = "record.json"
_COLUMNS = ("status", "error", "wall_s", "result")


# -- the grid ------------------------------------------------------------------------------
def point_key(point: dict) -> str:
    """The directory name of ``point``: a hash of its names and values (as given: 1 and 1.0
    are different points), the same in every process and session."""
    text = json.dumps(point, sort_keys=True, separators=(",", ":"))
    return "p" + hashlib.sha256(text.encode()).hexdigest()[:16]


def _plain(value):
    """A grid value as a JSON scalar, or ``None`` if it is not one."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, str):
        return value
    return None


def _points(grid) -> tuple[list[str], list[dict], list[str]]:
    """``(axes, points, problems)`` of a grid; problems name the parameter at fault."""
    problems = []
    if isinstance(grid, dict):
        axes = list(grid)
        columns = []
        for name, values in grid.items():
            values = np.atleast_1d(values).tolist() if isinstance(values, np.ndarray) else values
            if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
                problems.append(f"{name!r}: expected a sequence of values, got {values!r}")
                values = []
            elif len(values) == 0:
                problems.append(f"{name!r}: the axis is empty")
            columns.append(list(values))
        points = [dict(zip(axes, combo)) for combo in itertools.product(*columns)] if not problems else []
        if not problems:
            problems += _check_values({n: c for n, c in zip(axes, columns)})
    elif isinstance(grid, (list, tuple)):
        if not grid:
            problems.append("the grid (a list of points) is empty")
        bad = [i for i, p in enumerate(grid) if not isinstance(p, dict)]
        if bad:
            problems.append(f"points {bad}: expected dicts {{name: value}}")
        points = [dict(p) for p in grid if isinstance(p, dict)]
        axes = list(dict.fromkeys(k for p in points for k in p))
        problems += _check_values({a: [p[a] for p in points if a in p] for a in axes})
        missing = {a: sum(a not in p for p in points) for a in axes}
        problems += [f"{a!r}: missing from {n} of the {len(points)} points" for a, n in missing.items() if n]
    else:
        raise TypeError(f"sweep: grid must be a dict {{name: values}} or a list of dicts, "
                        f"got {type(grid).__name__}")
    points = [{k: _plain(v) for k, v in p.items()} for p in points] if not problems else []
    return axes, points, problems


def _check_values(columns: dict) -> list[str]:
    problems = []
    for name, values in columns.items():
        wrong = [v for v in values if _plain(v) is None]
        if wrong:
            problems.append(f"{name!r}: values must be numbers, booleans or strings, got {wrong[0]!r}")
        bad = [v for v in values if isinstance(_plain(v), float) and not math.isfinite(v)]
        if bad:
            problems.append(f"{name!r}: non-finite value {bad[0]!r}")
    return problems


def _check(fn, axes: list[str], points: list[dict], chains) -> list[str]:
    """What is wrong with calling ``fn`` at these points: unknown or missing parameters, a
    chain axis that is not on the grid, repeated points."""
    problems = []
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return problems
    params = sig.parameters
    takes_any = any(p.kind is p.VAR_KEYWORD for p in params.values())
    named = {n for n, p in params.items() if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    if not takes_any:
        problems += [f"{a!r}: not a parameter of {fn.__name__}{sig}" for a in axes if a not in named]
    needed = [n for n, p in params.items() if p.default is p.empty
              and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and n not in axes and n != PREVIOUS]
    problems += [f"{n!r}: a parameter of {fn.__name__} without a default, not on the grid" for n in needed]
    if PREVIOUS in axes:
        problems.append(f"{PREVIOUS!r}: reserved for the warm start of a chain, not a grid axis")
    if chains is not None:
        axis, start = _chain_axis(chains)
        if axis not in axes:
            problems.append(f"chains={chains!r}: not an axis of the grid (axes: {axes})")
        elif start is not None:
            problems += [f"chains={chains!r}: the start {start!r} is not a value of {axis!r} "
                         f"in the chain {rest}" for rest, chain in _groups(axes, points, axis).items()
                         if _plain(start) not in [p[axis] for p in chain]]
        if PREVIOUS not in params and not takes_any:
            problems.append(f"chains={chains!r}: {fn.__name__} must take a {PREVIOUS!r} argument "
                            f"(the prior point's returned dict, or None)")
    keys = [point_key(p) for p in points]
    if len(set(keys)) < len(keys):
        seen, dup = set(), None
        for p, k in zip(points, keys):
            if k in seen:
                dup = p
                break
            seen.add(k)
        problems.append(f"the point {dup} appears more than once")
    return problems


def _chain_axis(chains) -> tuple[str, object]:
    """``chains`` as (axis, start value or None)."""
    if isinstance(chains, (tuple, list)):
        if len(chains) != 2:
            raise ValueError(f"sweep: chains={chains!r}: an axis name or (axis, start value)")
        return chains[0], chains[1]
    return chains, None


def _groups(axes: list[str], points: list[dict], axis: str) -> dict[str, list[dict]]:
    """The points by their values on the other axes, in grid order."""
    groups: dict[str, list[dict]] = {}
    for p in points:
        groups.setdefault(json.dumps({a: p[a] for a in axes if a != axis}, sort_keys=True), []).append(p)
    return groups


def _chains(axes: list[str], points: list[dict], chains) -> list[list[tuple[dict, dict | None]]]:
    """The points grouped into chains of (point, the point it starts from or None), in
    the order to submit them: along the axis in grid order, or from the start value
    outward (first towards the end of the axis, then towards its beginning); one point
    each if no chains."""
    if chains is None:
        return [[(p, None)] for p in points]
    axis, start = _chain_axis(chains)
    linked = []
    for chain in _groups(axes, points, axis).values():
        i0 = 0 if start is None else [p[axis] for p in chain].index(_plain(start))
        up = [(chain[i], chain[i - 1]) for i in range(i0 + 1, len(chain))]
        down = [(chain[i], chain[i + 1]) for i in range(i0 - 1, -1, -1)]
        linked.append([(chain[i0], None)] + up + down)
    return linked


def _strands(chain: list[tuple[dict, dict | None]]) -> int:
    """How many points of a chain can run at once (1, or 2 from a start in the middle)."""
    return max(1, sum(1 for p, before in chain if before is chain[0][0]))


# -- one point, on a worker ----------------------------------------------------------------
def _read(directory: Path) -> dict | None:
    try:
        return json.loads((directory / RECORD).read_text())
    except (OSError, ValueError):
        return None


def _stored(directory: Path) -> dict | None:
    """The value a finished point hands its chain's next point: its metrics, its result and
    its saved state; ``None`` if it failed."""
    rec = _read(directory)
    if rec is None or rec["status"] != "done":
        return None
    value = dict(rec["metrics"])
    if rec.get("result"):
        value[RESULT] = load_result(directory / "result")
    if (directory / "state.pkl").exists():
        value[STATE] = pickle.loads((directory / "state.pkl").read_bytes())
    return value


def _run_point(fn, point: dict, out: str, previous, chained: bool) -> dict:
    """Run ``fn`` at ``point`` (unless its record exists), write its directory, return
    ``{"record": ..., "value": what the next point of the chain receives}``."""
    out = Path(out)
    final = out / point_key(point)
    if isinstance(previous, str):                 # a finished point on disk
        previous = _stored(Path(previous))
    rec = _read(final)
    if rec is not None:                           # done by an earlier task: never twice
        return {"record": rec, "value": _stored(final)}
    kwargs = dict(point, **({PREVIOUS: previous} if chained else {}))
    t0 = time.perf_counter()
    try:
        value = fn(**kwargs)
        metrics, result, state = _split(value, point)
        error, status = "", "done"
    except Exception as exc:                      # the point fails, the map goes on
        value, metrics, result, state = None, {}, None, None
        error, status = f"{type(exc).__name__}: {exc}", "failed"
        tb = traceback.format_exc()
    wall = time.perf_counter() - t0
    tmp = out / f".tmp-{final.name}-{uuid.uuid4().hex[:8]}"
    tmp.mkdir(parents=True)
    try:
        rec = {"key": final.name, "point": point, "metrics": metrics, "status": status,
               "error": error, "wall_s": wall, "result": None}
        if status == "failed":
            rec["traceback"] = tb
        if result is not None:
            result.save(tmp / "result")
            rec["result"] = f"{final.name}/result"
        if state is not None:
            try:
                blob = pickle.dumps(state)
            except Exception as exc:              # kept in memory along the chain only
                rec["state_not_saved"] = f"{type(exc).__name__}: {exc}"
            else:
                _atomic(tmp / "state.pkl", lambda f: f.write(blob))
        _atomic(tmp / RECORD, lambda f: f.write(json.dumps(rec, indent=1, default=_jsonable).encode()))
        try:
            os.rename(tmp, final)                 # whole or not at all
        except OSError:                           # another task wrote it first: keep that one
            shutil.rmtree(tmp, ignore_errors=True)
            rec = _read(final) or rec
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"record": rec, "value": value if status == "done" else None}


def _split(value, point: dict) -> tuple[dict, object, object]:
    if not isinstance(value, dict):
        raise TypeError(f"expected fn to return a dict of metrics, got {type(value).__name__}")
    result, state = value.get(RESULT), value.get(STATE)
    if result is not None and not hasattr(result, "save"):
        raise TypeError(f"value under {RESULT!r} is a {type(result).__name__}, not a phocp Result")
    metrics = {k: v for k, v in value.items() if k not in (RESULT, STATE)}
    clash = [k for k in metrics if k in point or k in _COLUMNS]
    if clash:
        raise ValueError(f"metrics {clash} have the names of grid axes or table columns")
    return json.loads(json.dumps(metrics, default=_metric_json)), result, state


def _metric_json(o):
    """numpy values as JSON; anything else is not a metric (nothing turned into a string)."""
    if isinstance(o, (np.ndarray, np.generic)):
        return o.tolist()
    raise TypeError(f"a metric is a number, string, bool, None or a list/dict of them, got a "
                    f"{type(o).__name__} (return a Result under {RESULT!r}, anything else under {STATE!r})")


def _record_of(output: dict) -> dict:
    return output["record"]


# -- the table -----------------------------------------------------------------------------
class SweepTable:
    """The points of a map in grid order: ``rows`` are dicts of the point's values, its
    metrics, ``status`` ("done", "failed", or "missing" for a point not run), ``error``,
    ``wall_s`` and ``result`` (the path of its saved Result, or ""). A point lost with its
    worker too often to be rescheduled is "failed" here but has no record on disk: the next
    call runs it.)"""

    def __init__(self, axes: list[str], rows: list[dict], out: Path):
        self.axes, self.rows, self.out = list(axes), rows, Path(out)

    @property
    def metrics(self) -> list[str]:
        """The names of the metrics the rows hold (every key but the axes and the bookkeeping)."""
        names = dict.fromkeys(k for r in self.rows for k in r if k not in self.axes and k not in _COLUMNS)
        return list(names)

    def column(self, name: str) -> np.ndarray:
        """One column as an array (NaN where a point failed or lacks it)."""
        if name not in self.axes and name not in self.metrics and name not in _COLUMNS:
            raise KeyError(f"{name!r}: not a column; axes {self.axes}, metrics {self.metrics}")
        vals = [r.get(name) for r in self.rows]
        if all(isinstance(v, (int, float, type(None))) and not isinstance(v, bool) for v in vals):
            return np.array([np.nan if v is None else v for v in vals], float)
        return np.array(vals, object)

    def where(self, **values) -> list[dict]:
        """The rows whose axes have these values."""
        return [r for r in self.rows if all(r.get(k) == v for k, v in values.items())]

    def to_csv(self, path=None) -> Path:
        """Write the table as CSV (default ``out/sweep.csv``, atomically); lists as JSON."""
        path = Path(path) if path is not None else self.out / "sweep.csv"
        buf = io.StringIO()
        w = csv.writer(buf)
        cols = [*self.axes, *self.metrics, *_COLUMNS]
        w.writerow(cols)
        for r in self.rows:
            w.writerow([_cell(r.get(c)) for c in cols])
        path.parent.mkdir(parents=True, exist_ok=True)
        _atomic(path, lambda f: f.write(buf.getvalue().encode()))
        return path

    def __len__(self) -> int:
        return len(self.rows)

    def __repr__(self) -> str:
        n = {s: sum(r["status"] == s for r in self.rows) for s in ("done", "failed", "missing")}
        return f"<SweepTable {len(self.rows)} points over {self.axes}: {n} in {self.out}>"


def _cell(v):
    if v is None:
        return ""
    return json.dumps(v) if isinstance(v, (list, dict)) else v


def _row(point: dict, rec: dict | None, out: Path) -> dict:
    if rec is None:
        return {**point, "status": "missing", "error": "", "wall_s": None, "result": ""}
    return {**point, **rec["metrics"], "status": rec["status"], "error": rec["error"],
            "wall_s": rec["wall_s"], "result": str(out / rec["result"]) if rec.get("result") else ""}


# -- the map -------------------------------------------------------------------------------
def sweep(fn, grid, out, scheduler: str | None = None, workers: int | None = None,
          chains: str | tuple | None = None, retry_failed: bool = False,
          progress: bool = True) -> SweepTable:
    """Run ``fn(**point)`` at every point of ``grid`` and gather the table (module docstring).

    ``scheduler``: a Dask scheduler address (``"tcp://host:8786"``) to run on an existing
    cluster; ``None`` starts a local cluster of ``workers`` processes (default: as many as
    there are cores, at most one per strand of a chain) and closes it at the end.
    ``chains``: the axis along which points run in order, warm-starting each other, or
    ``(axis, start value)`` to run from that value outward (``None``: all independent).
    A bad grid is refused before anything starts; Ctrl-C keeps every finished point."""
    axes, points, problems = _points(grid)
    if not problems:
        problems = _check(fn, axes, points, chains)
    if workers is not None and (scheduler is not None or int(workers) < 1):
        problems.append(f"workers={workers!r}: a number >= 1 of local processes, and only "
                        f"without a scheduler (an existing cluster has its own)")
    if problems:
        raise ValueError("sweep: bad grid:\n  " + "\n  ".join(problems))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob(".tmp-*"):              # left by a process killed while writing
        shutil.rmtree(stale, ignore_errors=True)
    records = {point_key(p): _read(out / point_key(p)) for p in points}
    if retry_failed:
        for k, rec in records.items():
            if rec is not None and rec["status"] == "failed":
                shutil.rmtree(out / k)
                records[k] = None
    try:
        _compute(fn, axes, points, chains, out, records, scheduler, workers, progress)
    finally:
        table = SweepTable(axes, [_row(p, records[point_key(p)], out) for p in points], out)
        table.to_csv()
    return table


def sweep_table(grid, out) -> SweepTable:
    """The table of the map ``grid`` from what is in ``out``, running nothing (points not
    run yet have status "missing")."""
    axes, points, problems = _points(grid)
    if problems:
        raise ValueError("sweep_table: bad grid:\n  " + "\n  ".join(problems))
    out = Path(out)
    return SweepTable(axes, [_row(p, _read(out / point_key(p)), out) for p in points], out)


def _compute(fn, axes, points, chains, out, records, scheduler, workers, progress) -> None:
    """Run the missing points and gather their records into ``records`` as they arrive. A
    point is submitted once the point it starts from is finished, with that point's value
    (not a dependency on its task, which would tie a chain to one worker): a free worker
    takes the ready point with the most points of its chain after it."""
    todo = [c for c in _chains(axes, points, chains) if any(records[point_key(p)] is None for p, _ in c)]
    if not todo:
        return
    Client, wait = _distributed("Client", "wait")
    after: dict[str, list[dict]] = {}             # point key -> the points that start from it
    weight: dict[str, int] = {}                   # point key -> it and the points after it
    for chain in todo:
        for p, start in chain:
            if start is not None:
                after.setdefault(point_key(start), []).append(p)
        for p, _ in reversed(chain):              # a point comes after the one it starts from
            weight[point_key(p)] = 1 + sum(weight[point_key(q)] for q in after.get(point_key(p), ()))

    n_missing = sum(records[point_key(p)] is None for c in todo for p, _ in c)
    cluster = None
    if scheduler is None:
        n = workers or max(1, min(os.cpu_count() or 1, sum(map(_strands, todo)) if chains else n_missing))
        cluster = local_cluster(n, chained=chains is not None)
    client = Client(cluster if cluster is not None else scheduler)
    bar = _Progress(len(points), sum(r is not None for r in records.values()),
                    sum(r is not None and r["status"] == "failed" for r in records.values()), progress)
    pending = {}

    def submit(p, previous):
        k = point_key(p)
        full = client.submit(_run_point, fn, p, str(out), previous, chains is not None, priority=weight[k],
                             key=f"sweep-point-{k}-{uuid.uuid4().hex[:6]}", pure=False)
        if any(records[point_key(q)] is None for q in after.get(k, ())):
            pending[full] = k, True               # its value goes on along the chain
        else:                                     # only its record comes back here
            pending[client.submit(_record_of, full, key=f"sweep-record-{k}-{uuid.uuid4().hex[:6]}")] = k, False

    try:
        ready = [(p, start) for chain in todo for p, start in chain if records[point_key(p)] is None
                 and (start is None or records[point_key(start)] is not None)]
        for p, start in sorted(ready, key=lambda link: -weight[point_key(link[0])]):   # a free worker takes the first
            submit(p, None if start is None else str(out / point_key(start)))
        while pending:
            try:
                done, _ = wait(list(pending), timeout=0.5, return_when="FIRST_COMPLETED")
            except TimeoutError:                  # nothing new: refresh the bar
                done = ()
            for f in done:
                (k, full), value = pending.pop(f), None
                if f.status == "finished":
                    output = f.result()
                    records[k], value = (output["record"], output["value"]) if full else (output, None)
                    bar.arrived(records[k]["status"] == "failed")
                else:                             # lost (a worker killed too often, a cancel)
                    why = f.exception() if f.status == "error" else f.status
                    records[k] = {"key": k, "metrics": {}, "status": "failed", "wall_s": None,
                                  "error": f"lost, not recorded (runs again next time): {why!r}"}
                    bar.arrived(True)
                for q in after.get(k, ()):
                    if records[point_key(q)] is None:
                        submit(q, value)
            bar.show(running=min(sum(client.nthreads().values()), len(pending)) if pending else 0)
    except KeyboardInterrupt:
        bar.note("interrupted: the finished points are kept; run the same map again to go on")
        raise
    finally:
        client.cancel(list(pending))
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()


def _distributed(*names):
    """Names from ``dask.distributed``, or an error that says how to install it."""
    try:
        import dask.distributed as dd
    except ImportError:
        raise ImportError("phocp.sweep runs its maps on Dask: pip install 'phocp[dask]' "
                          "(in a checkout: pip install -e '.[dask]')") from None
    return tuple(getattr(dd, n) for n in names)


def local_cluster(workers: int, chained: bool = False):
    """A Dask cluster of ``workers`` single-threaded processes on this machine (no
    dashboard; its HTTP endpoint on a free port). Dask holds each worker's BLAS and OpenMP
    to one thread, so two workers on two cores do not oversubscribe them. ``chained``: the
    scheduler hands a worker its next point only when it is free (a worker saturation of
    1), so the first free worker takes the next ready point of any chain; otherwise Dask's
    default queues a next point on each busy worker, which saves a round trip per point
    (about 2 ms)."""
    LocalCluster, = _distributed("LocalCluster")
    import dask
    with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}) if chained else contextlib.nullcontext():
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"})


class _Progress:
    """Points done, failed, running, elapsed and remaining: tqdm's bar (terminal or
    notebook, through ``tqdm.auto``) when it is installed, else a line on stderr every few
    seconds."""

    def __init__(self, total: int, done: int, failed: int, enabled: bool):
        self.total, self.done, self.failed, self.enabled = total, done, failed, enabled
        self.start_done, self.t0, self.last, self.running = done, time.perf_counter(), 0.0, 0
        self.bar = None
        if enabled:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                pass
            else:
                self.bar = tqdm(total=total, initial=done, desc="sweep", unit="point")

    def arrived(self, failed: bool) -> None:
        self.done += 1
        self.failed += failed
        if self.bar is not None:
            self.bar.update(1)

    def show(self, running: int) -> None:
        self.running = running
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed, running=running, refresh=False)
            self.bar.refresh()
            return
        now = time.perf_counter()
        if now - self.last >= 5.0:
            self.last = now
            print(self._line(now), file=sys.stderr, flush=True)

    def _line(self, now: float) -> str:
        elapsed, new = now - self.t0, self.done - self.start_done
        left = f"~{elapsed / new * (self.total - self.done):.0f} s remaining" if new else "remaining unknown"
        return (f"sweep: {self.done}/{self.total} done, {self.failed} failed, {self.running} running, "
                f"{elapsed:.0f} s elapsed, {left}")

    def note(self, text: str) -> None:
        if self.enabled:
            print(f"sweep: {text}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.enabled and self.done > self.start_done:
            print(self._line(time.perf_counter()), file=sys.stderr, flush=True)
