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


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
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
