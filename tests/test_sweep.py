"""ph.sweep on a real local Dask cluster: parallel equals serial, a killed worker, a
failing point, interrupt and resume, chains and their warm starts, bad grids."""
import _thread
import json
import os
import re
import shutil
import signal
import sys
import threading
import time

import numpy as np
import pytest

pytest.importorskip("dask.distributed")
import cloudpickle  # noqa: E402

import phocp as ph  # noqa: E402
from phocp.outputs.sweep import local_cluster, point_key  # noqa: E402

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import tests/
GRID = {"theta0": [0.1, 0.5, 1.0], "body": ["rod", "point"]}
POINTS = [{"theta0": t, "body": b} for t in GRID["theta0"] for b in GRID["body"]]


def period(theta0, body, log=None, kill_at=None, fail_at=None, pause=0.0):
    """The pendulum's period over one swing against the exact elliptic integral; ``log``
    records every call, ``kill_at`` kills the worker's process at that angle (once, rod),
    ``fail_at`` raises there."""
    from phocp.problems import pendulum
    if log is not None:
        with open(log, "a") as f:
            f.write(json.dumps({"theta0": theta0, "body": body}) + "\n")
        if kill_at == theta0 and body == "rod" and not os.path.exists(f"{log}.killed"):
            open(f"{log}.killed", "w").close()
            os.kill(os.getpid(), signal.SIGKILL)
    if fail_at == theta0:
        raise FloatingPointError(f"no swing at theta0 = {theta0}")
    time.sleep(pause)
    m, res = pendulum.measure(body, theta0, periods=1.0)
    return {"period_sim": m["period_sim"], "period_exact": m["period_exact"],
            "rel_error": m["rel_error"], "result": res}


def logged(log):
    with open(log) as f:
        return [(c["theta0"], c["body"]) for c in map(json.loads, f)]


@pytest.fixture(scope="module")
def cluster():
    with local_cluster(2) as c:
        yield c


@pytest.fixture(scope="module")
def serial():
    """Every point of GRID run in this process, one after the other."""
    return {(p["theta0"], p["body"]): period(**p) for p in POINTS}


def assert_equal_serial(table, serial, skip=()):
    for row in table.rows:
        if (row["theta0"], row["body"]) in skip:
            continue
        want = serial[row["theta0"], row["body"]]
        assert row["status"] == "done" and row["error"] == "", row
        for k in ("period_sim", "period_exact", "rel_error"):
            assert abs(row[k] - want[k]) <= 1e-12 * abs(want[k]), (row, k)


def test_two_workers_equal_serial(cluster, serial, tmp_path):
    table = ph.sweep(period, GRID, out=tmp_path, scheduler=cluster.scheduler_address, progress=False)
    assert [(r["theta0"], r["body"]) for r in table.rows] == list(serial)   # grid order
    assert_equal_serial(table, serial)
    assert np.all(table.column("rel_error") < 1e-6)          # the physics: the elliptic period
    for row in table.rows:                                   # the saved motion is the serial one
        want = serial[row["theta0"], row["body"]]["result"]
        np.testing.assert_allclose(ph.load_result(row["result"]).q("wing"), want.q("wing"),
                                   rtol=0, atol=1e-12)
    lines = (tmp_path / "sweep.csv").read_text().splitlines()
    assert lines[0].split(",")[:3] == ["theta0", "body", "period_sim"] and len(lines) == 1 + len(POINTS)


def test_killed_worker_loses_nothing(cluster, serial, tmp_path):
    log = tmp_path / "calls.log"
    out = tmp_path / "map"
    table = ph.sweep(lambda theta0, body: period(theta0, body, log=str(log), kill_at=0.5, pause=0.2),
                     GRID, out=out, scheduler=cluster.scheduler_address, progress=False)
    assert (tmp_path / "calls.log.killed").exists()          # the worker did die mid-point
    assert_equal_serial(table, serial)                       # ... and every point completed
    calls = logged(log)
    assert sorted(calls) == sorted([(0.5, "rod")] + list(serial))  # only the killed one twice
    assert sorted(p.name for p in out.iterdir()) == sorted([*map(point_key, POINTS), "sweep.csv"])
    for p in POINTS:                                         # whole directories, nothing half-written
        assert sorted(f.name for f in (out / point_key(p)).iterdir()) == ["record.json", "result.json",
                                                                          "result.npz"]


def test_failing_point_recorded_map_goes_on(cluster, serial, tmp_path):
    log = tmp_path / "calls.log"
    fn = lambda theta0, body: period(theta0, body, log=str(log), fail_at=1.0)  # noqa: E731
    table = ph.sweep(fn, GRID, out=tmp_path / "map", scheduler=cluster.scheduler_address, progress=False)
    failed = [r for r in table.rows if r["status"] == "failed"]
    assert [(r["theta0"], r["body"]) for r in failed] == [(1.0, "rod"), (1.0, "point")]
    assert all(r["error"] == "FloatingPointError: no swing at theta0 = 1.0" for r in failed)
    assert all(r["result"] == "" and "period_sim" not in r for r in failed)
    assert_equal_serial(table, serial, skip={(1.0, "rod"), (1.0, "point")})
    n = len(logged(log))
    again = ph.sweep(fn, GRID, out=tmp_path / "map", scheduler=cluster.scheduler_address, progress=False)
    assert len(logged(log)) == n and again.rows == table.rows   # recorded: not run again
    ph.sweep(period, GRID, out=tmp_path / "map", scheduler=cluster.scheduler_address, progress=False,
             retry_failed=True)
    assert_equal_serial(ph.sweep(period, GRID, out=tmp_path / "map", progress=False), serial)


def test_interrupt_and_resume(cluster, serial, tmp_path):
    log, out = tmp_path / "calls.log", tmp_path / "map"
    # the first angle's two points finish at once, the others take 1.5 s: Ctrl-C lands mid-map
    fn = lambda theta0, body: period(theta0, body, log=str(log), pause=0.0 if theta0 == 0.1 else 1.5)  # noqa: E731

    def press_ctrl_c():                                      # once two points are on disk
        while len([p for p in out.glob("p*") if (p / "record.json").exists()]) < 2:
            time.sleep(0.02)
        _thread.interrupt_main()

    watcher = threading.Thread(target=press_ctrl_c, daemon=True)
    # Python's own Ctrl-C handler (a suite started in the background inherits SIGINT ignored,
    # and interrupt_main then does nothing)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        watcher.start()
        with pytest.raises(KeyboardInterrupt):               # its own local cluster of 2
            ph.sweep(fn, GRID, out=out, workers=2, progress=False)
        watcher.join()
    finally:
        signal.signal(signal.SIGINT, previous)
    kept = {(p["theta0"], p["body"]) for p in POINTS if (out / point_key(p) / "record.json").exists()}
    assert 2 <= len(kept) < len(POINTS)
    n = len(logged(log))
    table = ph.sweep(fn, GRID, out=out, scheduler=cluster.scheduler_address, progress=False)
    assert sorted(logged(log)[n:]) == sorted(set(serial) - kept)   # only the missing points ran
    assert not list(out.glob(".tmp-*"))
    assert_equal_serial(table, serial)


def accumulate(step, rate, previous=None, log=None):
    """A chain's running sum: each point adds ``rate * step`` to its predecessor's state."""
    if log is not None:
        with open(log, "a") as f:
            f.write(json.dumps({"theta0": step, "body": rate}) + "\n")
    total = (previous["state"] if previous else 0.0) + rate * step
    return {"total": total, "from_previous": previous is not None, "state": total}


def test_chains_in_order_and_resumed_from_saved_state(cluster, tmp_path):
    log, grid = tmp_path / "calls.log", {"step": [1, 2, 3, 4], "rate": [1.0, 10.0]}
    fn = lambda step, rate, previous=None: accumulate(step, rate, previous, str(log))  # noqa: E731
    table = ph.sweep(fn, grid, out=tmp_path / "map", chains="step",
                     scheduler=cluster.scheduler_address, progress=False)
    for rate in grid["rate"]:
        assert [r["total"] for r in table.where(rate=rate)] == [rate * s for s in (1, 3, 6, 10)]
        assert [r["from_previous"] for r in table.where(rate=rate)] == [False, True, True, True]
    gone = point_key({"step": 3, "rate": 10.0})
    shutil.rmtree(tmp_path / "map" / gone)                   # one point of a chain missing
    n = len(logged(log))
    again = ph.sweep(fn, grid, out=tmp_path / "map", chains="step",
                     scheduler=cluster.scheduler_address, progress=False)
    assert logged(log)[n:] == [(3, 10.0)]                    # it alone, from its saved predecessor
    assert again.rows == [dict(r, wall_s=a["wall_s"]) for r, a in zip(table.rows, again.rows)]
    # independent points (the default) get no previous: a chained fn then needs a default
    free = ph.sweep(accumulate, grid, out=tmp_path / "free", scheduler=cluster.scheduler_address,
                    progress=False)
    assert [r["total"] for r in free.rows] == [s * r for s in grid["step"] for r in grid["rate"]]



def test_chains_outward_from_a_start(cluster, tmp_path):
    """chains=(axis, start): the start first, then each side from its neighbour nearer the
    start; a missing point reruns from its saved neighbour; a start off the axis is refused."""
    log, grid = tmp_path / "calls.log", {"step": [1, 2, 3, 4], "rate": [1.0, 10.0]}
    fn = lambda step, rate, previous=None: accumulate(step, rate, previous, str(log))  # noqa: E731
    table = ph.sweep(fn, grid, out=tmp_path / "map", chains=("step", 3),
                     scheduler=cluster.scheduler_address, progress=False)
    for rate in grid["rate"]:
        assert [r["total"] for r in table.where(rate=rate)] == [rate * s for s in (6, 5, 3, 7)]
        assert [r["from_previous"] for r in table.where(rate=rate)] == [True, True, False, True]
    shutil.rmtree(tmp_path / "map" / point_key({"step": 2, "rate": 10.0}))
    n = len(logged(log))
    again = ph.sweep(fn, grid, out=tmp_path / "map", chains=("step", 3),
                     scheduler=cluster.scheduler_address, progress=False)
    assert logged(log)[n:] == [(2, 10.0)]
    assert again.rows == [dict(r, wall_s=a["wall_s"]) for r, a in zip(table.rows, again.rows)]
    with pytest.raises(ValueError, match=r"the start 5 is not a value of 'step'"):
        ph.sweep(fn, grid, out=tmp_path / "bad", chains=("step", 5), progress=False)


def test_longest_chain_starts_first(tmp_path):
    """The chain with the most points to run starts first, wherever it is on the grid (a
    map of more chains than workers then ends soonest)."""
    log = tmp_path / "calls.log"
    grid = [{"step": 1, "rate": 1.0}] + [{"step": s, "rate": 10.0} for s in (1, 2, 3)]
    fn = lambda step, rate, previous=None: accumulate(step, rate, previous, str(log))  # noqa: E731
    table = ph.sweep(fn, grid, out=tmp_path / "map", chains="step", workers=1, progress=False)
    assert [r["total"] for r in table.rows] == [1.0, 10.0, 30.0, 60.0]
    assert logged(log)[0] == (1, 10.0)


def test_local_workers_keep_one_blas_thread(cluster):
    """The local workers' BLAS and OpenMP run on one thread each (two workers, two cores)."""
    from dask.distributed import Client
    with Client(cluster) as client:
        env = client.run(lambda: {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")})
    assert len(env) == 2
    assert all(e == {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"} for e in env.values()), env


@pytest.mark.parametrize("grid, chains, names", [
    ({"theta0": [0.1], "bodyy": ["rod"]}, None, ["'bodyy': not a parameter", "'body': a parameter"]),
    ({"theta0": [], "body": ["rod"]}, None, ["'theta0': the axis is empty"]),
    ({"theta0": [0.1, float("nan")], "body": ["rod"]}, None, ["'theta0': non-finite value nan"]),
    ({"theta0": [0.1, np.inf], "body": ["rod"]}, None, ["'theta0': non-finite value inf"]),
    ([{"theta0": 0.1, "body": "rod"}, {"theta0": 0.2}], None, ["'body': missing from 1 of the 2"]),
    ({"theta0": [0.1], "body": ["rod"]}, "speed", ["chains='speed': not an axis",
                                                   "must take a 'previous' argument"]),
])
def test_bad_grid_refused_before_anything_starts(grid, chains, names, tmp_path):
    with pytest.raises(ValueError) as err:
        ph.sweep(period, grid, out=tmp_path / "map", chains=chains, progress=False)
    for name in names:
        assert name in str(err.value)
    assert not (tmp_path / "map").exists()


def test_map_plots_the_table(cluster, serial, tmp_path):
    from phocp.outputs import viz
    table = ph.sweep(period, GRID, out=tmp_path, scheduler=cluster.scheduler_address, progress=False)
    fig = viz.sweep_map(table, "period_sim")                 # a line per body over theta0
    for line in fig.axes[0].lines:
        body = line.get_label().split(" = ")[1]
        np.testing.assert_array_equal(line.get_xdata(), GRID["theta0"])
        np.testing.assert_array_equal(line.get_ydata(), [serial[t, body]["period_sim"] for t in GRID["theta0"]])
    image = viz.sweep_map(table, "rel_error", x="theta0", y="body")
    Z = image.axes[0].collections[0].get_array().reshape(2, 3)  # bodies sorted: point, rod
    np.testing.assert_array_equal(Z[1], [serial[t, "rod"]["rel_error"] for t in GRID["theta0"]])
    with pytest.raises(ValueError, match="'speed' is not an axis"):
        viz.sweep_map(table, "period_sim", x="speed")


def test_progress_line_without_tqdm(cluster, tmp_path, capsys, monkeypatch):
    """Without tqdm the progress is a line on stderr: done, failed, running, elapsed, remaining."""
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)     # as if tqdm were not installed
    ph.sweep(lambda theta0, body: period(theta0, body, fail_at=1.0), GRID, out=tmp_path,
             scheduler=cluster.scheduler_address)
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert re.fullmatch(r"sweep: 6/6 done, 2 failed, 0 running, \d+ s elapsed, ~0 s remaining", last), last


def test_metrics_are_numbers_not_objects(cluster, tmp_path):
    table = ph.sweep(lambda theta0: {"model": ph.Model("m")}, {"theta0": [0.1]}, out=tmp_path,
                     scheduler=cluster.scheduler_address, progress=False)
    assert table.rows[0]["status"] == "failed" and "a metric is a number" in table.rows[0]["error"]


def test_point_that_keeps_killing_its_worker_is_failed_not_recorded(cluster, serial, tmp_path):
    """A point whose worker dies every time (here: more often than the scheduler allows) is
    failed in the table, left off the disk, and runs on the next call."""
    import dask

    def deadly(theta0, body):
        if (theta0, body) == (0.5, "rod"):
            os.kill(os.getpid(), signal.SIGKILL)
        return period(theta0, body)
    others = [p for p in POINTS if (p["theta0"], p["body"]) != (0.5, "rod")]
    ph.sweep(period, others, out=tmp_path, scheduler=cluster.scheduler_address, progress=False)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # lost at its first death
        table = ph.sweep(deadly, GRID, out=tmp_path, workers=1, progress=False)
    lost = table.where(theta0=0.5, body="rod")[0]
    assert lost["status"] == "failed" and "KilledWorker" in lost["error"]
    assert not (tmp_path / point_key({"theta0": 0.5, "body": "rod"})).exists()
    assert_equal_serial(table, serial, skip={(0.5, "rod")})
    again = ph.sweep(period, GRID, out=tmp_path, scheduler=cluster.scheduler_address, progress=False)
    assert_equal_serial(again, serial)


def test_phocp_run_resumes_a_stopped_map(cluster, tmp_path, monkeypatch):
    """``phocp run NAME`` stopped in its map keeps the finished points in NAME.failed/map;
    the next run carries them over and computes only the rest."""
    import types
    from pathlib import Path

    from phocp.outputs import cli
    log, grid = tmp_path / "calls.log", {"theta0": [0.1, 0.5, 1.0], "body": ["rod"]}

    def main(argv, stop):
        out = Path(argv[argv.index("--out") + 1])
        ph.sweep(lambda theta0, body: period(theta0, body, log=str(log)),
                 dict(grid, theta0=grid["theta0"][:1]) if stop else grid, out=out / "map",
                 scheduler=cluster.scheduler_address, progress=False)
        if stop:
            raise KeyboardInterrupt
        (out / "summary.json").write_text("{}")

    monkeypatch.setattr(cli, "problems", lambda: {"mapping": "a map"})
    for stop in (True, False):
        monkeypatch.setitem(sys.modules, "phocp.problems.mapping",
                            types.SimpleNamespace(main=lambda argv: main(argv, stop)))
        if stop:
            with pytest.raises(KeyboardInterrupt):
                cli.main(["run", "mapping", "--out", str(tmp_path / "mapping")])
        else:
            assert cli.main(["run", "mapping", "--out", str(tmp_path / "mapping")]) == 0
    assert sorted(logged(log)) == [(0.1, "rod"), (0.5, "rod"), (1.0, "rod")]   # each point once (two run at once)
    assert len(list((tmp_path / "mapping" / "map").glob("p*"))) == 3
    assert not (tmp_path / "mapping.failed" / "map").exists()
