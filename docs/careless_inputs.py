"""The careless-input table: inputs a new user with only the README might give, what phocp
does with each, and the message it gives. Run ``python docs/careless_inputs.py`` to write
``docs/careless_inputs.rst``; ``tests/test_careless_inputs.py`` checks that the page is
current and that every row is *clear* (refused, the message naming what is wrong) or
*right* (accepted, and the answer checked).

A row is ``(input, expected)``: ``input`` is the code as a user would type it, run in a
namespace holding ``ph``, ``np``, ``aero``, ``inertia``, ``ocp``, ``profiles`` and the small
models below; ``expected`` is ``("refused", [words the message must hold])`` or
``("right", check)``, ``check`` a function of the value the code returns.
"""
from __future__ import annotations

import sys
import textwrap
import warnings
from pathlib import Path

import casadi as ca
import numpy as np

import phocp as ph
from phocp import aero, inertia, ocp, profiles, stability

HERE = Path(__file__).resolve().parent
PAGE = HERE / "careless_inputs.rst"


def arm(drive=None, free=("rz",)) -> ph.Model:
    """A rod on a turntable: the smallest model with a joint."""
    m = ph.Model("arm", gravity=0.0)
    m.parent("base", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=free)
    m.child("arm", "base", ph.Revolute((0, 0, 1)), inertia.shift(inertia.rod(0.1, 0.2, "x"), (0.1, 0, 0)),
            drive=drive)
    return m


def wing(air=True, surfaces=1, coefficients=None) -> ph.Model:
    """A flapping plate on a fixed base, with ``surfaces`` copies of one surface."""
    m = arm(ph.Velocity(profiles.sine(0.4, 2.0, quantity="angle")), free=())
    if air:
        m.air(aero.Air())
    plate = aero.Surface(span=0.2, chord=0.05, span_axis="x", normal_axis="y", root=(0.0, 0, 0))
    for _ in range(surfaces):
        m.aero("arm", plate, coefficients or aero.Dickinson())
    return m


def lift_at(coefficients, deg: float) -> float:
    """The lift coefficient the port gives a plate held at ``deg`` (the air from ahead, below)."""
    a, plate = np.radians(deg), aero.Surface(span=1.0, chord=1.0, strips=1)
    air = aero.Air(density=2.0, wind=(-np.cos(a), 0.0, np.sin(a)), eps=0.0)
    W = np.array(ca.evalf(aero.strip_wrench(air, aero.Part("b", plate, coefficients), 0.0, ca.DM.eye(3),
                                            ca.DM.zeros(6))["wrench"])).ravel()
    return float(W[3:] @ (np.sin(a), 0.0, np.cos(a)))


def problem() -> ocp.Problem:
    return ocp.Problem(arm(), ["arm"], 1.0).minimize(ocp.EffortSquared())


def urdf(text: str, tmp: Path) -> Path:
    path = tmp / "robot.urdf"
    path.write_text(textwrap.dedent(text))
    return path


LINK = '<link name="{0}"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'

CASES = [
    # the model
    ("ph.pose(rpy=(0, 0))", ("refused", ["pose: rpy must be 3 finite numbers", "(0, 0)"])),
    ("ph.assemble(arm(free='rz'))", ("refused", ["testbed: free must be a list of DOF names", "the string 'rz'"])),
    ("inertia.plate(1.0, 0.5, -0.2)", ("refused", ["inertia.plate: chord", "-0.2"])),
    ("inertia.rod(-1.0, 0.5)", ("refused", ["inertia.rod: m must be a finite mass > 0"])),
    ("ph.Model('m').parent('a', inertia.sphere(1, 0.1)).child('c', 'a', ph.Revolute((0, 0, 0)), "
     "inertia.sphere(1, 0.1)).validate()", ("refused", ["joint of 'c'", "axis (0, 0, 0) is zero"])),
    ("ph.Model('m').parent('a', inertia.sphere(1, 0.1)).parent('b', inertia.sphere(1, 0.1)).validate()",
     ("refused", ["parent 'b'", "already has a parent ('a')"])),
    ("ph.Model('m').parent('a', inertia.sphere(1, 0.1)).child('c', 'nobody', ph.Revolute((1, 0, 0)), "
     "inertia.sphere(1, 0.1)).validate()", ("refused", ["body 'c'", "'nobody'"])),
    ("ph.assemble(arm(ph.Effort(profiles.sine(0.1, 1.0))))",
     ("refused", ["drive of 'arm'", "Effort takes effort profiles"])),
    ("ph.assemble(arm(ph.Velocity(lambda t: 'fast')))", ("refused", ["drive of 'arm'", "got str 'fast'"])),
    ("ph.assemble(arm(ph.Effort(lambda t, q, qd: None)))", ("refused", ["drive of 'arm'", "got NoneType"])),
    ("ph.simulate(arm(ph.Velocity(profiles.cosine(0.4, 2.0, quantity='angle'))), 0.1).q('arm')[0]",
     ("right", lambda q0: abs(q0 - 0.4) < 1e-12)),   # an angle profile is the joint angle from t = 0
    # the air
    ("ph.assemble(wing(surfaces=2))", ("refused", ["body 'arm' carries the same surface twice"])),
    ("ph.assemble(wing(air=False))", ("refused", ["surfaces on ['arm'] but no air", "m.air(None)"])),
    ("ph.simulate(wing(air=False).air(None), 0.1).meta['status']", ("right", lambda s: s == "complete")),
    ("ph.assemble(wing().air(aero.Air(density=-1.0)))", ("refused", ["air: density must be a finite number >= 0"])),
    ("ph.assemble(arm().aero('nobody', aero.Surface(0.2, 0.05), aero.Wang()).air(aero.Air()))",
     ("refused", ["aero: unknown body 'nobody'"])),
    ("lift_at(aero.Coefficients(cl=lambda a: 0.5 + 0 * a, cd=lambda a: 0 * a), 5.0)",
     ("right", lambda cl: abs(cl - 0.5) < 1e-12)),   # a user's curve reads the full angle
    ("lift_at(aero.Coefficients(cl=lambda a: 2 * np.pi * (a + 0.05), cd=lambda a: 0 * a), 5.0)",
     ("right", lambda cl: abs(cl - 2 * np.pi * (np.radians(5.0) + 0.05)) < 1e-12)),
    ("ph.assemble(wing(coefficients=aero.Table(np.arange(-20.0, 21.0, 5.0), np.ones(9), np.ones(9))))",
     ("refused", ["'arm'", "alpha_deg must run from -180 to 180"])),
    ("ph.assemble(wing(coefficients=aero.Table(np.arange(-180.0, 181.0, 10.0), np.arange(37.0), np.ones(37))))",
     ("refused", ["'arm'", "must close the circle"])),
    # simulation
    ("ph.simulate(arm(), -1.0)", ("refused", ["t_final"])),
    ("ph.simulate(arm(), 1.0, dt=0.0)", ("refused", ["dt"])),
    ("ph.simulate(arm(), 1.0, rtol=-1e-8)", ("refused", ["rtol"])),
    ("ph.simulate(arm(), 1.0, method='rk4')", ("refused", ["method", "'rk4'"])),
    # optimal control
    ("problem().mean(lambda s: s.q('arm'), 1.0, 0.5, label='arm angle').transcribe()", ("refused", ["mean 'arm angle'", "1.0", "0.5"])),
    ("problem().bounds('arm', q=(1.0, -1.0)).transcribe()", ("refused", ["bounds 'arm' q", "1.0", "-1.0"])),
    ("problem().bounds('arm', qdot=(float('nan'), 1.0)).transcribe()", ("refused", ["bounds 'arm' qdot", "NaN"])),
    ("problem().final(yaw=float('nan')).transcribe()", ("refused", ["final yaw", "finite"])),
    ("ocp.Problem(arm(), ['arm'], 1.0).minimize('effort').transcribe()", ("refused", ["unknown term 'effort'"])),
    ("ocp.Problem(arm(), ['nobody'], 1.0).minimize(ocp.EffortSquared()).transcribe()", ("refused", ["'nobody'"])),
    ("ocp.Problem(arm(), ['arm'], -1.0).minimize(ocp.EffortSquared()).transcribe()", ("refused", ["horizon"])),
    # stability
    ("stability.floquet(wing(), 0.3)", ("refused", ["not periodic with period 0.3 s"])),
    ("stability.floquet(arm(), 0.5, x0=[0.3, 0.0])", ("refused", ["floquet: x0 has 2 entries"])),
    ("stability.floquet(wing(), 0.5)", ("refused", ["arm has no free states"])),
    # URDF
    ("ph.from_urdf(urdf('<robot name=\"r\"><link name=\"a\"></robot>', tmp))", ("refused", ["robot.urdf", "line 1"])),
    ("ph.from_urdf(urdf('<robot name=\"r\">' + LINK.format('a') + '<joint name=\"j\" type=\"revolute\">"
     "<parent link=\"a\"/><child link=\"b\"/><axis xyz=\"1 0 0\"/></joint></robot>', tmp))",
     ("refused", ["robot.urdf", "joint 'j'", "'b'"])),
    ("ph.from_urdf(urdf('<robot name=\"r\">' + LINK.format('a') + '<link name=\"b\"/><joint name=\"j\" "
     "type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"1 0 0\"/></joint></robot>', tmp))",
     ("refused", ["robot.urdf", "'b'", "'j'"])),
    ("ph.from_urdf(urdf('<robot name=\"r\">' + LINK.format('a'), tmp))", ("refused", ["robot.urdf", "line 1"])),
]


def run(code: str, tmp: Path):
    """``("value", v)``, ``("error", exception)`` or ``("warning", message)`` of one input."""
    scope = dict(ph=ph, np=np, aero=aero, inertia=inertia, ocp=ocp, profiles=profiles, arm=arm, wing=wing,
                 lift_at=lift_at, stability=stability,
                 problem=problem, urdf=urdf, LINK=LINK, tmp=tmp)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return "value", eval(code, scope)
        except Exception as e:   # every outcome is a row of the table, a crash included
            return "error", e


def verdict(outcome, expected) -> tuple[str, str]:
    """(verdict, what happened) of one row: clear, right, weak, wrong or crash."""
    kind, got = outcome
    want, arg = expected
    if kind == "value":
        said = f"returns {got!r}"[:120]
        return ("right" if want == "right" and arg(got) else "wrong"), said
    message = " ".join(str(got).split())
    said = f"{type(got).__name__}: {message}"
    if want == "right":
        return "crash", said
    if not isinstance(got, (ValueError, KeyError, TypeError)) or isinstance(got, (IndexError,)):
        return "crash", said
    return ("clear" if all(w in str(got) for w in arg) else "weak"), said


def table(tmp: Path) -> list[tuple[str, str, str]]:
    return [(code, *verdict(run(code, tmp), expected)) for code, expected in CASES]


def page(rows) -> str:
    counts = {v: sum(r[1] == v for r in rows) for v in ("clear", "right", "weak", "wrong", "crash")}
    lines = ["Careless inputs", "===============", "",
             "What phocp does with inputs a new user might give (written by ``python docs/careless_inputs.py``;",
             "``tests/test_careless_inputs.py`` checks the page is current). *clear*: refused, the message",
             "naming what is wrong; *right*: accepted and checked. "
             + ", ".join(f"{n} {v}" for v, n in counts.items()) + f" of {len(rows)}.", "",
             ".. list-table::", "   :header-rows: 1", "   :widths: 40 8 52", "",
             "   * - input", "     - verdict", "     - what happens"]
    for code, v, said in rows:
        lines += [f"   * - ``{code}``", f"     - {v}", f"     - {said.replace('*', chr(92) + '*')}"]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        rows = table(Path(d))
    text = page(rows).replace(d, "TMP")
    PAGE.write_text(text)
    print(f"wrote {PAGE} ({len(rows)} inputs)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
