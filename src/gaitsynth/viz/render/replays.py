"""Replay any trace (kinematic or physical) in MuJoCo's renderer, offscreen.

The MJCF model of the trace's robot and terrain (the terrain's course lengthened to
cover everything the trace's body and legs reach, so there is ground past the goal
line), posed at each drawn step from the trace's body x (and body height, where a
physics trace has it; a trace holds no body orientation, so the body is drawn level)
and its joint angles, ``mj_forward``, drawn offscreen.  Legs are coloured by class
(stance blue, swing pink, out grey); the support polygon's edges and the CoG's ground
projection are drawn into the scene.

MuJoCo picks its GL backend (``MUJOCO_GL``) when it is first imported, for the whole
process.  So the drawing runs in a child process (``python -m gaitsynth.viz.render.replays
JOB``) whose environment alone gets ``MUJOCO_GL``: the user's value where set, else
``egl`` and then ``osmesa``.  This process's environment is never changed, and a GL
driver that crashes takes only the child down (docs/decisions/mujoco-replays.md).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.robot.terrain import Terrain
from gaitsynth.trace import Trace
from gaitsynth.viz.render.scene import (
    COG_COLOR,
    GOAL_COLOR,
    OFF_COLOR,
    STANCE_COLOR,
    SUPPORT_COLOR,
    SWING_COLOR,
    Scene,
    frame_indices,
)

#: GL backends tried, in order, where the user has not set MUJOCO_GL
GL_BACKENDS = ("egl", "osmesa")

_failed: str | None = None  # why MuJoCo could not draw, once it failed in this process


def replays(tr: Trace, folder: Path, engine: str = "auto") -> str:
    """An interactive page (``replay.html``, plotly, every 10th step) and a GIF
    (``replay.gif``, 640 x 480, every 20th step) of a run, into ``folder``.  ``engine``
    draws the GIF: "mujoco", "matplotlib", or "auto": MuJoCo where it is installed and
    can render, else matplotlib (after one failure this process does not try again).

    Returns who drew the GIF: "mujoco" or "matplotlib", the latter followed by the
    reason in parentheses where "auto" fell back."""
    global _failed
    from gaitsynth.viz.render import render_html, render_video

    if engine not in ("auto", "mujoco", "matplotlib"):
        raise ValueError(f"engine must be auto, mujoco or matplotlib, got {engine!r}")
    render_html(tr, folder / "replay.html", stride=10)
    gif = folder / "replay.gif"
    if engine == "mujoco" or (engine == "auto" and _failed is None):
        try:
            render_mujoco(tr, gif, stride=20, size=(640, 480))
            return "mujoco"
        except ConfigError as exc:
            if engine == "mujoco":
                raise
            _failed = str(exc)
    render_video(tr, gif, stride=20, size=(640, 480))
    return "matplotlib" if engine == "matplotlib" else f"matplotlib ({_failed})"


def mujoco_available() -> bool:
    """Whether the mujoco package is installed (rendering may still lack GL)."""
    return importlib.util.find_spec("mujoco") is not None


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
    """Write a GIF or MP4 of ``trace`` drawn by MuJoCo, atomically; returns the path.

    ConfigError (one line, naming what is missing) where MuJoCo is not installed or
    cannot render on this machine with any GL backend tried."""
    if not mujoco_available():
        raise ConfigError("--engine mujoco needs MuJoCo: pip install 'gaitsynth[physics]'")
    path = Path(path)
    if path.suffix.lower() not in (".gif", ".mp4"):
        raise ValueError(f"video file {path}: suffix must be .gif or .mp4")
    if camera not in ("follow", "fixed"):
        raise ValueError(f"camera must be follow or fixed, got {camera!r}")
    if fps < 1:
        raise ValueError(f"fps must be >= 1, got {fps}")
    frame_indices(trace.steps, start, stop, stride)  # a bad range: ValueError here
    chosen = os.environ.get("MUJOCO_GL")
    backends = (chosen,) if chosen else GL_BACKENDS
    failures = []
    with tempfile.TemporaryDirectory(prefix="gaitsynth-mujoco-") as d:
        job = Path(d) / "job.json"
        trace.save(Path(d) / "trace.npz")
        opts = dict(start=start, stop=stop, stride=stride, camera=camera, size=list(size),
                    fps=fps, progress=progress)  # fmt: skip
        job.write_text(json.dumps({"trace": str(Path(d) / "trace.npz"),
                                   "out": str(path.resolve()), **opts}))  # fmt: skip
        for gl in backends:
            env = {**os.environ, "MUJOCO_GL": gl}
            if gl in ("egl", "osmesa"):
                env["PYOPENGL_PLATFORM"] = gl
            err = Path(d) / "error.txt"
            err.unlink(missing_ok=True)
            proc = subprocess.run(
                [sys.executable, "-m", "gaitsynth.viz.render.replays", str(job)],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=None if progress else subprocess.PIPE,
                text=True,
                check=False,
            )
            if proc.returncode == 0:
                return path
            if err.exists():
                why = err.read_text().strip()
            elif proc.returncode < 0:
                why = f"the renderer died of signal {-proc.returncode}"
            else:
                lines = (proc.stderr or "").strip().splitlines()
                why = lines[-1] if lines else f"exit status {proc.returncode}"
            failures.append(f"MUJOCO_GL={gl}: {why}")
    raise ConfigError("MuJoCo cannot render here (" + "; ".join(failures) + ")")


GROUND_RGBA = 'rgba="0.72 0.68 0.6 1" contype="1"'  # the ground boxes in build_mjcf's MJCF
CHECKER = (
    '<texture name="checker" type="2d" builtin="checker" rgb1="0.78 0.72 0.6" '
    'rgb2="0.68 0.62 0.52" width="64" height="64"/>'
    '<material name="checker" texture="checker" texrepeat="1 1" texuniform="true"/>'
)


def _checkered(mjcf: str) -> str:
    """The model's ground in 1 m squares of two shades (0.5 m each way: a checker
    texture's 2 x 2 cells repeated once a metre), to see the robot move over it."""
    if GROUND_RGBA not in mjcf or "</asset>" not in mjcf:
        return mjcf  # another ground colouring: drawn as it is
    return mjcf.replace("</asset>", CHECKER + "</asset>", 1).replace(
        GROUND_RGBA, 'material="checker" contype="1"'
    )


def course_for(scene: Scene) -> Terrain:
    """The trace's terrain with its course lengthened to everything the trace's body and
    legs cover (``Scene.ground_extent``): the same segments, so the same heights
    (``Terrain.height``), and MJCF ground (``build_mjcf``) under the robot past the goal
    line however far it walked."""
    t = scene.trace.terrain
    return t.model_copy(update={"length": max(t.length, scene.ground_extent()[1])})


def _hex_rgba(color: str) -> np.ndarray:
    return np.array([int(color[i : i + 2], 16) / 255 for i in (1, 3, 5)] + [1.0])


def draw_frames(
    trace: Trace,
    path: Path,
    *,
    start: int,
    stop: int | None,
    stride: int,
    camera: str,
    size: tuple[int, int],
    fps: int,
    progress: bool,
) -> Path:
    """Draw and write the replay in this process (the child's work: MUJOCO_GL must
    have been chosen before mujoco is imported)."""
    import mujoco
    from PIL import Image, ImageDraw, ImageFont

    from gaitsynth.physics.mjcf import build_mjcf
    from gaitsynth.viz.render.video import write_video

    frames = frame_indices(trace.steps, start, stop, stride)
    scene = Scene(trace)
    robot, posture = trace.robot, trace.simulator.posture
    terrain = course_for(scene)
    model = mujoco.MjModel.from_xml_string(_checkered(build_mjcf(robot, terrain, posture)))
    w, h = size
    model.vis.global_.offwidth, model.vis.global_.offheight = max(w, 640), max(h, 480)
    # software GL spends most of a frame on multisampling and the shadow map: neither
    # (a smaller shadow map speckles the ground; the support polygon shows the contacts)
    model.vis.quality.offsamples = 0
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, h, w)
    cam = mujoco.MjvCamera()
    cam.distance, cam.elevation, cam.azimuth = 2.6, -20.0, 135.0
    qadr = np.array([[model.joint(f"{n}_q{j}").qposadr[0] for j in (1, 2, 3)]
                     for n in robot.leg_names])  # fmt: skip
    leg_geoms = []
    for n in robot.leg_names:
        bodies = {model.body(f"{n}_{part}").id for part in ("coxa", "femur", "tibia")}
        leg_geoms.append(np.flatnonzero(np.isin(model.geom_bodyid, list(bodies))))
    rgba = {"stance": _hex_rgba(STANCE_COLOR), "swing": _hex_rgba(SWING_COLOR),
            "off": _hex_rgba(OFF_COLOR)}  # fmt: skip
    foot_r = float(model.geom(f"{robot.leg_names[0]}_foot").size[0])
    x_mid = 0.5 * (trace.body_x[frames[0]] + trace.body_x[frames[-1]])
    font = ImageFont.load_default(size=max(10, h // 45))

    def mark(kind: int, a: np.ndarray, b: np.ndarray | None, width: float, color: str) -> None:
        scn = renderer.scene
        if scn.ngeom >= scn.maxgeom:
            return
        g = scn.geoms[scn.ngeom]
        c = _hex_rgba(color)
        mujoco.mjv_initGeom(g, kind, np.full(3, width), a, np.eye(3).ravel(), c)
        if b is not None:
            mujoco.mjv_connector(g, kind, width, a, b)
        scn.ngeom += 1

    def draw(k: int) -> np.ndarray:
        f = scene.frame(k)
        data.qpos[:3] = f.cog_body
        data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        data.qpos[qadr.ravel()] = trace.joint[k].ravel()
        for ids, c in zip(leg_geoms, f.leg_class, strict=True):
            model.geom_rgba[ids] = rgba[c]
        mujoco.mj_forward(model, data)
        cam.lookat[:] = (trace.body_x[k] if camera == "follow" else x_mid, 0.0, 0.1)
        if camera != "follow":
            cam.distance = 2.6 + abs(trace.body_x[frames[-1]] - trace.body_x[frames[0]])
        renderer.update_scene(data, camera=cam)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        lift = np.array([0.0, 0.0, 0.004 - foot_r])  # onto MuJoCo's ground, foot_r lower
        sup = f.support + lift
        for a, b in zip(sup[:-1], sup[1:], strict=True):
            mark(mujoco.mjtGeom.mjGEOM_CAPSULE, a, b, 0.006, SUPPORT_COLOR)
        mark(mujoco.mjtGeom.mjGEOM_SPHERE, f.cog + lift, None, 0.018, COG_COLOR)
        goal = trace.terrain.length
        z = scene.ground_height(goal, 0.0) + lift[2]
        mark(mujoco.mjtGeom.mjGEOM_CAPSULE, np.array([goal, -1.5, z]),
             np.array([goal, 1.5, z]), 0.008, GOAL_COLOR)  # fmt: skip
        img = Image.fromarray(renderer.render())
        title = f"t = {f.t:6.2f} s   step {f.step}   v = {trace.speed[k]:.3f} m/s   (MuJoCo)"
        ImageDraw.Draw(img).text((0.02 * w, 0.04 * h), title, fill=(0, 0, 0), font=font,
                                 anchor="ls")  # fmt: skip
        return np.asarray(img)

    try:
        return write_video(path, draw, frames, fps, progress)
    finally:
        renderer.close()


def _child(job_path: str) -> int:
    """The child process: draw the job's replay; on failure write one line to
    error.txt beside the job and return 1."""
    job = json.loads(Path(job_path).read_text())
    err = Path(job_path).parent / "error.txt"
    try:
        trace = Trace.load(job["trace"])
        opts = {k: job[k] for k in ("start", "stop", "stride", "camera", "fps", "progress")}
        draw_frames(trace, Path(job["out"]), size=tuple(job["size"]), **opts)
    except Exception as exc:  # no GL context, a driver's error: the parent tries another
        err.write_text(f"{type(exc).__name__}: {' '.join(str(exc).split())}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(_child(sys.argv[1]))
