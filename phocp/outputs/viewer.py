"""An interactive 3D view of a result in the browser: one self-contained HTML file.

The page draws each body as its solids (as :mod:`phocp.outputs.viz` does in the GIF), the world axes
and a ground grid, the wing tips' trails and, when the result holds them, arrows for the joint
wrenches (``wrench/<body>``) and the air's (``aero_wrench/<body>``); it has play/pause, a time
slider, a speed choice and an orbit camera that can follow the parent. It is drawn with
three.js, bundled into ``phocp/outputs/assets/three.min.js`` (see ``assets/README.md``) and written
into the page with the motion, so the file opens offline and needs nothing but a browser.

The motion is stored as integers, each frame as its difference from the one before:
positions in steps of ``pos_step`` metres (1e-4 of the model's size) and unit quaternions in
steps of 1/``quat_step`` (1e-4 rad), between which the page interpolates; arrows in steps of
1/``arrow_step`` of the largest. At most 60 frames a second, 1000 in all and 250 000 numbers
of motion and arrows keep a page under 2 MB, however long the result and many its bodies
(three.js is 0.56 MB of it). That budget would alias a fast motion (60 frames a second are
20 a beat at 3 Hz, and fewer in a long page): a wing would jump or seem to stand still. So
the beat comes first: a page holds at least ``per_beat`` (20) frames per period of the
fastest oscillation of its solids, read from their poses (every sample, with a warning, if
the result holds fewer), and warns when it passes 5 MB.
"""
from __future__ import annotations

import html
import json
import re
import warnings
from importlib import resources
from pathlib import Path

import numpy as np

__all__ = ["write", "show", "scene", "html_page"]

_QUAT_STEP = 10000          # attitude to about 1e-4 rad
_ARROW_STEP = 250           # arrows to 0.4 % of the longest
_NUMBERS = 250_000          # at most this many numbers of motion and arrows in a page
_TRAIL_S = 1.0              # the tip trails show the last second
_STILL = 1e-3               # a body moving less than this of the model's size is still (< 1 px)
_LARGE = 5e6                # a page past this many bytes gets a warning
_WRENCHES = (("wrench", "joint"), ("aero_wrench", "air"))


def _frames(t, max_frames: int, fps: float, step: float = np.inf) -> np.ndarray:
    """Indices of the samples to store: every k-th, the smallest k that keeps to ``fps`` per
    second and ``max_frames`` in all, or the largest that keeps frames at most ``step``
    seconds apart if that is smaller (never below 1: every sample); the last sample always
    kept."""
    t = np.asarray(t, dtype=float)
    n = max(2, min(max_frames, int(np.floor((t[-1] - t[0]) * fps)) + 1))
    every = max(1, int(np.ceil((len(t) - 1) / (n - 1))))
    if len(t) > 1 and np.isfinite(step):
        every = max(1, min(every, int(np.floor(step / np.diff(t).max() * (1 + 1e-9)))))
    return np.unique(np.r_[np.arange(0, len(t), every), len(t) - 1])


def _points(solids) -> np.ndarray:
    """(M, 3) points that show how a body's solids move, in its frame: each solid's centre
    and the two ends of each of its axes."""
    ends = np.r_[np.zeros((1, 3)), np.eye(3), -np.eye(3)]
    return np.concatenate([(ends * np.asarray(s.size, float) / 2) @ s.pose[:3, :3].T + s.pose[:3, 3]
                           for s in solids])


def _fastest(t, H, drawing, parents) -> tuple[float, str] | None:
    """The period (s) of the fastest oscillation the page shows and the body that makes it,
    or None when nothing moves. Per body, its solids' points (:func:`_points`) relative to
    its nearest drawn ancestor (the root's: its attitude in the world), on a uniform grid,
    linear trend removed, Hann-windowed; its frequency is the peak of their summed power
    spectrum, refined to 1/20 of a bin; the fastest body's counts. A body moving less than
    ``_STILL`` of the model's size is left out. Read from the poses the page draws, so it
    holds for every result: prescribed, optimised or motor-driven, loaded or not."""
    t = np.asarray(t, dtype=float)
    if len(t) < 4 or not t[-1] > t[0]:
        return None
    grid = np.linspace(t[0], t[-1], len(t))
    tau, h = grid - grid[0], grid[1] - grid[0]
    uniform = np.allclose(t, grid, rtol=0, atol=1e-9 * (t[-1] - t[0]))
    start = np.concatenate([_points(s) @ H[b][0, :3, :3].T + H[b][0, :3, 3] for b, (s, _) in drawing.items()])
    size = float(np.ptp(start, axis=0).max())
    fastest = None
    for b, (solids, _) in drawing.items():
        a = parents.get(b)
        while a is not None and a not in drawing:
            a = parents.get(a)
        X_0 = np.einsum("kij,mj->kmi", H[b][:, :3, :3], _points(solids)) + H[b][:, None, :3, 3]
        X_a = X_0 - H[b][:, None, :3, 3] if a is None else \
            np.einsum("kji,kmj->kmi", H[a][:, :3, :3], X_0 - H[a][:, None, :3, 3])
        y = X_a.reshape(len(t), -1)
        if not uniform:
            y = np.stack([np.interp(grid, t, c) for c in y.T], axis=1)
        line = np.polyfit(tau, y, 1)
        y = y - np.outer(tau, line[0]) - line[1]
        if not np.ptp(y, axis=0).max() > _STILL * size:
            continue
        y = y * np.hanning(len(t))[:, None]
        k = 1 + int(np.argmax((np.abs(np.fft.rfft(y, axis=0)[1:]) ** 2).sum(axis=1)))
        f = (k + np.linspace(-0.5, 0.5, 21)) / (len(t) * h)
        power = (np.abs(np.exp(-2j * np.pi * np.outer(f, tau)) @ y) ** 2).sum(axis=1)
        period = 1 / float(f[np.argmax(power)])
        if fastest is None or period < fastest[0]:
            fastest = (period, b)
    return fastest


def _nice(x: float) -> float:
    """1, 2 or 5 times a power of ten, the nearest at or below x."""
    e = 10.0 ** np.floor(np.log10(x))
    return float(max(v for v in (1, 2, 5) if v * e <= x + 1e-12 * e) * e)


def _validate(max_frames, fps, per_beat) -> None:
    if not (isinstance(max_frames, (int, np.integer)) and max_frames >= 2):
        raise ValueError(f"view: max_frames must be an integer of at least 2, got {max_frames!r}")
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"view: fps must be a positive number, got {fps!r}")
    if not (isinstance(per_beat, (int, np.integer)) and per_beat >= 1):
        raise ValueError(f"view: per_beat must be an integer of at least 1, got {per_beat!r}")


def _framing(corners, H_root, n: int) -> dict:
    """Camera, grid and the quantisation step from where the solids are: the view frames the
    model at t = 0 (``centre``, ``half`` its largest half extent); the grid, one cell per
    about half of that, covers the parent's travel on the ground (z = 0, or below the
    lowest solid); the camera follows the parent at first if it travels farther than that."""
    first = corners(0)
    seen = np.concatenate([corners(k) for k in range(0, n, max(1, n // 40))])
    half = max(0.5 * float(np.ptp(first, axis=0).max()), 1e-3)
    travel = float(np.ptp(H_root[:, :2, 3], axis=0).max())
    step = _nice(half / 2)
    mid = 0.5 * (seen.min(0) + seen.max(0))
    return {"centre": np.round(0.5 * (first.max(0) + first.min(0)), 6).tolist(), "half": round(half, 6),
            "grid": {"step": step, "cells": int(min(200, max(4, 2 * np.ceil((0.5 * travel + 2 * half) / step)))),
                     "centre": [round(float(np.round(mid[0] / step) * step), 6),
                                round(float(np.round(mid[1] / step) * step), 6),
                                round(min(0.0, float(seen[:, 2].min())), 6)]},
            "follow": travel > half, "pos_step": _nice(half * 1e-4)}


def _motion(H_0_b, pos_step: float) -> list:
    """A body's poses as (x, y, z, qx, qy, qz, qw) integers per frame, less the frame before."""
    from scipy.spatial.transform import Rotation
    q = Rotation.from_matrix(H_0_b[:, :3, :3]).as_quat()                # x, y, z, w
    motion = np.c_[np.rint(H_0_b[:, :3, 3] / pos_step), np.rint(q * _QUAT_STEP)].astype(int)
    return np.diff(motion, axis=0, prepend=0).ravel().tolist()


def _arrows(result, names, H, idx, half: float) -> list:
    """Per body, source (joint, air) and part (moment, force) with data: the world vectors
    per frame, in steps of the largest of its source and part over all bodies, which is
    drawn 0.6 ``half`` long. ``wrench/<body>`` and ``aero_wrench/<body>`` are (moment,
    force) in the body's frame; the arrows start at the body frame's origin."""
    arrows = []
    for key, source in _WRENCHES:
        found = [(n, b) for n, b in enumerate(names) if f"{key}/{b}" in result.data]
        for part, cols in (("moment", slice(0, 3)), ("force", slice(3, 6))):
            v = {n: np.einsum("kij,kj->ki", H[b][:, :3, :3],
                              np.asarray(result[f"{key}/{b}"], dtype=float)[idx][:, cols])
                 for n, b in found}
            peak = max((float(np.linalg.norm(w, axis=1).max()) for w in v.values()), default=0.0)
            arrows += [{"body": n, "source": source, "part": part, "peak": peak,
                        "scale": 0.6 * half / _ARROW_STEP,
                        "v": np.rint(w / peak * _ARROW_STEP).astype(int).ravel().tolist()}
                       for n, w in v.items() if peak > 0 and np.abs(w).max() > 1e-3 * peak]
    return arrows


def scene(result, max_frames: int = 1000, fps: float = 60.0, per_beat: int = 20) -> dict:
    """What the page draws, as plain numbers: the bodies' solids and tips (from the model
    description saved with the result), their motion, the wrench arrows, the camera and
    the grid. The motion: at most ``fps`` frames a second and ``max_frames`` in all (and
    250 000 numbers), unless the motion needs more: at least ``per_beat`` frames per period
    of its fastest oscillation (:func:`_fastest`), or every sample of the result if it holds
    fewer (then with a warning)."""
    from .viz import _drawing, _solid_geometry
    _validate(max_frames, fps, per_beat)
    drawing = {b: d for b, d in _drawing(result.meta).items() if f"pose/{b}" in result.data}
    if not drawing:
        raise ValueError("view: the result has no poses of bodies with mass in its model "
                         "description to draw")
    names = list(drawing)
    parents = {b["name"]: b["parent"] for b in (result.meta.get("model_description") or {}).get("bodies", [])}
    fastest = _fastest(result.t, {b: result.pose(b) for b in names}, drawing, parents)
    step = np.inf if fastest is None else fastest[0] / per_beat
    if fastest is not None and np.diff(result.t).max() > step * (1 + 1e-9):
        warnings.warn(f"view: the result holds {fastest[0] / np.diff(result.t).max():.1f} samples per "
                      f"period of its fastest oscillation ({fastest[1]}'s, {fastest[0]:.3g} s), fewer "
                      f"than the {per_beat} frames asked: the page shows every sample (save it more "
                      f"densely)", stacklevel=2)
    per_frame = 7 * len(names) + 6 * sum(f"{key}/{b}" in result.data for key, _ in _WRENCHES for b in names)
    idx = _frames(result.t, min(max_frames, max(2, _NUMBERS // per_frame)), fps, step)
    H = {b: result.pose(b)[idx] for b in names}
    root = names[0]       # the description lists the parent first: the first body drawn

    def corners(k):
        """(M, 3) every corner of every solid at frame k, in the world."""
        placed = [_solid_geometry(H[b][k], s) for b, (solids, _) in drawing.items() for s in solids]
        return np.concatenate([np.concatenate(g) if isinstance(g, list) else g for g in placed])

    frame = _framing(corners, H[root], len(idx))
    bodies = [{"name": b, "solids": [{"kind": s.kind, "size": [round(float(v), 6) for v in s.size],
                                      "pose": np.round(s.pose, 6).ravel().tolist()} for s in solids],
               "tip": None if tip is None else np.round(tip, 6).tolist(),
               "motion": _motion(H[b], frame["pos_step"])} for b, (solids, tip) in drawing.items()]
    t = result.t[idx]
    return {"title": str(result.meta.get("model", "phocp result")), "t": np.round(t, 5).tolist(),
            "dt": float(np.median(np.diff(t))) if len(t) > 1 else 1.0, "bodies": bodies, "root": 0,
            "arrows": _arrows(result, names, H, idx, frame["half"]), **frame,
            "quat_step": _QUAT_STEP, "arrow_step": _ARROW_STEP, "trail_s": _TRAIL_S}


def _asset(name: str) -> str:
    return resources.files("phocp.outputs").joinpath("assets", name).read_text(encoding="utf-8")


def html_page(result, **kw) -> str:
    """The self-contained HTML page of a result (see :func:`scene` for the options)."""
    data = scene(result, **kw)
    parts = {"TITLE": html.escape(data["title"]),
             "ROOT": html.escape(data["bodies"][data["root"]]["name"]),
             "FOLLOW": " checked" if data["follow"] else "",
             "DATA": json.dumps(data, separators=(",", ":")).replace("</", "<\\/"),
             "THREE": _asset("three.min.js"), "VIEWER": _asset("viewer.js")}
    page = re.sub(r"__(TITLE|ROOT|FOLLOW|DATA|THREE|VIEWER)__", lambda m: parts[m.group(1)],
                  _asset("viewer.html"))
    size = len(page.encode("utf-8"))
    if size > _LARGE:
        warnings.warn(f"view: the page is {size / 1e6:.1f} MB ({len(data['t'])} frames of "
                      f"{len(data['bodies'])} bodies, kept for a fast motion's beat): a browser "
                      f"opens it slowly; a shorter result or fewer frames per beat (per_beat) make "
                      f"it smaller", stacklevel=2)
    return page


def write(result, path, **kw) -> Path:
    """Write the view of ``result`` to ``path`` (an ``.html`` file); returns the path."""
    from ..results.result import _atomic
    path = Path(path)
    page = html_page(result, **kw).encode("utf-8")
    path.parent.mkdir(parents=True, exist_ok=True)
    _atomic(path, lambda f: f.write(page))
    return path


def show(result, path=None, **kw):
    """Show the view: in a notebook (IPython running a kernel) inline, as a frame holding
    the page, returning None; elsewhere, or when ``path`` is given, write it (to ``path``,
    default ``view.html`` in the working directory) and return the path."""
    try:
        from IPython import get_ipython
        from IPython.display import HTML, display
    except ImportError:
        get_ipython = None
    in_kernel = get_ipython is not None and getattr(get_ipython(), "kernel", None) is not None
    if path is not None or not in_kernel:
        return write(result, path if path is not None else "view.html", **kw)
    page = html.escape(html_page(result, **kw))
    display(HTML(f'<iframe srcdoc="{page}" style="width:100%;height:520px;border:0"></iframe>'))
    return None
