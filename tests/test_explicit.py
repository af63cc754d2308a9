"""The explicit form: the articulated-body recursion solves the same residuals as a dense
solve of the composite inertia, and its size grows linearly with the number of bodies."""
import casadi as ca
import numpy as np
import pytest

import phocp as ph
import test_pinocchio as tp
from momentum_balance import assert_momentum_balance
from phocp import inertia, profiles
from test_multidof import universal
from test_physics import lopsided


def flexible_wing(sections: int) -> ph.Model:
    """A body with a wing of ``sections`` plates per side on passive spring-damper joints,
    the first flapped by a prescribed rate."""
    m = ph.Model(f"flexible_{sections}", gravity=0.0)
    m.parent("body", inertia=inertia.cylinder(0.5, 0.05, 0.3, "x"))
    for side, s in (("L", 1), ("R", -1)):
        parent, length = "body", 0.4 / sections
        for k in range(sections):
            name = f"w{side}{k}"
            drive = ph.Velocity(profiles.sine(3.0, 2.0)) if k == 0 else ph.SpringDamper(0.5 / sections, 0.001)
            m.child(name, parent=parent, joint=ph.Revolute(axis=(-s, 0, 0), point=(0, s * (0.05 if k == 0 else length / 2), 0)),
                    inertia=inertia.plate(0.02 / sections, length, 0.1, "y"),
                    pose=ph.pose((0, s * ((0.05 + length / 2) if k == 0 else length), 0)), drive=drive)
            parent = name
    return m


MODELS = [lambda: tp.phocp_model(tp.random_tree(3, "passive")), lambda: tp.phocp_model(tp.random_tree(4)),
          lambda: lopsided(9.81, free=("rx", "rz", "x")), lambda: lopsided(9.81, free=()),
          lambda: universal(ph.SpringDamper(0.02, 0.01)), lambda: flexible_wing(5)]


@pytest.mark.parametrize("build", MODELS)
def test_recursion_equals_dense_solve(build):
    s = ph.assemble(build())
    d = s.dae
    M = ca.jacobian(d["alg"], d["z"])
    b = ca.substitute(d["alg"], d["z"], ca.DM.zeros(d["z"].shape))
    f = ca.Function("f", [d["t"], d["x"], d["u"]], [ca.solve(M, -b), s.z_explicit])
    rng = np.random.default_rng(7)
    for _ in range(3):
        x = s.x0 + 0.3 * rng.normal(size=s.x0.shape)
        dense, rec = (np.array(v).reshape(-1) for v in f(rng.uniform(0, 2), x, np.zeros(len(s.u_names))))
        assert np.allclose(rec, dense, rtol=1e-11, atol=1e-11 * max(1.0, np.abs(dense).max()))


def test_recursion_is_linear_in_the_number_of_bodies():
    """The explicit accelerations' expression graph doubles (not more) when the bodies do."""
    sizes = [ph.assemble(flexible_wing(n)).z_explicit for n in (8, 16, 32)]
    nodes = [ca.Function("z", [ca.vertcat(*ca.symvar(e))], [e]).n_instructions() for e in sizes]
    assert nodes[2] / nodes[1] < 2.2 and nodes[1] / nodes[0] < 2.2


def test_flexible_wing_runs_with_cvodes_and_agrees_with_idas():
    m = flexible_wing(4)
    a = ph.simulate(m, 1.0, 0.01, rtol=1e-10, atol=1e-13)
    b = ph.simulate(m, 1.0, 0.01, rtol=1e-9, atol=1e-12, method="idas")  # (IDAS: see closing note)
    assert a.meta["method"] == "cvodes"
    assert np.allclose(a.pose("wL3"), b.pose("wL3"), atol=1e-6)
    assert np.max(np.abs(a.energy_balance())) < 1e-8 * np.max(a.kinetic())
    assert_momentum_balance(a, m, 1e-8)


def test_result_counts_the_integrators_steps_over_every_segment():
    """meta["steps"]: the steps of the whole run, summed over its segments (a run cut in four
    takes about as many as one in a piece), more at a tighter tolerance."""
    m = flexible_wing(2)
    whole = ph.simulate(m, 1.0, 0.01, rtol=1e-8, compile=False)
    cut = ph.simulate(m, 1.0, 0.01, rtol=1e-8, segment=0.25, compile=False)
    tight = ph.simulate(m, 1.0, 0.01, rtol=1e-11, compile=False)
    assert 0 < whole.meta["steps"] < tight.meta["steps"]
    assert 0.9 < cut.meta["steps"] / whole.meta["steps"] < 1.5
    # meta["counters"] sums the integrator's other counters the same way: Adams's fixed-point
    # corrector evaluates the right-hand side at least once a step and sets up no Newton system
    for r in (whole, cut, tight):
        c = r.meta["counters"]
        assert c["nsteps"] == r.meta["steps"]
        assert c["nfevals"] >= c["nsteps"] and c["nlinsetups"] == 0
    assert 0.9 < cut.meta["counters"]["nfevals"] / whole.meta["counters"]["nfevals"] < 1.5
    bdf = ph.simulate(m, 1.0, 0.01, rtol=1e-8, compile=False, method="cvodes-bdf").meta["counters"]
    assert 0 < bdf["nlinsetups"] < bdf["nsteps"] <= bdf["nniters"]
