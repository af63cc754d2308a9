"""Bodies are drawn as the solids their inertia was built from: carried through frame changes,
described with the model, saved with a result, and rendered into a small GIF."""
import json

import numpy as np
import pytest

import base_flapping
import phocp as ph
from phocp.outputs import cli, viz
from phocp import inertia, lie


def _axis_of(G):
    """The principal axis of G's rotational inertia whose moment differs from the other two."""
    ev, Q = np.linalg.eigh(inertia.rotational(G))
    odd = 0 if abs(ev[1] - ev[2]) < abs(ev[0] - ev[1]) else 2
    return Q[:, odd]


def test_solid_follows_shift_rotate_transform():
    """After any frame change the solid sits at G's centre of mass, its axis along G's
    symmetry axis: two independent computations of where the body is."""
    rng = np.random.default_rng(4)
    G = inertia.cylinder(2.0, 0.05, 0.4, axis="x")
    moved = [inertia.shift(G, (0.1, -0.2, 0.3)),
             inertia.rotate(G, lie.rpy_to_R(rng.normal(size=3))),
             inertia.transform(G, lie.homogeneous(lie.rpy_to_R(rng.normal(size=3)), rng.normal(size=3)))]
    for G_b in moved:
        (s,) = inertia.solids(G_b)
        assert s.kind == "cylinder" and np.allclose(s.size, (0.1, 0.1, 0.4))
        assert np.allclose(s.pose[:3, 3], inertia.com(G_b))
        assert np.isclose(abs(s.pose[:3, 2] @ _axis_of(G_b)), 1.0)
    assert np.allclose(inertia.solids(inertia.shift(G, (0, 0.2, 0)))[0].pose[:3, 3], (0, -0.2, 0))


def test_every_builder_carries_its_solid():
    kinds = {"point": inertia.point(1.0), "ellipsoid": inertia.sphere(1.0, 0.1), "box": inertia.box(1, (1, 2, 3)),
             "rod": inertia.rod(1.0, 1.0, axis="y"), "plate": inertia.plate(1.0, 0.5, 0.2, "z", "x")}
    for kind, G in kinds.items():
        assert [s.kind for s in inertia.solids(G)] == [kind]
    assert np.allclose(inertia.solids(kinds["plate"])[0].size, (0.2, 0.0, 0.5))
    assert np.allclose(inertia.solids(kinds["rod"])[0].pose[:3, 2], (0, 1, 0))
    assert inertia.solids(inertia.massless()) == () and inertia.solids(inertia.from_parts(1.0)) == ()


def test_arithmetic_drops_the_solid_and_combine_keeps_the_parts():
    G = inertia.plate(0.1, 0.5, 0.2)
    for other in (G + 0, 2 * G, G @ np.eye(6), np.copy(G), G[:3, :3], np.asarray(G)):
        assert inertia.solids(other) == () and type(other) is np.ndarray
    assert len(inertia.solids(G.copy())) == 1
    written = G.copy()
    written[0, 0] = 1.0
    assert inertia.solids(written) == ()
    both = inertia.combine(G, inertia.shift(inertia.sphere(1.0, 0.1), (0, 0.3, 0)))
    assert np.allclose(both, np.asarray(G) + inertia.shift(inertia.sphere(1.0, 0.1), (0, 0.3, 0)))
    assert [s.kind for s in inertia.solids(both)] == ["plate", "ellipsoid"]
    assert inertia.solids(inertia.combine(G, np.asarray(G))) == ()


def test_shapes_reach_describe_and_survive_save_load(tmp_path):
    res = ph.simulate(base_flapping.build(), 0.1, 0.02)
    back = ph.load_result(res.save(tmp_path / "run"))
    bodies = {b["name"]: b for b in back.meta["model_description"]["bodies"]}
    (body,) = bodies["body"]["shape"]
    assert body["kind"] == "cylinder" and np.allclose(body["size"], (0.3, 0.3, 0.7))
    assert np.allclose(np.asarray(body["pose"])[:3, 2], (1, 0, 0))     # along the body's x
    assert [s["kind"] for s in bodies["wing_L"]["shape"]] == ["plate"]


def _model():
    m = ph.Model("shapes", gravity=0)
    m.parent("body", inertia=np.asarray(inertia.box(1.0, (0.3, 0.1, 0.05))))     # a raw matrix
    m.child("link", "body", ph.Revolute((0, 0, 1), (0.15, 0, 0)), inertia.massless(), pose=ph.pose((0.15, 0, 0)))
    m.child("rod", "link", ph.Revolute((0, 0, 1)), inertia.shift(inertia.rod(0.1, 0.2), (-0.1, 0, 0)))
    m.child("ball", "body", ph.Revolute((0, 0, 1), (-0.15, 0, 0)), inertia.point(0.1), pose=ph.pose((-0.3, 0, 0)))
    m.child("fin", "body", ph.Fixed(), np.asarray(inertia.plate(0.01, 0.1, 0.05)),
            pose=ph.pose((0, 0, 0.1)), shape=inertia.Solid("plate", (0.05, 0.1, 0.0)))
    return m


def test_drawing_falls_back_to_the_equivalent_box():
    """A raw-matrix body is drawn as the box of its inertia; a massless one not at all; a
    ``shape=`` given for a raw matrix is used; old descriptions without shapes still draw."""
    desc = _model().describe()
    shapes = {b["name"]: b["shape"] for b in desc["bodies"]}
    assert shapes["body"] is None and shapes["link"] is None and shapes["ball"][0]["kind"] == "point"
    drawn = viz._drawing({"model_description": desc})
    assert set(drawn) == {"body", "rod", "ball", "fin"}
    (box,) = drawn["body"][0]
    assert box.kind == "box" and np.allclose(sorted(box.size), (0.05, 0.1, 0.3))
    assert np.isclose(np.linalg.det(box.pose[:3, :3]), 1.0)
    assert drawn["fin"][0][0].kind == "plate"
    assert np.allclose(drawn["rod"][1], (0.2, 0, 0))       # the rod's far end is its tip
    for b in desc["bodies"]:
        del b["shape"]
    old = viz._drawing({"model_description": desc})
    assert [s.kind for s in old["rod"][0]] == ["box"] and [s.kind for s in old["ball"][0]] == ["point"]


def test_bad_shapes_are_reported():
    m = ph.Model("hints")
    m.parent("body", inertia.sphere(1.0, 0.1), shape={"sphere": 0.1})
    m.child("wing", "body", ph.Revolute((1, 0, 0)), inertia.plate(0.1, 0.3, 0.1), shape="plate")
    with pytest.raises(ph.ModelError, match="'body': shape must be") as err:
        m.validate()
    assert "'wing': shape must be" in str(err.value)


def test_animate_writes_a_small_gif(tmp_path):
    m = _model()
    t = np.linspace(0, 1, 11)
    H = lambda k, b: lie.homogeneous(lie.rpy_to_R((0, 0, 0.3 * k)), (0.02 * k, 0, 0)) @ (
        np.asarray(m.body(b).pose) if m.body(b).parent == "body" else np.eye(4))
    data = {f"pose/{b}": np.array([H(k, b) for k in range(len(t))]) for b in ("body", "link", "ball", "fin")}
    data["pose/rod"] = data["pose/link"]
    res = ph.Result(t, data, {"model": "shapes", "model_description": m.describe()})
    viz.use_backend(False)
    path = viz.animate(res, tmp_path / "animation.gif", frames=6)
    from PIL import Image
    with Image.open(path) as im:
        assert im.n_frames == 6
    assert 0 < path.stat().st_size < 1_000_000


def test_cli_re_renders_a_saved_result_also_one_saved_before_shapes(tmp_path, capsys):
    m = _model()
    t = np.linspace(0, 1, 5)
    data = {f"pose/{b}": np.repeat(np.eye(4)[None], len(t), 0) for b in m.names}
    res = ph.Result(t, data, {"model": "shapes", "model_description": m.describe()})
    res.save(tmp_path / "result")
    meta = json.loads((tmp_path / "result.json").read_text())
    for b in meta["model_description"]["bodies"]:
        del b["shape"]
    (tmp_path / "result.json").write_text(json.dumps(meta))
    assert cli.main(["animate", str(tmp_path), "--frames", "3"]) == 0
    assert (tmp_path / "animation.gif").stat().st_size < 1_000_000
    assert cli.main(["animate", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err


def _flapping(f=2.0, T=3.0, n=601):
    """A result whose wing joint beats at f Hz, on a stand that moves along x at 0.5 m/s."""
    t = np.linspace(0, T, n)
    q = {"q/wing": 0.8 * np.sin(2 * np.pi * f * t) + 0.2 * np.sin(4 * np.pi * f * t), "q/testbed.x": 0.5 * t}
    return ph.Result(t, q, {"model": "flap"})


def test_beat_period_is_the_fundamental_of_the_joint_motion():
    assert viz.beat_period(_flapping(f=2.0)) == pytest.approx(0.5, rel=1e-9)
    assert viz.beat_period(_flapping(f=2.5, T=0.4, n=321)) == pytest.approx(0.4)   # one beat
    t = np.linspace(0, 2, 401)   # a stronger second harmonic (a bat's wrist) still beats at 2 Hz
    wrist = ph.Result(t, {"q/wrist": 0.5 * np.sin(4 * np.pi * t) + 0.8 * np.sin(8 * np.pi * t)})
    assert viz.beat_period(wrist) == pytest.approx(0.5)
    still = ph.Result(np.linspace(0, 1, 11), {"q/wing": np.zeros(11)})
    assert viz.beat_period(still) is None


def test_frames_are_tied_to_the_wingbeat_and_the_window():
    res = _flapping(f=2.0)                       # period 0.5 s
    t, period = viz.frame_times(res)
    assert period == pytest.approx(0.5) and len(t) == 72 and np.allclose(np.diff(t), 0.5 / 24)
    t, _ = viz.frame_times(res, start=1.0, stop=1.5, per_beat=12)
    assert len(t) == 13 and t[0] == 1.0 and t[-1] == pytest.approx(1.5)
    t, period = viz.frame_times(res, frames=5)
    assert period is None and np.allclose(t, np.linspace(0, 3, 5))
    for bad in (dict(start=2.0, stop=1.0), dict(stop=4.0), dict(per_beat=0)):
        with pytest.raises(ValueError, match="animate: "):
            viz.frame_times(res, **bad)


def test_camera_follows_the_parent_or_frames_the_whole_motion():
    parent = np.array([[0.1 * k, 0.0, 0.0] for k in range(5)])
    points = {k: parent[k] + np.array([[0.2, 0, 0], [-0.1, 0.05, 0]]) for k in range(5)}
    centre, half = viz._camera(points, parent)
    assert all(np.array_equal(centre[k], parent[k]) for k in range(5)) and half == pytest.approx(0.22)
    centre, half = viz._camera(points)
    assert np.allclose(centre[0], centre[4]) and np.allclose(centre[0], (0.25, 0.025, 0))
    assert half == pytest.approx(1.1 * 0.35)


def test_animation_is_640_px_with_24_frames_per_beat(tmp_path):
    m = _model()
    beat = _flapping(f=2.0, T=0.5, n=101)
    data = {f"pose/{b}": np.repeat(np.asarray(m.body(b).pose)[None], 101, 0) for b in ("body", "link", "ball", "fin")}
    data["pose/rod"] = data["pose/link"]
    data["q/wing"] = beat.q("wing")
    res = ph.Result(beat.t, data, {"model": "shapes", "model_description": m.describe()})
    viz.use_backend(False)
    path = viz.animate(res, tmp_path / "a.gif")
    from PIL import Image
    with Image.open(path) as im:
        assert im.size == (640, 640) and im.n_frames == 25      # t = 0, T/24, ..., T
    with pytest.warns(UserWarning, match="samples per wingbeat"):
        viz.animate(res.subset(every=10), tmp_path / "b.gif", max_frames=4)


def test_a_label_keeps_its_colour_across_panels_and_no_two_labels_share_one():
    t = np.linspace(0, 1, 5)
    fig = viz.overlay([("a [m]", {"optimum": (t, t), "hand": (t, 2 * t)}),
                       ("b [m]", {"optimum at the hand yaw": (t, t), "optimum": (t, 3 * t)})],
                      xlabel="shoulder [deg]")
    colour = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            colour.setdefault(line.get_label(), set()).add((line.get_color(), line.get_linestyle()))
    assert all(len(c) == 1 for c in colour.values())
    assert len({next(iter(c)) for c in colour.values()}) == 3
    assert fig.axes[-1].get_xlabel() == "shoulder [deg]"


def test_overlay_marks_the_points_of_a_sparse_map_only():
    """A map over three speeds shows its three points; a time series and a constant
    reference line are drawn as lines."""
    import numpy as np
    from phocp.outputs import viz
    s, t = np.array([1.0, 3.0, 5.0]), np.linspace(0, 1, 200)
    fig = viz.overlay([("share", {"map": (s, [0.97, 0.86, -0.14]), "reference": (s, np.full(3, 0.5))}),
                       ("signal", {"motion": (t, np.sin(t))})], xlabel="speed [m/s]")
    marks = {line.get_label(): line.get_marker() for ax in fig.axes for line in ax.get_lines()}
    assert marks == {"map": "o", "reference": "None", "motion": "None"}, marks


def test_no_axis_label_is_cut_at_the_figures_edge(tmp_path):
    """robird_flight's trim plot: the first tight layout made the panels taller, the height
    panel's ticks went from 0.05 to 0.025 steps with a digit more, and its label was cut at
    the figure's left edge. Every label must lie inside the saved figure."""
    t = np.linspace(0, 0.25, 201)
    wave = np.sin(8 * np.pi * t)
    fig = viz.overlay([("voltage [V]", {"optimum": (t, 20 + 17 * wave)}),
                       ("wing angle [deg]", {"left wing": (t, 30 * wave)}),
                       ("body pitch [deg]", {"trim": (t, -5 + 3.6 * wave)}),
                       ("height [m]", {"trim": (t, 0.048 + 0.0675 * np.sin(8 * np.pi * t - 0.3))})],
                      "a trim over one wingbeat")
    fig.canvas.draw()
    for ax in fig.axes:
        box = ax.yaxis.label.get_window_extent()
        assert box.x0 >= 0, f"{ax.get_ylabel()!r} starts {box.x0:.0f} px left of the figure"
    viz.save(fig, tmp_path / "trim.png")
