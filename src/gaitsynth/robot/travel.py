"""What a controller may ask of the body's travel besides the modes (ours): a travel
reserve, the critical margin the body keeps while it travels, and a gait stroke, the
centred part of the working range the legs step in (``Simulator.step``)."""

from __future__ import annotations

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.robot.config import RobotConfig


def check_reserve(reserve: np.ndarray, batch: int) -> np.ndarray:
    """The travel reserve (B,) m as floats; ValueError unless finite and >= 0."""
    reserve = np.asarray(reserve, dtype=float)
    if reserve.shape != (batch,):
        raise ValueError(f"travel reserve of shape ({batch},) expected, got {reserve.shape}")
    if not np.all(np.isfinite(reserve) & (reserve >= 0)):
        raise ValueError("the travel reserve must be finite and >= 0 (m)")
    return reserve


def check_stroke(stroke: np.ndarray, batch: int, sd: float) -> np.ndarray:
    """The gait stroke (B,) m as floats; ValueError unless each is in (0, Sd]."""
    stroke = np.asarray(stroke, dtype=float)
    if stroke.shape != (batch,):
        raise ValueError(f"gait stroke of shape ({batch},) expected, got {stroke.shape}")
    if not np.all(np.isfinite(stroke) & (stroke > 0) & (stroke <= sd)):
        raise ValueError(f"the gait stroke must be in (0, Sd = {sd:g}] (m)")
    return stroke


def stroke_window(robot: RobotConfig, stroke: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(PEP', AEP') (B, 1) each, m: the gait strokes ``stroke`` (B,) centred in the legs'
    working range [PEP, AEP]."""
    mid, half = (robot.aep + robot.pep) / 2, np.asarray(stroke, dtype=float)[:, None] / 2
    return mid - half, mid + half


def onto_stroke(robot: RobotConfig, x: np.ndarray, stroke: np.ndarray) -> np.ndarray:
    """Leg-frame x (B, n) in [PEP, AEP] scaled about the middle onto each robot's gait
    stroke (B,) m: [PEP, AEP] -> [PEP', AEP']."""
    mid = (robot.aep + robot.pep) / 2
    return mid + (x - mid) * (np.asarray(stroke, dtype=float) / robot.stroke)[:, None]


def from_stroke(robot: RobotConfig, x: np.ndarray, stroke: np.ndarray) -> np.ndarray:
    """The inverse of ``onto_stroke``, clipped to [PEP, AEP]: [PEP', AEP'] -> [PEP, AEP]."""
    mid = (robot.aep + robot.pep) / 2
    scale = (robot.stroke / np.asarray(stroke, dtype=float))[:, None]
    return np.clip(mid + (x - mid) * scale, robot.pep, robot.aep)


# ----- planar walking: a body velocity command (docs/decisions/velocity-command.md) ----------
def lateral_half(robot: RobotConfig) -> float:
    """Half the lateral working range, m: a tip's leg-frame y stays in [-Sd/4, +Sd/4] (the
    planar working space is the rectangle [PEP, AEP] x [-Sd/4, Sd/4];
    docs/decisions/planar-pose.md)."""
    return robot.stroke / 4


def check_planar_reach(robot: RobotConfig) -> None:
    """ConfigError unless every corner of the planar working space is reachable by the
    leg at the top and the bottom of the vertical range (a robot whose legs reach only
    the straight stroke cannot step sideways)."""
    from gaitsynth.robot.kinematics import inverse_kinematics

    h, w = robot.aep, lateral_half(robot)
    pts = np.array([[x, y, z] for x in (-h, h) for y in (-w, w)
                    for z in (robot.z_bottom, robot.z_top)])  # fmt: skip
    n = robot.n_legs
    tips = np.broadcast_to(pts[:, None, :], (pts.shape[0], n, 3))
    q = inverse_kinematics(robot, tips, check=False)
    if not np.all(np.isfinite(q)):
        raise ConfigError(
            f"this robot's legs cannot reach the planar working space (tip y within "
            f"+-{w:g} m of the stroke): it walks straight ahead only"
        )


def check_command(robot: RobotConfig, command: np.ndarray, batch: int) -> np.ndarray:
    """The body velocity command (B, 3) as floats: (vx m/s, vy m/s, yaw rate rad/s) in the
    body frame, one per robot (a row (3,) for all). ConfigError unless finite and within
    reach: the fastest working-space centre may move at most at the swing speed rho."""
    command = np.asarray(command, dtype=float)
    if command.shape == (3,):
        command = np.broadcast_to(command, (batch, 3))
    if command.shape != (batch, 3):
        raise ConfigError(f"a body velocity command of shape ({batch}, 3) expected, "
                          f"got {command.shape}")  # fmt: skip
    if not np.all(np.isfinite(command)):
        raise ConfigError("the body velocity command must be finite (vx, vy m/s; yaw rate rad/s)")
    fastest = np.max(centre_speeds(robot, command), axis=1)
    if np.any(fastest > robot.swing_speed + 1e-12):
        b = int(np.argmax(fastest))
        raise ConfigError(
            f"command {tuple(float(v) for v in command[b])} is beyond reach: a leg's "
            f"working space would move at {fastest[b]:.3f} m/s, the legs swing at most at "
            f"rho = {robot.swing_speed:g} m/s"
        )
    return command


def centre_speeds(robot: RobotConfig, command: np.ndarray) -> np.ndarray:
    """(B, n) speed of each leg's working-space centre under the command (B, 3), m/s:
    |v + omega x r| with r the centre's body-frame position."""
    o = robot.foot_xy_offset()
    vx = command[:, 0:1] - command[:, 2:3] * o[None, :, 1]
    vy = command[:, 1:2] + command[:, 2:3] * o[None, :, 0]
    return np.hypot(vx, vy)


def command_plan(
    robot: RobotConfig, command: np.ndarray | None, batch: int
) -> tuple[np.ndarray, ...]:
    """What ``step_jit`` takes of a command (B, 3) (None: the thesis's straight walk,
    along +x at the velocity law's speed): the unit twist (B, 3) (the command over the
    speed of its fastest working-space centre, so that (v, 0, 0) gives (1, 0, 0)
    exactly), each leg's swing direction (B, n, 2) (a support foot travels the other way:
    its velocity relative to the body is -(v + omega x r) at the working-space centre r),
    each leg's stroke ratio (B, n) (the chord of the working space along that direction
    through its centre over Sd: 1 straight ahead, 1/2 sideways) and the speed cap (B,)
    m/s (the command's fastest centre speed; +inf without a command). A zero command
    stands: cap 0, the margins and strokes those of the straight walk."""
    n = robot.n_legs
    if command is None:
        twist = np.zeros((batch, 3))
        twist[:, 0] = 1.0
        u = np.zeros((batch, n, 2))
        u[..., 0] = 1.0
        return twist, u, np.ones((batch, n)), np.full(batch, np.inf)
    command = check_command(robot, command, batch)
    ref = np.max(centre_speeds(robot, command), axis=1)
    moving = ref > 0
    straight = np.array([1.0, 0.0, 0.0])
    twist = np.where(moving[:, None], command / np.where(moving, ref, 1.0)[:, None], straight)
    o = robot.foot_xy_offset()
    wx = twist[:, 0:1] - twist[:, 2:3] * o[None, :, 1]  # the centre's velocity, per unit
    wy = twist[:, 1:2] + twist[:, 2:3] * o[None, :, 0]
    norm = np.hypot(wx, wy)
    still = norm <= 1e-12
    safe = np.where(still, 1.0, norm)
    u = np.stack([np.where(still, 1.0, wx / safe), np.where(still, 0.0, wy / safe)], axis=-1)
    u = u + 0.0  # no negative zeros: the straight walk's -0.0 would reach the tips' bits
    ax, ay = np.abs(u[..., 0]), np.abs(u[..., 1])
    with np.errstate(divide="ignore"):
        half = np.minimum(np.where(ax > 0, robot.aep / np.where(ax > 0, ax, 1.0), np.inf),
                          np.where(ay > 0, lateral_half(robot) / np.where(ay > 0, ay, 1.0),
                                   np.inf))  # fmt: skip
    ratio = half / robot.aep
    if np.any(~still & (np.abs(u[..., 1]) > 0)):
        check_planar_reach(robot)
    cap = np.where(moving, ref, 0.0)
    return (np.ascontiguousarray(twist), np.ascontiguousarray(u), np.ascontiguousarray(ratio),
            np.ascontiguousarray(cap))  # fmt: skip


def stroke_positions(
    tip: np.ndarray, direction: np.ndarray, ratio: np.ndarray, robot: RobotConfig
) -> np.ndarray:
    """Each tip's position along its leg's own stroke (B, n), scaled onto [PEP, AEP] (the
    rule base's x): (tip . u) / ratio, u the leg's swing direction and ratio its stroke
    over Sd (``command_plan``); the tip x itself straight ahead."""
    sigma = tip[..., 0] * direction[..., 0] + tip[..., 1] * direction[..., 1]
    return np.clip(sigma / ratio, robot.pep, robot.aep)
