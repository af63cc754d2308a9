"""Result: a simulated (or optimised) motion on a time grid, read by name; save and load.

Everything is stored as named arrays whose first axis is time: ``pose/<body>`` (N, 4, 4)
``H_0_c``; ``twist/<body>`` (N, 6) ``T_c``; ``momentum/<body>`` (N, 6) ``G_c T_c`` in the
body frame and ``momentum_world/<body>`` about the world origin; ``q/<joint>``,
``qdot/<joint>``, ``qddot/<joint>``, ``effort/<joint>`` and ``power_residual/<joint>`` (N,);
``kinetic``/``potential`` per body and in total; ``power/<joint>`` (what each drive books:
its power less what its potential stores), ``power_ext/<body>`` (external wrenches),
``power_air/<body>`` (the air's, less what added mass stores), and ``work``, their integral
since t = 0; ``aero_wrench/<body>`` (N, 6) and ``aero_power/<body>`` the air's wrench (body frame,
about the body's origin) and power on a body with surfaces (:mod:`phocp.aero`), with
``air_force/<body>`` and ``air_moment/<body>`` (N, 3) its force and its moment about the
model's centre of mass in the world frame, and ``air_force``, ``air_moment`` their sums. A joint is named after the body it carries; the test bed's stand
coordinates are ``testbed.x`` ... ``testbed.rx``.
"""
from __future__ import annotations

import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from .flight import flight_lines

__all__ = ["Result", "load_result"]

_FORMAT = "phocp-result-1"


class Result:
    """Named time series of one run. ``meta`` records the model, settings and status."""

    def __init__(self, t, data: dict, meta: dict | None = None, more=None):
        """``more``: a function returning further named arrays, called the first time the
        data are read (a simulation's outputs are computed when first asked for, so a run
        that needs only its states does not pay for them)."""
        self.t = np.asarray(t, dtype=float)
        self._data = {k: np.asarray(v) for k, v in data.items()}
        self._more = more
        self.meta = dict(meta or {})

    @property
    def data(self) -> dict:
        """Every named array (``x``, ``z``, ``u`` and the outputs)."""
        if self._more is not None:
            more, self._more = self._more, None
            self._data.update({k: np.asarray(v) for k, v in more().items()})
        return self._data

    # -- access ------------------------------------------------------------------------
    def __getitem__(self, key: str) -> np.ndarray:
        try:
            return self.data[key]
        except KeyError:
            kind = key.split("/")[0]
            have = sorted(k.split("/", 1)[1] for k in self.data if k.startswith(kind + "/"))
            raise KeyError(f"result has no {key!r}; {kind} is known for {have}") from None

    def names(self, kind: str) -> list[str]:
        """The bodies or joints a quantity is recorded for, e.g. ``names("q")``."""
        return [k.split("/", 1)[1] for k in self.data if k.startswith(kind + "/")]

    @property
    def bodies(self) -> list[str]:
        """The bodies with a recorded pose (the model's names; the parent first)."""
        return self.names("pose")

    @property
    def joints(self) -> list[str]:
        """The joints with recorded coordinates, test-bed coordinates ``testbed.x`` ... ``testbed.rz`` included."""
        return self.names("q")

    def pose(self, body: str) -> np.ndarray:
        """(N, 4, 4) pose of the body in the world, ``H_0_c``."""
        return self[f"pose/{body}"]

    def position(self, body: str) -> np.ndarray:
        """(N, 3) world position of the body frame's origin."""
        return self.pose(body)[:, :3, 3]

    def rpy(self, body: str) -> np.ndarray:
        """(N, 3) roll, pitch, yaw (rad) of the body, as :func:`phocp.pose` takes them;
        yaw is unwrapped in time."""
        R = self.pose(body)[:, :3, :3]
        roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
        pitch = np.arctan2(-R[:, 2, 0], np.hypot(R[:, 2, 1], R[:, 2, 2]))
        yaw = np.unwrap(np.arctan2(R[:, 1, 0], R[:, 0, 0]))
        return np.stack([roll, pitch, yaw], axis=1)

    def twist(self, body: str) -> np.ndarray:
        """(N, 6) body twist ``T_c = (omega, v)`` in the body's own frame."""
        return self[f"twist/{body}"]

    def momentum(self, body: str, frame: str = "body") -> np.ndarray:
        """(N, 6) momentum ``G T`` (angular, linear): in the body frame, or the world's."""
        if frame not in ("body", "world"):
            raise ValueError(f"momentum: frame must be 'body' or 'world', got {frame!r}")
        return self[f"momentum/{body}" if frame == "body" else f"momentum_world/{body}"]

    def centre_of_mass(self, model=None) -> np.ndarray:
        """(N, 3) world centre of mass of the whole tree (masses and centres from ``model``,
        or from the model description saved with the result)."""
        from ..maths import inertia
        bodies = ([(b.name, np.asarray(b.inertia, float)) for b in model.bodies] if model is not None
                  else [(b["name"], np.asarray(b["inertia"], float))
                        for b in self.meta["model_description"]["bodies"]])
        total = sum(inertia.mass(G) for _, G in bodies)
        return sum(inertia.mass(G) * (self.pose(n) @ np.append(inertia.com(G), 1.0))[:, :3]
                   for n, G in bodies) / total

    def total_momentum(self) -> np.ndarray:
        """(N, 6) world momentum of the whole tree about the world origin."""
        return sum(self.momentum(b, "world") for b in self.bodies)

    def q(self, joint: str) -> np.ndarray:
        """(N,) or (N, dof) coordinates of the joint (rad, or m for a sliding one), 0 at the pose given."""
        return self[f"q/{joint}"]

    def qdot(self, joint: str) -> np.ndarray:
        """(N,) or (N, dof) rates of the joint's coordinates."""
        return self[f"qdot/{joint}"]

    def qddot(self, joint: str) -> np.ndarray:
        """(N,) or (N, dof) accelerations of the joint's coordinates."""
        return self[f"qddot/{joint}"]

    def effort(self, joint: str) -> np.ndarray:
        """(N,) the joint's actuator effort: the drive's, or what a prescribed motion takes."""
        return self[f"effort/{joint}"]

    def power_balance(self, joint: str | None = None) -> np.ndarray:
        """Actuator + parent-port + child-port power into the joint: zero (to round-off).
        With no joint named: the largest absolute residual over all joints, per time."""
        if joint is not None:
            return self[f"power_residual/{joint}"]
        rows = [np.abs(self[f"power_residual/{j}"]) for j in self.joints]
        return np.max(rows, axis=0) if rows else np.zeros_like(self.t)

    def aero_wrench(self, body: str) -> np.ndarray:
        """(N, 6) wrench ``(tau, f)`` of the air on the body, in the body frame, about its
        origin (strips, and with added mass the fluid's inertial response)."""
        return self[f"aero_wrench/{body}"]

    def aero_power(self, body: str) -> np.ndarray:
        """(N,) power of the air on the body, ``T . W_air``."""
        return self[f"aero_power/{body}"]

    def reaction(self) -> np.ndarray:
        """(N, 6) wrench of the test bed on the parent, in the parent's frame."""
        return self["reaction"]

    def kinetic(self, body: str | None = None) -> np.ndarray:
        """Kinetic energy (J): of the whole model, or of ``body``."""
        return self["kinetic" if body is None else f"kinetic/{body}"]

    def potential(self, body: str | None = None) -> np.ndarray:
        """Gravity's potential energy (and the body's joint spring's)."""
        return self["potential" if body is None else f"potential/{body}"]

    def energy(self) -> dict:
        """Kinetic + potential energy: ``{body: E_body(t), ..., "total": E(t)}``; the total
        also holds what motors store (rotor and inductance)."""
        out = {b: self.kinetic(b) + self.potential(b) for b in self.bodies}
        out["total"] = self.kinetic() + self.potential() + self["stored"]
        return out

    def work(self) -> np.ndarray:
        """Work done on the model by drives and external wrenches since t = 0."""
        return self["work"]

    def energy_balance(self) -> np.ndarray:
        """``E(t) - E(0) - work(t)``: zero up to the integration error."""
        E = self.energy()["total"]
        return E - E[0] - self.work()

    def plot(self, what: str = "overview", **kw):
        """A matplotlib figure of this result (see :func:`phocp.viz.plot_result`)."""
        from ..outputs.viz import plot_result
        return plot_result(self, what, **kw)

    def plot_kinds(self) -> list[str]:
        """The kinds :meth:`plot` can draw from the data this result holds."""
        from ..outputs.viz import plot_kinds
        return plot_kinds(self)

    def show(self, path=None, **kw):
        """An interactive 3D view of this result in the browser (see :func:`phocp.viewer.show`):
        shown inline in a notebook, else written to ``path`` (default ``view.html``)."""
        from ..outputs.viewer import show
        return show(self, path, **kw)

    def summary(self) -> str:
        """A few lines saying what this result is."""
        m = self.meta
        lines = [f"{m.get('model', '?')}: {len(self.t)} samples over t = "
                 f"[{self.t[0]:g}, {self.t[-1]:g}] s, status {m.get('status', '?')}",
                 f"  bodies: {', '.join(self.bodies)}", f"  joints: {', '.join(self.joints)}"]
        if "kinetic" in self.data:
            peak = max(np.abs(self.kinetic()).max(), 1e-300)
            lines.append(f"  peak kinetic energy {peak:.4g} J, energy balance "
                         f"{np.abs(self.energy_balance()).max() / peak:.2g} of it")
        lines += self._air_lines() + flight_lines(self)
        lines += self._limit_lines()
        for joint, note in m.get("handover", {}).items():
            lines.append(f"  control {joint}: {note}")
        terms = m.get("objective_terms", [])   # an optimum: its objective term by term
        if terms:
            width = max(len(t["term"]) for t in terms)
            lines.append(f"  objective {m.get('objective', sum(t['value'] for t in terms)):.6g}, by term "
                         f"(share: of the sum of |value|):")
            lines += [f"    {t['term']:<{width}}  {t['value']:12.6g}  {100 * t['share']:6.2f} %" for t in terms]
        if "steps" in m:   # a simulation: how hard its integrator worked
            c = m.get("counters", {})
            did = [f"{m['steps']} steps"] + [f"{c[k]} {what}" for k, what in (
                ("nfevals", "evaluations"), ("nlinsetups", "Newton set-ups")) if c.get(k)]
            lines.append(f"  {m.get('method', '?')}{' (C)' if m.get('compiled') else ''}: {', '.join(did)}")
        for k in ("rtol", "atol", "wall_time_s"):
            if k in m:
                lines.append(f"  {k} = {m[k]:g}")
        return "\n".join(lines)

    def weight(self) -> float:
        """The whole model's weight (N), from the model description saved with the result."""
        from ..maths import inertia
        desc = self.meta.get("model_description", {})
        return float(desc.get("gravity") or 0.0) * sum(inertia.mass(np.asarray(b["inertia"], float))
                                                       for b in desc.get("bodies", ()))

    def _air_lines(self) -> list[str]:
        """The air's mean world force and moment (about the centre of mass) over the run."""
        if "air_force" not in self.data:
            return []
        fmt = lambda v: "(" + ", ".join(f"{x:.4g}" for x in v) + ")"  # noqa: E731
        F, M, W = self["air_force"].mean(axis=0), self["air_moment"].mean(axis=0), self.weight()
        lines = [f"  mean air force (world) {fmt(F)} N, moment about the centre of mass {fmt(M)} N m"
                 + (f"; weight {W:.4g} N, mean lift {F[2] / W:.3g} of it" if W > 0 else "")]
        lines += [f"    {b}: force {fmt(self[f'air_force/{b}'].mean(axis=0))} N, moment "
                  f"{fmt(self[f'air_moment/{b}'].mean(axis=0))} N m" for b in self.names("air_force")]
        return lines

    def _limit_lines(self) -> list[str]:
        """Each joint limit the run crossed (``meta["limit_crossings"]``, from :func:`phocp.simulate`)."""
        return [f"  {_crossing_text(c)}" for c in self.meta.get("limit_crossings", [])]

    def __repr__(self):
        return f"<Result {self.meta.get('model', '?')}: {len(self.t)} samples, " \
               f"t_final={self.t[-1] if len(self.t) else 0:g}, {self.meta.get('status', '?')}>"

    # -- persistence -------------------------------------------------------------------
    def subset(self, kinds=None, every: int = 1) -> "Result":
        """A lighter copy: only quantities of the given kinds (e.g. ``("pose", "q")``), every
        ``every``-th sample (the last one always kept)."""
        idx = np.unique(np.r_[np.arange(0, len(self.t), max(1, int(every))), len(self.t) - 1])
        keep = {k: v[idx] for k, v in self.data.items()
                if kinds is None or k.split("/")[0] in kinds}
        return Result(self.t[idx], keep, dict(self.meta, subset={"kinds": kinds, "every": every}))

    def save(self, path) -> Path:
        """Write ``path.npz`` (arrays) and ``path.json`` (metadata); each file is written to a
        temporary name and renamed, so a half-written result never replaces a good one."""
        path = Path(path)
        if path.suffix in (".npz", ".json"):
            path = path.with_suffix("")
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = dict(self.meta, format=_FORMAT, keys=sorted(self.data))
        _atomic(path.with_suffix(".npz"), lambda f: np.savez_compressed(f, t=self.t, **{
            k.replace("/", "|"): v for k, v in self.data.items()}))
        _atomic(path.with_suffix(".json"),
                lambda f: f.write(json.dumps(meta, indent=1, default=_jsonable).encode()))
        return path


def _crossing_text(c: dict) -> str:
    """One crossing of ``meta["limit_crossings"]`` in words."""
    return (f"{c['joint']}: {c['quantity']} passes its limit {c['limit']:g} at t = {c['time_s']:g} s "
            f"({c['value']:.6g} there; {c['samples']} samples outside)")


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    return str(o)


def _atomic(target: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=target.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        os.unlink(tmp)
        raise


def load_result(path) -> Result:
    """Read a result written by :meth:`Result.save` (give the path with or without suffix,
    or a directory holding ``result.npz``)."""
    path = Path(path)
    if path.is_dir():
        path = path / "result"
    if path.suffix in (".npz", ".json"):
        path = path.with_suffix("")
    npz, js = path.with_suffix(".npz"), path.with_suffix(".json")
    for f in (npz, js):
        if not f.exists():
            raise FileNotFoundError(f"load_result: {f} does not exist (a result is a .npz "
                                    f"and a .json written by Result.save)")
    try:
        meta = json.loads(js.read_text())
    except (ValueError, OSError) as exc:
        raise ValueError(f"load_result: cannot read {js} as JSON: {exc}") from None
    if not zipfile.is_zipfile(npz):
        raise ValueError(f"load_result: {npz} is not an .npz archive (truncated, or not written "
                         f"by Result.save)")
    try:
        with np.load(npz, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (ValueError, OSError, zipfile.BadZipFile) as exc:
        raise ValueError(f"load_result: cannot read {npz}: {exc}") from None
    if meta.get("format") != _FORMAT or "t" not in arrays:
        raise ValueError(f"load_result: {path} is not a phocp result (format "
                         f"{meta.get('format')!r}, expected {_FORMAT!r})")
    t = arrays.pop("t")
    return Result(t, {k.replace("|", "/"): v for k, v in arrays.items()}, meta)
