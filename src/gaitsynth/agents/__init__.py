"""Learners behind one interface: a reward, a budget of robot-steps and a seed in; a
``LearnResult`` (held-out learning curve, final reward per evaluation robot, gaits, wall
time, settings, robot-steps trained) out. The names are the registry's
(``gaitsynth.learners``): ``search`` (the default: one robot's searches under the
priority lift), ``thesis`` and ``traces`` (one shared online GARIC synthesizer on 16
robots), ``cma`` (CMA-ES over the nine consequent parameters, the ``cma`` extra) and
``ppo`` (SB3's PPO on the vector environment, the ``rl`` extra); each learner's module
is imported only when it runs."""

from __future__ import annotations

from gaitsynth import learners as registry
from gaitsynth.agents.common import LearnResult

LEARNERS = registry.NAMES

__all__ = ["LEARNERS", "LearnResult", "learn", "run_settings"]


def run_settings(name: str) -> dict:
    """The settings a run of learner ``name`` records today, as JSON reads them back
    (``gaitsynth compare`` reuses a stored run only if they are the same)."""
    import json

    x = registry.learner(name, option="learner")
    if x.online:
        from gaitsynth.agents import garic

        d = garic.run_settings(name)
    elif x.trains == "search":
        from gaitsynth.agents import search

        d = search.run_settings()
    elif x.trains == "CMA-ES":
        from gaitsynth.agents import cma

        d = cma.run_settings()
    else:
        from gaitsynth.agents import ppo

        d = ppo.run_settings()
    return json.loads(json.dumps(d, default=float))


def learn(name: str, reward: str, budget: int, seed: int, progress: bool = False) -> LearnResult:
    """Run learner ``name`` (one of LEARNERS; ConfigError naming the extra to install if
    its extra is missing)."""
    x = registry.require(name)
    if x.online:
        from gaitsynth.agents import garic

        return garic.learn(name, reward, budget, seed, progress)
    if x.trains == "search":
        from gaitsynth.agents import search

        return search.learn(reward, budget, seed, progress)
    if x.trains == "CMA-ES":
        from gaitsynth.agents import cma

        return cma.learn(reward, budget, seed, progress)
    from gaitsynth.agents import ppo

    return ppo.learn(reward, budget, seed, progress)
