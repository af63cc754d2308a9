"""The README's speed table is only worth its errors: each phocp setting committed in
results/benchmarks/summary.json (the base_flapping models and the flexible wings) and in
results/benchmarks/large_flapping/summary.json (the hard variant), re-run with today's
code, still reaches the error target it was chosen for.

The benchmark's error is the worse of the energy balance over the peak kinetic energy and
the momentum drift over the exchanged momentum (benchmarks/runners.py, ``Run.errors``),
with the committed scales (large_flapping: its fixed momentum scales, models.py). The
re-run is uncompiled (the "default" setting too, as compile="auto" would decide on a
fresh machine): the same CasADi functions evaluated by its virtual machine rather than as
generated C, so no compiler is needed; the same integrator on the same equations, whose
round-off differs from the C's by ulps, and whose error therefore agrees with the
committed one to far better than the factor of 2 allowed.

The rigid rows are re-run over the table's whole horizon. The flexible-wing rows, whose
chains of N links are slower to evaluate uncompiled, over 16/N s (16 s for one link,
0.5 s for 32: about the same work for each, 1 to 3 s): the error is a running maximum, so
over a shorter horizon it can only be smaller than the committed one; the check is that it
is not larger (by the factor of 2 for round-off) and within the target, which a setting
whose error grew with a change of the code would break early on. The two largest chains
(32 and 64 links: minutes uncompiled) are re-run over the whole 20 s under the ``slow``
marker (``pytest -m slow``), where the error must also be no less than half the committed.
The air benchmark's settings (results/benchmarks/air_speed.json) are re-run likewise.
"""
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
import models  # noqa: E402  (benchmarks/, not a package)
import runners  # noqa: E402

BENCH = ROOT / "results" / "benchmarks"
SUMMARIES = {f: json.loads((BENCH / f).read_text()) for f in ("summary.json", "large_flapping/summary.json")}
CASES = [(f, r["model"], r["error_target"]) for f, S in SUMMARIES.items() for r in S["rows"]
         if r["tool"] == "phocp" and r["reached"]]
SLOW_LINKS = 32   # chains of this many links or more: the whole horizon, under the slow marker


def _links(model):
    return int(model.split("_")[1]) if model.startswith("flex_") else 0


def test_every_phocp_row_is_checked():
    """Every model of each table at every target, and phocp reached each target."""
    for f, S in SUMMARIES.items():
        assert sorted((m, t) for g, m, t in CASES if g == f) == \
            sorted((m, t) for m in S["models"] for t in S["targets"]), f
    assert {"base_flapping", "base_flapping_roll"} <= set(SUMMARIES["summary.json"]["models"])
    assert len([m for m in SUMMARIES["summary.json"]["models"] if m.startswith("flex_")]) >= 6
    assert "large_flapping" in SUMMARIES["large_flapping/summary.json"]["models"]


def _spec(model):
    if model.startswith("flex_"):
        return models.flexible(_links(model))
    return next(s for s in models.catalogue(ns=()) if s.name == model)


@pytest.fixture(scope="module")
def sims():
    """One assembled (uncompiled) model per name, shared by its targets."""
    cache = {}

    def get(model):
        if model not in cache:
            cache[model] = runners.PhocpSim(_spec(model))
            cache[model].compiles = lambda method: False
        return cache[model]
    return get


@pytest.mark.parametrize("summary, model, target", [pytest.param(*c, marks=pytest.mark.slow)
                                                     if _links(c[1]) >= SLOW_LINKS else c for c in CASES])
def test_committed_setting_still_reaches_its_error(summary, model, target, sims):
    S = SUMMARIES[summary]
    row = next(r for r in S["rows"] if (r["tool"], r["model"], r["error_target"]) == ("phocp", model, target))
    sim, setting = sims(model), row["setting"]
    if setting["method"] != "default":   # what PhocpSim.run passes; "default" passes rtol only
        assert setting["atol"] == pytest.approx(setting["rtol"] * 1e-4, rel=1e-12)
    short = 0 < _links(model) < SLOW_LINKS
    t_final = 16.0 / _links(model) if short else S["t_final"]
    dt = S["dt"][model] if isinstance(S["dt"], dict) else S["dt"]
    r = sim.finish(sim.run(setting["rtol"], setting["method"], t_final, dt))
    assert r.ok, r.message
    assert r.setting["atol"] == pytest.approx(setting["atol"], rel=1e-12)
    scales = S["models"][model]["scales"]
    err = r.errors(scales["peak_kinetic_J"], scales["exchanged_momentum"], sim.spec.scales)["error"]
    assert err <= target, f"{model} at {setting}: error {err:.3g} over the target {target:g}"
    low = 0.0 if short else row["error_reached"] / 2  # over a shorter horizon: not more
    assert low <= err <= 2 * row["error_reached"], (err, row["error_reached"])


AIR = json.loads((BENCH / "air_speed.json").read_text())
AIR_CASES = sorted({(r["model"], r["target"]) for r in AIR["rows"]})


@pytest.fixture(scope="module")
def air_systems():
    """benchmarks/air_speed.py's models (vacuum, still air, head wind), assembled once."""
    import air_speed  # noqa: E402  (benchmarks/)
    import phocp as ph
    winds = {"vacuum": None, **{f"air, wind {w:g} m/s": w for w in air_speed.WINDS}}
    return air_speed, {name: ph.assemble(air_speed.model(w)) for name, w in winds.items()}


def test_every_air_row_is_checked(air_systems):
    """Each model of the air benchmark at each of its targets, in both columns."""
    air_speed, systems = air_systems
    assert AIR_CASES == sorted((m, t) for m in systems for t in air_speed.TARGETS)
    assert all(sorted(r["run"] for r in AIR["rows"] if (r["model"], r["target"]) == c) == sorted(air_speed.COLUMNS)
               for c in AIR_CASES)


@pytest.mark.parametrize("model, target", AIR_CASES)
def test_committed_air_setting_still_reaches_its_error(model, target, air_systems):
    """The air benchmark's settings (each column's fastest, README's "Cost" line) re-run
    uncompiled over the whole 20 s: within the target, and the committed error to the factor
    of 2 allowed for round-off (measured: equal to 4 digits)."""
    import phocp as ph
    air_speed, systems = air_systems
    for row in (r for r in AIR["rows"] if (r["model"], r["target"]) == (model, target)):
        res = ph.simulate(systems[model], AIR["t_final"], dt=0.01, rtol=row["rtol"], atol=row["atol"],
                          progress=False, compile=False)
        err = air_speed.error(res)
        assert err <= target, f"{model} at rtol {row['rtol']:g}: error {err:.3g} over {target:g}"
        assert row["error"] / 2 <= err <= 2 * row["error"], (err, row["error"])
