"""Unsteady lift against Theodorsen's function (Theodorsen 1935, NACA Report 496, eq. for
the lift; Bisplinghoff, Ashley & Halfman, Aeroelasticity, 1955, sec. 5-6).

A 2D plate (one strip of a 1 m span, the thin airfoil's slope 2 pi, no drag) in a 10 m/s
stream, pitching by alpha0 sin(w t) about an axis ``a`` semichords aft of mid-chord, or
plunging by h0 sin(w t), with ``unsteady=True`` (Wagner's lag, R. T. Jones' two states) and
``added_mass=True`` (the apparent mass as inertia). Its lift per span, once the start has
died away, is Theodorsen's

    L = pi rho b^2 (h'' + U alpha' - b a alpha'') + 2 pi rho U b C(k) (h' + U alpha + b (1/2 - a) alpha'),

with C(k) = H1(k) / (H1(k) + i H0(k)) (Hankel functions of the second kind, scipy), k = w b / U.
The lift's first harmonic, fitted over the last two periods, is compared in magnitude and
phase: within 2 % and 2 deg for k 0.05 to 0.5. The room is Jones' approximation of C(k),
within 0.013 of its real and imaginary parts (the 1.7 % and 1.1 deg measured).

What it would catch: the pitch rate's circulation added outside the lag (off by up to 27 %
and 24 deg at k = 0.5, as measured before it went through the lag), a lag of the wrong time
scale, apparent mass at the wrong point of the chord or without the stream's U alpha' term."""
import numpy as np
import pytest
from scipy.special import hankel2

import phocp as ph
from phocp import aero, inertia, profiles

RHO, U, C, SPAN = 1.2, 10.0, 0.2, 1.0
B = C / 2
AMPLITUDE = 0.02       # rad (pitch), or semichords (plunge): small, so the flow stays linear


def theodorsen(k: float) -> complex:
    H1, H0 = hankel2(1, k), hankel2(0, k)
    return H1 / (H1 + 1j * H0)


def plate(k: float, a: float, plunge: bool) -> ph.Model:
    """The plate on a prescribed pitch hinge (its axis ``a`` semichords aft of mid-chord; the
    hinge about -y, so a positive angle raises the leading edge, +x) or plunge slider (z)."""
    f = k * U / B / (2 * np.pi)
    m = ph.Model("theodorsen", gravity=0.0)
    m.parent("frame", inertia=inertia.sphere(1.0, 0.1))
    m.testbed(free=())
    G = inertia.box(0.01, (C, SPAN, 0.001))
    if plunge:
        m.child("plate", "frame", ph.Prismatic((0, 0, 1)), G,
                drive=ph.Velocity(profiles.sine(AMPLITUDE * B, f, quantity="angle")))
        mid = 0.0
    else:
        mid = a * B                                   # the mid-chord, ahead of the axis for a < 0
        m.child("plate", "frame", ph.Revolute((0, -1, 0)), inertia.shift(G, (-mid, 0, 0)),
                drive=ph.Velocity(profiles.sine(AMPLITUDE, f, quantity="angle")))
    m.air(aero.Air(density=RHO, wind=(-U, 0.0, 0.0), eps=0.0))
    m.aero("plate", aero.Surface(span=SPAN, chord=C, span_axis="y", normal_axis="z", root=(mid, -SPAN / 2, 0.0),
                                 strips=1), coefficients=aero.ThinAirfoil(None, cd0=0.0),
           unsteady=True, added_mass=True)
    return m


def lift_harmonic(k: float, a: float = -0.5, plunge: bool = False) -> complex:
    """The complex amplitude (of sin w t) of the lift coefficient per unit amplitude."""
    w = k * U / B
    T = 2 * np.pi / w
    t_final = max(8 * T, 3.0)        # the slow lag's time constant is c / (2 U 0.0455) = 0.22 s
    res = ph.simulate(plate(k, a, plunge), t_final, dt=T / 64, rtol=1e-10)
    last = res.t >= t_final - 2 * T
    t, L = res.t[last], res["air_force/plate"][last, 2]
    s, c, _ = np.linalg.lstsq(np.column_stack([np.sin(w * t), np.cos(w * t), np.ones(t.size)]), L, rcond=None)[0]
    return (s + 1j * c) / (0.5 * RHO * U ** 2 * C * SPAN) / AMPLITUDE


def theodorsen_lift(k: float, a: float = -0.5, plunge: bool = False) -> complex:
    """Theodorsen's lift coefficient per unit amplitude, h positive downward (the slider's
    z = h0 sin w t is h = -h0 sin w t)."""
    w, Ck = k * U / B, theodorsen(k)
    if plunge:
        h = -B                                   # per semichord of amplitude
        L = np.pi * RHO * B ** 2 * (-w ** 2 * h) + 2 * np.pi * RHO * U * B * Ck * (1j * w * h)
    else:
        L = (np.pi * RHO * B ** 2 * (1j * w * U + B * a * w ** 2)
             + 2 * np.pi * RHO * U * B * Ck * (U + B * (0.5 - a) * 1j * w))
    return L / (0.5 * RHO * U ** 2 * C)


@pytest.mark.parametrize("k", [0.05, 0.1, 0.2, 0.3, 0.5])
@pytest.mark.parametrize("motion", ["pitch about the quarter chord", "plunge"])
def test_lift_of_a_pitching_or_plunging_plate_is_theodorsens(k, motion):
    plunge = motion == "plunge"
    got, want = lift_harmonic(k, plunge=plunge), theodorsen_lift(k, plunge=plunge)
    assert abs(abs(got) / abs(want) - 1) < 0.02, (k, motion, abs(got), abs(want))
    assert abs(np.degrees(np.angle(got / want))) < 2.0, (k, motion, np.degrees(np.angle(got)), np.degrees(np.angle(want)))


@pytest.mark.parametrize("a", [0.0, 0.5])
def test_the_pitch_axis_moves_the_lift_as_theodorsen_says(a):
    """About the mid-chord and the three-quarter chord, at k = 0.3: Theodorsen's lift turns
    with the axis (its phase 13.7, 5.8 and -2.4 deg about the quarter, mid and three-quarter
    chord) and phocp's with it."""
    got, want = lift_harmonic(0.3, a), theodorsen_lift(0.3, a)
    assert abs(abs(got) / abs(want) - 1) < 0.02 and abs(np.degrees(np.angle(got / want))) < 2.0
    assert abs(np.degrees(np.angle(want / theodorsen_lift(0.3, -0.5)))) > 7.0
