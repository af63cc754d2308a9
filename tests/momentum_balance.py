"""The whole robot's momentum balance: the check that goes with every energy balance.

An energy balance cannot see a workless term (the gyroscopic ``ad(T)^T G T`` with its sign
flipped does no work, and the energy still closes); the momentum balance does: the change
of the robot's world momentum since t = 0, angular about its centre of mass and linear,
read from the recorded body momenta, equals the time integral of what acts on it from
outside: gravity, the air, external wrenches and the test bed's reaction
(:func:`phocp.split.momentum_split` over the whole robot, whose ``residual`` is exactly
that difference). With nothing outside (free flight, no gravity, no air) it says the
momentum is conserved; in free flight under gravity, that the angular momentum about the
centre of mass is conserved and the linear momentum falls by M g t; on a test bed, that
the stand's reaction and gravity's moment are the rate of change of the angular momentum.

The bound has three parts:

- the integrator's: the momenta are linear in the states, so they are good to the
  relative tolerance the calling test already holds the energy balance to (a quadratic
  quantity, whose error is twice a linear one's), ``rel``, of the momentum's scale (the
  largest body momentum about the centre of mass, change or part of that kind);
- the quadrature's: the outside wrenches are integrated on the output samples by
  Simpson's rule, error O(dt^4). Integrating again on every other sample gives 16 times
  that error; their difference, 15 times the fine grid's error, is allowed on top. It must
  itself be small (1 % of the scale): a model whose wrenches the samples do not resolve
  (a wrong one that flails, say) cannot pass by the size of its own quadrature error;
- round-off: 1e-12 of the size of the terms (``|L_b| + |c| |p_b|`` for the angular part
  about the centre of mass c, and the parts' alike), which is all a robot whose angular momentum about its centre
  is nil (by symmetry, or translating without turning) can be held to.
"""
import numpy as np

from phocp import split

KINDS = (("angular", slice(0, 3)), ("linear", slice(3, 6)))
ROUNDOFF = 1e-12   # of the terms' size: a few thousand ulps over sums of ~1e3 samples
RESOLVED = 1e-2    # the largest quadrature error allowed: past it the check could not tell


def momentum_balance(res, model=None) -> dict:
    """``{kind: (residual, scale, quadrature bound, round-off bound)}`` for kind angular and
    linear: the largest residual of the whole robot's momentum balance over the run, the
    momentum's scale and the two error bounds (module docstring)."""
    s = split.momentum_split(res, model, about="com")
    c = res.centre_of_mass(model)
    r_c = np.linalg.norm(c, axis=1)
    # each body's momentum about the centre of mass, L_b - c x p_b, and the size of the terms
    # of that difference (and of the parts', moved from the world origin to c alike)
    bodies, terms = [], 0.0
    for b in res.bodies:
        P = res.momentum(b, "world")
        bodies.append(np.concatenate([P[:, :3] - np.cross(c, P[:, 3:]), P[:, 3:]], axis=1))
        terms = max(terms, (np.linalg.norm(P[:, :3], axis=1) + r_c * np.linalg.norm(P[:, 3:], axis=1)).max())
    for k in split.PARTS:
        W = getattr(s, k)
        terms = max(terms, (np.linalg.norm(W[:, :3], axis=1) + 2 * r_c * np.linalg.norm(W[:, 3:], axis=1)).max())
    parts = sum(getattr(s, k) for k in split.PARTS)
    rate = sum(s.rate[k] for k in split.PARTS)
    if len(res.t) >= 5:
        coarse = split.integral(res.t[::2], rate[::2])
        quad = np.abs(coarse - parts[::2])
    else:
        quad = np.zeros_like(parts)
    out = {}
    for kind, sl in KINDS:
        scale = max(max(np.abs(P[:, sl]).max() for P in bodies), np.abs(s.change[:, sl]).max(),
                    max(np.abs(getattr(s, k)[:, sl]).max() for k in split.PARTS))
        out[kind] = (float(np.abs(s.residual[:, sl]).max()), float(scale), float(quad[:, sl].max()),
                     ROUNDOFF * float(terms if kind == "angular" else scale))
    return out


def assert_momentum_balance(res, model=None, rel=1e-8) -> dict:
    """Assert the whole robot's momentum balance closes to ``rel`` of its scale plus the
    quadrature's error and round-off (module docstring); returns :func:`momentum_balance`'s figures."""
    out = momentum_balance(res, model)
    name = res.meta.get("model")
    assert max(scale for _, scale, _, _ in out.values()) > 0, f"{name}: no momentum to check"
    for kind, (residual, scale, quad, roundoff) in out.items():
        assert quad <= RESOLVED * scale + roundoff, (
            f"{name}: the samples do not resolve the outside wrenches ({kind}): Simpson's rule on "
            f"every other sample differs by {quad / max(scale, 1e-300):.3g} of the momentum's scale")
        assert residual <= rel * scale + quad + roundoff, (
            f"{name}: the {kind} momentum balance misses by {residual:.3g}, {residual / max(scale, 1e-300):.3g} "
            f"of its scale {scale:.3g} (allowed {rel:g} of it + quadrature {quad:.3g} + round-off {roundoff:.3g})")
    return out

