r"""Analytic inverse and forward kinematics of the three-link leg (thesis section 4.1).

Angle conventions (every leg alike; arrays end in an axis of 3 = (q1, q2, q3))::

    top view, left leg (a right leg is its mirror image)

          +x (forward, walking direction)
           ^
           |      q1 > 0: tip ahead of the coxa (protraction)
           |     /
           |    /  q1
      body |   /)
     ======o--------------> outward (+y for a left leg, -y for a right leg)
         coxa joint (yaw about the vertical axis)

    side view along the leg (outward distance u, height z)

                 knee
        femur  __o
             _/   \         q2: femur pitch above the horizontal (> 0 up)
      coxa  /      \ tibia  q3: tibia pitch relative to the femur,
     o----o/        \            in (-pi, 0): the knee-up branch, always used
     coxa  femur     \
     joint joint      * tip (point foot)

Leg frame: origin at the centre of the leg's working space, axes parallel to the
body frame (x forward, y left, z up).  The coxa joint sits at
(0, -side * foot_spread, +hip_height) in it, side = +1 left, -1 right.  With the
knee-up branch the solution is unique, and ``RobotConfig`` checks that every
point of the working space lies strictly inside the annulus
|femur - tibia| < d < femur + tibia, so IK exists everywhere and never flips.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from gaitsynth.robot.config import RobotConfig


def inverse_kinematics(
    robot: RobotConfig, tip: np.ndarray, side: np.ndarray | None = None, *, check: bool = True
) -> np.ndarray:
    """Joint angles (..., n, 3) in radians of leg-frame tip positions (..., n, 3) in m.

    ``side`` is +1/-1 per leg (defaults to the robot's legs).  Unreachable targets
    raise ValueError when ``check``; otherwise their angles are NaN.
    """
    tip = np.asarray(tip, dtype=float)
    if tip.shape[-1] != 3:
        raise ValueError(f"tip positions need a last axis of 3, got shape {tip.shape}")
    if side is None:
        side = robot.sides().astype(float)
    shape = tip.shape[:-1]
    sides = np.asarray(side, dtype=float)
    if sides.shape != shape:
        sides = np.broadcast_to(sides, shape)
    q, ok = _leg_angles(np.ascontiguousarray(tip).reshape(-1, 3),
                        np.ascontiguousarray(sides).ravel(), float(robot.foot_spread),
                        float(robot.hip_height), float(robot.coxa), float(robot.femur),
                        float(robot.tibia))  # fmt: skip
    q, ok = q.reshape(shape + (3,)), ok.reshape(shape)
    if check and not np.all(ok):
        bad = np.argwhere(~ok)[0]
        raise ValueError(f"tip position {tip[tuple(bad)].tolist()} is out of reach")
    return q


@numba.njit(cache=True)
def _leg_angles(tip, side, spread, hip, l1, l2, l3):  # noqa: ANN001, ANN202 - numba types
    """Joint angles (N, 3) and reachability (N,) of leg-frame tips (N, 3), sides (N,):
    the tip relative to the coxa joint, x, u = side y + spread (outward), z = z - hip,
    and r = hypot(x, u) - l1 the horizontal distance from the femur joint; q1 =
    atan2(x, u); q3 on the knee-up branch from the law of cosines; q2 from the femur
    joint's view of the tip; NaN where out of reach. libm's hypot, acos and atan2
    (compiled): NumPy's arccos takes other SIMD loops on an AVX-512 CPU, and the angles
    must be the same bits on every machine."""
    n = tip.shape[0]
    q = np.empty((n, 3))
    ok = np.empty(n, dtype=np.bool_)
    for k in range(n):
        x = tip[k, 0]
        u = side[k] * tip[k, 1] + spread
        z = tip[k, 2] - hip
        r = math.hypot(x, u) - l1
        cos_q3 = (r * r + z * z - l2 * l2 - l3 * l3) / (2 * l2 * l3)
        ok[k] = abs(cos_q3) < 1.0 and r > 0 and u > 0
        if ok[k]:
            q3 = -math.acos(cos_q3)
            q[k, 0] = math.atan2(x, u)
            q[k, 1] = math.atan2(z, r) - math.atan2(l3 * math.sin(q3), l2 + l3 * math.cos(q3))
            q[k, 2] = q3
        else:
            q[k, 0] = q[k, 1] = q[k, 2] = np.nan
    return q, ok


def forward_kinematics(
    robot: RobotConfig, joint: np.ndarray, side: np.ndarray | None = None
) -> np.ndarray:
    """Leg-frame tip positions (..., n, 3) in m of joint angles (..., n, 3) in radians."""
    pts = joint_positions(robot, joint, side)
    return pts[..., -1, :]


def joint_positions(
    robot: RobotConfig, joint: np.ndarray, side: np.ndarray | None = None
) -> np.ndarray:
    """Leg-frame positions (..., n, 4, 3) of coxa joint, femur joint, knee and tip, m.

    Used by drawing code to put the three links of every leg on screen.
    """
    joint = np.asarray(joint, dtype=float)
    if side is None:
        side = robot.sides().astype(float)
    side = np.asarray(side, dtype=float)
    q1, q2, q3 = joint[..., 0], joint[..., 1], joint[..., 2]
    l1, l2, l3 = robot.coxa, robot.femur, robot.tibia
    s1, c1 = np.sin(q1), np.cos(q1)
    reach = (0.0, l1, l1 + l2 * np.cos(q2), l1 + l2 * np.cos(q2) + l3 * np.cos(q2 + q3))
    height = (0.0, 0.0, l2 * np.sin(q2), l2 * np.sin(q2) + l3 * np.sin(q2 + q3))
    out = []
    for r, h in zip(reach, height, strict=True):
        r = np.broadcast_to(r, q1.shape)
        h = np.broadcast_to(h, q1.shape)
        x = s1 * r
        u = c1 * r
        y = side * (u - robot.foot_spread)
        out.append(np.stack([x, y, h + robot.hip_height], axis=-1))
    return np.stack(out, axis=-2)
