"""Linear MPC along a periodic orbit (phocp.stability.linear_mpc) against the periodic LQR
it extends, on tests/test_stability_control.py's oscillators.

- Unconstrained, with the periodic Riccati solution as the cost of the window's end, the
  window's first move is the LQR's ``-K_k xi`` for any window (dynamic programming: the
  cost-to-go of the infinite horizon at the window's end is ``xi' P xi``), on the Mathieu
  oscillator at every phase of its period, and a run through simulate is the LQR's run.
- A window of one sample with a bound: the QP in one move is a scalar quadratic whose
  unconstrained minimiser is ``-K_k xi``, so its solution is that clipped to the bound.
- Bounded, from a deviation where the LQR's force is beyond the bound, the loop's held
  force stays inside it at every output and brings the inverted oscillator back.
- Bad input refused by name.
"""
import numpy as np
import pytest

import phocp as ph
from phocp import stability

from test_stability_control import RTOL, ZERO, mathieu, slider


def _lqr_mathieu(steps=24):
    return stability.periodic_lqr(mathieu(), np.pi, steps, ["mass"], np.diag([1.0, 0.5]), 30.0, inputs=ZERO)


def test_unconstrained_mpc_moves_as_the_lqr():
    lqr = _lqr_mathieu()
    lin, h = lqr.linearisation, np.pi / 24
    rng = np.random.default_rng(1)
    for horizon in (1, 5, 24, 37):
        law = stability.linear_mpc(lqr, horizon).controller.law
        for k in (0, 7, 23, 30):   # 30: the second period's phase 6
            xi = rng.normal(size=2) * 0.1
            u = law(k * h, np.r_[xi, 0.0])
            assert np.allclose(u, -lqr.K[k % 24] @ xi, rtol=1e-9, atol=1e-12 * np.abs(lqr.K[0]).max()), (horizon, k)
    mpc = stability.linear_mpc(lqr, 10)
    x0 = lin.orbit[0] + np.array([0.01, 0.0, 0.0])
    runs = [ph.simulate(mathieu(), 2 * np.pi, dt=h, x0=x0, inputs=ZERO, rtol=RTOL, atol=RTOL * 1e-2, method="cvodes",
                        segment=h, controller=c) for c in (stability.controller(lqr), mpc.controller)]
    assert np.abs(runs[0]["x"][:, :2] - runs[1]["x"][:, :2]).max() < 300 * RTOL * 0.01
    assert np.abs(runs[0]["control/u:mass"]).max() > 0
    assert all(mpc.qp_success) and len(mpc.qp_success) == 48


def test_a_one_sample_window_clips_the_lqr_move():
    lqr = _lqr_mathieu()
    h, lo, hi = np.pi / 24, -0.02, 0.05
    law = stability.linear_mpc(lqr, 1, lower=lo, upper=hi).controller.law
    rng = np.random.default_rng(2)
    clipped = 0
    for k in range(24):
        xi = rng.normal(size=2) * 0.2
        free = float((-lqr.K[k] @ xi)[0])
        clipped += not lo <= free <= hi
        assert law(k * h, np.r_[xi, 0.0])[0] == pytest.approx(np.clip(free, lo, hi), rel=1e-9, abs=1e-12)
    assert 5 < clipped < 20   # both kinds of moves were tried


def test_a_bounded_loop_holds_its_bound_and_recovers():
    """The inverted oscillator y'' = y + u from y = 0.5 (the LQR's first force -1.78), the force
    held to |u| <= 0.8: recoverable, since the unstable mode's amplitude y' + y = 0.5 grows as
    e^t only while |u| < y' + y."""
    Q, R, N = np.diag([4.0, 1.0]), 0.5, 10
    lqr = stability.periodic_lqr(slider(), 1.0, N, ["mass"], Q, R, inputs=ZERO)
    x0 = np.array([0.5, 0.0, 0.0])
    assert abs((lqr.K[0] @ x0[:2])[0]) > 1.7
    mpc = stability.linear_mpc(lqr, 2 * N, lower=-0.8, upper=0.8)
    res = ph.simulate(slider(), 8.0, dt=0.1 / 4, x0=x0, inputs=ZERO, rtol=RTOL, atol=RTOL * 1e-2, method="cvodes",
                      segment=0.1, controller=mpc.controller)
    u = res["control/u:mass"]
    assert np.abs(u).max() <= 0.8 + 1e-9 and np.abs(u).max() > 0.8 - 1e-9   # on the bound, never past it
    assert np.abs(res["x"][-1, :2]).max() < 1e-3 * 0.5 and all(mpc.qp_success)


def test_bad_mpc_input_is_refused():
    lqr = stability.periodic_lqr(slider(), 1.0, 4, ["mass"], np.eye(2), 1.0, inputs=ZERO)
    with pytest.raises(ValueError, match="horizon must be a positive whole number of samples"):
        stability.linear_mpc(lqr, 0)
    with pytest.raises(ValueError, match="lower <= upper"):
        stability.linear_mpc(lqr, 2, lower=1.0, upper=-1.0)
    with pytest.raises(ValueError, match=r"must be \(4, 1\) bounds"):
        stability.linear_mpc(lqr, 2, lower=np.zeros(3))
    with pytest.raises(ValueError, match="Q must be a finite 2x2"):
        stability.periodic_lqr(slider(), 1.0, 4, ["mass"], np.eye(3), 1.0, inputs=ZERO)
