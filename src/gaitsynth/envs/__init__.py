"""Gymnasium environments of the hexapod (the ``gymnasium`` extra).

``gymnasium.make("gaitsynth/Hexapod-v0")`` works once ``gaitsynth`` is imported (or with
the module prefix, ``gymnasium.make("gaitsynth:gaitsynth/Hexapod-v0")``);
``HexapodVectorEnv(num_envs=B)`` steps B robots at once.  ``gaitsynth/HexapodCommand-v0``
(``HexapodCommandEnv``, ``HexapodCommandVectorEnv``) walks in the plane under a body
velocity command, drawn per episode or fixed, with a command-tracking reward.
"""

from __future__ import annotations

from gaitsynth.envs.hexapod import (
    HexapodCommandEnv,
    HexapodCommandEnvConfig,
    HexapodCommandVectorEnv,
    HexapodEnvConfig,
    HexapodGaitEnv,
    HexapodVectorEnv,
)

ENV_ID = "gaitsynth/Hexapod-v0"
COMMAND_ENV_ID = "gaitsynth/HexapodCommand-v0"

__all__ = [
    "COMMAND_ENV_ID",
    "ENV_ID",
    "HexapodCommandEnv",
    "HexapodCommandEnvConfig",
    "HexapodCommandVectorEnv",
    "HexapodEnvConfig",
    "HexapodGaitEnv",
    "HexapodVectorEnv",
    "register_envs",
]


def register_envs() -> None:
    """Register ``gaitsynth/Hexapod-v0`` and ``gaitsynth/HexapodCommand-v0`` (and their
    vector forms) with Gymnasium, once."""
    import gymnasium as gym

    for env_id, single, vector in (
        (ENV_ID, "HexapodGaitEnv", "HexapodVectorEnv"),
        (COMMAND_ENV_ID, "HexapodCommandEnv", "HexapodCommandVectorEnv"),
    ):
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=f"gaitsynth.envs.hexapod:{single}",
            vector_entry_point=f"gaitsynth.envs.hexapod:{vector}",
            max_episode_steps=None,
        )


register_envs()
