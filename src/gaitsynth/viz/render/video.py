"""GIF and MP4 replays of a trace, drawn with matplotlib's 3-D axes.

Body, the three links of every leg (stance blue, swing pink), the support polygon,
the CoG projection, and the ground under both foot tracks (holes and bumps drawn).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib import font_manager
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import proj3d
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from PIL import Image, ImageDraw, ImageFont
from tqdm.auto import tqdm

from gaitsynth.fileio import UMASK
from gaitsynth.trace import Trace
from gaitsynth.viz.render.scene import (
    BODY_COLOR,
    COG_COLOR,
    GROUND_COLOR,
    OFF_COLOR,
    STANCE_COLOR,
    SUPPORT_COLOR,
    SWING_COLOR,
    Scene,
    frame_indices,
)

COLORS = {"stance": STANCE_COLOR, "swing": SWING_COLOR, "off": OFF_COLOR}


class VideoRenderer:
    """Draws frames of a scene into RGB arrays (H, W, 3) uint8."""

    def __init__(
        self,
        scene: Scene,
        size: tuple[int, int] = (800, 600),
        camera: str = "follow",
        x_range: tuple[float, float] | None = None,
    ) -> None:
        if camera not in ("follow", "fixed"):
            raise ValueError(f"camera must be follow or fixed, got {camera!r}")
        w, h = size
        if w < 64 or h < 64:
            raise ValueError(f"size must be at least 64x64, got {w}x{h}")
        self.scene, self.camera = scene, camera
        self.size = (w - w % 2, h - h % 2)  # even sizes for H.264
        dpi = 100
        self.fig = Figure(figsize=(self.size[0] / dpi, self.size[1] / dpi), dpi=dpi)
        FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_axes((0, 0, 1, 1), projection="3d")
        self.ax.set_proj_type("persp")
        self.ax.view_init(elev=24, azim=-62)
        self.ax.set_axis_off()
        x0, x1 = x_range or scene.x_range(0, scene.steps)
        self._x_all = (x0, x1)
        self._draw_ground(x0, x1)
        self.legs = [
            self.ax.plot([], [], [], lw=3.0, solid_capstyle="round")[0]
            for _ in range(scene.robot.n_legs)
        ]
        (self.body,) = self.ax.plot([], [], [], color=BODY_COLOR, lw=2.5)
        (self.support,) = self.ax.plot([], [], [], color=SUPPORT_COLOR, lw=1.5, ls="--")
        (self.cog,) = self.ax.plot([], [], [], "o", color=COG_COLOR, ms=5)
        # the title is drawn onto each frame with PIL (matplotlib's text layout and glyph
        # rendering took a quarter of a frame's time), in matplotlib's own font and size
        path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans"))
        self._font = ImageFont.truetype(path, size=round(10 * dpi / 72))  # 10 pt
        self._title_at = (0.02 * self.size[0], 0.04 * self.size[1])  # left, baseline

    def _draw_ground(self, x0: float, x1: float) -> None:
        coll = Poly3DCollection(
            self.scene.ground_quads(x0, x1),
            facecolor=GROUND_COLOR,
            edgecolor="#9a8a6a",
            lw=0.3,
            alpha=0.9,
        )
        self.ax.add_collection3d(coll)

    def _limits(self, bx: float) -> None:
        r = self.scene.robot
        half = r.body_length / 2 + r.stroke / 2 + 0.25
        if self.camera == "follow":
            x0, x1 = bx - half, bx + half
        else:
            x0, x1 = self._x_all
        y_half = max(abs(y) for y in self.scene.track_y()) + 0.2
        z0, z1 = -0.25, self.scene.body_height + 0.2
        self.ax.set_xlim(x0, x1)
        self.ax.set_ylim(-y_half, y_half)
        self.ax.set_zlim(z0, z1)
        self.ax.set_box_aspect((x1 - x0, 2 * y_half, z1 - z0), zoom=1.25)

    def draw(self, k: int) -> np.ndarray:
        f = self.scene.frame(k)
        for line, pts, cls in zip(self.legs, f.legs, f.leg_class, strict=True):
            line.set_data_3d(pts[:, 0], pts[:, 1], pts[:, 2])
            line.set_color(COLORS[cls])
        self.body.set_data_3d(f.body[:, 0], f.body[:, 1], f.body[:, 2])
        if len(f.support):
            self.support.set_data_3d(f.support[:, 0], f.support[:, 1], f.support[:, 2])
        else:
            self.support.set_data_3d([], [], [])
        self.cog.set_data_3d([f.cog[0]], [f.cog[1]], [f.cog[2]])
        self._limits(float(self.scene.trace.body_x[k]))
        self.fig.canvas.draw()
        rgba = np.asarray(self.fig.canvas.buffer_rgba())
        rgb = np.empty(rgba.shape[:2] + (3,), dtype=np.uint8)
        for ch in range(3):  # plane by plane: 5x faster than a strided copy of [..., :3]
            rgb[..., ch] = rgba[..., ch]
        title = f"t = {f.t:6.2f} s   step {f.step}   v = {self.scene.trace.speed[k]:.3f} m/s"
        img = Image.fromarray(rgb)
        ImageDraw.Draw(img).text(
            self._title_at, title, fill=(0, 0, 0), font=self._font, anchor="ls"
        )
        return np.asarray(img).copy()

    def screen_xy(self, points: np.ndarray) -> np.ndarray:
        """Pixel (column, row from the top) of world points (m, 3) in the last frame."""
        x, y, _ = proj3d.proj_transform(
            points[:, 0], points[:, 1], points[:, 2], self.ax.get_proj()
        )
        disp = self.ax.transData.transform(np.stack([x, y], axis=1))
        h = self.size[1]
        return np.stack([disp[:, 0], h - disp[:, 1]], axis=1)


def write_video(
    path: Path,
    draw: Callable[[int], np.ndarray],
    frames: np.ndarray,
    fps: int,
    progress: bool = False,
) -> Path:
    """Write ``draw(k)`` (H, W, 3 uint8) for every step k of ``frames`` as a GIF or MP4
    (chosen by the suffix), atomically, with a plain file's permissions."""
    fmt = path.suffix.lower()
    if fmt not in (".gif", ".mp4"):
        raise ValueError(f"video file {path}: suffix must be .gif or .mp4")
    if fps < 1:
        raise ValueError(f"fps must be >= 1, got {fps}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=fmt)
    os.close(fd)
    try:
        it = tqdm(frames, desc=f"render {path.name}", unit="frame", disable=not progress)
        if fmt == ".gif":
            # fast octree quantisation: PIL's default (median cut) took 3/4 of a GIF's time
            fast = Image.Quantize.FASTOCTREE
            images = [Image.fromarray(draw(int(k))).quantize(256, method=fast) for k in it]
            images[0].save(
                tmp,
                save_all=True,
                append_images=images[1:],
                duration=int(round(1000 / fps)),
                loop=0,
            )
        else:
            import imageio.v2 as imageio

            with imageio.get_writer(
                tmp,
                format="FFMPEG",
                mode="I",
                fps=fps,
                codec="libx264",
                macro_block_size=1,
                ffmpeg_log_level="error",
            ) as w:
                for k in it:
                    w.append_data(draw(int(k)))
        os.chmod(tmp, 0o666 & ~UMASK)  # mkstemp's 0600 -> a plain file's permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def render_video(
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
    """Write a GIF or MP4 replay (chosen by the suffix), atomically.  Returns the path."""
    path = Path(path)
    if path.suffix.lower() not in (".gif", ".mp4"):
        raise ValueError(f"video file {path}: suffix must be .gif or .mp4")
    scene = Scene(trace)
    frames = frame_indices(trace.steps, start, stop, stride)
    renderer = VideoRenderer(
        scene, size=size, camera=camera, x_range=scene.x_range(int(frames[0]), int(frames[-1]) + 1)
    )
    return write_video(path, renderer.draw, frames, fps, progress)
