"""The periodic LQR (phocp.stability.lqr) against the time-invariant Riccati equation and on
a phocp model whose orbit is unstable.

- An LTI system treated as periodic (N copies of A, B) has the DARE's solution at every
  step (scipy.linalg.solve_discrete_are).
- A periodic system's solution is the diagonal of the DARE's on the cyclic lifted system
  (block (k+1 mod N, k) = A_k, B_k; Bittanti, Colaneri & De Nicolao 1991).
- The Mathieu oscillator in its first unstable band, driven by an effort Input: the steps'
  A_k multiply to the Floquet monodromy (phocp.stability.floquet), and the periodic LQR's
  closed loop has every multiplier inside the unit circle.
Bad weights and controls are refused by name."""
import numpy as np
import pytest
from scipy.linalg import block_diag, solve_discrete_are

import casadi as ca
import phocp as ph
from phocp import inertia, stability
from phocp.stability.lqr import closed_loop, linearise, periodic_lqr, periodic_riccati


def test_an_lti_system_as_periodic_is_the_dare():
    rng = np.random.default_rng(0)
    A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 2))
    Q, R = np.diag([1.0, 2.0, 0.5]), np.diag([0.3, 1.0])
    P, K = periodic_riccati([A] * 4, [B] * 4, Q, R)
    X = solve_discrete_are(A, B, Q, R)
    for Pk in P:
        assert np.allclose(Pk, X, rtol=1e-9, atol=1e-9 * np.abs(X).max())


def test_a_periodic_system_is_the_lifted_dare():
    rng = np.random.default_rng(1)
    N, n, m = 3, 2, 1
    A = [rng.normal(size=(n, n)) for _ in range(N)]
    B = [rng.normal(size=(n, m)) for _ in range(N)]
    Q, R = np.eye(n), 0.5 * np.eye(m)
    P, K = periodic_riccati(A, B, Q, R)
    Ac, Bc = np.zeros((N * n, N * n)), np.zeros((N * n, N * m))
    for k in range(N):
        j = (k + 1) % N
        Ac[j * n:(j + 1) * n, k * n:(k + 1) * n] = A[k]
        Bc[j * n:(j + 1) * n, k * m:(k + 1) * m] = B[k]
    X = solve_discrete_are(Ac, Bc, block_diag(*[Q] * N), block_diag(*[R] * N))
    for k in range(N):
        assert np.allclose(P[k], X[k * n:(k + 1) * n, k * n:(k + 1) * n], rtol=1e-8, atol=1e-8)
    M = np.eye(n)
    for k in range(N):
        M = (A[k] - B[k] @ K[k]) @ M
    assert np.abs(np.linalg.eigvals(M)).max() < 1


def driven_mathieu(a=1.0, q=0.6):
    """y'' + (a - 2 q cos 2t) y = u, unstable in the band about a = 1 for q = 0.6."""
    m = ph.Model("mathieu", gravity=0.0)
    m.parent("frame", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    m.child("mass", "frame", ph.Prismatic((0, 0, 1)), inertia.sphere(1.0, 0.01),
            drive=ph.Input("effort", passive=None))
    m.wrench("mass", lambda t, H, T: ca.vertcat(0, 0, 0, 0, 0, -(a - 2 * q * ca.cos(2 * t)) * H[2, 3]), frame="world")
    return m


ZERO = {"mass": lambda t: 0 * t}


def test_the_lqr_holds_an_unstable_mathieu_oscillator():
    m = driven_mathieu()
    fl = stability.floquet(m, np.pi, inputs=ZERO)
    assert not fl.stable
    lin = linearise(m, np.pi, 24, ["mass"], inputs=ZERO)
    assert lin.states == fl.states and lin.controls == ["u:mass"]
    assert np.allclose(lin.monodromy, fl.monodromy, rtol=1e-7, atol=1e-8)
    lqr = periodic_lqr(m, np.pi, 24, ["mass"], np.eye(2), 0.1, inputs=ZERO)
    assert lqr.spectral_radius < 1 < np.abs(fl.multipliers).max()


def test_bad_weights_and_controls_are_refused():
    A, B = [np.eye(2)], [np.ones((2, 1))]
    with pytest.raises(ValueError, match="Q must be a finite 2x2"):
        periodic_riccati(A, B, np.eye(3), 1.0)
    with pytest.raises(ValueError, match="R must be positive definite"):
        periodic_riccati(A, B, np.eye(2), 0.0)
    with pytest.raises(ValueError, match="Q must be symmetric"):
        periodic_riccati(A, B, [[1.0, 1.0], [0.0, 1.0]], 1.0)
    with pytest.raises(ValueError, match=r"controls \['wing'\] are no inputs of the model"):
        linearise(driven_mathieu(), np.pi, 4, ["wing"], inputs=ZERO)


def test_the_lqr_recovers_from_a_kick_that_the_open_loop_does_not():
    """The unstable Mathieu oscillator kicked by 0.01 off its orbit (y = 0): open loop its
    deviation grows by the unstable multiplier each period; under the sampled periodic LQR
    (24 steps a period) it dies out, the feedback's per-period decay the closed loop's
    spectral radius."""
    m = driven_mathieu()
    lqr = periodic_lqr(m, np.pi, 24, ["mass"], np.eye(2), 0.1, inputs=ZERO)
    kick = np.zeros(len(ph.assemble(m).x_names))
    kick[0] = 0.01
    free = closed_loop(m, lqr, 4, kick=kick, inputs=ZERO, feedback=False)
    held = closed_loop(m, lqr, 4, kick=kick, inputs=ZERO)
    mu = np.abs(stability.floquet(m, np.pi, inputs=ZERO).multipliers).max()
    per_period = held["deviation"][24::24] / held["deviation"][:-24:24]
    assert free["deviation"][-1] > 0.01 * mu ** 3 > 0.01
    assert held["deviation"][-1] < 0.1 * 0.01
    assert np.all(per_period < 1)
