"""Replay any trace (kinematic or physical) in MuJoCo's renderer, offscreen: the MJCF
model of the trace's robot and terrain, posed at each drawn step from the trace's body
x (and body height, where a physics trace has it) and its joint angles. Headless
machines render through EGL (``MUJOCO_GL=egl``, the default set here) or OSMesa."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from gaitsynth.errors import ConfigError
from gaitsynth.physics.mjcf import build_mjcf
from gaitsynth.trace import Trace


def _frames(steps: int, start: int, stop: int | None, stride: int) -> np.ndarray:
    stop = steps if stop is None else min(stop, steps)
    if stride < 1 or start < 0 or start >= stop:
        raise ValueError(f"no frames: start {start}, stop {stop}, stride {stride}, {steps} steps")
    return np.arange(start, stop, stride)


def render_mujoco(
    trace: Trace,
    path: str | Path,
    *,
    start: int = 0,
    stop: int | None = None,
    stride: int = 10,
    camera: str = "follow",
    size: tuple[int, int] = (800, 600),
    fps: int = 20,
    progress: bool = False,
) -> Path:
    """Write a GIF or MP4 of ``trace`` drawn by MuJoCo, atomically; returns the path."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco
    except ImportError:
        msg = "--engine mujoco needs MuJoCo: pip install 'gaitsynth[physics]'"
        raise ConfigError(msg) from None
    path = Path(path)
    fmt = path.suffix.lower()
    if fmt not in (".gif", ".mp4"):
        raise ValueError(f"video file {path}: suffix must be .gif or .mp4")
    if fps < 1:
        raise ValueError(f"fps must be >= 1, got {fps}")
    frames = _frames(trace.steps, start, stop, stride)
    robot, posture = trace.robot, trace.simulator.posture
    model = mujoco.MjModel.from_xml_string(build_mjcf(robot, trace.terrain, posture))
    w, h = size
    model.vis.global_.offwidth, model.vis.global_.offheight = max(w, 640), max(h, 480)
    data = mujoco.MjData(model)
    try:
        renderer = mujoco.Renderer(model, h, w)
    except Exception as exc:  # no GL context on this machine
        raise ConfigError(f"MuJoCo cannot render here ({exc}); try MUJOCO_GL=osmesa") from None
    cam = mujoco.MjvCamera()
    cam.distance, cam.elevation, cam.azimuth = 2.6, -20.0, 135.0
    qadr = np.array([[model.joint(f"{n}_q{j}").qposadr[0] for j in (1, 2, 3)]
                     for n in robot.leg_names])  # fmt: skip
    z = trace.extras.get("body_z")
    height = robot.height(posture)
    x_mid = 0.5 * (trace.body_x[frames[0]] + trace.body_x[frames[-1]])
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=fmt)
    os.close(fd)

    def draw(k: int) -> np.ndarray:
        data.qpos[:3] = (trace.body_x[k], 0.0, height if z is None else z[k])
        data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        q = np.nan_to_num(trace.joint[k])
        data.qpos[qadr.ravel()] = q.ravel()
        mujoco.mj_kinematics(model, data)
        cam.lookat[:] = (trace.body_x[k] if camera == "follow" else x_mid, 0.0, 0.1)
        if camera != "follow":
            cam.distance = 2.6 + abs(trace.body_x[frames[-1]] - trace.body_x[frames[0]])
        renderer.update_scene(data, camera=cam)
        return renderer.render()

    try:
        it = tqdm(frames, desc=f"render {path.name}", unit="frame", disable=not progress)
        if fmt == ".gif":
            from PIL import Image

            images = [Image.fromarray(draw(int(k))) for k in it]
            images[0].save(tmp, save_all=True, append_images=images[1:],
                           duration=int(round(1000 / fps)), loop=0)  # fmt: skip
        else:
            import imageio.v2 as imageio

            opts = {"format": "FFMPEG", "mode": "I", "fps": fps, "codec": "libx264",
                    "macro_block_size": 1, "ffmpeg_log_level": "error"}  # fmt: skip
            with imageio.get_writer(tmp, **opts) as wr:
                for k in it:
                    wr.append_data(draw(int(k)))
        from gaitsynth.fileio import UMASK

        os.chmod(tmp, 0o666 & ~UMASK)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        renderer.close()
    return path
