"""CMA-ES as a learner under a robot-step budget: the nine shared consequent parameters
(as `experiment bound`), each candidate scored on a batch of robots from new random
starts; the policy is the search's mean."""

from __future__ import annotations

import time

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.agents.common import LearnResult, checkpoints, evaluate_rule_base
from gaitsynth.learners import SIGMA0
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.rules import CONSEQUENT_INIT
from gaitsynth.synth.search_training import MIN_SPREAD, consequents
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import train

#: candidates a generation, robots per candidate, steps per candidate robot (the first
#: quarter not scored): the registry's
POPSIZE, ROBOTS, EPISODE = (registry.CMA[k] for k in ("popsize", "robots", "episode"))


def _score(xs: list[np.ndarray], reward: str, seeds: list[int]) -> list[float]:
    synth = GaitSynthesizer(
        RobotConfig(), SynthesizerConfig(reward=reward), seeds * len(xs), learn=False,
        explore=False,
    )  # fmt: skip
    n = len(seeds)
    for k, x in enumerate(xs):
        synth.garic.asn.params[k * n : (k + 1) * n] = consequents(x)
    res = [runs[0] for runs in train(synth, 1, EPISODE)]
    r = np.array([tr.trace.extras["reward"][EPISODE // 4 :].mean() for tr in res])
    return [float(v) for v in r.reshape(len(xs), n).mean(axis=1)]


def run_settings() -> dict:
    """What a run records as its settings (and compare checks on resume)."""
    return {"popsize": POPSIZE, "robots": ROBOTS, "episode": EPISODE, "sigma0": SIGMA0,
            "min_spread": MIN_SPREAD}  # fmt: skip


def learn(reward: str, budget: int, seed: int, progress: bool = False) -> LearnResult:
    """CMA-ES from the thesis's labels; each generation scores POPSIZE candidates on
    ROBOTS robots with new seeds (new starts) for EPISODE steps."""
    import cma

    per_gen = POPSIZE * ROBOTS * EPISODE
    es = cma.CMAEvolutionStrategy(
        CONSEQUENT_INIT.reshape(-1), SIGMA0, {"popsize": POPSIZE, "seed": seed + 1, "verbose": -9}
    )
    out = LearnResult("cma", reward, seed)
    out.settings = run_settings()
    done, gen, wall = 0, 0, 0.0
    for target in checkpoints(budget, per_gen):
        t0 = time.perf_counter()
        while done < target:
            seeds = [10**7 * (seed + 1) + gen * ROBOTS + j for j in range(ROBOTS)]
            xs = es.ask()
            es.tell(xs, [-v for v in _score(xs, reward, seeds)])
            done += per_gen
            gen += 1
        wall += time.perf_counter() - t0
        params = np.broadcast_to(consequents(es.mean), (6, 3, 3))
        out.final, out.gaits = evaluate_rule_base(params, reward)
        out.curve.append((done, float(np.mean(out.final))))
    out.wall_s, out.robot_steps = wall, done
    return out
