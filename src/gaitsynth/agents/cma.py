"""CMA-ES as a learner under a robot-step budget: the nine shared consequent parameters
(as `experiment bound`), each candidate scored on a batch of robots from new random
starts; the policy is the search's mean. ``learn_on_grounds``: the same search for a
task, its candidates' rollouts walking given grounds in turn (the rescue benchmark)."""

from __future__ import annotations

import time

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.agents.common import LearnResult, checkpoints, evaluate_rule_base
from gaitsynth.learners import SIGMA0
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.synth.rules import CONSEQUENT_INIT
from gaitsynth.synth.search_training import (
    MIN_SPREAD,
    ROLLOUT_STEPS,
    ROLLOUT_WARMUP,
    Ground,
    consequents,
    rollout_reward,
    rollout_seed,
    simulators,
)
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


def generations_within(budget: int, steps: int = ROLLOUT_STEPS) -> int:
    """The generations of ``learn_on_grounds`` that fit in ``budget`` robot-steps per
    member (POPSIZE candidates x ROBOTS rollouts of ``steps`` steps each); at least one."""
    per_gen = POPSIZE * ROBOTS * steps
    if budget < per_gen:
        raise ValueError(f"a budget of {budget} robot-steps is under one generation ({per_gen})")
    return budget // per_gen


def learn_on_grounds(
    grounds: list[Ground],
    budget: int,
    members: int,
    sim_config: SimulatorConfig,
    config: SynthesizerConfig,
    *,
    steps: int = ROLLOUT_STEPS,
    warmup: int = ROLLOUT_WARMUP,
    progress: bool = False,
) -> tuple[GaitSynthesizer, int, list[float]]:
    """``members`` synthesizers (seeds 0..members-1, settings ``config``) whose shared
    labels are each one CMA-ES's mean (member m's CMA-ES seeded m + 1, from the
    thesis's labels, step SIGMA0), learning and exploration off.

    Generation g of member m scores its POPSIZE candidates by ``rollout_reward`` (mean
    reward over steps ``warmup``..``steps``) on ROBOTS rollouts each: rollout j walks
    ``grounds[(g ROBOTS + j) mod len(grounds)]`` under ``sim_config`` from start
    ``rollout_seed(m, g, j)``, the same ground and start for every candidate of the
    generation (the ranking compares labels, not starts). As many generations as fit in
    ``budget`` robot-steps per member. Returns the synthesizers, the robot-steps spent
    per member and the mean candidate score of each generation."""
    import cma
    from tqdm.auto import tqdm

    if not 0 <= warmup < steps:
        raise ValueError(f"warmup must be in [0, steps), got {warmup} of {steps}")
    gens = generations_within(budget, steps)
    robot = RobotConfig()
    sims = simulators(robot, grounds, sim_config)
    ess = [
        cma.CMAEvolutionStrategy(
            CONSEQUENT_INIT.reshape(-1), SIGMA0, {"popsize": POPSIZE, "seed": m + 1, "verbose": -9}
        )
        for m in range(members)
    ]
    history: list[float] = []
    for g in tqdm(range(gens), desc="cma", unit="gen", disable=not progress):
        xs = [es.ask() for es in ess]
        labels = consequents(np.asarray(xs).reshape(members * POPSIZE, -1))
        f = np.empty((members, POPSIZE, ROBOTS))
        for j in range(ROBOTS):
            starts = [rollout_seed(m, g, j) for m in range(members) for _ in range(POPSIZE)]
            roll = GaitSynthesizer(robot, config, starts, learn=False, explore=False)
            roll.garic.asn.params[:] = labels[:, None]
            sim = sims[(g * ROBOTS + j) % len(sims)]
            f[:, :, j] = rollout_reward(roll, sim, steps, warmup).reshape(members, POPSIZE)
        score = f.mean(axis=2)
        for m, es in enumerate(ess):
            es.tell(xs[m], [-float(v) for v in score[m]])
        history.append(float(score.mean()))
    synth = GaitSynthesizer(robot, config, list(range(members)), learn=False, explore=False)
    synth.garic.asn.params[:] = consequents(np.stack([es.mean for es in ess]))[:, None]
    return synth, gens * POPSIZE * ROBOTS * steps, history
