"""What the gait synthesizer observes of a state: each leg's label memberships of its
tip x (the GSM's antecedents, phase gated and not) and the GEM's input vector (tips and
tip velocities in leg frames, modes, a bias)."""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import HexapodState
from gaitsynth.synth.rules import memberships_both

N_EVAL_PER_LEG = 8  # x, z, vx, vz (normalised) and a one-hot of the four modes


def evaluation_inputs(state: HexapodState, robot: RobotConfig) -> np.ndarray:
    """GEM input (B, 6 * 8 + 1): tip positions and velocities in leg frames, modes, bias."""
    c, r = np.ascontiguousarray, robot
    return _evaluation_inputs(
        c(state.tip, dtype=float), c(state.tip_velocity, dtype=float), c(state.mode), r.aep,
        r.z_top, r.swing_speed, r.vertical_speed,
    )  # fmt: skip


@numba.njit(cache=True)
def _evaluation_inputs(tip, vel, mode, aep, z_top, swing_speed, vertical_speed):  # noqa: ANN001, ANN202
    """``evaluation_inputs`` (B, 8 n + 1) of the tips and tip velocities (B, n, 3) in leg
    frames and the modes (B, n): per leg x / AEP, z / z_top, vx / rho, vz / vertical
    speed, a one-hot of modes -2, -1, 2, 1; then the bias 1."""
    nb, n = mode.shape
    out = np.empty((nb, N_EVAL_PER_LEG * n + 1))
    for b in range(nb):
        for i in range(n):
            k, m = N_EVAL_PER_LEG * i, mode[b, i]
            out[b, k] = tip[b, i, 0] / aep
            out[b, k + 1] = tip[b, i, 2] / z_top
            out[b, k + 2] = vel[b, i, 0] / swing_speed
            out[b, k + 3] = vel[b, i, 2] / vertical_speed
            out[b, k + 4] = 1.0 if m == -2 else 0.0
            out[b, k + 5] = 1.0 if m == -1 else 0.0
            out[b, k + 6] = 1.0 if m == 2 else 0.0
            out[b, k + 7] = 1.0 if m == 1 else 0.0
        out[b, N_EVAL_PER_LEG * n] = 1.0
    return out


@numba.njit(cache=True)
def memberships_and_inputs(tip_x, mode, disabled, c, sl, sr, swing_label, tip, vel, aep,  # noqa: ANN001, ANN201
                           z_top, swing_speed, vertical_speed):  # fmt: skip
    """``rules.memberships_both`` and ``evaluation_inputs`` in one call."""
    gated, free = memberships_both(tip_x, mode, disabled, c, sl, sr, swing_label)
    return gated, free, _evaluation_inputs(tip, vel, mode, aep, z_top, swing_speed,
                                           vertical_speed)  # fmt: skip


def observed(
    labels: tuple[np.ndarray, ...], tip_x: np.ndarray, state: HexapodState, robot: RobotConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The label memberships of tip x (B, n), phase gated and not (the label arrays
    ``rules.label_arrays``), and the GEM's inputs of ``state``, by one kernel."""
    c, r = np.ascontiguousarray, robot
    return memberships_and_inputs(
        c(tip_x, dtype=float), c(state.mode), c(state.disabled, dtype=bool), *labels,
        c(state.tip, dtype=float), c(state.tip_velocity, dtype=float), r.aep, r.z_top,
        r.swing_speed, r.vertical_speed,
    )  # fmt: skip
