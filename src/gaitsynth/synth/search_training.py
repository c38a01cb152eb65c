"""Training the gait synthesizer's consequent labels by parameter-exploring search.

Each robot of a ``GaitSynthesizer`` is one learner (seeded by its seed). A generation
scores every learner's 2P candidates (``gaitsynth.garic.search``) on rollouts of
``steps`` steps from fresh random starts, learning and exploration off, by the mean
reward over steps ``warmup``..``steps`` -- the score of the learning study, on starts
the evaluation never uses -- and all learners' rollouts run as one batch. What is
learnt: the nine (c, sL, sR) of the labels St, Tr, Sw, shared by the legs as in the
thesis (spreads kept >= MIN_SPREAD); at the end each robot's ASN holds its labels.
"""

from __future__ import annotations

import numpy as np
from tqdm.auto import tqdm

from gaitsynth.garic.search import SearchConfig, search
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import Terrain, flat_terrain
from gaitsynth.synth.synthesizer import GaitSynthesizer

MIN_SPREAD = 0.05  #: the smallest consequent spread a candidate gets (task share)
ROLLOUT_STEPS = 1000  #: steps of one rollout
ROLLOUT_WARMUP = 300  #: rollout steps not scored (the walk from the random start)
_STREAM = 3  #: SeedSequence(seed).spawn child for the search's perturbations (0-2 are taken)


def consequents(x: np.ndarray) -> np.ndarray:
    """Candidates (..., 9) as consequent labels (..., 3, 3) = (c, sL, sR) of St, Tr, Sw;
    spreads |x| and >= MIN_SPREAD."""
    p = np.asarray(x, dtype=float).reshape(*np.shape(x)[:-1], 3, 3).copy()
    p[..., 1:] = np.maximum(np.abs(p[..., 1:]), MIN_SPREAD)
    return p


def rollout_seed(seed: int, generation: int, pair: int) -> int:
    """The start seed of pair ``pair``'s rollouts in ``generation`` for learner ``seed``
    (distinct for every pair < 1000 and generation < 10**6: none is a learner's seed)."""
    return (seed + 1) * 10**9 + generation * 1000 + pair


def rollout_reward(synth: GaitSynthesizer, sim: Simulator, steps: int, warmup: int) -> np.ndarray:
    """(B,) mean reward over steps warmup..steps of one session of ``synth``'s robots from
    their next starts, nothing recorded (the figure ``trace.extras["reward"][warmup:]``
    of a recorded session gives)."""
    state = sim.reset(synth.initial_tip_x(sim, len(synth.seeds), np.random.default_rng(0)))
    synth.reset(sim, state)
    total = np.zeros(len(synth.seeds))
    for t in range(steps):
        action = synth.act(state)
        if t >= warmup:
            total += action.extras["reward"]
        state = sim.step(state, action.modes, action.search)
    return total / (steps - warmup)


def search_train(
    synth: GaitSynthesizer,
    config: SearchConfig | None = None,
    *,
    steps: int = ROLLOUT_STEPS,
    warmup: int = ROLLOUT_WARMUP,
    terrain: Terrain | None = None,
    sim_config: SimulatorConfig | None = None,
    progress: bool = False,
) -> list[float]:
    """Learn every robot's consequent labels; returns the mean candidate score of each
    generation (the last ``config.validation`` entries: the final check's). The robots'
    ASNs hold the learnt labels afterwards; their start streams are not touched."""
    config = config or SearchConfig()
    if not 0 <= warmup < steps:
        raise ValueError(f"warmup must be in [0, steps), got {warmup} of {steps}")
    seeds = synth.seeds
    p = config.pairs
    params = synth.garic.asn.params  # (B, legs, 3 labels, 3)
    if not np.array_equal(params, np.broadcast_to(params[:, :1], params.shape)):
        raise ValueError("search_train learns labels shared by the legs; these robots' differ")
    theta0 = params[:, 0].reshape(len(seeds), -1)
    rngs = [
        np.random.default_rng(np.random.SeedSequence(s).spawn(_STREAM + 1)[_STREAM]) for s in seeds
    ]
    history: list[float] = []
    total = config.generations + config.validation
    bar = tqdm(total=total, desc="search", unit="gen", disable=not progress)
    sim = Simulator(
        robot=synth.robot,
        config=sim_config or SimulatorConfig(),
        terrain=terrain or flat_terrain(),
    )

    def score(cand: np.ndarray, g: int) -> np.ndarray:
        starts = [rollout_seed(s, g, k) for s in seeds for k in (*range(p), *range(p))]
        roll = GaitSynthesizer(synth.robot, synth.config, starts, synth.rule_base)
        roll.garic.asn.params[:] = consequents(cand.reshape(len(starts), -1))[:, None]
        roll.learn, roll.explore = False, False
        return rollout_reward(roll, sim, steps, warmup).reshape(len(seeds), 2 * p)

    def note(g: int, f: np.ndarray) -> None:
        history.append(float(f.mean()))
        bar.update(1)

    theta = search(theta0, score, config, rngs, note)
    bar.close()
    synth.garic.asn.params[:] = consequents(theta)[:, None]
    return history
