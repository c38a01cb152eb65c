"""Replay any trace (kinematic or physical) in MuJoCo's renderer, offscreen: the MJCF
model of the trace's robot and terrain, posed at each drawn step from the trace's body
x (and body height, where a physics trace has it) and its joint angles. Headless
machines render through EGL (``MUJOCO_GL=egl``, which ``gaitsynth.physics`` sets
without a display) or OSMesa."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.physics.mjcf import build_mjcf
from gaitsynth.trace import Trace
from gaitsynth.viz.render.scene import frame_indices
from gaitsynth.viz.render.video import write_video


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
    try:  # gaitsynth.physics has set MUJOCO_GL=egl where there is no display
        import mujoco
    except ImportError:
        msg = "--engine mujoco needs MuJoCo: pip install 'gaitsynth[physics]'"
        raise ConfigError(msg) from None
    path = Path(path)
    if path.suffix.lower() not in (".gif", ".mp4"):
        raise ValueError(f"video file {path}: suffix must be .gif or .mp4")
    frames = frame_indices(trace.steps, start, stop, stride)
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
        return write_video(path, draw, frames, fps, progress)
    finally:
        renderer.close()
