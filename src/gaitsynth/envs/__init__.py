"""Gymnasium environments of the hexapod (the ``gymnasium`` extra).

``gymnasium.make("gaitsynth/Hexapod-v0")`` works once ``gaitsynth`` is imported (or with
the module prefix, ``gymnasium.make("gaitsynth:gaitsynth/Hexapod-v0")``);
``HexapodVectorEnv(num_envs=B)`` steps B robots at once.
"""

from __future__ import annotations

from gaitsynth.envs.hexapod import HexapodEnvConfig, HexapodGaitEnv, HexapodVectorEnv

ENV_ID = "gaitsynth/Hexapod-v0"

__all__ = ["ENV_ID", "HexapodEnvConfig", "HexapodGaitEnv", "HexapodVectorEnv", "register_envs"]


def register_envs() -> None:
    """Register ``gaitsynth/Hexapod-v0`` (and its vector form) with Gymnasium, once."""
    import gymnasium as gym

    if ENV_ID in gym.registry:
        return
    gym.register(
        id=ENV_ID,
        entry_point="gaitsynth.envs.hexapod:HexapodGaitEnv",
        vector_entry_point="gaitsynth.envs.hexapod:HexapodVectorEnv",
        max_episode_steps=None,
    )


register_envs()
