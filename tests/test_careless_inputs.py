"""The careless-input table (docs/careless_inputs.rst) is what docs/careless_inputs.py makes
of today's phocp, and every row is clear (refused, naming what is wrong) or right."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("careless_inputs", ROOT / "docs" / "careless_inputs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_careless_input_is_refused_by_name_or_answered_right(tmp_path):
    mod = _script()
    rows = mod.table(tmp_path)
    bad = [(code, v, said) for code, v, said in rows if v not in ("clear", "right")]
    assert not bad, "\n".join(f"{v}: {code} -> {said}" for code, v, said in bad)
    committed = (ROOT / "docs" / "careless_inputs.rst").read_text()
    assert mod.page(rows).replace(str(tmp_path), "TMP") == committed, "run python docs/careless_inputs.py"


def test_a_silent_answer_is_a_wrong_row(tmp_path):
    """The verdicts are not vacuous: a refusal whose message misses a word is weak, an
    accepted input whose answer fails its check is wrong, a raw IndexError is a crash."""
    mod = _script()
    assert mod.verdict(("error", ValueError("bounds in [1, 0]")), ("refused", ["mean"]))[0] == "weak"
    assert mod.verdict(("value", 0.0), ("right", lambda v: v == 0.4))[0] == "wrong"
    assert mod.verdict(("value", 0.0), ("refused", ["x"]))[0] == "wrong"
    assert mod.verdict(("error", IndexError("index 3")), ("refused", ["index"]))[0] == "crash"
