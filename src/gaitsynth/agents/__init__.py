"""Learners behind one interface: a reward, a budget of robot-steps and a seed in; a
``LearnResult`` (held-out learning curve, final reward per evaluation robot, gaits, wall
time, settings) out.  ``garic-thesis`` and ``garic``: one shared GARIC synthesizer on
16 robots; ``cma``: CMA-ES over the nine consequent parameters; ``ppo``: SB3's PPO on
the vector environment (the ``rl`` extra)."""

from __future__ import annotations

from gaitsynth.agents.common import LearnResult

LEARNERS = ("garic-thesis", "garic", "cma", "ppo")

__all__ = ["LEARNERS", "LearnResult", "learn", "run_settings"]


def run_settings(name: str) -> dict:
    """The settings a run of learner ``name`` records today, as JSON reads them back
    (``gaitsynth compare`` reuses a stored run only if they are the same)."""
    import json

    from gaitsynth.errors import ConfigError

    if name in ("garic-thesis", "garic"):
        from gaitsynth.agents import garic

        d = garic.run_settings("thesis" if name == "garic-thesis" else "traces")
    elif name == "cma":
        from gaitsynth.agents import cma

        d = cma.run_settings()
    elif name == "ppo":
        from gaitsynth.agents import ppo

        d = ppo.run_settings()
    else:
        raise ConfigError(f"unknown learner {name!r} (expected {', '.join(LEARNERS)})")
    return json.loads(json.dumps(d, default=float))


def learn(name: str, reward: str, budget: int, seed: int, progress: bool = False) -> LearnResult:
    """Run learner ``name`` (one of LEARNERS)."""
    from gaitsynth.errors import ConfigError

    if name in ("garic-thesis", "garic"):
        from gaitsynth.agents import garic

        return garic.learn("thesis" if name == "garic-thesis" else "traces", reward, budget,
                           seed, progress)  # fmt: skip
    if name == "cma":
        from gaitsynth.agents import cma

        return cma.learn(reward, budget, seed, progress)
    if name == "ppo":
        from gaitsynth.agents import ppo

        return ppo.learn(reward, budget, seed, progress)
    raise ConfigError(f"unknown learner {name!r} (expected {', '.join(LEARNERS)})")
