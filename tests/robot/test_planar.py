"""Planar walking under a body velocity command (docs/decisions/planar-pose.md,
velocity-command.md, path-follower.md): the straight walk's bits, feet held in the world,
a circle, a turn in place, a sideways walk, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaitsynth.errors import ConfigError
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.paths import PathFollower, parse_path, path_errors, trace_pose
from gaitsynth.robot.simulator import SUPPORT, Simulator
from gaitsynth.robot.stability import geometry_dir_row, others, pairs
from gaitsynth.robot.travel import check_command, command_plan
from gaitsynth.runner import run

KEYS = ("body_x", "speed", "cm", "sm", "modes", "contact", "tip", "tip_velocity")


def _walk(gait: str, steps: int, command: np.ndarray | None = None, path: str | None = None):
    sim = Simulator()
    ctrl = FixedGaitController(gait, command=command)
    if path is not None:
        ctrl = PathFollower(ctrl, parse_path(path))
    return run(sim, ctrl, steps).traces[0]


@pytest.mark.parametrize("gait", ["tripod", "wave"])
def test_straight_command_is_the_straight_walk_to_the_bit(gait: str) -> None:
    """(rho, 0, 0) goes step by step through the planar code (a pose in the state) and
    gives the compiled straight walk's every bit; y and yaw stay exactly 0."""
    rho = RobotConfig().swing_speed
    plain = _walk(gait, 400)
    commanded = _walk(gait, 400, np.array([rho, 0.0, 0.0]))
    assert commanded.body_y is not None and plain.body_y is None
    for k in KEYS:
        a, b = getattr(plain, k), getattr(commanded, k)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), k
    assert not np.any(commanded.body_y) and not np.any(commanded.body_yaw)
    assert plain.body_x[-1] > 0.5  # it walked


def test_straight_plan_is_exact() -> None:
    """(v, 0, 0) plans the unit twist (1, 0, 0), strokes along +x of ratio 1, exactly."""
    r = RobotConfig()
    twist, u, ratio, cap = command_plan(r, np.array([[0.13, 0.0, 0.0]]), 1)
    assert twist.tolist() == [[1.0, 0.0, 0.0]]
    assert np.all(u[..., 0] == 1.0) and np.all(u[..., 1] == 0.0)
    assert not np.any(np.signbit(u))  # no negative zeros
    assert np.all(ratio == 1.0) and cap.tolist() == [0.13]


def test_sideways_strokes_are_lateral() -> None:
    """A sideways command gives every leg a lateral stroke of the lateral range."""
    r = RobotConfig()
    _, u, ratio, _ = command_plan(r, np.array([0.0, 0.05, 0.0]), 1)
    assert np.allclose(u[0], [[0.0, 1.0]] * r.n_legs)
    assert np.allclose(ratio, 0.5)


def test_turn_gives_each_leg_its_own_stroke() -> None:
    """Turning in place: each stroke perpendicular to the leg's centre radius, the corner
    legs' shorter than the middle legs'."""
    r = RobotConfig()
    _, u, ratio, _ = command_plan(r, np.array([0.0, 0.0, 0.2]), 1)
    o = r.foot_xy_offset()
    assert np.allclose(np.sum(u[0] * o, axis=1), 0.0)  # tangential
    mid = [r.leg_index("R2"), r.leg_index("L2")]
    corner = [r.leg_index("R1"), r.leg_index("L3")]
    assert np.all(ratio[0, corner] < ratio[0, mid].min() - 0.1)


def test_support_feet_stay_put_in_the_world() -> None:
    """Under a command that turns and translates, a foot supporting in two consecutive
    steps keeps its world position (to rounding)."""
    tr = _walk("tripod", 300, np.array([0.06, 0.03, 0.12]))
    r = RobotConfig()
    o = r.foot_xy_offset()
    x, y, yaw = trace_pose(tr)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    bx, by = o[None, :, 0] + tr.tip[..., 0], o[None, :, 1] + tr.tip[..., 1]
    wx, wy = x[:, None] + c * bx - s * by, y[:, None] + s * bx + c * by
    held = (tr.modes[1:] == SUPPORT) & (tr.modes[:-1] == SUPPORT) & tr.contact[:-1]
    assert held.sum() > 500
    moved = np.hypot(np.diff(wx, axis=0), np.diff(wy, axis=0))[held]
    assert moved.max() < 1e-9, moved.max()
    assert abs(yaw[-1]) > 0.5  # it turned


def test_tripod_follows_a_circle() -> None:
    """Tripod on circle:1.0: mean path error <= 0.02 m, the circle walked."""
    tr = _walk("tripod", 3000, path="circle:1.0")
    e = path_errors(parse_path("circle:1.0"), *trace_pose(tr))
    assert e["path_error_mean_m"] <= 0.02, e
    assert e["path_done"] > 0.95, e


def test_turn_in_place_ends_on_its_heading() -> None:
    """turn:360 in place ends within 5 degrees of a full turn, the body where it was."""
    tr = _walk("tripod", 3000, path="turn:360")
    x, y, yaw = trace_pose(tr)
    assert abs(math.degrees(yaw[-1]) - 360) < 5, math.degrees(yaw[-1])
    assert np.hypot(x, y).max() < 0.01


def test_sideways_walk_keeps_its_heading() -> None:
    """(0, 0.05, 0): the body travels within 2 degrees of +y, its yaw within 2 degrees."""
    tr = _walk("tripod", 800, np.array([0.0, 0.05, 0.0]))
    x, y, yaw = trace_pose(tr)
    assert y[-1] > 1.0
    assert abs(math.degrees(math.atan2(y[-1], x[-1])) - 90) < 2
    assert np.degrees(np.abs(yaw)).max() < 2
    assert np.max(tr.speed) <= 0.05 * (1 + 1e-9)  # at most the command's speed


def test_front_margin_along_the_travel() -> None:
    """The front margin is taken along the direction of travel: a square of feet
    +-1 m about the CoG has front margin 1 along +y and sqrt(2) along the diagonal."""
    px = np.array([1.0, -1.0, -1.0, 1.0])
    py = np.array([1.0, 1.0, -1.0, -1.0])
    sup = np.ones(4, dtype=np.bool_)
    pi, pj = pairs(4)
    k = pi.size
    scratch = [np.empty(k) for _ in range(6)]
    _, front, rear, _ = geometry_dir_row(px, py, sup, pi, pj, others(4), *scratch, 0.0, 1.0)
    assert front == pytest.approx(1.0) and rear == pytest.approx(1.0)
    d = 1 / math.sqrt(2)
    _, front, _, _ = geometry_dir_row(px, py, sup, pi, pj, others(4), *scratch, d, d)
    assert front == pytest.approx(math.sqrt(2))


@pytest.mark.parametrize(
    "command", [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (math.nan, 0.0, 0.0), (0.1, 0.0)]
)
def test_command_beyond_reach_or_malformed(command: tuple) -> None:
    with pytest.raises(ConfigError):
        check_command(RobotConfig(), np.array(command), 1)


@pytest.mark.parametrize(
    "spec", ["circle", "circle:x", "circle:0", "line:-1", "turn:nan", "spiral:1", "line:1e9"]
)
def test_bad_path_specs(spec: str) -> None:
    with pytest.raises(ConfigError):
        parse_path(spec)


def test_waypoint_files(tmp_path) -> None:  # noqa: ANN001
    good = tmp_path / "ok.txt"
    good.write_text("# x y\n1 0\n1,1  # a corner\n\n")
    p = parse_path(f"waypoints:{good}")
    assert p.length == pytest.approx(2.0)
    for text in ("1 2 3\n", "a b\n", "", "1 inf\n"):
        bad = tmp_path / "bad.txt"
        bad.write_text(text)
        with pytest.raises(ConfigError):
            parse_path(f"waypoints:{bad}")
    with pytest.raises(ConfigError):
        parse_path(f"waypoints:{tmp_path / 'missing.txt'}")
    binary = tmp_path / "bin.txt"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ConfigError):
        parse_path(f"waypoints:{binary}")
