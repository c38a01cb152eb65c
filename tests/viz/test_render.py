"""Replays: real content of GIF, MP4 and the HTML page (in headless Chromium)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import zipfile

import imageio.v2 as imageio
import numpy as np
import pytest
from PIL import Image

from gaitsynth.cli import main
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.viz.render.scene import STANCE_COLOR, SWING_COLOR, Scene
from gaitsynth.viz.render.video import VideoRenderer, render_video
from gaitsynth.viz.render.web import render_html

SIZE = (320, 240)


def _rgb(hex_color: str) -> np.ndarray:
    return np.array([int(hex_color[i : i + 2], 16) for i in (1, 3, 5)], dtype=float)


BLUE, PINK = _rgb(STANCE_COLOR), _rgb(SWING_COLOR)


@pytest.fixture(scope="module")
def trace():
    sim = Simulator(terrain=generate_rough_terrain(3), config=SimulatorConfig(posture="lowered"))
    return run(sim, FixedGaitController("tripod"), 60).traces[0]


def _leg_colours(img: np.ndarray, renderer: VideoRenderer, k: int) -> list[str | None]:
    """Per leg, the class ("stance"/"swing") of the leg colour found around the middle of
    its tibia in the picture, or None when neither colour is there."""
    f = renderer.scene.frame(k)
    mids = (f.legs[:, 2] + f.legs[:, 3]) / 2
    px = renderer.screen_xy(mids)
    out = []
    for c, r in px:
        c, r = int(round(c)), int(round(r))
        win = img[max(r - 3, 0) : r + 4, max(c - 3, 0) : c + 4].reshape(-1, 3).astype(float)
        db = np.linalg.norm(win - BLUE, axis=1).min()
        dp = np.linalg.norm(win - PINK, axis=1).min()
        out.append(None if min(db, dp) > 90 else ("stance" if db < dp else "swing"))
    return out


def _expected(trace, k: int) -> list[str]:
    return ["swing" if m in (1, 2) else "stance" for m in trace.modes[k]]


@pytest.mark.parametrize("suffix", [".gif", pytest.param(".mp4", marks=pytest.mark.slow)])
def test_video_frames_size_and_leg_colours(tmp_path, trace, suffix):
    path = render_video(trace, tmp_path / f"r{suffix}", stride=5, size=SIZE, camera="follow")
    if suffix == ".gif":
        im = Image.open(path)
        assert im.n_frames == 12 and im.size == SIZE
        frames = []
        for i in range(im.n_frames):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB")))
    else:
        reader = imageio.get_reader(path, format="FFMPEG")
        frames = [np.asarray(f) for f in reader]
        reader.close()
        assert len(frames) == 12 and frames[0].shape == (SIZE[1], SIZE[0], 3)
    renderer = VideoRenderer(Scene(trace), size=SIZE, camera="follow")
    checked = 0
    both = 0
    for i, k in enumerate(range(0, 60, 5)):
        renderer.draw(k)  # same camera as the file's frame i
        found = _leg_colours(frames[i], renderer, k)
        want = _expected(trace, k)
        for f, w in zip(found, want, strict=True):
            if f is not None:  # a leg hidden behind the ground is not seen
                assert f == w
                checked += 1
        both += len(set(want)) == 2
    assert checked >= 40 and both >= 8  # most legs seen, in frames with both kinds


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _screenshot(exe: str, page, frame: int, out, tmp_path) -> np.ndarray:
    profile = tmp_path / f"profile{frame}"
    cmd = [
        exe,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--window-size=1200,700",
        "--virtual-time-budget=10000",
        f"--screenshot={out}",
        f"file://{page}#frame={frame}",
    ]
    subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    return np.asarray(Image.open(out).convert("RGB")).astype(float)


@pytest.mark.slow
def test_html_page_in_headless_chromium(tmp_path, trace):
    exe = _chromium()
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing: .ci/run installs Debian's chromium")
        pytest.skip("chromium not installed")
    page = render_html(trace, tmp_path / "replay.html", stride=5)
    html = page.read_text()
    assert "<script" in html and not re.search(r"<script[^>]*\bsrc=", html)  # no external JS
    a = _screenshot(exe, page, 0, tmp_path / "a.png", tmp_path)
    b = _screenshot(exe, page, 9, tmp_path / "b.png", tmp_path)
    for img, k in ((a, 0), (b, 45)):
        blue = (np.linalg.norm(img - BLUE, axis=2) < 40).sum()
        pink = (np.linalg.norm(img - PINK, axis=2) < 40).sum()
        assert blue > 200  # the stance legs are drawn (and the legend swatch)
        if "swing" in _expected(trace, k):
            assert pink > 200
    changed = (np.abs(a - b).sum(axis=2) > 30).mean()
    assert changed > 0.005  # the robot moved and the cursors with it


def test_bad_traces_give_one_line_errors(tmp_path, trace, capsys):
    good = trace.save(tmp_path / "t.npz")
    cut = tmp_path / "cut.npz"
    cut.write_bytes(good.read_bytes()[:2000])
    nojoint = tmp_path / "nojoint.npz"
    with zipfile.ZipFile(good) as z, zipfile.ZipFile(nojoint, "w") as w:
        for n in z.namelist():
            if n != "joint.npy":
                w.writestr(n, z.read(n))
    for bad, match in ((cut, "not a readable"), (nojoint, "missing arrays joint")):
        for fmt in ("gif", "html"):
            assert main(["render", str(bad), "--out", str(tmp_path / "o"), "--format", fmt]) == 2
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and match in err[0]
    assert main(["render", str(good), "--out", str(tmp_path / "o"), "--format", "webm"]) == 2
    assert "unknown --format 'webm'" in capsys.readouterr().err
    assert main(["render", str(good), "--out", str(tmp_path / "o"), "--from-step", "99999"]) == 2
    assert "--from-step/--to-step" in capsys.readouterr().err
    assert not any(p.name.startswith("o") for p in tmp_path.iterdir())


# ----- the scene's geometry: ground wherever the robot is, solids, support, CoG ---------


@pytest.fixture(scope="module")
def past_goal():
    """A tripod walk that passes the goal line of a short course (0.8 m) with a hole
    and a bump on it."""
    from gaitsynth.robot.terrain import Segment, Terrain

    course = Terrain(
        name="short",
        length=0.8,
        segments=(
            Segment(kind="hole_shallow", x=0.30, length=0.10, height=-0.03, side="left"),
            Segment(kind="bump_low", x=0.55, length=0.15, height=0.02, side="right"),
        ),
    )
    sim = Simulator(terrain=course, config=SimulatorConfig(posture="lowered"))
    return run(sim, FixedGaitController("tripod"), 220).traces[0]


def _feet_world(tr) -> np.ndarray:
    """(T, n, 3) world tip positions from the trace's own tips (not the scene's FK)."""
    r = tr.robot
    origin = np.concatenate(
        [r.foot_xy_offset(), np.full((r.n_legs, 1), r.leg_origin_z(tr.simulator.posture))],
        axis=1,
    )
    return tr.tip + origin + np.stack([tr.body_x, 0 * tr.body_x, 0 * tr.body_x], 1)[:, None]


def test_the_ground_covers_the_trace_past_the_goal_line(past_goal):
    tr = past_goal
    scene = Scene(tr)
    feet = _feet_world(tr)
    body_front = tr.body_x.max() + tr.robot.body_length / 2
    assert body_front - tr.robot.body_length > tr.terrain.length  # the whole body passed it
    x0, x1, y0, y1 = scene.ground_extent()
    assert x0 < min(feet[..., 0].min(), tr.body_x.min() - tr.robot.body_length / 2)
    assert x1 > max(feet[..., 0].max(), body_front) > tr.terrain.length + 0.5
    assert y0 < feet[..., 1].min() and y1 > feet[..., 1].max()
    quads, shade = scene.ground(x0, x1)
    assert len(shade) == len(quads)
    floors = quads[np.ptp(quads[:, :, 2], axis=1) == 0]
    for left in (True, False):
        side = floors[(floors[:, :, 1].mean(axis=1) > 0) == left]
        # each side's floor pieces tile [x0, x1] without a gap, at every y tile
        for yc in np.unique(side[:, :, 1].mean(axis=1).round(6)):
            row = side[np.isclose(side[:, :, 1].mean(axis=1), yc)]
            a, b = row[:, :, 0].min(axis=1), row[:, :, 0].max(axis=1)
            o = np.argsort(a)
            assert a[o][0] == x0 and b[o][-1] == x1 and np.allclose(a[o][1:], b[o][:-1])
        # and lie at the terrain's own height there, past the goal line too
        mid = side.mean(axis=1)
        want = tr.terrain.height(mid[:, 0], np.full(len(mid), left))
        assert np.allclose(mid[:, 2], want)
        assert (mid[:, 0] > tr.terrain.length + 0.3).any()
    assert np.isclose(floors[:, :, 2].min(), -0.03) and np.isclose(floors[:, :, 2].max(), 0.02)


def _edges_closed(faces: np.ndarray) -> bool:
    """Every edge of the quads is used once each way: a closed, consistently wound solid."""
    directed = [(int(f[i]), int(f[(i + 1) % 4])) for f in faces for i in range(4)]
    return len(set(directed)) == len(directed) and {(b, a) for a, b in directed} == set(directed)


def test_body_and_legs_are_solids(past_goal):
    from gaitsynth.viz.render.scene import BODY_THICKNESS, LEG_RADIUS, TUBE_SIDES

    scene = Scene(past_goal)
    r = past_goal.robot
    k = 120
    f = scene.frame(k)
    box = f.body_solid.vertices
    assert np.allclose(np.ptp(box, axis=0), [r.body_length, r.body_width, BODY_THICKNESS])
    assert np.allclose(box.mean(axis=0), [past_goal.body_x[k], 0, scene.body_height])
    assert _edges_closed(f.body_solid.faces)
    assert len(f.leg_solids) == r.n_legs
    for leg, solid in zip(f.legs, f.leg_solids, strict=True):
        assert _edges_closed(solid.faces)
        v = solid.vertices.reshape(3, 2, TUBE_SIDES, 3)  # link, end, ring
        for link in range(3):
            a, b = leg[link], leg[link + 1]
            d = (b - a) / np.linalg.norm(b - a)
            for end, p in ((0, a), (1, b)):
                rel = v[link, end] - p
                along = rel @ d
                radial = np.linalg.norm(rel - along[:, None] * d, axis=1)
                assert np.allclose(along, 0, atol=1e-9) and np.allclose(radial, LEG_RADIUS)
    # the video draws them: one face per solid face, in the robot's collection
    renderer = VideoRenderer(scene, size=(160, 120))
    renderer.draw(k)
    n_faces = len(f.body_solid.faces) + sum(len(s.faces) for s in f.leg_solids)
    assert len(renderer.robot.get_paths()) == n_faces


def test_support_polygon_is_the_stance_feet_hull_and_the_cog_is_projected(past_goal):
    from scipy.spatial import ConvexHull

    tr = past_goal
    scene = Scene(tr)
    feet = _feet_world(tr)
    checked = 0
    for k in (40, 90, 140, 200):
        stance = ~np.isin(tr.modes[k], (1, 2)) & tr.contact[k] & ~tr.disabled[k]
        f = scene.frame(k)
        if stance.sum() < 3:
            assert len(f.support) == 0
            continue
        hull = feet[k, stance][ConvexHull(feet[k, stance, :2]).vertices]
        got = f.support[:-1]
        assert np.allclose(f.support[0], f.support[-1])  # closed
        assert len(got) == len(hull)
        assert {tuple(p) for p in got.round(9)} == {tuple(p) for p in hull.round(9)}
        assert np.allclose(f.cog, [tr.body_x[k], 0.0, feet[k, stance, 2].mean()])
        assert np.allclose(f.cog_body, [tr.body_x[k], 0.0, scene.body_height])
        checked += 1
    assert checked >= 2


# ----- MuJoCo draws any trace; the demo's replays fall back to matplotlib ------------


def test_mujoco_course_reaches_past_the_goal_line_with_the_same_heights(past_goal):
    from gaitsynth.viz.render.replays import course_for

    scene = Scene(past_goal)
    course = course_for(scene)
    assert course.length >= scene.ground_extent()[1] > past_goal.terrain.length
    x = np.linspace(-1.0, course.length, 500)
    for left in (True, False):
        side = np.full(x.shape, left)
        assert np.array_equal(course.height(x, side), past_goal.terrain.height(x, side))


def test_mujoco_draws_a_kinematic_trace(tmp_path, past_goal):
    pytest.importorskip("mujoco", reason="mujoco is not installed (the physics extra)")
    from gaitsynth.errors import ConfigError
    from gaitsynth.viz.render.replays import render_mujoco

    try:
        gif = render_mujoco(past_goal, tmp_path / "m.gif", start=100, stride=50, size=(200, 150))
    except ConfigError as exc:
        pytest.skip(f"MuJoCo has no offscreen GL here: {exc}")
    with Image.open(gif) as im:
        assert im.size == (200, 150) and im.n_frames == 3
        frames = []
        for i in range(im.n_frames):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB")).astype(float))
    for i, k in enumerate((100, 150, 200)):  # 200: the body's rear is past the goal line
        img = frames[i]
        blue = (np.linalg.norm(img - BLUE, axis=2) < 60).sum()
        pink = (np.linalg.norm(img - PINK, axis=2) < 60).sum()
        assert blue > 30  # stance legs drawn in their colour
        if "swing" in _expected(past_goal, k):
            assert pink > 30
        sky = img[: img.shape[0] // 4].mean(axis=(0, 1))
        below = img[-img.shape[0] // 4 :].mean(axis=(0, 1))
        assert np.linalg.norm(sky - below) > 30  # ground under the robot, not the sky
    assert past_goal.body_x[200] - past_goal.robot.body_length / 2 > past_goal.terrain.length


def test_replays_fall_back_to_matplotlib_without_mujoco(tmp_path, trace, monkeypatch):
    from gaitsynth.viz.render import replays as render

    monkeypatch.setattr(render, "mujoco_available", lambda: False)
    monkeypatch.setattr(render, "_failed", None)
    drawn = render.replays(trace, tmp_path)
    assert drawn.startswith("matplotlib (") and "needs MuJoCo" in drawn
    assert "\n" not in drawn
    with Image.open(tmp_path / "replay.gif") as im:
        assert im.n_frames == 3
    assert (tmp_path / "replay.html").stat().st_size > 0


def test_importing_the_mujoco_renderer_sets_no_environment():
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    code = (
        "import os, gaitsynth.viz.render.replays, gaitsynth.physics.walk; "
        "print(os.environ.get('MUJOCO_GL'), os.environ.get('PYOPENGL_PLATFORM'))"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.split() == ["None", "None"]
