"""Bodies are drawn as the solids their inertia was built from: carried through frame changes,
described with the model, saved with a result, and rendered into a small GIF."""
import json

import numpy as np
import pytest

import base_flapping
import phocp as ph
from phocp import cli, inertia, lie, viz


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
