"""The README's speed table is only worth its errors: each phocp setting committed in
results/benchmarks/summary.json for the base_flapping models (and in
results/benchmarks/large_flapping/summary.json for the hard variant), re-run with today's
code, still reaches the error target it was chosen for.

The benchmark's error is the worse of the energy balance over the peak kinetic energy and
the momentum drift over the exchanged momentum (benchmarks/runners.py, ``Run.errors``),
with the committed scales (large_flapping: its fixed momentum scales, models.py). The
re-run is uncompiled (the "default" setting: as compile="auto" decides; the same CasADi
functions evaluated by
its virtual machine rather than as generated C, so no compiler is needed): the same
integrator on the same equations, whose round-off differs from the C's by ulps, and whose
error therefore agrees with the committed one to far better than the factor of 2 allowed.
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
SUMMARIES = {f: json.loads((BENCH / f).read_text()) for f in ("summary.json", "large_flapping/summary.json")
             if (BENCH / f).exists()}
RIGID = ("base_flapping", "base_flapping_roll", "large_flapping")
CASES = [(f, r["model"], r["error_target"]) for f, S in SUMMARIES.items() for r in S["rows"]
         if r["tool"] == "phocp" and r["model"] in RIGID and r["reached"]]


def test_every_rigid_row_is_checked():
    S = SUMMARIES["summary.json"]
    assert sorted((m, t) for f, m, t in CASES if f == "summary.json" and m != "large_flapping") == \
        sorted((m, t) for m in ("base_flapping", "base_flapping_roll") for t in S["targets"])


@pytest.mark.parametrize("summary, model, target", CASES)
def test_committed_setting_still_reaches_its_error(summary, model, target):
    S = SUMMARIES[summary]
    row = next(r for r in S["rows"] if (r["tool"], r["model"], r["error_target"]) == ("phocp", model, target))
    spec = next(s for s in models.catalogue(ns=()) if s.name == model)
    sim = runners.PhocpSim(spec)
    sim.compiles = lambda method: False
    setting = row["setting"]
    if setting["method"] != "default":   # what PhocpSim.run passes; "default" passes rtol only
        assert setting["atol"] == pytest.approx(setting["rtol"] * 1e-4, rel=1e-12)
    dt = S["dt"][model] if isinstance(S["dt"], dict) else S["dt"]
    r = sim.finish(sim.run(setting["rtol"], setting["method"], S["t_final"], dt))
    assert r.setting["atol"] == pytest.approx(setting["atol"], rel=1e-12)
    scales = S["models"][model]["scales"]
    err = r.errors(scales["peak_kinetic_J"], scales["exchanged_momentum"], spec.scales)["error"]
    assert err <= target, f"{model} at {setting}: error {err:.3g} over the target {target:g}"
    assert row["error_reached"] / 2 <= err <= 2 * row["error_reached"], (err, row["error_reached"])
