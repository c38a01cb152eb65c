"""The online GARIC learners under a robot-step budget: ``thesis`` (the thesis's update
rules, with the library's mechanisms: the chapter-5 groups' ``thesis`` preset) and
``traces`` (eligibility traces, at the learning study's rates), each as ONE learner fed
by a batch of robots (``GaricConfig.shared``), as PPO is fed by its environments."""

from __future__ import annotations

import time

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.agents.common import LearnResult, checkpoints, evaluate_rule_base
from gaitsynth.learners import garic_config, synthesizer
from gaitsynth.synth.training import train

ROBOTS = 16  #: robots feeding the one learner
SESSION = 1000  #: steps per session (each from new random starts)


def run_settings(name: str) -> dict:
    """What a run of learner ``name`` records as its settings (and compare checks on
    resume)."""
    garic = {**registry.LEARNERS[name].garic, "shared": True}
    return {"robots": ROBOTS, "session_steps": SESSION,
            **garic_config(garic=garic).model_dump(mode="json")}  # fmt: skip


def learn(name: str, reward: str, budget: int, seed: int, progress: bool = False) -> LearnResult:
    """Train one shared GARIC synthesizer on ROBOTS robots (seeds seed * ROBOTS, ...) for
    ``budget`` robot-steps in sessions of SESSION steps; the curve scores its rule base on
    the held-out robots at CURVE_POINTS budgets. ``wall_s``: training time only."""
    x = registry.LEARNERS[name]
    garic = {**x.garic, "shared": True}
    synth = synthesizer(ROBOTS, reward=reward, garic=garic, first_seed=seed * ROBOTS, lift=x.lift)
    out = LearnResult(name, reward, seed)
    out.settings = {"robots": ROBOTS, "session_steps": SESSION,
                    **synth.config.garic.model_dump(mode="json")}  # fmt: skip
    done, wall = 0, 0.0
    for target in checkpoints(budget, ROBOTS * SESSION):
        t0 = time.perf_counter()
        train(synth, (target - done) // (ROBOTS * SESSION), SESSION, progress=progress)
        wall += time.perf_counter() - t0
        done = target
        out.final, out.gaits = evaluate_rule_base(synth.garic.asn.params[0], reward, lift=x.lift)
        out.curve.append((done, float(np.mean(out.final))))
    out.wall_s, out.robot_steps = wall, done
    return out
