"""Generalised inertias: shapes, frame changes, validation."""
import numpy as np
import pytest

from phocp import inertia, lie


def test_kinetic_energy_is_frame_independent():
    """G moved to another frame gives the same kinetic energy for the same motion."""
    rng = np.random.default_rng(0)
    G = inertia.from_parts(0.3, np.diag([0.01, 0.02, 0.025]), (0.1, -0.2, 0.05))
    H_a_b = lie.homogeneous(lie.rpy_to_R(rng.normal(size=3)), rng.normal(size=3))
    G_b = inertia.transform(G, H_a_b)
    T_b = rng.normal(size=6)
    T_a = lie.Ad(H_a_b) @ T_b
    assert np.isclose(T_b @ G_b @ T_b, T_a @ G @ T_a, rtol=1e-12)
    assert inertia.check(G_b) == []


def test_parallel_axis_and_shapes():
    m, L = 0.1, 1.0
    end = inertia.shift(inertia.rod(m, L, axis="z"), (0, 0, L / 2))
    assert np.isclose(end[0, 0], m * L ** 2 / 3)          # rod about its end: m L^2 / 3
    assert np.allclose(inertia.com(end), (0, 0, -L / 2))
    plate = inertia.plate(0.01, span=0.5, chord=0.2, span_axis="y")
    assert np.allclose(np.diag(plate)[:3], [0.01 * 0.25 / 12, 0.01 * 0.04 / 12, 0.01 * 0.29 / 12])
    assert np.allclose(np.diag(inertia.cylinder(2.0, 0.1, 0.4, axis="x"))[:3],
                       [0.01, 2 * (0.03 + 0.16) / 12, 2 * (0.03 + 0.16) / 12])
    for G in (inertia.point(1.0), inertia.rod(1.0, 1.0), inertia.sphere(1, 1), inertia.box(1, (1, 2, 3)),
              inertia.ellipsoid(1, 1, 2, 3), plate):
        assert inertia.check(G) == []


@pytest.mark.parametrize("G, words", [
    (np.diag([1, 2, 3, 1, 1, 1.0]) + np.triu(np.full((6, 6), 0.01), 1), "symmetric"),
    (np.diag([1, 1, 1, -1, -1, -1.0]), "mass must be positive"),
    (np.diag([-1, 1, 1, 1, 1, 1.0]), "semi-definite"),
    (np.diag([0, 0, 1, 1, 1, 1.0]), "triangle"),
])
def test_invalid_inertias_are_named(G, words):
    problems = inertia.check(G, "body 'wing'")
    assert problems and words in problems[0] and "wing" in problems[0]
