"""The body's pose in the plane: the plan's feet placed in the world by it, and a
heading and lateral hold (``PhysicsConfig.plane_hold``, docs/decisions/heading-hold.md).

The kinematic plan walks a straight world: its body at (x, y = 0, yaw = 0), each foot
on its side's track at world x = body x + leg offset + tip x, where the plan reads the
ground. On MuJoCo the body drifts in y and yaw, and leg-frame tips handed to the
servos as they are put the feet off that x: a body yawed 9.3 deg puts a rear foot 7 cm
behind the ground the plan reads (docs/physics.md, "What breaks"). ``PlaneHold``
places each swinging foot at the plan's world x, whatever the yaw, and turns the
stance feet so that the body goes back to y = 0, yaw = 0. Roll, pitch and height are
left alone here."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numba
import numpy as np


class PhysicsWorld(Protocol):
    """What the pose reads of a MuJoCo world (``physics.walk.PhysicsWorld``)."""

    data: Any
    torso: int


@dataclass(frozen=True)
class PlanarPose:
    """A body pose in the plane: x, y (m) and yaw (rad, about +z, 0 along +x)."""

    x: float
    y: float
    yaw: float

    @classmethod
    def of(cls, world: PhysicsWorld) -> PlanarPose:
        """The measured body's pose: its position's x, y and the heading of its x axis
        in the plane (atan2 of the rotation's first column; roll and pitch aside)."""
        d = world.data
        rot = d.xmat[world.torso]  # row-major 3 x 3, body -> world
        pos = d.xpos[world.torso]
        return cls(float(pos[0]), float(pos[1]), math.atan2(float(rot[3]), float(rot[0])))


def placed(tip: np.ndarray, offset: np.ndarray, yaw: float) -> np.ndarray:
    """Leg-frame tips (n, 3), m, of a body yawed by ``yaw`` (rad) that put each foot at
    the world x, relative to the body, where the plan's leg-frame tips ``tip`` (n, 3)
    put it with the body at yaw 0: x_b cos(yaw) - y_b sin(yaw) = offset_x + tip_x, the
    body-frame y_b = offset_y + tip_y and z kept. ``offset`` (n, 2): the leg frames'
    origins in the body frame (``RobotConfig.foot_xy_offset``). The lateral place is
    the body's: the ground is two tracks along x, 3 m wide each, so a foot's ground
    depends on its world x alone, and moving the feet sideways upsets the tripod's
    rocking (docs/decisions/heading-hold.md)."""
    out = np.array(tip, dtype=float, copy=True)
    _placed_jit(np.ascontiguousarray(offset, dtype=float), float(yaw), out)
    return out


@numba.njit(cache=True)
def _placed_jit(offset, yaw, out):  # noqa: ANN001, ANN202 - numba types
    """``placed`` in place on ``out`` (n, 3), the plan's tips: x_b = (offset_x + tip_x +
    (offset_y + tip_y) sin(yaw)) / cos(yaw) - offset_x; libm's sin and cos."""
    s, c = math.sin(yaw), math.cos(yaw)
    for i in range(out.shape[0]):
        y_b = offset[i, 1] + out[i, 1]
        out[i, 0] = (offset[i, 0] + out[i, 0] + y_b * s) / c - offset[i, 0]


def world_x(tip: np.ndarray, offset: np.ndarray, yaw: float) -> np.ndarray:
    """World x (n,), m, relative to the body, of leg-frame tips ``tip`` (n, 3) of a body
    yawed by ``yaw`` (rad): the plan's x of the feet that ``placed`` puts there."""
    return (offset[:, 0] + tip[:, 0]) * math.cos(yaw) - (offset[:, 1] + tip[:, 1]) * math.sin(yaw)


def hold(pose: PlanarPose, gain: float, max_y: float, max_yaw: float) -> PlanarPose:
    """The pose the body is commanded to in one control step: the measured ``pose`` moved
    back towards y = 0, yaw = 0 by ``gain`` (share, 1/step) of its error, by at most
    ``max_y`` (m) and ``max_yaw`` (rad) a step. Gain 0 holds nothing."""
    y, yaw = _hold_jit(pose.y, pose.yaw, gain, max_y, max_yaw)
    return PlanarPose(pose.x, y, yaw)


@numba.njit(cache=True)
def _clip(v, lo, hi):  # noqa: ANN001, ANN202 - numba types
    """``np.clip`` of one number (NaN stays NaN)."""
    return lo if v < lo else hi if v > hi else v


@numba.njit(cache=True)
def _hold_jit(y, yaw, gain, max_y, max_yaw):  # noqa: ANN001, ANN202 - numba types
    """``hold``'s commanded y (m) and yaw (rad) of a measured y and yaw."""
    return y - _clip(gain * y, -max_y, max_y), yaw - _clip(gain * yaw, -max_yaw, max_yaw)


@numba.njit(cache=True)
def _hold_targets_jit(tip, step, y, yaw, gain, max_y, max_yaw, reach, offset, last,
                      feet, stance, keep, out):  # noqa: ANN001, ANN202 - numba types  # fmt: skip
    """``PlaneHold.targets`` into ``out`` (n, 3), the plan's tips ``tip`` copied in:
    ``feet`` (n, 3) the physical feet, or ``out``'s placed tips where there are none
    (an empty array)."""
    to_y, to_yaw = _hold_jit(y, yaw, gain, max_y, max_yaw)
    dy, dyaw = to_y - y, to_yaw - yaw
    _placed_jit(offset, to_yaw, out)
    c0, s0 = math.cos(yaw), math.sin(yaw)
    c1, s1 = math.cos(dyaw), math.sin(dyaw)
    placed_base = feet.shape[0] == 0
    for i in range(out.shape[0]):
        if keep[i]:
            out[i, 0], out[i, 1], out[i, 2] = tip[i, 0], tip[i, 1], tip[i, 2]
            continue
        if not stance[i]:
            continue
        mx, my = c0 * -step[i] + s0 * dy, s0 * step[i] + c0 * dy  # the body's move
        bx = offset[i, 0] + last[i, 0] - mx
        by = offset[i, 1] + last[i, 1] - my
        hx = (c1 * bx + s1 * by) - offset[i, 0]
        hy = (-s1 * bx + c1 * by) - offset[i, 1]
        # at most ``reach`` from where the physical foot is: a body that cannot follow
        # (feet off the ground, blocked) does not wind the commands out of the legs'
        # reach. Not from the plan's place as ``placed`` turns it with the measured yaw:
        # a stance command held there turns with the body and lets it spin
        base_x, base_y = (out[i, 0], out[i, 1]) if placed_base else (feet[i, 0], feet[i, 1])
        ox, oy = hx - base_x, hy - base_y
        norm = math.hypot(ox, oy)
        scale = reach / (1e-12 if norm < 1e-12 else norm)  # np.maximum: NaN stays NaN
        scale = 1.0 if scale >= 1.0 else scale  # np.minimum(1, scale)
        out[i, 0], out[i, 1] = base_x + ox * scale, base_y + oy * scale


_NO_FEET = np.empty((0, 3))  #: ``_hold_targets_jit``'s feet where there are none


class PlaneHold:
    """The heading and lateral hold's state: the tips (n, 3) commanded last step, in the
    leg frames of the body as it was then.

    Each control step (``targets``), with the body measured at ``pose``:

    * the hold's step: the body is to move by ``hold``'s correction (dy, dyaw) this
      step, at most ``max_y`` and ``max_yaw``;
    * a leg not in a stance mode is ``placed`` for the body's yaw after that step: it
      lands at the world x where the plan reads its ground, whatever the yaw;
    * a stance leg's foot stands still in the world while the body moves: its last
      command, moved by the plan's own tip step (along world x: the plan's stance tips
      go back as its body goes on) and by the hold's step, taken rigidly
      (p' = R(dyaw)^T (p - R(yaw)^T (-step, dy)), body frame). It is incremental, not
      placed afresh from the measured pose: placed afresh, every step would drop the
      servos' standing error (their command set to where the foot is) and the body
      would creep by that error every step (about 1.5 mm a step, seen); incremental,
      the hold's steps add up and take the body back to y = 0, yaw = 0. A command is
      kept within ``reach`` of its physical foot (``feet``), so that a body that does
      not follow cannot wind it up.

    z stays the plan's (stance feet pressed to the ground by ``walk.stance_targets``);
    a leg out of the gait keeps its plan tip."""

    def __init__(self, offset: np.ndarray, tip: np.ndarray, gain: float, max_y: float,
                 max_yaw: float, reach: float) -> None:  # fmt: skip
        self.offset = np.asarray(offset, dtype=float)  #: (n, 2) leg-frame origins, m
        self.last = np.array(tip, dtype=float, copy=True)  #: (n, 3) last command, m
        self.gain, self.max_y, self.max_yaw, self.reach = gain, max_y, max_yaw, reach

    def move_frames(self, delta: np.ndarray) -> None:
        """The plan's leg frames moved forward by ``delta`` (n,) m (``Simulator.respread``):
        the origins with them, the last command re-expressed in them (the feet kept)."""
        self.offset = self.offset.copy()
        self.offset[:, 0] += delta
        self.last[:, 0] -= delta

    def targets(self, tip: np.ndarray, step: np.ndarray, pose: PlanarPose,
                stance: np.ndarray, keep: np.ndarray,
                feet: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
        """Leg-frame targets (n, 3) of the plan's tips ``tip`` (n, 3), whose x moved by
        ``step`` (n,) m in this step's plan, for the body measured at ``pose``;
        ``stance`` (n,) legs in a stance mode, ``keep`` (n,) legs out of the gait;
        ``feet`` (n, 3): the physical feet now, leg frames (``PhysicsWorld.pose``), that
        the reach is taken from (None: from the plan's place, ``placed``)."""
        out = np.array(tip, dtype=float, copy=True)
        _hold_targets_jit(tip, np.asarray(step, dtype=float), pose.y, pose.yaw, self.gain,
                          self.max_y, self.max_yaw, self.reach, self.offset, self.last,
                          _NO_FEET if feet is None else feet, stance, keep, out)  # fmt: skip
        self.last = out.copy()
        return out
