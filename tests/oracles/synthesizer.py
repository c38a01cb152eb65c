"""NumPy references of the synthesizer's elementwise steps (``synthesizer.modes_from_share``,
``synthesizer.evaluation_inputs``), as arrays over the batch: the kernels' test oracles."""

from __future__ import annotations

import numpy as np

from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import HexapodState


def modes_from_share(
    mode: np.ndarray, share: np.ndarray, t21: float | np.ndarray, t_21: float | np.ndarray
) -> np.ndarray:
    """Modes (B, n) int8 of task shares (B, n); thresholds broadcasting against them."""
    stance = (mode == -2) | (mode == -1)
    swing = (mode == 1) | (mode == 2)
    out = np.where(stance, np.where(share < t_21, -2, -1), mode)
    return np.where(swing, np.where(share > t21, 2, 1), out).astype(np.int8)


def evaluation_inputs(state: HexapodState, robot: RobotConfig) -> np.ndarray:
    """The GEM's inputs (B, 8 n + 1): per leg x, z, vx, vz normalised and a one-hot of
    modes -2, -1, 2, 1; then the bias."""
    tip, vel, mode = state.tip, state.tip_velocity, state.mode
    feats = [
        tip[..., 0] / robot.aep,
        tip[..., 2] / robot.z_top,
        vel[..., 0] / robot.swing_speed,
        vel[..., 2] / robot.vertical_speed,
    ] + [(mode == m).astype(float) for m in (-2, -1, 2, 1)]
    x = np.stack(feats, axis=-1).reshape(state.batch, -1)
    return np.concatenate([x, np.ones((state.batch, 1))], axis=1)
