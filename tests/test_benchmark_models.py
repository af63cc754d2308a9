"""The flexible-wing families of benchmarks/models.py are the mechanics they claim to be.

``beam(n)``: joints ``k = EI / h`` make the chain a lumped cantilever beam, so its natural
frequencies converge (first order in 1/N) to the Euler-Bernoulli clamped-free beam's,
``w_i = (beta_i L)^2 sqrt(EI / (mu L^4))`` with beta_1 L = 1.87510, beta_2 L = 4.69409;
the first is set to ``F_LOCAL``. ``flexible(n)`` keeps every mode below 7.3 Hz while its
lowest softens like 1/N^2 (the reason its time per doubling of N grows faster than N).
"""
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import models  # noqa: E402  (benchmarks/, not a package)

BETA_L = (1.87510407, 4.69409113)


def beam_frequencies(n: int) -> np.ndarray:
    spec = models.beam(n)
    span = models.WING["span"] - models.ROOT_SPAN
    ks, _ = spec.springs()
    M = models.chain_mass_matrix(n, span, models.WING["m"] * span / models.WING["span"])
    K = np.diag(ks[:n])    # the left wing's chain (the right one is its mirror image)
    return np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * np.pi)


def test_beam_converges_to_the_euler_bernoulli_cantilever():
    f32, f64 = beam_frequencies(32), beam_frequencies(64)
    limit = 2 * f64[:2] - f32[:2]          # Richardson: the error is first order in 1/N
    spec = models.beam(64)
    span = models.WING["span"] - models.ROOT_SPAN
    mu = models.WING["m"] / models.WING["span"]
    exact = np.array(BETA_L) ** 2 * np.sqrt(spec.info["EI"] / (mu * span ** 4)) / (2 * np.pi)
    assert exact[0] == pytest.approx(models.F_LOCAL, rel=1e-6)
    assert limit == pytest.approx(exact, rel=2e-3)
    assert abs(f64[0] - exact[0]) < 0.55 * abs(f32[0] - exact[0])   # first order: halves
    assert f64[-1] > 3.5 * f32[-1]     # the highest mode grows like N^2: a stiff chain


def test_beam_keeps_the_flexible_wing_geometry():
    a, b = models.flexible(16), models.beam(16)
    assert [x.name for x in a.bodies] == [x.name for x in b.bodies]
    for x, y in zip(a.bodies, b.bodies):
        np.testing.assert_array_equal(x.G, y.G)
        np.testing.assert_array_equal(x.H0, y.H0)
        assert x.prescribed == y.prescribed


def test_flexible_chain_softens_like_one_over_n_squared():
    lows = [models.chain_frequencies(n)[0] for n in (16, 32, 64)]
    assert max(models.chain_frequencies(64)) < 7.35
    for f, g in zip(lows, lows[1:]):
        assert g / f == pytest.approx(0.25, rel=0.1)
