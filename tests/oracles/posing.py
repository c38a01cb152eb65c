"""References in NumPy for the plane hold's compiled kernels
(``gaitsynth.physics.posing``): ``placed``, ``hold`` and ``PlaneHold.targets`` one NumPy
operation at a time, as they were written before they were compiled."""

from __future__ import annotations

import math

import numpy as np


def placed(tip: np.ndarray, offset: np.ndarray, yaw: float) -> np.ndarray:
    y_b = offset[:, 1] + tip[:, 1]
    out = np.array(tip, dtype=float, copy=True)
    out[:, 0] = (offset[:, 0] + tip[:, 0] + y_b * math.sin(yaw)) / math.cos(yaw) - offset[:, 0]
    return out


def hold(y: float, yaw: float, gain: float, max_y: float, max_yaw: float) -> tuple[float, float]:
    dy = float(np.clip(gain * y, -max_y, max_y))
    dyaw = float(np.clip(gain * yaw, -max_yaw, max_yaw))
    return y - dy, yaw - dyaw


def hold_targets(tip: np.ndarray, step: np.ndarray, y: float, yaw: float, gain: float,
                 max_y: float, max_yaw: float, reach: float, offset: np.ndarray,
                 last: np.ndarray, stance: np.ndarray, keep: np.ndarray,
                 feet: np.ndarray | None) -> np.ndarray:  # fmt: skip
    """``PlaneHold(offset, last, gain, max_y, max_yaw, reach).targets(tip, step,
    PlanarPose(0, y, yaw), stance, keep, feet)``."""
    to_y, to_yaw = hold(y, yaw, gain, max_y, max_yaw)
    dy, dyaw = to_y - y, to_yaw - yaw
    out = placed(tip, offset, to_yaw)
    c, s = math.cos(yaw), math.sin(yaw)
    mx, my = c * -step + s * dy, s * step + c * dy
    bx = offset[:, 0] + last[:, 0] - mx
    by = offset[:, 1] + last[:, 1] - my
    c, s = math.cos(dyaw), math.sin(dyaw)
    held = np.stack([c * bx + s * by, -s * bx + c * by], axis=1) - offset
    base = out[:, :2] if feet is None else feet[:, :2]
    off = held - base
    norm = np.hypot(off[:, 0], off[:, 1])
    scale = np.minimum(1.0, reach / np.maximum(norm, 1e-12))
    out[stance, :2] = (base + off * scale[:, None])[stance]
    out[keep] = tip[keep]
    return out


def inverse_kinematics(robot, tip: np.ndarray, side: np.ndarray) -> np.ndarray:  # noqa: ANN001
    """``robot.kinematics.inverse_kinematics(robot, tip, side, check=False)`` with the
    coxa-relative tip in NumPy (elementwise, as it was written before it was compiled)
    and the angles in plain Python's libm."""
    x = tip[..., 0]
    u = side * tip[..., 1] + robot.foot_spread
    z = tip[..., 2] - robot.hip_height
    r = np.hypot(x, u) - robot.coxa
    l2, l3 = robot.femur, robot.tibia
    q = np.full(x.shape + (3,), np.nan)
    for k in np.ndindex(x.shape):
        cos_q3 = (r[k] * r[k] + z[k] * z[k] - l2 * l2 - l3 * l3) / (2 * l2 * l3)
        if abs(cos_q3) < 1.0 and r[k] > 0 and u[k] > 0:
            q3 = -math.acos(cos_q3)
            q2 = math.atan2(z[k], r[k]) - math.atan2(l3 * math.sin(q3), l2 + l3 * math.cos(q3))
            q[k] = (math.atan2(x[k], u[k]), q2, q3)
    return q
