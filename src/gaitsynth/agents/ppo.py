"""PPO (stable-baselines3, the ``rl`` extra) as a learner under a robot-step budget, on
the vector environment through a small SB3 VecEnv adapter.

Settings: SB3's PPO defaults (gamma 0.99, GAE lambda 0.95, clip 0.2, 10 epochs, an MLP
of 64 x 64 for actor and critic, a state-independent Gaussian), except a rollout of 256
steps x 16 environments and minibatches of 256 (SB3's n_steps 2048 would give one update
per 32,768 robot-steps) and a step size of 1e-3 instead of 3e-4, both chosen by the
tuning pass (``gaitsynth.agents.ppo_tuning``, docs/results/ppo-tuning.md); torch on one
thread (on 2 cores torch's default threading starves). The policy is the Gaussian's
mean (deterministic)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.agents.common import LearnResult, checkpoints, evaluate_policy

ENVS: int = registry.PPO["envs"]
#: what differs from SB3's PPO defaults (n_steps 2048, batch 64, log_std_init 0, ...):
#: the registry's; docs/results/ppo-tuning.md has the tuning pass that chose it
SETTINGS: dict[str, Any] = {k: v for k, v in registry.PPO.items() if k != "envs"}


def run_settings(tuned: dict[str, Any] | None = None) -> dict[str, Any]:
    """What a run records as its settings (and compare checks on resume)."""
    tuned = SETTINGS if tuned is None else tuned
    return {"envs": ENVS, **tuned, "policy": "MlpPolicy (64, 64)", "torch_threads": 1}


def _ppo_kwargs(settings: dict[str, Any]) -> dict[str, Any]:
    """PPO's keyword arguments from a settings dict (log_std_init goes to the policy)."""
    kw = {k: v for k, v in settings.items() if k != "log_std_init"}
    if "log_std_init" in settings:
        kw["policy_kwargs"] = {"log_std_init": settings["log_std_init"]}
    return kw


def _vec_env(reward: str, seed: int, max_steps: int = 1000):
    from stable_baselines3.common.vec_env import VecEnv

    from gaitsynth.envs import HexapodVectorEnv

    class HexapodSB3(VecEnv):
        """SB3's VecEnv over HexapodVectorEnv (same-step autoreset, as SB3 expects)."""

        def __init__(self) -> None:
            self.venv = HexapodVectorEnv(
                num_envs=ENVS, autoreset_mode="SameStep", reward=reward, max_steps=max_steps
            )
            super().__init__(ENVS, self.venv.single_observation_space,
                             self.venv.single_action_space)  # fmt: skip
            self._seed, self._actions = seed, np.zeros((ENVS, 6))

        def reset(self) -> np.ndarray:
            return self.venv.reset(seed=self._seed)[0]

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = actions

        def step_wait(self) -> tuple:
            obs, r, term, trunc, info = self.venv.step(self._actions)
            done = term | trunc
            infos: list[dict[str, Any]] = [{} for _ in range(ENVS)]
            for b in np.flatnonzero(done):
                infos[b]["terminal_observation"] = info["final_obs"][b]
                infos[b]["TimeLimit.truncated"] = bool(trunc[b])
            return obs, r.astype(np.float32), done, infos

        def close(self) -> None:
            pass

        def get_attr(self, name: str, indices: Any = None) -> list:
            return [getattr(self.venv, name)] * ENVS

        def set_attr(self, name: str, value: Any, indices: Any = None) -> None:
            pass

        def env_method(self, *args: Any, **kwargs: Any) -> list:
            return [None] * ENVS

        def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list:
            return [False] * ENVS

    return HexapodSB3()


def learn(
    reward: str,
    budget: int,
    seed: int,
    progress: bool = False,
    settings: dict[str, Any] | None = None,
) -> LearnResult:
    """PPO for ``budget`` robot-steps (environments seeded 1000 * seed + b); ``settings``
    replaces SETTINGS (the tuning pass)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    torch.set_num_threads(1)
    env = _vec_env(reward, 1000 * seed)
    settings = SETTINGS if settings is None else settings
    model = PPO("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **_ppo_kwargs(settings))
    model.set_logger(Logger(None, []))  # SB3's default logger makes a folder in /tmp per run
    out = LearnResult("ppo", reward, seed)
    out.settings = run_settings(settings)
    policy = lambda obs: model.predict(obs, deterministic=True)[0]  # noqa: E731
    done, wall = 0, 0.0
    for target in checkpoints(budget, ENVS * settings.get("n_steps", 2048)):
        t0 = time.perf_counter()
        model.learn(total_timesteps=target - done, reset_num_timesteps=False,
                    progress_bar=False)  # fmt: skip
        wall += time.perf_counter() - t0
        done = int(model.num_timesteps)
        out.final, out.gaits = evaluate_policy(policy, reward)
        out.curve.append((done, float(np.mean(out.final))))
    out.wall_s, out.robot_steps = wall, done
    return out
