"""What every learner shares: the result record, the held-out evaluation, and a
controller that walks the simulator with any policy over the env's observation."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gaitsynth.analysis import analyse_gait
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.controller import Action
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.runner import run
from gaitsynth.scoring import STEPS, WARMUP, outcome, scores
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import SessionResult, session_summary
from gaitsynth.task.modes import modes_from_share
from gaitsynth.task.rewards import make_reward

#: held-out evaluation: robots seeded EVAL_SEED, EVAL_SEED + 1, ..., none of which any
#: learner trains on, each from its own random start, scored as `experiment learning`
#: scores (mean reward over steps WARMUP..STEPS, learning and exploration off)
EVAL_SEED = 10**6
EVAL_ROBOTS = 20
CURVE_POINTS = 6
#: a policy maps observations (B, 48) of ``envs`` to task shares (B, 6)
Policy = Callable[[np.ndarray], np.ndarray]


@dataclass
class LearnResult:
    """One learner's run: its learning curve [(robot-steps, held-out mean reward)], the
    final held-out reward per robot and the gaits, wall time, settings, and the
    robot-steps its final policy trained for (at most the budget for the search learner,
    which may stop short of it; at least one unit of the others' updates)."""

    learner: str
    reward: str
    seed: int
    curve: list[tuple[int, float]] = field(default_factory=list)
    final: list[float] = field(default_factory=list)
    gaits: dict[str, int] = field(default_factory=dict)
    wall_s: float = 0.0
    settings: dict[str, Any] = field(default_factory=dict)
    robot_steps: int = 0

    @property
    def final_reward(self) -> float:
        return float(np.mean(self.final)) if self.final else float("nan")


def checkpoints(budget: int, unit: int) -> list[int]:
    """Robot-step counts (multiples of ``unit``, the last = the budget rounded down) at
    which a curve is evaluated; at least one unit."""
    units = max(1, budget // unit)
    ks = sorted({max(1, round(units * (j + 1) / CURVE_POINTS)) for j in range(CURVE_POINTS)})
    return [k * unit for k in ks]


def _gaits(results: list[SessionResult]) -> dict[str, int]:
    d: dict[str, int] = {}
    for r in results:
        name = outcome(r.gait)
        d[name] = d.get(name, 0) + 1
    return d


def evaluate_rule_base(
    params: np.ndarray,
    reward: str,
    *,
    lift: str = "joint",
    stroke: float | None = None,
    travel_reserve: float = 0.0,
) -> tuple[list[float], dict[str, int]]:
    """Held-out scores and gaits of consequent parameters (legs, labels, 3) on the
    synthesizer under ``lift``, learning and exploration off; every robot on gait stroke
    ``stroke`` (m; None: Sd) with travel reserve ``travel_reserve`` (m)."""
    seeds = list(range(EVAL_SEED, EVAL_SEED + EVAL_ROBOTS))
    synth = GaitSynthesizer(
        RobotConfig(), SynthesizerConfig(reward=reward, lift=lift), seeds, learn=False,
        explore=False,
    )  # fmt: skip
    synth.garic.asn.params[:] = params
    if stroke is not None:
        synth.stroke = np.full(EVAL_ROBOTS, float(stroke))
    if travel_reserve:
        synth.travel_reserve = np.full(EVAL_ROBOTS, float(travel_reserve))
    return _scored(synth)


def _scored(controller: Any) -> tuple[list[float], dict[str, int]]:
    res = run(Simulator(), controller, STEPS, batch=EVAL_ROBOTS)
    results = []
    for b, tr in enumerate(res.traces):
        name, speed, cm = session_summary(tr, STEPS - WARMUP)
        results.append(SessionResult(EVAL_SEED + b, 0, tr, name, speed, cm))
    return scores(results)["reward"], _gaits(results)


class PolicyController:
    """Walks B robots with a policy over the env's observation; the starts are the
    synthesizer's for the same seeds, so every learner is scored from the same starts.
    On ground with pits every leg searches for ground, as in the environment."""

    name = "policy"

    def __init__(self, policy: Policy, reward: str, seeds: list[int]) -> None:
        from gaitsynth.envs.hexapod import observation

        self._observation = observation
        self.policy, self.robot = policy, RobotConfig()
        self.reward = make_reward(reward)
        self._starts = GaitSynthesizer(RobotConfig(), SynthesizerConfig(), seeds)
        self._share = np.zeros((len(seeds), self.robot.n_legs))
        self._search: np.ndarray | None = None

    def initial_tip_x(self, sim: Simulator, batch: int, rng: np.random.Generator) -> np.ndarray:
        return self._starts.initial_tip_x(sim, batch, rng)

    def reset(self, sim: Simulator, state: HexapodState) -> None:
        self._share[:] = 0.0
        # the environment's ground search (HexapodVectorEnv): every leg where pits are
        pits = sim.terrain.has_pits
        self._search = np.ones((state.batch, self.robot.n_legs), bool) if pits else None

    def act(self, state: HexapodState) -> Action:
        r, _ = self.reward(state, self.robot)
        obs = self._observation(state, self._share, self.robot)
        share = np.clip(np.asarray(self.policy(obs), dtype=float), -2.0, 2.0)
        self._share = share
        modes = modes_from_share(state.mode, share, 0.1, -0.1)
        return Action(modes=modes, task_share=share, extras={"reward": r}, search=self._search)


def evaluate_policy(policy: Policy, reward: str) -> tuple[list[float], dict[str, int]]:
    """Held-out scores and gaits of a policy over observations."""
    seeds = list(range(EVAL_SEED, EVAL_SEED + EVAL_ROBOTS))
    return _scored(PolicyController(policy, reward, seeds))


def steps_to(curve: list[tuple[int, float]], target: float) -> int | None:
    """The first robot-step count whose held-out reward reaches ``target``."""
    return next((n for n, v in curve if v >= target), None)


def gait_of(tr_gaits: dict[str, int]) -> str:
    """The commonest gait among the evaluation robots."""
    return max(tr_gaits, key=lambda k: tr_gaits[k]) if tr_gaits else "-"


__all__ = [
    "EVAL_ROBOTS",
    "EVAL_SEED",
    "LearnResult",
    "PolicyController",
    "analyse_gait",
    "checkpoints",
    "evaluate_policy",
    "evaluate_rule_base",
    "gait_of",
    "steps_to",
]
