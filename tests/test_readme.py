"""The README as a new user reads it: the Quickstart is two commands, the second the one CI
runs, and the first example with the twist snippet runs as written and says true things."""
import re
import textwrap
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _blocks(lang: str) -> list[str]:
    """Every fenced block of ``lang``, indented ones (inside a list) dedented."""
    return [textwrap.dedent(b) for b in re.findall(rf"^( *)```{lang}\n(.*?)^\1```", README, re.S | re.M)
            for b in [b[1]]]


def _commands(block: str) -> list[str]:
    return [line.split("#")[0].strip() for line in block.splitlines() if line.split("#")[0].strip()]


def test_the_quickstart_is_two_commands_and_ci_runs_the_second():
    quick = re.search(r"## Quickstart\n(.*?)\n## ", README, re.S).group(1)
    blocks = re.findall(r"```bash\n(.*?)```", quick, re.S)   # the whole section: one block, two commands
    assert len(blocks) == 1
    install_run, install_test = _commands(blocks[0])          # exactly two
    assert install_run.startswith("pip install -e . && phocp run ")
    assert install_test.startswith('pip install -e ".[test]" && ')
    test_command = install_test.split("&&", 1)[1].strip()
    ci = (ROOT / ".ci" / "run").read_text()
    assert test_command in _commands(ci), f".ci/run does not run the README's test command {test_command!r}"


def test_the_first_example_and_the_twist_snippet_run_and_are_right(tmp_path, monkeypatch):
    """The README's model, then its snippet turning a body twist into world velocities: the
    origin's velocity is the time derivative of the recorded position, and the angular
    velocity that of the recorded rotation (R_dot = [omega]x R), to the central difference's
    O(dt^2) error on samples 1 ms apart."""
    monkeypatch.chdir(tmp_path)
    model_block = next(b for b in _blocks("python") if "ph.Model(" in b)
    twist_block = next(b for b in _blocks("python") if "omega_world" in b)
    scope: dict = {"np": np}
    exec(model_block.replace("t_final=20.0, dt=0.01", "t_final=1.0, dt=0.001"), scope)
    exec(twist_block, scope)
    res, H = scope["res"], scope["H"]
    dt = res.t[1] - res.t[0]
    v_fd = np.gradient(H[:, :3, 3], dt, axis=0)[1:-1]
    assert np.abs(scope["v_origin"][1:-1] - v_fd).max() < 1e-3 * max(np.abs(v_fd).max(), 1e-3)
    R = H[:, :3, :3]
    W = np.einsum("nij,nkj->nik", np.gradient(R, dt, axis=0), R)[1:-1]    # R_dot R^T = [omega]x
    w_fd = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
    assert np.abs(scope["omega_world"][1:-1] - w_fd).max() < 1e-3 * max(np.abs(w_fd).max(), 1e-3)
    assert np.abs(w_fd).max() > 0.1 and np.abs(v_fd).max() > 0.01  # the wing moves and turns


def test_the_flight_numbers_the_readme_quotes_are_the_committed_ones():
    """The README's sentence on the thesis's robots as fliers quotes robird_flight's and the
    robot bat's numbers as the committed summaries give them (rounded as written)."""
    import json
    robird = json.loads((ROOT / "results" / "robird_flight" / "summary.json").read_text())["metrics"]["flight"]
    bat = json.loads((ROOT / "results" / "bat_turn_air" / "summary.json").read_text())["metrics"]["flight"]
    text = " ".join(README.split())
    assert f"tip Strouhal {robird['tip_strouhal']:.2f} with {100 * robird['stalled_fraction']:.0f} % of its" in text
    assert f"draws {robird['electrical_power_W']:.0f} W" in text
    assert f"wing loading is {bat['wing_loading_N_m2']:.0f} N/m^2" in text
