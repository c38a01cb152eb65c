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


def _vec_env(reward: str, seed: int, max_steps: int = 1000, venvs: list | None = None):
    """SB3's VecEnv over ``venvs`` (HexapodVectorEnvs, same-step autoreset, robots of
    venv i seeded by ``seed + 1000 i + b``), or one of ENVS robots on flat ground."""
    from stable_baselines3.common.vec_env import VecEnv

    from gaitsynth.envs import HexapodVectorEnv

    if venvs is None:
        venvs = [HexapodVectorEnv(num_envs=ENVS, autoreset_mode="SameStep", reward=reward,
                                  max_steps=max_steps)]  # fmt: skip
    sizes = [v.num_envs for v in venvs]
    n = sum(sizes)
    cuts = np.cumsum(sizes)[:-1]

    class HexapodSB3(VecEnv):
        """SB3's VecEnv over HexapodVectorEnvs (same-step autoreset, as SB3 expects),
        their robots one after the other."""

        def __init__(self) -> None:
            self.venvs = venvs
            super().__init__(n, venvs[0].single_observation_space,
                             venvs[0].single_action_space)  # fmt: skip
            self._seed, self._actions = seed, np.zeros((n, 6))

        def reset(self) -> np.ndarray:
            return np.concatenate(
                [v.reset(seed=self._seed + 1000 * i)[0] for i, v in enumerate(self.venvs)]
            )

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = actions

        def step_wait(self) -> tuple:
            split = np.split(self._actions, cuts)
            parts = [v.step(a) for v, a in zip(self.venvs, split, strict=True)]
            obs = np.concatenate([p[0] for p in parts])
            r = np.concatenate([p[1] for p in parts])
            term = np.concatenate([p[2] for p in parts])
            trunc = np.concatenate([p[3] for p in parts])
            done = term | trunc
            infos: list[dict[str, Any]] = [{} for _ in range(n)]
            base = 0
            for size, p in zip(sizes, parts, strict=True):
                for b in np.flatnonzero(p[2] | p[3]):
                    infos[base + b]["terminal_observation"] = p[4]["final_obs"][b]
                    infos[base + b]["TimeLimit.truncated"] = bool(p[3][b])
                base += size
            return obs, r.astype(np.float32), done, infos

        def close(self) -> None:
            pass

        def get_attr(self, name: str, indices: Any = None) -> list:
            return [getattr(v, name) for v, size in zip(self.venvs, sizes, strict=True)
                    for _ in range(size)]

        def set_attr(self, name: str, value: Any, indices: Any = None) -> None:
            pass

        def env_method(self, *args: Any, **kwargs: Any) -> list:
            return [None] * n

        def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list:
            return [False] * n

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


def ground_envs(grounds: list, per_ground: int, reward: str = "speed",
                posture: str = "lowered", max_steps: int = 1000) -> list:  # fmt: skip
    """One HexapodVectorEnv of ``per_ground`` robots on each ground (a
    ``search_training.Ground``), same-step autoreset. The vector environment takes leg
    events from the start only (its robots reset on their own), so a ground's legs are
    lost (or held) from every episode's first step."""
    from gaitsynth.envs import HexapodVectorEnv

    return [
        HexapodVectorEnv(num_envs=per_ground, autoreset_mode="SameStep", reward=reward,
                         max_steps=max_steps, terrain=g.terrain, posture=posture,
                         events=tuple(e.model_copy(update={"step": 0}) for e in g.events))
        for g in grounds
    ]  # fmt: skip


def learn_on_grounds(grounds: list, updates: int, seed: int, per_ground: int,
                     reward: str = "speed", posture: str = "lowered", max_steps: int = 1000,
                     callback: Any = None):  # fmt: skip
    """A PPO model (SETTINGS, torch on one thread, CPU) trained for ``updates`` updates
    of rollouts on ``ground_envs`` (``per_ground`` robots a ground, every update
    ``per_ground x len(grounds) x n_steps`` robot-steps); returns it and the robot-steps
    it trained for; ``callback``: SB3's (e.g. progress notes)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    if updates < 1:
        raise ValueError(f"updates must be >= 1, got {updates}")
    torch.set_num_threads(1)
    env = _vec_env(reward, 1000 * seed, max_steps,
                   ground_envs(grounds, per_ground, reward, posture, max_steps))  # fmt: skip
    model = PPO("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **_ppo_kwargs(SETTINGS))
    model.set_logger(Logger(None, []))  # SB3's default logger makes a folder in /tmp per run
    unit = env.num_envs * SETTINGS.get("n_steps", 2048)
    model.learn(total_timesteps=updates * unit, callback=callback, progress_bar=False)
    return model, int(model.num_timesteps)
