"""NumPy references of the built-in rewards and their failure rule (``task.rewards``),
as arrays over the batch: the compiled ``mixed_rewards``'s test oracle."""

from __future__ import annotations

import numpy as np

from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import HexapodState
from gaitsynth.robot.stability import sm_margin


def waiting_at_aep(state: HexapodState, robot: RobotConfig) -> np.ndarray:
    """(B,) some leg in mode 1 moves down with its tip x >= its AEP (or AEP') - 1e-12."""
    descending = (state.mode == 1) & (state.tip_velocity[..., 2] < 0)
    end = robot.aep if state.swing_end is None else state.swing_end[:, None]
    return np.any(descending & (state.tip[..., 0] >= end - 1e-12), axis=1)


def stopped(state: HexapodState, robot: RobotConfig) -> np.ndarray:
    """(B,) the failure rule: Cm <= 0 or v_B <= 0 while no leg waits at its AEP."""
    return ((state.cm <= 0) | (state.speed <= 0)) & ~waiting_at_aep(state, robot)


def reward(
    name: str, state: HexapodState, robot: RobotConfig, bound: float = 0.1
) -> tuple[np.ndarray, np.ndarray]:
    """r and the failure flags (B,) of the built-in reward ``name`` (``bound``, m: the
    speed-margin reward's Cm bound)."""
    bad = stopped(state, robot)
    if name == "speed-margin":
        bad = bad | (state.cm < bound)
    if name in ("speed", "speed-margin"):
        r = state.speed / robot.swing_speed
    elif name == "margin":
        r = state.cm / robot.cm_max
    elif name == "stability":
        m = sm_margin(state.sm, state.tip[..., 0], state.mode, state.contact, state.disabled,
                      robot.pep)  # fmt: skip
        r = m / robot.cm_max
    else:
        raise ValueError(name)
    return np.where(bad, -1.0, r), bad
