"""Learners behind one interface: a reward, a budget of robot-steps and a seed in; a
``LearnResult`` (held-out learning curve, final reward per evaluation robot, gaits, wall
time, settings) out.  ``garic-thesis`` and ``garic``: one shared GARIC synthesizer on
16 robots; ``cma``: CMA-ES over the nine consequent parameters; ``ppo``: SB3's PPO on
the vector environment (the ``rl`` extra)."""

from __future__ import annotations

from gaitsynth.agents.common import LearnResult

LEARNERS = ("garic-thesis", "garic", "cma", "ppo")

__all__ = ["LEARNERS", "LearnResult", "learn"]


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
