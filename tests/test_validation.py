"""Bad models and arguments are refused before integration, naming the body or joint."""
import numpy as np
import pytest

import phocp as ph
from phocp import inertia, profiles


def small(**child):
    m = ph.Model("m", gravity=0.0)
    m.parent("body", inertia=inertia.sphere(1.0, 0.1))
    kw = dict(joint=ph.Revolute(axis=(1, 0, 0)), inertia=inertia.rod(0.1, 1.0, "y"),
              pose=ph.pose((0, 0.5, 0)), drive=ph.Velocity(profiles.sine(1.0, 1.0)))
    kw.update(child)
    m.child("wing", parent=kw.pop("parent", "body"), **kw)
    return m


def refused(m, *words):
    with pytest.raises(ph.ModelError) as e:
        ph.assemble(m)
    text = str(e.value)
    for w in words:
        assert w in text, text
    return e.value


@pytest.mark.parametrize("child, words", [
    (dict(joint=ph.Revolute(axis=(0, 0, 0))), ("'wing'", "zero")),
    (dict(pose=np.diag([1.0, 1, -1, 1])), ("'wing'", "not a rotation")),
    (dict(pose=np.vstack([np.eye(4)[:3], [0, 0, 1, 1]])), ("'wing'", "last row")),
    (dict(inertia=np.diag([1, 2, 3, 1, 1, 1.0]) + np.triu(np.ones((6, 6)), 1)), ("'wing'", "symmetric")),
    (dict(inertia=np.diag([0.1, 0.1, 0.1, 0, 0, 0.0])), ("'wing'", "mass")),
    (dict(inertia=np.diag([-1, 1, 1, 1, 1, 1.0])), ("'wing'", "semi-definite")),
    (dict(inertia=np.diag([0, 0, 1, 1, 1, 1.0])), ("'wing'", "triangle")),
    (dict(parent="nobody"), ("'wing'", "unknown parent 'nobody'")),
    (dict(drive=ph.Velocity(lambda t: np.nan + 0 * t)), ("'wing'", "nan")),
    (dict(drive=ph.Velocity(lambda t: t * ph.profiles.ca.SX.sym("y"))), ("'wing'", "time alone")),
    (dict(joint=ph.Fixed()), ("'wing'", "Fixed joint takes no drive")),
    (dict(drive=ph.Effort(lambda t: t)), ("'wing'", "fn(t, q, qdot)", "positional")),
    (dict(drive=ph.Effort(lambda t, q, qd: ph.profiles.ca.vertcat(q, qd))), ("'wing'", "1 value(s)")),
    (dict(drive=ph.Effort(lambda t, q, qd: q * ph.profiles.ca.SX.sym("k"))), ("'wing'", "t, q and qdot", "'k'")),
    (dict(drive=ph.Effort(lambda t, q, qd: 1 / qd)), ("'wing'", "inf", "qdot = 0")),
])
def test_bad_child(child, words):
    refused(small(**child), *words)


def test_duplicate_name_and_unknown_dof_all_reported_at_once():
    m = small()
    m.child("wing", parent="body", joint=ph.Fixed(), inertia=inertia.point(0.1))
    m.testbed(free=("z", "pitch"))
    err = refused(m, "'wing'", "used 2 times", "'pitch'")
    assert len(err.problems) == 2


def test_massless_free_dof_is_refused():
    m = small(inertia=inertia.point(0.1), joint=ph.Revolute(axis=(0, 1, 0)), drive=None,
              pose=ph.pose((0, 0.5, 0)))  # a point on its own rotation axis: no inertia
    m.testbed(free=())
    with pytest.raises(ph.ModelError, match="singular"):
        ph.simulate(m, 0.1)


@pytest.mark.parametrize("kw, word", [
    (dict(t_final=0.0), "t_final"), (dict(t_final=1.0, dt=-1.0), "dt"),
    (dict(t_final=1.0, rtol=0.0), "rtol"), (dict(t_final=1.0, atol=float("nan")), "atol"),
    (dict(t_final=1.0, method="rk4"), "method"),
])
def test_bad_simulate_arguments(kw, word):
    with pytest.raises(ValueError, match=word):
        ph.simulate(small(), **kw)


def test_axes_are_normalised():
    """A non-unit axis means the same joint as its unit direction (documented)."""
    a = ph.simulate(small(joint=ph.Revolute(axis=(3, 0, 0))), 0.5, 0.05)
    b = ph.simulate(small(joint=ph.Revolute(axis=(1, 0, 0))), 0.5, 0.05)
    assert np.allclose(a.pose("wing"), b.pose("wing"), atol=1e-12)
