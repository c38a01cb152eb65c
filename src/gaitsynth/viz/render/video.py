"""GIF and MP4 replays of a trace, drawn with matplotlib's 3-D axes.

The body as a box and the legs as shaded tubes (stance blue, swing pink, out grey),
the support polygon filled on the ground, the CoG's ground projection with a drop line
from the body, and the ground wherever the robot goes (holes, steps and the goal line
drawn; past the goal line the terrain's own flat ground).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib import font_manager
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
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
    GOAL_COLOR,
    GROUND_COLOR,
    OFF_COLOR,
    STANCE_COLOR,
    SUPPORT_COLOR,
    SWING_COLOR,
    Scene,
    face_normals,
    frame_indices,
    shade,
)

COLORS = {"stance": STANCE_COLOR, "swing": SWING_COLOR, "off": OFF_COLOR}
_RGB = {k: np.array(to_rgb(v)) for k, v in COLORS.items()}


class VideoRenderer:
    """Draws frames of a scene into RGB arrays (H, W, 3) uint8.

    Painter's order, fixed: ground, support polygon, CoG marks, then the robot's faces
    sorted by depth among themselves (the robot stands above the ground it is drawn on).
    """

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
        self.ax.computed_zorder = False
        self.ax.set_proj_type("persp")
        self.ax.view_init(elev=24, azim=-62)
        self.ax.set_axis_off()
        x0, x1 = x_range or scene.x_range(0, scene.steps)
        self._x_all = (x0, x1)
        self._extent = scene.ground_extent()
        self._ground_rgb = np.array(to_rgb(GROUND_COLOR))
        self.ground = Poly3DCollection(np.zeros((0, 4, 3)), lw=0.5, zorder=1)
        self.ax.add_collection3d(self.ground)
        self._ground_at: tuple[float, float] | None = None
        length = scene.trace.terrain.length
        ex0, ex1, ey0, ey1 = self._extent
        z = scene.ground_height(length, 0.0)
        (self.goal,) = self.ax.plot([length, length], [ey0, ey1], [z, z], color=GOAL_COLOR,
                                    lw=2.0, zorder=1.5, clip_on=False)  # fmt: skip
        self.goal.set_visible(False)  # shown where the ground drawn reaches it
        self.support = Poly3DCollection(
            np.zeros((0, 3, 3)), facecolor=SUPPORT_COLOR, alpha=0.35, lw=0.0, zorder=2
        )
        self.ax.add_collection3d(self.support)
        (self.support_edge,) = self.ax.plot([], [], [], color=SUPPORT_COLOR, lw=1.5, zorder=2.1)
        (self.cog_drop,) = self.ax.plot([], [], [], color=COG_COLOR, lw=1.0, ls=":", zorder=3)
        (self.cog,) = self.ax.plot([], [], [], "o", color=COG_COLOR, ms=6, mec="black",
                                   mew=0.6, zorder=3.1)  # fmt: skip
        self.robot = Poly3DCollection(np.zeros((0, 4, 3)), lw=0.3, zorder=4)
        self.ax.add_collection3d(self.robot)
        for art in (self.ground, self.support, self.robot):
            art.set_clip_on(False)  # the 3-D axes clip to a square: draw to the picture's edges
        n = scene.robot.n_legs
        f0 = scene.frame(0)
        self._n_body = len(f0.body_solid.faces)
        self._n_leg = len(f0.leg_solids[0].faces)
        self._body_rgb = np.array(to_rgb(BODY_COLOR))
        self._n_legs = n
        # the title is drawn onto each frame with PIL (matplotlib's text layout and glyph
        # rendering took a quarter of a frame's time), in matplotlib's own font and size
        path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans"))
        self._font = ImageFont.truetype(path, size=round(10 * dpi / 72))  # 10 pt
        self._title_at = (0.02 * self.size[0], 0.04 * self.size[1])  # left, baseline

    def _view(self, bx: float) -> tuple[float, float]:
        r = self.scene.robot
        half = r.body_length / 2 + r.stroke / 2 + 0.25
        return (bx - half, bx + half) if self.camera == "follow" else self._x_all

    def _draw_ground(self, x0: float, x1: float) -> None:
        """The ground over the view [x0, x1] widened by 0.5 to 1 m, cut to the extent."""
        ex0, ex1, _, _ = self._extent
        step = 0.5  # the window snaps to 0.5 m: rebuilt every 0.5 m walked, not every frame
        a = max(np.floor((x0 - 0.5) / step) * step, ex0)
        b = min(np.ceil((x1 + 0.5) / step) * step, ex1)
        if self._ground_at == (a, b) or b <= a:
            return
        quads, shade = self.scene.ground(a, b)
        self.ground.set_verts(quads)
        rgb = np.clip(shade[:, None] * self._ground_rgb, 0, 1)
        self.ground.set_facecolor(rgb)
        self.ground.set_edgecolor(rgb)  # hides the seams between neighbouring quads
        self.goal.set_visible(a <= self.scene.trace.terrain.length <= b)
        self._ground_at = (a, b)

    def _limits(self, x0: float, x1: float) -> None:
        y_half = max(abs(y) for y in self.scene.track_y()) + 0.2
        z0, z1 = -0.25, self.scene.body_height + 0.2
        self.ax.set_xlim(x0, x1)
        self.ax.set_ylim(-y_half, y_half)
        self.ax.set_zlim(z0, z1)
        self.ax.set_box_aspect((x1 - x0, 2 * y_half, z1 - z0), zoom=1.25)

    def draw(self, k: int) -> np.ndarray:
        f = self.scene.frame(k)
        x0, x1 = self._view(float(self.scene.trace.body_x[k]))
        self._draw_ground(x0, x1)
        polys = np.concatenate([f.body_solid.polygons(), *(s.polygons() for s in f.leg_solids)])
        base = np.concatenate(
            [np.repeat(self._body_rgb[None], self._n_body, axis=0)]
            + [np.repeat(_RGB[c][None], self._n_leg, axis=0) for c in f.leg_class]
        )
        # every face, back faces too: culling them changes the edges' blending and made
        # the GIFs far larger
        rgb = np.clip(base * shade(face_normals(polys))[:, None], 0, 1)
        self.robot.set_verts(polys)
        self.robot.set_facecolor(rgb)
        self.robot.set_edgecolor(rgb * 0.85)
        if len(f.support):
            self.support.set_verts([f.support[:-1]])
            self.support_edge.set_data_3d(f.support[:, 0], f.support[:, 1], f.support[:, 2])
        else:
            self.support.set_verts(np.zeros((0, 3, 3)))
            self.support_edge.set_data_3d([], [], [])
        bottom = float(f.body_solid.vertices[:, 2].min())
        self.cog_drop.set_data_3d([f.cog[0]] * 2, [f.cog[1]] * 2, [f.cog[2], bottom])
        self.cog.set_data_3d([f.cog[0]], [f.cog[1]], [f.cog[2]])
        self._limits(x0, x1)
        self.fig.canvas.draw()
        rgba = np.asarray(self.fig.canvas.buffer_rgba())
        out = np.empty(rgba.shape[:2] + (3,), dtype=np.uint8)
        for ch in range(3):  # plane by plane: 5x faster than a strided copy of [..., :3]
            out[..., ch] = rgba[..., ch]
        title = f"t = {f.t:6.2f} s   step {f.step}   v = {self.scene.trace.speed[k]:.3f} m/s"
        img = Image.fromarray(out)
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
