"""World-frame geometry of a trace, frame by frame, for the replays.

Everything in metres, world frame: x along the course, y to the left, z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitsynth.errors import FileFormatError
from gaitsynth.robot.kinematics import joint_positions
from gaitsynth.trace import Trace

STANCE_COLOR = "#1f4fd8"  # blue: supporting legs (the thesis's rendering)
SWING_COLOR = "#e040a0"  # pink: swinging legs
OFF_COLOR = "#8a8a8a"  # grey: legs out of the gait
BODY_COLOR = "#303030"
SUPPORT_COLOR = "#20a040"
COG_COLOR = "#e08000"
GROUND_COLOR = "#c8b89a"
TRACK_WIDTH = 0.24  # m: width of a foot track drawn under each side
PIT_DRAW_DEPTH = 0.3  # m: holes deeper than this are drawn cut off


@dataclass(frozen=True)
class Frame:
    """One step's geometry: legs (n, 4, 3) coxa/femur/knee/tip, leg class per leg
    ("stance", "swing", "off"), body outline (5, 3), support polygon (k, 3) closed
    (empty with fewer than 3 feet), CoG projection (3,), time (s) and step index."""

    step: int
    t: float
    legs: np.ndarray
    leg_class: tuple[str, ...]
    body: np.ndarray
    support: np.ndarray
    cog: np.ndarray


class Scene:
    """The geometry of a whole trace; ``frame(k)`` is step k."""

    def __init__(self, trace: Trace) -> None:
        if not np.all(np.isfinite(trace.joint)):
            raise FileFormatError("trace: joint angles are missing or not finite")
        self.trace = trace
        self.robot = trace.robot
        self.posture = trace.simulator.posture
        r = self.robot
        off = r.foot_xy_offset()
        self._offset = np.concatenate(
            [off, np.full((r.n_legs, 1), r.leg_origin_z(self.posture))], axis=1
        )  # (n, 3) leg-frame origins in the body frame
        self._pts = joint_positions(r, trace.joint)  # (T, n, 4, 3) leg frames
        self.body_height = r.height(self.posture)

    @property
    def steps(self) -> int:
        return self.trace.steps

    def frame(self, k: int) -> Frame:
        tr = self.trace
        bx = tr.body_x[k]
        legs = self._pts[k] + self._offset[:, None, :] + np.array([bx, 0.0, 0.0])
        mode = tr.modes[k]
        cls = tuple(
            "off" if tr.disabled[k, i] else ("swing" if mode[i] in (1, 2) else "stance")
            for i in range(len(mode))
        )
        half_l, half_w = self.robot.body_length / 2, self.robot.body_width / 2
        z = self.body_height
        body = np.array(
            [
                [bx + half_l, half_w, z],
                [bx - half_l, half_w, z],
                [bx - half_l, -half_w, z],
                [bx + half_l, -half_w, z],
                [bx + half_l, half_w, z],
            ]
        )
        feet = legs[:, -1, :]
        sup = np.array([c == "stance" for c in cls]) & tr.contact[k]
        support = _hull(feet[sup]) if sup.sum() >= 3 else np.zeros((0, 3))
        ground_c = float(np.mean(feet[sup, 2])) if sup.any() else 0.0
        cog = np.array([bx, 0.0, ground_c])
        return Frame(
            step=k, t=float(tr.t[k]), legs=legs, leg_class=cls, body=body, support=support, cog=cog
        )

    def ground_strips(self, x0: float, x1: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per side (left, right): x breakpoints (m) and ground heights (m) over [x0, x1]
        of the foot track, heights clipped at -PIT_DRAW_DEPTH."""
        from gaitsynth.viz.plots import terrain_profile

        out = []
        for left in (True, False):
            gx, gz = terrain_profile(self.trace.terrain, left, x0, x1)
            out.append((gx, np.maximum(gz, -PIT_DRAW_DEPTH)))
        return out

    def ground_quads(self, x0: float, x1: float) -> list[list[tuple[float, float, float]]]:
        """The ground over [x0, x1] as quads (4 corners, m): the floor of each piece of
        both foot tracks and a vertical wall at every change of height."""
        quads: list[list[tuple[float, float, float]]] = []
        for (gx, gz), yc in zip(self.ground_strips(x0, x1), self.track_y(), strict=True):
            y0, y1 = yc - TRACK_WIDTH / 2, yc + TRACK_WIDTH / 2
            for a, b, z in zip(gx[:-1:2], gx[1::2], gz[::2], strict=True):
                quads.append([(a, y0, z), (b, y0, z), (b, y1, z), (a, y1, z)])
            for k in range(1, len(gx) - 1, 2):
                za, zb = gz[k - 1], gz[k + 1]
                if za != zb:
                    x = gx[k]
                    quads.append([(x, y0, za), (x, y1, za), (x, y1, zb), (x, y0, zb)])
        return quads

    def track_y(self) -> tuple[float, float]:
        """Lateral world y (m) of the left and right foot tracks."""
        off = self.robot.foot_xy_offset()
        sides = self.robot.sides()
        return float(off[sides > 0, 1].mean()), float(off[sides < 0, 1].mean())

    def x_range(self, start: int, stop: int) -> tuple[float, float]:
        xs = self.trace.body_x[start:stop]
        reach = self.robot.body_length / 2 + self.robot.stroke
        return float(xs.min() - reach), float(xs.max() + reach)


def _hull(points: np.ndarray) -> np.ndarray:
    """Closed convex hull (k + 1, 3) of points in the horizontal plane (monotone chain)."""
    p = points[np.lexsort((points[:, 1], points[:, 0]))]

    def half(seq: np.ndarray) -> list[np.ndarray]:
        h: list[np.ndarray] = []
        for q in seq:
            while len(h) >= 2 and _cross2(h[-2], h[-1], q) <= 0:
                h.pop()
            h.append(q)
        return h

    lower, upper = half(p), half(p[::-1])
    hull = np.array(lower[:-1] + upper[:-1])
    return np.vstack([hull, hull[:1]]) if len(hull) else np.zeros((0, 3))


def _cross2(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def frame_indices(steps: int, start: int, stop: int | None, stride: int) -> np.ndarray:
    """Steps to draw; ValueError (one line) on a bad range."""
    stop = steps if stop is None else stop
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    if not 0 <= start < stop <= steps:
        raise ValueError(f"frame range [{start}, {stop}) is not within the trace's 0..{steps}")
    return np.arange(start, stop, stride)
