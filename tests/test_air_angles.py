"""The full angle of attack (phocp.aero.coefficients): user coefficients and airfoil tables
read the angle from the leading edge in (-pi, pi], positive with the air from the side
opposite the normal; lift points to the normal's side at small positive angles, drag along
the air, the pitching moment turns the leading edge toward the normal. The flat plate's sets
give the forces they gave before the convention was written down.

What each test would catch: a folded angle (half the atan2 of the doubled angle) or a lift
direction of the wrong sign gives -0.5 for a constant 0.5 and 0.23 for the cambered curve
2 pi (a + 0.05) at 5 deg, where 0.86 is right; a couple of the wrong sign turns a free plate
the wrong way; a table read in radians, or off by a sample, misses its own polar."""
import casadi as ca
import numpy as np
import pytest

import phocp as ph
from phocp import aero, inertia, ocp, profiles

ANGLES = (5.0, 10.0, -5.0, 170.0, -100.0)     # deg: attached, both signs, air from behind and below
RHO, CHORD, SPAN, Q = 1.2, 0.2, 1.0, 10.0
E_C, E_N = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])


def camber(a):
    return 2 * np.pi * (a + 0.05)           # thin cambered airfoil, zero lift at -0.05 rad


def polar(a):
    """A smooth cambered polar over the whole circle (2 pi periodic: a table of it closes)."""
    return (1.2 * ca.sin(2 * a) + 0.3 * (1 + ca.cos(a)) / 2 * ca.cos(a) ** 2,
            1.1 - ca.cos(2 * a) + 0.05 * ca.sin(a),
            -0.1 * ca.sin(a) - 0.02 * (1 + ca.cos(a)))


SETS = {"constant": (aero.Coefficients(cl=lambda a: 0.5 + 0 * a, cd=lambda a: 0.1 + 0 * a,
                                       cm=lambda a: -0.1 + 0 * a), lambda a: (0.5, 0.1, -0.1)),
        "cambered": (aero.Coefficients(cl=camber, cd=lambda a: 0.02 + 0 * a), lambda a: (camber(a), 0.02, 0.0)),
        "polar": (aero.Coefficients(*[lambda a, k=k: polar(a)[k] for k in range(3)]),
                  lambda a: tuple(float(v) for v in polar(a)))}


def held_plate(coefficients, deg, q=Q, eps=0.0):
    """(C_L, C_D, C_m) the port gives a one-strip plate at rest whose air comes at ``deg``:
    lift across the air (toward the normal at a = 0), drag along it, the moment about the
    quarter chord about e_c x e_n, each over 1/2 rho q^2 S (and the chord, for C_m)."""
    a = np.radians(deg)
    u = q * (-np.cos(a) * E_C + np.sin(a) * E_N)
    air = aero.Air(density=RHO, wind=tuple(u), eps=eps)
    surface = aero.Surface(span=SPAN, chord=CHORD, span_axis="y", normal_axis="z", strips=1)
    W = np.array(ca.evalf(aero.strip_wrench(air, aero.Part("plate", surface, coefficients), 0.0,
                                            ca.DM.eye(3), ca.DM.zeros(6))["wrench"])).ravel()
    F, M = W[3:], W[:3]
    M_quarter = M - np.cross([0.25 * CHORD, 0.5 * SPAN, 0.0], F)
    k = 0.5 * RHO * q * q * CHORD * SPAN
    return (F @ (np.sin(a) * E_C + np.cos(a) * E_N) / k, F @ (u / q) / k,
            M_quarter @ np.cross(E_C, E_N) / (k * CHORD))


@pytest.mark.parametrize("deg", ANGLES)
@pytest.mark.parametrize("name", sorted(SETS))
def test_user_coefficients_read_the_full_angle(name, deg):
    """The port's lift, drag and moment coefficients are the user's functions at the full
    angle: 0.5 at every angle for the constant set, 0.8625 at 5 deg for 2 pi (a + 0.05)."""
    cset, want = SETS[name]
    got = held_plate(cset, deg)
    assert np.allclose(got, want(np.radians(deg)), rtol=1e-12, atol=1e-12), (name, deg, got)
    if name == "cambered" and deg == 5.0:
        assert abs(got[0] - 0.8625) < 1e-4


@pytest.mark.parametrize("deg", ANGLES)
def test_a_table_is_its_polar(deg):
    """An airfoil table sampled every 2 deg from a smooth polar gives the polar: exactly at a
    sample (the B-spline interpolates), within the cubic spline's error between samples;
    ``evaluate`` and ``moment`` read the same curves."""
    grid = np.arange(-180.0, 180.1, 2.0)
    cl, cd, cm = (np.array([float(polar(np.radians(d))[k]) for d in grid]) for k in range(3))
    table = aero.Table(grid, cl, cd, cm)
    assert table.problems() == []
    want = [float(v) for v in polar(np.radians(deg))]
    got = held_plate(table, deg)
    tol = 1e-12 if deg % 2 == 0 else 1e-5   # 4th-order error, h = 2 deg: ~ 1e-6 of the curves
    assert np.allclose(got, want, atol=tol), (deg, got, want)
    assert np.allclose(held_plate(table, deg + 1.0), [float(v) for v in polar(np.radians(deg + 1.0))], atol=1e-5)
    assert np.allclose([table.evaluate(np.radians(deg))[0], table.evaluate(np.radians(deg))[1],
                        table.moment(np.radians(deg))], got, atol=1e-12)


def test_a_table_runs_on_across_the_back():
    """Continued periodically past +-180 deg before the fit: value and slope agree on both
    sides of the air from straight behind (a spline fitted to the open interval would not)."""
    grid = np.arange(-180.0, 180.1, 5.0)
    cl = np.array([float(polar(np.radians(d))[0]) for d in grid])
    table = aero.Table(grid, cl, cl * 0 + 1.0)
    side = np.radians([179.0, -179.0])
    v = table.evaluate(side)[0]
    slope = (table.evaluate(side + 1e-6)[0] - table.evaluate(side - 1e-6)[0]) / 2e-6
    assert abs(v[0] - float(polar(side[0])[0])) < 1e-3 and abs(v[1] - float(polar(side[1])[0])) < 1e-3
    assert abs(slope[0] - slope[1]) < 0.05 * max(1.0, abs(slope[0]))


def _reference_flat_plate_force(cset, u_c, u_n, eps):
    """The force on one strip as phocp wrote it before the angle was the full one: the set fed
    sin 2a = 2 u_c u_n / q^2 (the folded angle) and lift along (u_c e_n - u_n e_c)."""
    q2 = u_c ** 2 + u_n ** 2 + eps ** 2
    cl, cd = (float(v) for v in cset(aero.Angle(2 * u_c * u_n / q2, (u_c ** 2 - u_n ** 2) / q2, None)))
    k = 0.5 * RHO * CHORD * SPAN * np.sqrt(q2)
    return k * (cl * (u_c * E_N - u_n * E_C) + cd * (u_c * E_C + u_n * E_N))


@pytest.mark.parametrize("cset", [aero.Wang(), aero.Dickinson(), aero.ThinAirfoil(aspect_ratio=6.0)],
                         ids=["Wang", "Dickinson", "ThinAirfoil"])
def test_the_flat_plate_sets_give_the_forces_they_gave(cset):
    """Wang, Dickinson and ThinAirfoil are 180-degree periodic and odd in lift: the full angle
    changes nothing of their forces, at any relative air (both signs of both components, at
    rest) and with the regularisation: within 1e-12 of the folded formula."""
    rng = np.random.default_rng(3)
    for u_c, u_n in [*rng.normal(0, 8, (12, 2)), (0.0, 0.0), (3.0, 0.0), (-3.0, 0.0), (0.0, -2.0)]:
        air = aero.Air(density=RHO, wind=(u_c, 0.0, u_n), eps=1e-3)
        surface = aero.Surface(span=SPAN, chord=CHORD, span_axis="y", normal_axis="z", strips=1)
        W = np.array(ca.evalf(aero.strip_wrench(air, aero.Part("plate", surface, cset), 0.0, ca.DM.eye(3),
                                                ca.DM.zeros(6))["wrench"])).ravel()
        ref = _reference_flat_plate_force(cset, u_c, u_n, 1e-3)
        assert np.allclose(W[3:], ref, rtol=1e-12, atol=1e-12 * (1 + np.abs(ref).max()))


def pitching_plate(coefficients, wind=(-8.0, 0.0, 0.0), stiffness=0.0, drive=None):
    """A plate on a pitch hinge at its quarter chord (a revolute about the span, y), in a wind
    coming from ahead (the leading edge is +x): its joint angle turns e_c toward -e_n for a
    positive rotation about +y, so a positive angle lowers the nose."""
    m = ph.Model("pitching_plate", gravity=0.0)
    m.parent("frame", inertia=inertia.box(1.0, (0.1, 0.1, 0.1)))
    m.child("plate", parent="frame", joint=ph.Revolute((0, 1, 0)),
            inertia=inertia.shift(inertia.box(0.05, (CHORD, SPAN, 0.002)), (0.25 * CHORD, 0, 0)),
            drive=drive or (ph.SpringDamper(stiffness, 0.0) if stiffness else None))
    m.air(aero.Air(density=RHO, wind=wind))
    m.aero("plate", aero.Surface(span=SPAN, chord=CHORD, span_axis="y", normal_axis="z",
                                 root=(-0.25 * CHORD, -0.5 * SPAN, 0.0), strips=4),
           coefficients=coefficients)
    return m


@pytest.mark.parametrize("cm", [0.1, -0.1])
def test_the_pitching_moment_turns_the_leading_edge_toward_the_normal(cm):
    """A plate free to pitch about its quarter chord in a head wind, no lift or drag, only a
    moment C_m: the hinge's acceleration at rest is 1/2 rho q^2 c^2 s C_m over the plate's
    inertia about the hinge, nose up (the joint angle falling) for C_m > 0, nose down for
    C_m < 0; released, it turns that way."""
    zero = lambda a: 0 * a
    m = pitching_plate(aero.Coefficients(cl=zero, cd=zero, cm=lambda a: cm + 0 * a))
    m.testbed(free=())
    res = ph.simulate(m, 0.05, 0.01, rtol=1e-10)
    I_hinge = float(inertia.shift(inertia.box(0.05, (CHORD, SPAN, 0.002)), (0.25 * CHORD, 0, 0))[1, 1])
    q2 = 8.0 ** 2 + aero.Air().eps ** 2                                  # the port's regularised q^2
    expected = -0.5 * RHO * q2 * CHORD ** 2 * SPAN * cm / I_hinge        # nose up: angle about +y falls
    assert np.isclose(res["qddot/plate"][0], expected, rtol=1e-9)
    assert np.sign(res["q/plate"][-1]) == np.sign(expected)


def test_bad_tables_and_functions_are_refused_by_name():
    """A table that does not run round the circle, that does not close it, of the wrong
    length, with angles not increasing; a moment that is not a function: refused at
    assembly, naming the body and what is wrong."""
    grid = np.arange(-180.0, 180.1, 10.0)
    ones = np.ones_like(grid)
    cases = [(aero.Table(np.arange(-90.0, 90.1, 10.0), np.ones(19), np.ones(19)), "must run from -180 to 180"),
             (aero.Table(grid, np.linspace(0, 1, grid.size), ones), "must close the circle"),
             (aero.Table(grid, ones[:-1], ones), "cl must be 37 finite numbers"),
             (aero.Table(grid[::-1], ones, ones), "strictly increasing"),
             (aero.Table(grid, ones, ones, cm=ones * np.nan), "cm must be 37 finite numbers"),
             (aero.Coefficients(cl=lambda a: a, cd=lambda a: a, cm=0.1), "cl, cd, cm must be functions")]
    for cset, words in cases:
        m = pitching_plate(cset)
        with pytest.raises(ph.ModelError) as err:
            ph.assemble(m)
        assert "'plate'" in str(err.value) and words in str(err.value), (words, str(err.value))


def test_a_table_flies_as_its_formula_in_simulation():
    """The plate on a torsional spring in a head wind, with the polar as functions and as a
    table sampled every 2 deg: the same motion to the spline's error (1e-5 of the curves);
    the energy balance closes with the air's work, the moment's included, to ten times the
    integrator's rtol (1e-10) of what it balances: the largest energy plus the work the air
    moved in and out (the integral of |P_air|)."""
    grid = np.arange(-180.0, 180.1, 2.0)
    cols = [np.array([float(polar(np.radians(d))[k]) for d in grid]) for k in range(3)]
    runs = []
    for cset in (SETS["polar"][0], aero.Table(grid, *cols)):
        m = pitching_plate(cset, stiffness=2.0)
        m.testbed(free=())
        res = ph.simulate(m, 0.5, 0.01, rtol=1e-10)
        P = res.aero_power("plate")
        moved = energy_moved(res, P)
        assert np.abs(res.energy_balance()).max() < 1e-9 * moved and np.abs(P).max() > 0
        runs.append(res["q/plate"])
    assert np.ptp(runs[0]) > 0.05                       # it moves: the air does something
    assert np.max(np.abs(runs[0] - runs[1])) < 1e-4 * np.ptp(runs[0]) + 1e-9


def test_the_ocp_gradient_of_a_table_is_its_finite_difference():
    """On the plate driven in pitch by the optimiser, with a table and a moment, the NLP's
    constraint Jacobian equals central differences of its constraints (h = 1e-6, scaled
    variables), to 1e-6 of the Jacobian's size: the spline's derivatives reach IPOPT."""
    grid = np.arange(-180.0, 180.1, 5.0)
    cols = [np.array([float(polar(np.radians(d))[k]) for d in grid]) for k in range(3)]
    m = pitching_plate(aero.Table(grid, *cols), drive=ph.Velocity(profiles.constant(0.0)))
    m.testbed(free=())
    problem = ocp.Problem(m, controls=["plate"], horizon=0.4)
    problem.bounds("plate", q=(-1.0, 1.0)).minimize(ocp.EffortSquared())
    assert_jacobian_is_finite_difference(problem.transcribe(ocp.DirectCollocation(N=3, degree=2)))


def energy_moved(res, P) -> float:
    """What an energy balance with the air is measured against: the largest energy plus the
    work the air moved in and out (the integral of |P|, trapezoids on the samples)."""
    return float(np.abs(res.energy()["total"]).max() + np.sum(0.5 * (np.abs(P[1:]) + np.abs(P[:-1])) * np.diff(res.t)))


def assert_jacobian_is_finite_difference(tr, h=1e-6, seed=0):
    """The transcription's constraint Jacobian (IPOPT's own, by blocks) against central
    differences of the constraints at a random point near the scaled initial bounds."""
    nlp, derivs = tr.functions["nlp"], tr.functions["derivatives"]
    g = ca.Function("g", [nlp["x"]], [nlp["g"]])
    jac = derivs["jac_g"] if "jac_g" in derivs else ca.Function("J", [nlp["x"]], [ca.jacobian(nlp["g"], nlp["x"])])
    rng = np.random.default_rng(seed)
    n = nlp["x"].numel()
    lo, hi = np.maximum(tr.lbx, -1.0), np.minimum(tr.ubx, 1.0)
    w = lo + (hi - lo) * rng.random(n)
    out = jac(w, []) if "jac_g" in derivs else [None, jac(w)]
    J = np.array(ca.densify(out[1]))
    fd = np.column_stack([(np.array(g(w + h * e)) - np.array(g(w - h * e))).ravel() / (2 * h)
                          for e in np.eye(n)])
    assert np.max(np.abs(J - fd)) < 1e-6 * max(1.0, np.abs(J).max()), np.max(np.abs(J - fd))
