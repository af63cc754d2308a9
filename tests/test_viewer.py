"""The browser view of a result: what it stores is the motion and the wrenches (read back
against the dynamics), and headless Chromium draws it, moving the wings and logging no error."""
import colorsys
import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import phocp as ph
from phocp.outputs import cli, viewer
from phocp import inertia, profiles

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
TIMES = (0.1, 0.35)


def _model(frequencies=(1.0, 1.0)):
    """A body sliding along x at 1 m/s on the test bed (mirror-image wings at one frequency
    pull it neither way), flapping two wings through about 110 degrees, under gravity:
    wing_L and wing_R at ``frequencies`` (Hz)."""
    m = ph.Model("flap_view", gravity=9.81)
    m.parent("body", inertia=inertia.cylinder(0.73, radius=0.15, length=0.70, axis="x"),
             twist=(0, 0, 0, 1.0, 0, 0))
    for side, s, f in (("L", 1.0, frequencies[0]), ("R", -1.0, frequencies[1])):
        m.child(f"wing_{side}", "body", ph.Revolute((-s, 0, 0), (0, s * 0.15, 0)),
                inertia.plate(0.01, span=0.5, chord=0.2, span_axis="y"), pose=ph.pose((0, s * 0.40, 0)),
                drive=ph.Velocity(profiles.sine(amplitude=6.0 * f, frequency=f)))
    return m.testbed(free=("x",))


@pytest.fixture(scope="module")
def res():
    return ph.simulate(_model(), 0.6, 0.005)


def _decoded(scene, n):
    """Body n's stored motion: (frames, 3) positions and (frames, 3, 3) attitudes."""
    m = np.cumsum(np.reshape(scene["bodies"][n]["motion"], (-1, 7)), axis=0).astype(float)
    x, y, z, w = (m[:, 3:] / scene["quat_step"]).T
    s = 2 / (x * x + y * y + z * z + w * w)    # the rotation of a quaternion, written out
    R = np.array([[1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
                  [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
                  [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)]])
    return m[:, :3] * scene["pos_step"], np.moveaxis(R, 2, 0)


def _scene_of(page):
    """The scene a written page embeds."""
    return json.loads(re.search(r'id="phocp-data">(.*?)</script>', page.read_text(), re.S).group(1))


def test_scene_stores_the_motion_to_its_quantisation(res):
    sc = viewer.scene(res, fps=50)
    t = np.asarray(sc["t"])
    assert np.allclose(t, res.t[::4])                                    # 50 per second
    idx = np.searchsorted(res.t, t - 1e-9)
    assert [b["name"] for b in sc["bodies"]] == ["body", "wing_L", "wing_R"] and sc["root"] == 0
    for n, b in enumerate(sc["bodies"]):
        p, R = _decoded(sc, n)
        H = res.pose(b["name"])[idx]
        assert np.abs(p - H[:, :3, 3]).max() <= 0.5 * sc["pos_step"] * (1 + 1e-9)
        assert np.abs(R - H[:, :3, :3]).max() < 3e-4            # quaternions to 1e-4
    tips = {b["name"]: b["tip"] for b in sc["bodies"]}
    assert tips["body"] is None and np.allclose(tips["wing_L"], (0, 0.25, 0))   # the span's end
    assert np.allclose(tips["wing_R"], (0, -0.25, 0))


def test_wrench_arrows_are_the_wings_newton_euler_wrench_in_the_world(res):
    """A wing's centre of mass is its frame's origin, so its joint's wrench is, in the world,
    force m (a - g) and moment R (J w' + w x J w): from the twist and its rate, not from
    the wrench the arrows were made of."""
    sc = viewer.scene(res, fps=50)
    idx = np.searchsorted(res.t, np.asarray(sc["t"]) - 1e-9)
    arrows = {(sc["bodies"][a["body"]]["name"], a["part"]): a for a in sc["arrows"]}
    assert {a["source"] for a in sc["arrows"]} == {"joint"}
    # the mirror-image wings' moments on the body cancel: the stand's moment is too small to draw
    assert set(arrows) == {("body", "force")} | {(b, p) for b in ("wing_L", "wing_R") for p in ("force", "moment")}
    G = inertia.plate(0.01, span=0.5, chord=0.2, span_axis="y")
    m, J = inertia.mass(G), inertia.rotational(G)
    for wing in ("wing_L", "wing_R"):
        R = res.pose(wing)[idx, :3, :3]
        w, v = res.twist(wing)[idx, :3], res.twist(wing)[idx, 3:]
        dw, dv = res[f"twist_rate/{wing}"][idx, :3], res[f"twist_rate/{wing}"][idx, 3:]
        force = m * (np.einsum("kij,kj->ki", R, dv + np.cross(w, v)) + [0, 0, 9.81])
        moment = np.einsum("kij,kj->ki", R, dw @ J.T + np.cross(w, w @ J.T))
        for part, exact in (("force", force), ("moment", moment)):
            a = arrows[(wing, part)]
            stored = np.reshape(a["v"], (-1, 3)) / sc["arrow_step"] * a["peak"]
            assert np.abs(stored - exact).max() <= 0.5 / sc["arrow_step"] * a["peak"] * (1 + 1e-6), (wing, part)
    # one scale per part: the stand carries the whole weight, far more than a wing's joint
    assert arrows[("body", "force")]["peak"] == arrows[("wing_L", "force")]["peak"] > 7


def test_scene_refuses_a_result_it_cannot_draw(res):
    with pytest.raises(ValueError, match="no poses of bodies"):
        viewer.scene(ph.Result(res.t, {"q/wing_L": res.q("wing_L")}, {}))
    with pytest.raises(ValueError, match="max_frames must be an integer of at least 2, got 1"):
        viewer.scene(res, max_frames=1)
    with pytest.raises(ValueError, match="fps must be a positive number, got 0"):
        viewer.scene(res, fps=0)
    with pytest.raises(ValueError, match="per_beat must be an integer of at least 1, got 0"):
        viewer.scene(res, per_beat=0)


def test_phocp_view_writes_a_small_page(res, tmp_path, capsys):
    res.subset(("pose",), 1).save(tmp_path / "result")
    assert cli.main(["view", str(tmp_path)]) == 0
    assert "three.js r187" in (tmp_path / "view.html").read_text()
    data = _scene_of(tmp_path / "view.html")
    assert data["arrows"] == [] and len(data["bodies"]) == 3
    assert res.show(tmp_path / "shown.html") == tmp_path / "shown.html"
    assert cli.main(["view", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_save_motion_writes_the_view_with_the_wrenches_unless_told_not_to(res, tmp_path):
    from phocp.outputs import report
    args = report.parse_args("flap_view", ["--quick", "--out", str(tmp_path / "a")])
    report.save_motion(args, res, samples=40)
    data = _scene_of(tmp_path / "a" / "view.html")
    assert np.allclose(data["t"], res.t[::4]) and len(data["arrows"]) == 5   # at most 60 a second
    args = report.parse_args("flap_view", ["--quick", "--no-view", "--out", str(tmp_path / "b")])
    report.save_motion(args, res, samples=40)
    assert (tmp_path / "b" / "animation.gif").exists() and not (tmp_path / "b" / "view.html").exists()


def test_show_in_a_notebook_displays_the_page_inline(res, monkeypatch, tmp_path):
    """With a kernel running, show() displays a frame holding the page and writes nothing."""
    import html
    import sys
    import types
    shown = []
    ipython = types.ModuleType("IPython")
    ipython.get_ipython = lambda: types.SimpleNamespace(kernel=object())
    display = types.ModuleType("IPython.display")
    display.HTML, display.display = str, shown.append
    monkeypatch.setitem(sys.modules, "IPython", ipython)
    monkeypatch.setitem(sys.modules, "IPython.display", display)
    monkeypatch.chdir(tmp_path)
    assert res.show() is None and not list(tmp_path.iterdir())
    (frame,) = shown
    page = html.unescape(re.fullmatch(r'<iframe srcdoc="(.*)" style=.*', frame, re.S).group(1))
    assert page == viewer.html_page(res)
    ipython.get_ipython = lambda: None        # IPython without a kernel: a file, as in a script
    assert res.show() == viewer.Path("view.html") and (tmp_path / "view.html").exists()


def test_the_bundle_has_every_three_class_the_viewer_uses():
    """viewer.js reads THREE.X only for the X that bundle/entry.js exports (else rebuild)."""
    assets = viewer.Path(viewer.__file__).parent / "assets"
    used = set(re.findall(r"THREE\.(\w+)", (assets / "viewer.js").read_text()))
    exported = set(re.findall(r"\b([A-Z]\w+)\b", (assets / "bundle" / "entry.js").read_text()))
    assert used <= exported, used - exported
    version = json.loads((assets / "bundle" / "package.json").read_text())["dependencies"]["three"]
    assert f"three@{version}" in (assets / "three.min.js").read_text()[:200]


def test_a_fast_wingbeat_gets_twenty_frames_a_beat_a_slow_one_sixty_a_second(tmp_path, recwarn):
    """Left wing at 25 Hz, right at 5 Hz, sampled every millisecond: 60 frames a second
    would be 2.4 a beat of the left wing (it would seem to jump or stand still); the page
    keeps at least 20 per beat of the fastest wing, also from a saved result holding only
    the poses (``phocp view``). The same model flapping at 1 Hz keeps 60 a second."""
    fast = ph.simulate(_model((25.0, 5.0)), 1.0, 1e-3)
    from phocp.outputs.viz import _drawing
    drawing = _drawing(fast.meta)
    period, body = viewer._fastest(fast.t, {b: fast.pose(b) for b in drawing}, drawing,
                                   {"body": None, "wing_L": "body", "wing_R": "body"})
    assert body == "wing_L" and abs(1 / period - 25) < 0.05     # the drive's, to 1/20 of a 1 Hz bin
    fast.subset(("pose",)).save(tmp_path / "result")
    assert cli.main(["view", str(tmp_path)]) == 0
    for page in (viewer.write(fast, tmp_path / "fast.html"), tmp_path / "view.html"):
        t = np.asarray(_scene_of(page)["t"])
        assert t[0] == 0 and t[-1] == 1 and np.diff(t).max() <= 1 / 25 / 20 + 1e-5, page   # t to 1e-5 s
        assert len(t) >= 20 * 25 and page.stat().st_size < 2e6
    assert not [w for w in recwarn if "view" in str(w.message)]
    slow = ph.simulate(_model((1.0, 1.0)), 1.0, 1e-3)
    t = np.asarray(_scene_of(viewer.write(slow, tmp_path / "slow.html"))["t"])
    assert np.allclose(t, np.r_[slow.t[::17], 1.0])                  # 60 a second, as before


def test_a_result_sampled_too_coarsely_for_its_beat_shows_every_sample_and_says_so():
    fast = ph.simulate(_model((25.0, 5.0)), 1.0, 1e-3).subset(every=4)      # 10 samples a beat
    with pytest.warns(UserWarning, match=r"holds 10\.0 samples per period of its fastest oscillation "
                                         r"\(wing_L's, 0\.04 s\), fewer than the 20 frames asked"):
        sc = viewer.scene(fast)
    assert np.allclose(sc["t"], fast.t)


def _tumbling(seconds: float, smooth: bool):
    """40 bodies in a chain with random wrenches, 100 samples a second: tumbling at random
    each sample (the worst case for the frame-to-frame differences the page stores), or
    ``smooth``: turning at up to 0.2 turns a second about random axes and swaying at up
    to 0.2 Hz (a slow motion)."""
    from scipy.spatial.transform import Rotation
    m = ph.Model("tumbling", gravity=0)
    m.parent("b0", inertia.box(1.0, (0.1, 0.2, 0.3)))
    for i in range(1, 40):
        m.child(f"b{i}", f"b{i - 1}", ph.Revolute((0, 0, 1)), inertia.plate(0.1, 0.3, 0.1), pose=ph.pose((0, 0.3 * i, 0)))
    rng = np.random.default_rng(3)
    t = np.linspace(0, seconds, int(100 * seconds) + 1)
    data = {}
    for b in m.names:
        H = np.tile(np.eye(4), (len(t), 1, 1))
        if smooth:
            w = rng.normal(size=3)
            w *= 2 * np.pi * 0.2 * rng.uniform() / np.linalg.norm(w)
            H[:, :3, :3] = (Rotation.from_rotvec(np.outer(t, w)) * Rotation.random(random_state=rng)).as_matrix()
            H[:, :3, 3] = rng.normal(size=3) * np.sin(2 * np.pi * 0.2 * rng.uniform(size=3) * t[:, None]
                                                      + rng.uniform(0, 2 * np.pi, 3))
        else:
            H[:, :3, :3] = Rotation.random(len(t), random_state=rng).as_matrix()
            H[:, :3, 3] = rng.normal(size=(len(t), 3))
        data[f"pose/{b}"], data[f"wrench/{b}"] = H, rng.normal(size=(len(t), 6))
    return ph.Result(t, data, {"model_description": m.describe()})


def test_a_slow_page_stays_under_two_megabytes_however_many_bodies_and_seconds(tmp_path, recwarn):
    """20 s of flapping at 1 Hz, 100 samples a second; then 40 bodies tumbling slowly with
    random wrenches: 250 000 numbers of motion and arrows (480 frames of 520) bound it."""
    long = ph.simulate(_model(), 20.0, 0.01)
    assert viewer.write(long, tmp_path / "flap.html").stat().st_size < 2e6
    tumbling = _tumbling(20.0, smooth=True)
    page = viewer.write(tumbling, tmp_path / "tumbling.html")
    assert page.stat().st_size < 2e6, page.stat().st_size
    assert np.allclose(_scene_of(page)["t"], tumbling.t[::5])       # every 5th: 401 frames
    assert not [w for w in recwarn if "view" in str(w.message)]


def test_a_page_past_five_megabytes_warns_with_its_size(tmp_path):
    """Tumbling at random each sample is an oscillation of two samples: the page keeps every
    one (3001 frames of 40 bodies, past the 250 000 numbers) and says how large it is."""
    with pytest.warns(UserWarning) as caught:
        page = viewer.write(_tumbling(30.0, smooth=False), tmp_path / "tumbling.html")
    size = page.stat().st_size
    assert size > 5e6 and len(_scene_of(page)["t"]) == 3001
    messages = [str(w.message) for w in caught]
    assert f"view: the page is {size / 1e6:.1f} MB (3001 frames of 40 bodies" in "\n".join(messages), messages
    assert any("fewer than the 20 frames asked" in m for m in messages)


# -- in the browser -------------------------------------------------------------------------

def _chromium(tmp_path, url, *args):
    """Run headless Chromium on url with a fresh profile; return what it logged."""
    profile = tmp_path / f"profile{len(list(tmp_path.glob('profile*')))}"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
           "--disable-quic", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}",
           "--enable-logging=stderr", "--v=0", "--window-size=900,650", *args, url]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr[-2000:]
    return run


def _masks(png):
    """Pixels of each body's colour (the page's palette: blue, orange, green), by hue, in
    the 3D view (above the controls' bar)."""
    import matplotlib.image
    rgb = matplotlib.image.imread(png)[:-60, :, :3]
    hsv = np.vectorize(colorsys.rgb_to_hsv)(rgb[..., 0], rgb[..., 1], rgb[..., 2])
    hue, sat = hsv[0] * 360, hsv[1]
    return {name: (sat > 0.5) & (np.abs(hue - h) < 12)
            for name, h in (("body", 205), ("wing_L", 27), ("wing_R", 120))}


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"), reason="no chromium here")
def test_chromium_draws_the_wings_moving_and_logs_no_error(res, tmp_path):
    page = viewer.write(res, tmp_path / "view.html")
    url = page.resolve().as_uri()
    dom = _chromium(tmp_path, url, "--virtual-time-budget=2000", "--dump-dom").stdout
    assert re.search(r'<html[^>]*data-status="ready"', dom), dom[:300]
    assert float(re.search(r'id="clock">t = ([0-9.]+) s<', dom).group(1)) > 0   # it plays
    masks, logs = [], []
    for view in (f"t={TIMES[0]}&follow=1", f"t={TIMES[1]}&follow=1", f"t={TIMES[1]}&follow=0"):
        png = tmp_path / f"{view}.png"
        logs.append(_chromium(tmp_path, f"{url}#{view}", f"--screenshot={png}").stderr)
        masks.append(_masks(png))
    console = [line for log in logs for line in log.splitlines() if ":CONSOLE" in line]
    assert all("GL Driver Message" in line for line in console), console   # the page logs nothing
    for name in ("body", "wing_L", "wing_R"):
        assert all(m[name].sum() > 1500 for m in masks[1:]), name       # drawn at t = 0.35
    wings = [m["wing_L"] | m["wing_R"] for m in masks]
    a, b = (m["body"] for m in masks[:2])   # following the body, it stays in its place
    body_moved = ((a & ~b & ~wings[1]) | (b & ~a & ~wings[0])).sum() / a.sum()   # not just hidden
    moved = {n: (masks[0][n] ^ masks[1][n]).sum() / max(masks[0][n].sum(), masks[1][n].sum())
             for n in ("wing_L", "wing_R")}
    assert body_moved < 0.02 and moved["wing_L"] > 0.5 and moved["wing_R"] > 0.5, (body_moved, moved)
    # not following, the camera stays put and the body slides 0.35 m along x, out of its place
    left = (masks[1]["body"] & ~masks[2]["body"]).sum() / masks[1]["body"].sum()
    assert left > 0.3, left
