"""Paths in the plane and a pure-pursuit follower that turns one into body velocity
commands (docs/decisions/path-follower.md).

A path is given relative to the robot's start pose (x forward, y left, heading 0):

* ``circle:R`` a full circle of radius R m, counter-clockwise (R < 0: clockwise),
  starting at the body and tangent to its heading;
* ``line:L`` straight ahead L m;
* ``turn:DEG`` a turn in place by DEG degrees (> 0 to the left);
* ``waypoints:FILE`` a polyline from the start through the points of FILE, a text file
  of one ``x y`` (or ``x,y``) pair a line, m (``#`` starts a comment).

The follower (``PathFollower``) wraps a controller that takes a body velocity command
(``command``: a fixed gait or the synthesizer): every step it sets the command from the
body's pose, pure pursuit on a polyline (Coulter 1992: curvature 2 y_L / L^2 to the
look-ahead point (x_L, y_L) in the body frame), a proportional yaw rate for a turn, and
a zero command (stand) at the path's end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.fileio import read_text
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.controller import Action, Controller
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.robot.travel import centre_speeds

#: the polyline's resolution, m
_DS = 0.005
#: the largest path (m of length, or points) a path may have
MAX_LENGTH_M, MAX_POINTS = 1000.0, 100_000


@dataclass(frozen=True)
class PlanarPath:
    """A path relative to the start pose: a polyline ``points`` (P, 2) m with arc lengths
    ``s`` (P,), or a turn in place by ``turn`` rad (``points`` then the start alone)."""

    spec: str
    points: np.ndarray
    s: np.ndarray
    turn: float | None = None

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def tangent(self, k: np.ndarray) -> np.ndarray:
        """Heading (rad) of the polyline at point indices k."""
        p = self.points
        a = np.clip(k, 0, len(p) - 2)
        d = p[a + 1] - p[a]
        return np.arctan2(d[..., 1], d[..., 0])


def _polyline(points: np.ndarray, spec: str) -> PlanarPath:
    """A path through ``points`` (P, 2), resampled every ``_DS`` m."""
    seg = np.diff(points, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    keep = np.concatenate([[True], lengths > 1e-9])
    points = points[keep]
    seg = np.diff(points, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    if lengths.size == 0:
        raise ConfigError(f"path {spec!r} has no length")
    total = float(lengths.sum())
    if total > MAX_LENGTH_M:
        raise ConfigError(f"path {spec!r} is {total:.1f} m long, at most {MAX_LENGTH_M:g} m")
    s = np.concatenate([[0.0], np.cumsum(lengths)])
    fine = np.linspace(0.0, total, max(2, int(math.ceil(total / _DS)) + 1))
    pts = np.stack([np.interp(fine, s, points[:, 0]), np.interp(fine, s, points[:, 1])], axis=1)
    return PlanarPath(spec, pts, fine)


def _number(spec: str, text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"bad --path {spec!r}: {what} must be a number") from None
    if not math.isfinite(v) or v == 0:
        raise ConfigError(f"bad --path {spec!r}: {what} must be finite and non-zero")
    return v


def read_waypoints(path: Path) -> np.ndarray:
    """The points (P, 2) of a waypoints file; ConfigError (one line) if it is not one."""
    text = read_text(path, "waypoints file", ConfigError)
    rows = []
    for k, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].replace(",", " ").split()
        if not body:
            continue
        try:
            xy = [float(v) for v in body]
        except ValueError:
            raise ConfigError(f"waypoints file {path}, line {k}: expected 'x y' in m") from None
        if len(xy) != 2 or not all(math.isfinite(v) for v in xy):
            raise ConfigError(f"waypoints file {path}, line {k}: expected two finite numbers")
        rows.append(xy)
    if not rows:
        raise ConfigError(f"waypoints file {path}: no points")
    if len(rows) > MAX_POINTS:
        raise ConfigError(f"waypoints file {path}: more than {MAX_POINTS} points")
    return np.array(rows, dtype=float)


def parse_path(spec: str) -> PlanarPath:
    """The path of a ``--path`` value (module docstring); ConfigError on a bad one."""
    kind, sep, arg = spec.partition(":")
    if not sep or not arg:
        raise ConfigError(f"bad --path {spec!r}: expected circle:R, line:L, turn:DEG or "
                          "waypoints:FILE")  # fmt: skip
    if kind == "circle":
        r = _number(spec, arg, "the radius")
        if abs(r) > MAX_LENGTH_M / (2 * math.pi):
            raise ConfigError(f"bad --path {spec!r}: the circle is too large")
        a = np.linspace(0.0, 2 * math.pi, max(16, int(2 * math.pi * abs(r) / _DS)) + 1)
        pts = np.stack([abs(r) * np.sin(a), r * (1 - np.cos(a))], axis=1)
        return _polyline(pts, spec)
    if kind == "line":
        length = _number(spec, arg, "the length")
        if length < 0:
            raise ConfigError(f"bad --path {spec!r}: the length must be > 0 m")
        return _polyline(np.array([[0.0, 0.0], [length, 0.0]]), spec)
    if kind == "turn":
        deg = _number(spec, arg, "the angle")
        if abs(deg) > 3600:
            raise ConfigError(f"bad --path {spec!r}: at most 3600 degrees")
        return PlanarPath(spec, np.zeros((1, 2)), np.zeros(1), turn=math.radians(deg))
    if kind == "waypoints":
        pts = read_waypoints(Path(arg))
        return _polyline(np.vstack([[0.0, 0.0], pts]), spec)
    raise ConfigError(f"unknown --path kind {kind!r} (expected circle, line, turn or waypoints)")


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into (-pi, pi]."""
    return -((-np.asarray(a) + np.pi) % (2 * np.pi) - np.pi)


class PathFollower:
    """A controller that follows ``path`` by setting the body velocity command of the
    controller ``inner`` (its ``command`` attribute) every step, then acting as it does.

    ``speed`` m/s: the body speed asked along a polyline, ``lookahead`` m: pure
    pursuit's look-ahead distance, ``yaw_rate`` rad/s: the turn's largest yaw rate; each
    command is scaled down to the robot's reach (``travel.check_command``)."""

    def __init__(
        self,
        inner: Controller,
        path: PlanarPath,
        speed: float = 0.1,
        lookahead: float = 0.3,
        yaw_rate: float = 0.25,
    ) -> None:
        if not hasattr(inner, "command"):
            raise ConfigError(f"controller {inner.name!r} takes no body velocity command")
        self.inner, self.path = inner, path
        self.name = inner.name
        self.speed, self.lookahead, self.yaw_rate = speed, lookahead, yaw_rate
        self.robot: RobotConfig | None = None
        self.progress = np.zeros(0, dtype=np.int64)  # (B,) nearest polyline point index
        self.turned = np.zeros(0)  # (B,) yaw turned so far, rad (a turn)
        self.done = np.zeros(0, dtype=bool)

    # the inner controller's start and reset
    def initial_tip_x(self, sim: Simulator, batch: int, rng: np.random.Generator) -> np.ndarray:
        return self.inner.initial_tip_x(sim, batch, rng)

    def reset(self, sim: Simulator, state: HexapodState) -> None:
        self.robot = sim.robot
        b = state.batch
        self.progress = np.zeros(b, dtype=np.int64)
        self.turned = np.zeros(b)
        self.done = np.zeros(b, dtype=bool)
        self.inner.command = np.zeros((b, 3))  # type: ignore[attr-defined]
        self.inner.reset(sim, state)

    def command_for(self, state: HexapodState) -> np.ndarray:
        """The command (B, 3) for the state's poses; advances the progress."""
        b = state.batch
        x, y, yaw = pose_of(state)
        path, cmd = self.path, np.zeros((b, 3))
        if path.turn is not None:
            left = path.turn - yaw
            self.turned = yaw
            self.done |= np.abs(left) < math.radians(0.25)
            rate = np.clip(2.0 * left, -self.yaw_rate, self.yaw_rate)
            cmd[:, 2] = np.where(self.done, 0.0, rate)
        else:
            pts, window = path.points, int(math.ceil(4 * self.lookahead / _DS))
            for r in range(b):
                k0 = int(self.progress[r])
                seg = pts[k0 : k0 + window]
                d2 = (seg[:, 0] - x[r]) ** 2 + (seg[:, 1] - y[r]) ** 2
                k = k0 + int(np.argmin(d2))
                self.progress[r] = k
                s_look = path.s[k] + self.lookahead
                end = path.s[-1]
                if s_look > end:  # beyond the end: aim at the end
                    gx, gy = pts[-1]
                else:
                    gx = np.interp(s_look, path.s, pts[:, 0])
                    gy = np.interp(s_look, path.s, pts[:, 1])
                dx, dy = gx - x[r], gy - y[r]
                c, s = math.cos(yaw[r]), math.sin(yaw[r])
                lx, ly = c * dx + s * dy, -s * dx + c * dy
                dist = math.hypot(lx, ly)
                to_end = math.hypot(pts[-1, 0] - x[r], pts[-1, 1] - y[r])
                if end - path.s[k] < 0.02 and to_end < 0.05:
                    self.done[r] = True
                if self.done[r] or dist < 1e-9:
                    continue
                v = (
                    self.speed
                    if end - path.s[k] > self.lookahead
                    else max(0.2 * self.speed, self.speed * to_end / self.lookahead)
                )
                curv = 2.0 * ly / dist**2
                cmd[r] = (v, 0.0, v * curv)
        return self.within_reach(cmd)

    def within_reach(self, cmd: np.ndarray) -> np.ndarray:
        """``cmd`` (B, 3) scaled down where its fastest working-space centre would move
        faster than 95 % of the swing speed."""
        assert self.robot is not None
        fastest = np.max(centre_speeds(self.robot, cmd), axis=1)
        top = 0.95 * self.robot.swing_speed
        scale = np.where(fastest > top, top / np.where(fastest > 0, fastest, 1.0), 1.0)
        return cmd * scale[:, None]

    def act(self, state: HexapodState) -> Action:
        self.inner.command = self.command_for(state)  # type: ignore[attr-defined]
        return self.inner.act(state)


def pose_of(state: HexapodState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The body's x, y and yaw (B,) each of a state (y and yaw 0 where it has none)."""
    zeros = np.zeros(state.batch)
    y = zeros if state.body_y is None else state.body_y
    yaw = zeros if state.body_yaw is None else state.body_yaw
    return state.body_x, y, yaw


def path_errors(path: PlanarPath, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> dict:
    """How a walked pose sequence (T,) each (world, from the start pose) followed
    ``path``: the mean and largest distance to the path (m), the mean heading error
    (deg: against the tangent of the nearest point, or for a turn against the turn's
    target), the final heading error (deg), and the share of the path covered
    (``path_done``, 0..1)."""
    if x.size == 0:
        return {"path_error_mean_m": 0.0, "path_error_max_m": 0.0,
                "heading_error_mean_deg": 0.0, "heading_error_final_deg": 0.0,
                "path_done": 0.0}  # fmt: skip
    if path.turn is not None:
        dist = np.hypot(x, y)
        err = np.degrees(np.abs(_wrap(yaw - path.turn)))
        # while turning, the heading error is how far the heading trails the target
        done = float(np.clip(yaw[-1] / path.turn, 0.0, 1.0))
        return {"path_error_mean_m": float(dist.mean()), "path_error_max_m": float(dist.max()),
                "heading_error_mean_deg": float(err.mean()),
                "heading_error_final_deg": float(err[-1]), "path_done": done}  # fmt: skip
    pts = path.points
    near = np.empty(x.size, dtype=np.int64)
    dist = np.empty(x.size)
    chunk = 256
    for a in range(0, x.size, chunk):
        d2 = (x[a : a + chunk, None] - pts[None, :, 0]) ** 2 + (
            y[a : a + chunk, None] - pts[None, :, 1]
        ) ** 2
        near[a : a + chunk] = np.argmin(d2, axis=1)
        dist[a : a + chunk] = np.sqrt(d2[np.arange(d2.shape[0]), near[a : a + chunk]])
    # progress along the path is monotone: the furthest point reached so far
    reached = np.maximum.accumulate(near)
    # a closed path (a circle) ends where it starts: its share covered is the walked arc
    # over its length, an open one's the furthest point reached
    if np.hypot(*(pts[-1] - pts[0])) < 1e-6:
        walked = float(np.sum(np.hypot(np.diff(x), np.diff(y)))) + math.hypot(x[0], y[0])
        done = min(1.0, walked / path.length)
    else:
        done = float(path.s[reached[-1]] / path.length)
    heading = np.degrees(np.abs(_wrap(yaw - path.tangent(near))))
    return {"path_error_mean_m": float(dist.mean()), "path_error_max_m": float(dist.max()),
            "heading_error_mean_deg": float(heading.mean()),
            "heading_error_final_deg": float(heading[-1]), "path_done": float(done)}  # fmt: skip


def trace_pose(trace: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A trace's body x (from its start), y and yaw (T,) each (0 where it has none)."""
    x = np.asarray(trace.body_x) - float(trace.body_x_initial)  # type: ignore[attr-defined]
    y = getattr(trace, "body_y", None)
    yaw = getattr(trace, "body_yaw", None)
    return (x, np.zeros_like(x) if y is None else np.asarray(y),
            np.zeros_like(x) if yaw is None else np.asarray(yaw))  # fmt: skip
