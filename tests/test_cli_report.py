"""What ``phocp run`` tells its user: where it wrote, a short summary, and the options every
problem takes."""
import pytest

from phocp.outputs import cli, report


def test_run_says_where_it_wrote_and_its_headline(tmp_path, capsys):
    out = tmp_path / "flap"
    assert cli.main(["run", "base_flapping", "--quick", "--no-show", "--no-animation", "--no-view", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"phocp run base_flapping: wrote {out}/ (balance.png, momentum.png, result.json, result.npz, " \
           f"result_zero_gravity.json, result_zero_gravity.npz, summary.json)" in text
    assert "\n  energy balance " in text                              # the headline, in words
    assert len(text.splitlines()) < 15


def test_run_help_lists_the_options_every_problem_takes(capsys):
    with pytest.raises(SystemExit):
        cli.main(["run", "--help"])
    text = capsys.readouterr().out
    for option in ("--quick", "--out", "--no-show", "--no-animation", "--from", "--to", "--per-beat",
                   "--frames", "--size", "--no-follow"):
        assert option in text, option


def test_animation_options_reach_the_problem_and_phocp_animate_alike():
    args = report.common_options(__import__("argparse").ArgumentParser()).parse_args(
        ["--from", "1.5", "--to", "2", "--per-beat", "12", "--size", "800", "--no-follow"])
    assert report.animation_options(args) == {"start": 1.5, "stop": 2.0, "per_beat": 12, "frames": None,
                                              "max_frames": 72, "fps": 15, "size": 800, "follow": False}


def test_short_metrics_are_printed_readably(capsys):
    report.finish({"error": 1.23456789e-9, "ok": True, "range": [0.1, 0.25], "cases": [{"a": 1}]})
    lines = capsys.readouterr().out.splitlines()
    assert lines == ["  error  1.235e-09", "  ok     True", "  range  [0.1, 0.25]", "  ... 1 more in summary.json"]
