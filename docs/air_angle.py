"""The angle of attack as phocp reads it (docs/air.rst): a strip seen along its span, the air
coming at it, lift and drag, at two angles; and two coefficient sets over the circle."""
import casadi as ca
import matplotlib.pyplot as plt
import numpy as np

from phocp import aero


def strip(ax, deg, cl, cd):
    a = np.radians(deg)
    ax.plot([-0.75, 0.25], [0, 0], color="0.3", lw=4, solid_capstyle="round")  # trailing to leading edge
    arrows = {"e_c (chord_axis: leading edge)": ((0, 0), (0.55, 0), "0.2"),
              "e_n (normal_axis)": ((0, 0), (0, 0.55), "0.2")}
    u = np.array([-np.cos(a), np.sin(a)])                    # the air's direction relative to the strip
    lift = cl * np.array([np.sin(a), np.cos(a)])             # across the air, toward e_n at small a
    drag = cd * u
    arrows.update({"relative air u": (-1.0 * u, 0.9 * u, "tab:blue"),
                   f"lift, C_L = {cl:.2f}": ((0, 0), 0.5 * lift, "tab:green"),
                   f"drag, C_D = {cd:.2f}": ((0, 0), 0.5 * drag, "tab:red")})
    for label, (start, d, colour) in arrows.items():
        ax.annotate("", xy=np.add(start, d), xytext=start, arrowprops=dict(arrowstyle="->", color=colour, lw=2))
        ax.plot([], [], color=colour, label=label)
    ax.set_title(f"a = {deg:+g} deg (Wang's set)")
    ax.set_aspect("equal")
    ax.set_xlim(-1.3, 1.3)
    ax.set_ylim(-1.3, 1.3)
    ax.axis("off")
    ax.legend(loc="lower left", fontsize=7, frameon=False)


fig, axes = plt.subplots(1, 3, figsize=(12, 4))
wang = aero.Wang()
for ax, deg in zip(axes[:2], (20.0, -100.0)):
    cl, cd = (float(v[0]) for v in wang.evaluate(np.radians([deg])))
    strip(ax, deg, cl, cd)
alpha = np.linspace(-180, 180, 721)
camber = aero.Coefficients(cl=lambda a: 1.2 * ca.sin(2 * a) + 0.3 * (1 + ca.cos(a)) / 2, cd=lambda a: 1.4 - ca.cos(2 * a))
for cset, label in ((wang, "Wang (flat plate, 180-deg periodic)"), (camber, "a cambered set (full angle)")):
    axes[2].plot(alpha, cset.evaluate(np.radians(alpha))[0], label=f"C_L, {label}")
axes[2].axhline(0, color="0.7", lw=0.8)
axes[2].set_xlabel("angle of attack a (deg)")
axes[2].set_ylabel("C_L")
axes[2].set_xticks(range(-180, 181, 90))
axes[2].legend(fontsize=7)
fig.tight_layout()
