"""Plots of results (the only module that imports matplotlib)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["use_backend", "show", "time_plots", "overlay", "save", "animate", "plot_result"]


_SHOW = {"on": False}


def use_backend(show: bool) -> None:
    """Choose an interactive backend only when a window is wanted and a display exists."""
    import os

    import matplotlib
    _SHOW["on"] = bool(show) and bool(os.environ.get("DISPLAY") or os.name == "nt")
    if not _SHOW["on"]:
        matplotlib.use("Agg", force=True)


def show() -> None:
    """Open the figures saved since :func:`use_backend` asked for windows (else nothing)."""
    import matplotlib.pyplot as plt
    if _SHOW["on"]:
        plt.show()


def time_plots(t, panels, title: str = ""):
    """One figure, one axis per panel; a panel is ``(ylabel, {label: series})`` on time t."""
    return overlay([(ylabel, {k: (t, y) for k, y in series.items()}) for ylabel, series in panels],
                   title)


def overlay(panels, title: str = ""):
    """Like :func:`time_plots`, each series with its own time: ``{label: (t, y)}``."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.2 * len(panels) + 0.6), sharex=True,
                             squeeze=False)
    for ax, (ylabel, series) in zip(axes[:, 0], panels):
        for label, (t, y) in series.items():
            ax.plot(t, y, label=label, lw=1.2)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if len(series) > 1:
            ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def save(fig, path: Path) -> Path:
    """Write a figure as PNG and close it."""
    import matplotlib.pyplot as plt
    path = Path(path)
    fig.savefig(path, dpi=110)
    if not _SHOW["on"]:
        plt.close(fig)
    return path


# -- 3D animation ---------------------------------------------------------------------------

def _boxes(meta: dict) -> dict:
    """Per body: (centre, axes, half extents) in the body frame of the box with the body's
    mass and principal moments (a plate for a thin body), and the leaves' tip in the body
    frame (the end of the box's long axis farthest from the joint)."""
    desc = meta.get("model_description") or {}
    bodies = desc.get("bodies", [])
    parents = {b["parent"] for b in bodies}
    out = {}
    for b in bodies:
        G = np.asarray(b["inertia"], dtype=float)
        m = G[3, 3]
        if m <= 0:
            continue
        from . import inertia as _inertia
        J = _inertia.rotational(G)
        ev, Q = np.linalg.eigh(0.5 * (J + J.T))
        Ix, Iy, Iz = ev
        ext = np.sqrt(np.clip(6 * np.array([Iy + Iz - Ix, Ix + Iz - Iy, Ix + Iy - Iz]) / m, 0, None)) / 2
        c = _inertia.com(G)
        tip = None
        if b["name"] not in parents and b["parent"] is not None:
            H0 = np.asarray(b["pose"], dtype=float)
            p = np.asarray((b.get("joint") or {}).get("point", (0.0, 0.0, 0.0)), dtype=float)
            p_c = np.linalg.solve(H0, np.r_[p, 1.0])[:3]
            k = int(np.argmax(ext))
            ends = [c + s * ext[k] * Q[:, k] for s in (1, -1)]
            tip = max(ends, key=lambda e: np.linalg.norm(e - p_c))
        out[b["name"]] = (c, Q, np.maximum(ext, 1e-3 * ext.max()), tip)
    return out


def _box_faces(H, c, Q, ext):
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    pts = (H[:3, :3] @ (c[:, None] + Q @ (corners * ext).T) + H[:3, 3:4]).T
    idx = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    return [pts[list(f)] for f in idx], pts


def animate(result, path, frames: int = 60, fps: int = 15, dpi: int = 64, title: str | None = None):
    """Render the motion as a GIF: each body as its inertia-equivalent box or plate, world
    axes, and a trail of every wing tip (the leaves' outer ends). Returns the path."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    boxes = {b: g for b, g in _boxes(result.meta).items() if f"pose/{b}" in result.data}
    if not boxes:
        raise ValueError("animate: the result has no poses with a model description to draw")
    idx = np.unique(np.linspace(0, len(result.t) - 1, min(frames, len(result.t))).astype(int))
    poses = {b: result.pose(b) for b in boxes}
    allpts = np.concatenate([_box_faces(poses[b][k], *boxes[b][:3])[1] for b in boxes for k in idx[::4]])
    centre = 0.5 * (allpts.max(0) + allpts.min(0))
    half = 0.5 * (allpts.max(0) - allpts.min(0)).max() * 1.1
    tips = {b: np.array([poses[b][k][:3, :3] @ g[3] + poses[b][k][:3, 3] for k in range(len(result.t))])
            for b, g in boxes.items() if g[3] is not None}
    colors = plt.get_cmap("tab10")
    fig = plt.figure(figsize=(4.6, 4.6))
    ax = fig.add_subplot(projection="3d")

    def draw(j):
        k = idx[j]
        ax.cla()
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_zlabel("z")
        for a, e in enumerate(np.eye(3)):
            ax.plot(*np.c_[centre - half, centre - half + 0.3 * half * e], color="krgb"[a + 1], lw=1)
        for n, (b, g) in enumerate(boxes.items()):
            faces, _ = _box_faces(poses[b][k], *g[:3])
            ax.add_collection3d(Poly3DCollection(faces, facecolor=colors(n % 10), edgecolor="k",
                                                 linewidths=0.3, alpha=0.8))
        for b, trail in tips.items():
            ax.plot(*trail[max(0, k - 200):k + 1].T, lw=0.8, color="0.3")
        ax.set_title(title or f"{result.meta.get('model', '')}   t = {result.t[k]:.2f} s", fontsize=9)
        return []

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    path = Path(path)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return path


# -- standard views of a result -------------------------------------------------------------

def plot_result(result, what: str = "overview", bodies=None, joints=None):
    """A figure of a result: ``"joints"`` (angles and efforts), ``"body"`` (position and
    roll-pitch-yaw of the bodies, default the parent), ``"momentum"``, ``"energy"``
    (energies, work and the balance), or ``"overview"`` (joints, parent, energy balance)."""
    t = result.t
    joints = list(joints or [j for j in result.joints if not j.startswith("testbed.")])
    bodies = list(bodies or result.bodies[:1])

    def series(kind, names):
        out = {}
        for n in names:
            y = result[f"{kind}/{n}"]
            if y.ndim == 1:
                out[n] = y
            else:
                out.update({f"{n}[{k}]": y[:, k] for k in range(y.shape[1])})
        return out

    rpy = {f"{b} {a}": np.degrees(result.rpy(b)[:, k]) for b in bodies for k, a in enumerate(("roll", "pitch", "yaw"))}
    pos = {f"{b} {a}": result.position(b)[:, k] for b in bodies for k, a in enumerate("xyz")}
    energy = {"kinetic": result.kinetic(), "potential": result.potential(), "work": result.work()}
    panels = {
        "joints": [("joint angle", series("q", joints)), ("effort", series("effort", joints))],
        "body": [("position [m]", pos), ("attitude [deg]", rpy)],
        "momentum": [(f"momentum of {b}", {n: result.momentum(b)[:, k] for k, n in
                                          enumerate(("Lx", "Ly", "Lz", "px", "py", "pz"))}) for b in bodies],
        "energy": [("energy [J]", energy), ("E - E0 - work [J]", {"balance": result.energy_balance()})],
    }
    panels["overview"] = [panels["joints"][0], panels["body"][1], panels["energy"][1]]
    if what not in panels:
        raise ValueError(f"plot: what must be one of {sorted(panels)}, got {what!r}")
    return time_plots(t, panels[what], f"{result.meta.get('model', '')}: {what}")
