"""The sparse form (System.sparse, simulate's "idas-sparse"): the same dynamics as the dense
form, with every moving link's twist, twist rate and joint wrench (and pose, under gravity,
wrenches or air) as algebraic unknowns, each defined by one residual of the two passes."""
import casadi as ca
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import phocp as ph
import test_pinocchio as tp
from momentum_balance import assert_momentum_balance
from phocp import aero, inertia, profiles
from test_air_strips import _flapper
from test_drives import _two_motors
from test_explicit import MODELS, flexible_wing
from test_physics import lopsided


def _pushed():
    """flexible_wing(3) pushed by a world-frame wrench that depends on the pose and twist."""
    m = flexible_wing(3)
    m.wrench("wL2", lambda t, H, T: ca.vertcat(0.01 * T[0:3], 0.02 * ca.sin(3 * t), 0.01 * H[2, 3], 0.0),
             frame="world")
    return m


SPARSE_MODELS = MODELS + [_two_motors, _flapper, _pushed]


def _functions(s: ph.System):
    d, e = s.sparse(), s.dae
    f = ca.Function("f", [d["t"], d["x"], d["z"], d["u"]], [d["ode"], d["alg"], ca.jacobian(d["alg"], d["z"])])
    g = ca.Function("g", [e["t"], e["x"], e["z"], e["u"]], [e["ode"]])
    return d, f, g


@pytest.mark.parametrize("build", SPARSE_MODELS)
def test_sparse_residuals_vanish_where_the_dense_form_is_solved(build):
    """At random states, the dense form's solution mapped by ``z_of`` zeroes every sparse
    residual and gives the same state rates, and the unknowns' Jacobian is regular there
    (index one: the solution is the only one). A residual or unknown that does not match
    the dense recursion, a missing residual or a mislabelled one would fail."""
    s = ph.assemble(build())
    d, f, g = _functions(s)
    assert len(d["z_names"]) == len(set(d["z_names"])) > len(s.z_names)
    rng = np.random.default_rng(11)
    for _ in range(3):
        t = rng.uniform(0, 2)
        x = s.x0 + 0.3 * rng.normal(size=s.x0.shape)
        u = rng.normal(size=len(s.u_names))
        z = s.consistent_z(t, x, u)
        zs = np.array(d["z_of"](t, x, z, u)).reshape(-1)
        ode, alg, J = (np.array(ca.densify(v)) for v in f(t, x, zs, u))
        scale = max(1.0, np.abs(zs).max())
        assert np.abs(alg).max() < 1e-12 * scale
        ode_dense = np.array(g(t, x, z, u)).reshape(-1)
        assert np.allclose(ode.reshape(-1), ode_dense, rtol=1e-11, atol=1e-11 * max(1.0, np.abs(ode_dense).max()))
        assert np.linalg.matrix_rank(J) == len(zs)


def _newton_matrix(s: ph.System, h: float = 1e-3):
    """IDAS's Newton matrix at the start, ``[x; z]`` in the DAE's order, as scipy CSC."""
    d = s.sparse()
    y, r = ca.vertcat(d["x"], d["z"]), ca.vertcat(d["ode"], d["alg"])
    J = ca.Function("J", [d["t"], d["x"], d["z"], d["u"]], [ca.jacobian(r, y)])
    z0 = np.array(d["z_of"](0.0, s.x0, s.consistent_z(0.0, s.x0), [])).reshape(-1)
    Jv = J(0.0, s.x0, z0, [])
    A = Jv.sparse() - sp.diags(np.r_[np.ones(s.x0.size), np.zeros(z0.size)] / h)
    return A.tocsc()


def test_the_newton_matrix_and_its_lu_in_the_given_order_grow_linearly():
    """Doubling the sections doubles (no more) the Newton matrix's nonzeros and what LU in
    the DAE's own order (CSparse's in IDAS; SuperLU with the natural order and a preference
    for the diagonal here) fills in: the order eliminates children before parents. In the
    order the unknowns are made (parents first, a link's acceleration before its wrench) the
    fill grew 2.6 and 2.9 times per doubling (N = 8, 16, 32; measured)."""
    nnz, fill = [], []
    for n in (8, 16):
        A = _newton_matrix(ph.assemble(flexible_wing(n)))
        lu = sla.splu(A, permc_spec="NATURAL", diag_pivot_thresh=1e-8)
        nnz.append(A.nnz)
        fill.append(lu.L.nnz + lu.U.nnz)
    assert nnz[1] / nnz[0] < 2.1 and fill[1] / fill[0] < 2.1


@pytest.mark.parametrize("build, body, rates", [
    (lambda: flexible_wing(4), "wL3", 0.0),                              # free flight, springs
    (lambda: lopsided(9.81, free=("rx", "rz", "x")), "tip", 0.0),       # test bed, gravity
    (lambda: tp.phocp_model(tp.random_tree(3, "passive")), "b5", 0.5),  # free joints, started
    (_flapper, "wing_L", 0.0),                                           # in air, gravity
])
def test_idas_sparse_follows_the_dense_form_and_closes_the_balances(build, body, rates):
    """The same trajectory as CVODES on the explicit form, and the energy and momentum
    balances close, to the tolerances CVODES's own tests hold at rtol 1e-10 (measured: poses
    6e-11 to 4e-9 apart, 1e-8 of the 4 m the flapper flies; twists 1e-10 to 5e-8 of their
    peak; energy balance 1e-11 to 2e-9 of the peak kinetic energy). ``rates``: every passive
    joint's start rate."""
    m = build()
    s = ph.assemble(m)
    x0 = np.where([n.startswith("qdot:") for n in s.x_names], rates, s.x0)
    a, b = (ph.simulate(s, 1.0, 0.01, rtol=1e-10, atol=1e-13, method=method, x0=x0)
            for method in ("cvodes", "idas-sparse"))
    assert b.meta["method"] == "idas-sparse" and b.meta["status"] == "complete"
    assert np.abs(a.pose(body) - b.pose(body)).max() < 1e-7 * max(1.0, np.abs(a.pose(body)).max())
    assert np.abs(a.twist(body) - b.twist(body)).max() < 1e-6 * max(1.0, np.abs(a.twist(body)).max())
    assert np.max(np.abs(b.energy_balance())) < 1e-8 * np.max(b.kinetic())
    assert_momentum_balance(b, m, 1e-8)


def test_auto_takes_the_sparse_form_for_a_long_stiff_chain():
    """flexible_wing(12) is stiff (a mode beyond STIFF_RATE) with 28 unknowns, more than
    SPARSE_UNKNOWNS: "auto" takes idas-sparse (over 2 s at rtol 1e-8 measured 0.13 s against
    BDF's 0.31 s on the explicit form, energy balances 8e-8 and 1.3e-7); a stiff chain of 3
    sections (10 unknowns) keeps BDF, a soft one of 12 (springs about 400 times weaker) Adams."""
    picks = {}
    for n, spring in ((12, None), (3, ph.SpringDamper(1.0, 0.01)), (12, ph.SpringDamper(1e-4, 1e-6))):
        m = flexible_wing(n)
        for b in m.bodies:
            if spring is not None and isinstance(b.drive, ph.SpringDamper):
                b.drive = spring
        picks[n, spring is None or spring.k > 0.1] = ph.simulate(m, 0.02, 0.01, rtol=1e-8).meta["method"]
    assert picks == {(12, True): "idas-sparse", (3, True): "cvodes-bdf", (12, False): "cvodes"}
