"""Air: a quasi-steady strip-theory port on any body (the thesis's "air_flow" port, 6.2).

    from phocp import aero
    m.air(aero.Air(density=1.225, wind=(0.0, 0.0, 0.0)))     # world frame; wind may be fn(t)
    m.aero("wing_L", aero.Surface(span=0.5, chord=0.12, span_axis="y", normal_axis="z",
                                  root=(0.0, -0.25, 0.0), strips=8),
           coefficients=aero.Dickinson())

A :class:`Surface` is a flat plate fixed in a body, cut into ``strips`` equal strips along
its span, each strip's chord turned by the surface's ``twist`` about the quarter-chord line. Per strip k, at its quarter-chord point ``r_k`` (body frame):

- the air's velocity relative to the strip, ``u = R^T w_air(t) - (v + omega x r_k)``, its
  spanwise part dropped, split into chordwise and normal components ``u_c``, ``u_n``;
- the angle of attack ``a = atan2(u_n, -u_c)`` in (-pi, pi]: from the leading edge
  (``Surface.chord_axis``) to the air coming at the strip, positive when the air comes from
  the side opposite the ``normal_axis`` (:mod:`.coefficients` says it once, with the sets);
- ``q^2 = u_c^2 + u_n^2 + eps^2`` (``eps``: :attr:`Air.eps`, the stated regularisation),
  ``sin 2a = -2 u_c u_n / q^2``, ``cos 2a = (u_c^2 - u_n^2) / q^2``: the flat plate's sets
  (180-degree periodic) read a only through these rational forms, so their forces are
  smooth in the state everywhere (no atan2, abs or sign; at zero relative speed they vanish
  smoothly); the sets of a real airfoil (:class:`Coefficients`, :class:`Table`) read the
  full angle, ``atan2(u_n, eps^2/q - u_c)`` (smooth but across the air from straight behind);
- lift ``1/2 rho c ds C_L(a) q (u_n e_c - u_c e_n)``, perpendicular to u in the chord-normal
  plane and toward the normal's side at small positive a, and drag
  ``1/2 rho c ds C_D(a) q (u_c e_c + u_n e_n)``, along u, both of magnitude
  ``1/2 rho c ds C q |u|``, applied at the quarter chord; their wrench about the body origin
  ``(r_k x F, F)`` summed over the strips, with the couple ``1/2 rho c^2 ds C_m q^2`` about
  ``e_c x e_n`` where the set has a pitching moment.

Lift does no work on the strip it acts on (it is perpendicular to u) and drag only
takes energy out, ``-1/2 rho c ds C_D q |u|^2 <= 0`` per strip in still air: the port is
resistive. Its power ``T . W_air`` is booked as work, so ``Result.energy_balance`` closes
with the air.

Options of :meth:`phocp.Model.aero`, each a switch:

- ``added_mass``: the fluid a plate moving normal to itself carries along, ``pi/4 rho c^2``
  per unit span at mid-chord, as inertia: a constant 6x6 added to the body's, acting on the
  twist relative to the air (Kirchhoff's equations: the fluid's momentum is
  ``M_a (T - T_air)``, ``T_air = (0, R^T w_air)``), so a body drifting with a steady wind
  feels no air. Its kinetic energy ``1/2 (T - T_air) M_a (T - T_air)`` is stored energy
  (``Result["stored"]``); gravity acts on the body's own mass only.
- ``rotational``: rotational circulation (Sane & Dickinson 2002): the normal velocity at the
  three-quarter chord instead of the quarter chord, ``dF = pi rho (-u_c) (c^2/2) omega_s ds``
  normal to the chord, ``omega_s = omega . (e_c x e_n)``; that is ``C_rot = pi (0.75 - x0)``
  with the angle taken at ``x0 = 1/4`` (``C_rot = pi/2``). It changes sign with the flow
  direction (the leading edge is the one the air meets), so it needs the surface's leading
  edge (``Surface.chord_axis``).
- ``unsteady``: the circulation lags its quasi-steady value ``Gamma_qs = C_L q c / 2`` as
  Wagner's indicial response in R. T. Jones' form
  ``Phi(s) = 1 - 0.165 e^(-0.0455 s) - 0.335 e^(-0.3 s)``, ``s = 2 U t / c``: two lag states
  per strip, ``dy_i/dt = (2 q / c) b_i (Gamma_qs - y_i)``, ``Gamma = 0.5 Gamma_qs + 0.165 y_1
  + 0.335 y_2``; lift ``rho ds Gamma (u_n e_c - u_c e_n)``. ``Gamma_qs`` is taken from the air
  at the three-quarter chord (the angle and ``q`` of ``u_n + (c/2) omega_s``), so the pitch
  rate's circulation lags with the rest, as in Theodorsen's circulatory lift, and the
  ``rotational`` term is not added again; with ``added_mass`` (the non-circulatory part) a
  pitching or plunging plate's lift is Theodorsen's within Jones' approximation of C(k)
  (1.7 % and 1.1 deg for k 0.05-0.5, tested). The states are ordinary DAE
  states (``lag:<body>.<k>``), starting at the quasi-steady value of the start state (a
  steady start; set them to 0 in ``simulate(x0=...)`` for an impulsive one).

Coefficient sets of (sin 2a, cos 2a): :class:`Dickinson` (revolving insect wing, Dickinson,
Lehmann & Sane 1999, made odd and periodic in a by a least-squares fit), :class:`Wang` (2D
flat plate, Wang, Birch & Dickinson 2004), :class:`ThinAirfoil` (attached flow with the
finite-wing slope ``2 pi AR/(AR + 2)`` and a parabolic polar, blended smoothly into
flat-plate normal force after stall); of the full angle a: :class:`Coefficients` (user
functions ``cl(a)``, ``cd(a)``, ``cm(a)``) and :class:`Table` (an airfoil's polar over the
circle, interpolated by B-splines).

The air is its own room: :mod:`.surface` holds the geometry alone (:class:`Surface`), the
models handed to it are apart (:mod:`.coefficients`: the coefficient sets; :mod:`.atmosphere`:
the air the surfaces move in), and :mod:`.strips` is the port that puts them together per strip
(:class:`Part`: a surface on a body with its set and options, :func:`strip_wrench`,
:func:`added_mass`).
"""
from .atmosphere import Air, still_air_drag
from .coefficients import Angle, Coefficients, Dickinson, DynamicStall, Table, ThinAirfoil, Wang
from .inflow import Inflow, LiftingLine, induced_velocities
from .strips import WAGNER, Part, added_mass, strip_wrench
from .surface import Surface

__all__ = ["Air", "Surface", "LiftingLine", "Inflow", "Angle", "Coefficients", "Table", "DynamicStall", "Dickinson", "Wang", "ThinAirfoil", "Part",
           "WAGNER", "strip_wrench", "added_mass", "still_air_drag", "induced_velocities"]
