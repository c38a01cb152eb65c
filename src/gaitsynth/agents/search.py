"""The search learner (the project's default, ``gaitsynth.learners``) under a robot-step
budget: one robot's searches, as ``experiment learning`` runs them for each seed, under
the priority lift.

Its phases run in ``improve``'s order: the gait stroke by a grid search, the labels by
parameter-exploring search on that stroke, the travel reserve by a grid search. Each
counts the robot-steps of all its rollouts (a grid's final check included), and each
starts only if its most robot-steps fit what is left of the budget; the search's
generations are cut to fit, its final check on fresh starts included. So the learner
stops when the budget is spent and keeps the best so far: a phase that did not run
leaves the thesis's value (stroke Sd, the thesis's labels, no reserve). With the full
search's budget (``improve_robot_steps``) or more it is ``improve`` itself, the same
bits. A curve point at n robot-steps is the learner run with a budget of n (the runs
share the phases they have in common); the learner's robot seed is the compare seed."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.agents.common import LearnResult, checkpoints, evaluate_rule_base
from gaitsynth.learners import synthesizer
from gaitsynth.synth.search_training import reserve_search, search_train, stroke_search
from gaitsynth.synth.synthesizer import GaitSynthesizer

#: what a budget buys: (stroke searched, generations of the label search, reserve searched)
Plan = tuple[bool, int, bool]


def run_settings() -> dict[str, Any]:
    """What a run records as its settings (and compare checks on resume)."""
    return {"robots": 1, **registry.LEARNERS["search"].settings()}


def phase_steps() -> tuple[int, int, int]:
    """The most robot-steps of the stroke's grid search, of one generation of the label
    search, and of the reserve's grid search (each grid with its final check)."""
    steps = registry.ROLLOUT[0]
    (strokes, k), (reserves, r) = registry.STROKES, registry.RESERVE
    generation = 2 * registry.SEARCH.pairs * steps
    return (len(strokes) + 2) * k * steps, generation, (len(reserves) + 2) * r * steps


def _grid_steps(scores: np.ndarray, values: np.ndarray, default: float, starts: int) -> int:
    """Robot-steps one robot's grid search spent: the grid, and the final check if the
    best score picked another value than ``default`` (``search_training._grid_search``)."""
    checked = values[int(np.argmax(scores[0]))] != default
    return (values.size + (2 if checked else 0)) * starts * registry.ROLLOUT[0]


class Search:
    """The learner's runs for one reward and seed; the phases that two budgets share
    run once. ``within(budget)`` gives what that budget learns."""

    def __init__(self, reward: str, seed: int, progress: bool = False) -> None:
        self.reward, self.seed, self.progress = reward, seed, progress
        self._stroke: tuple[np.ndarray, int, float] | None = None  # stroke, spent, wall
        self._labels: dict[tuple[bool, int], tuple[np.ndarray, float]] = {}
        self._reserve: dict[tuple[bool, int], tuple[np.ndarray, int, float]] = {}

    def fresh(self) -> GaitSynthesizer:
        """The learner's robot, untrained, under its lift."""
        x = registry.LEARNERS["search"]
        return synthesizer(1, reward=self.reward, garic=x.garic, lift=x.lift,
                           first_seed=self.seed)  # fmt: skip

    def _robot(self, plan: Plan) -> GaitSynthesizer:
        """The robot with what ``plan``'s phases learnt (run before: ``within``)."""
        synth = self.fresh()
        stroked, g, reserved = plan
        if stroked:
            synth.stroke = self._stroke[0].copy()  # type: ignore[index]
        if g:
            synth.garic.asn.params[:] = self._labels[(stroked, g)][0]
        if reserved:
            synth.travel_reserve = self._reserve[(stroked, g)][0].copy()
        return synth

    def within(self, budget: int) -> tuple[Plan, int, float]:
        """Run what ``budget`` robot-steps buy (the phases not run before); returns the
        plan, the robot-steps it spends and its training time (s)."""
        (steps, warmup), cap = registry.ROLLOUT, registry.SEARCH
        most_stroke, generation, most_reserve = phase_steps()
        left, wall = budget, 0.0
        stroked = left >= most_stroke
        if stroked:
            if self._stroke is None:
                t0 = time.perf_counter()
                synth = self.fresh()
                grid, k = registry.STROKES
                f = stroke_search(synth, grid, k, steps=steps, warmup=warmup)
                sd = synth.robot.stroke
                spent = _grid_steps(f, np.asarray(grid) * sd, sd, k)
                self._stroke = (synth.stroke.copy(), spent, time.perf_counter() - t0)
            left -= self._stroke[1]
            wall += self._stroke[2]
        g = int(min(cap.generations, left // generation - cap.validation))
        g = max(g, 0)
        if g:
            if (stroked, g) not in self._labels:
                t0 = time.perf_counter()
                synth = self._robot((stroked, 0, False))
                config = cap.model_copy(update={"generations": g})
                search_train(synth, config, steps=steps, warmup=warmup, progress=self.progress)
                self._labels[(stroked, g)] = (synth.garic.asn.params.copy(),
                                              time.perf_counter() - t0)  # fmt: skip
            left -= (g + cap.validation) * generation
            wall += self._labels[(stroked, g)][1]
        reserved = left >= most_reserve
        if reserved:
            if (stroked, g) not in self._reserve:
                t0 = time.perf_counter()
                synth = self._robot((stroked, g, False))
                grid, k = registry.RESERVE
                f = reserve_search(synth, grid, k, steps=steps, warmup=warmup)
                spent = _grid_steps(f, np.asarray(grid, dtype=float), 0.0, k)
                self._reserve[(stroked, g)] = (synth.travel_reserve.copy(), spent,
                                               time.perf_counter() - t0)  # fmt: skip
            left -= self._reserve[(stroked, g)][1]
            wall += self._reserve[(stroked, g)][2]
        return (stroked, g, reserved), budget - left, wall

    def learnt(self, plan: Plan) -> GaitSynthesizer:
        """The robot with what ``plan`` learnt (``within`` ran it)."""
        return self._robot(plan)


def learn(reward: str, budget: int, seed: int, progress: bool = False) -> LearnResult:
    """The search learner with ``budget`` robot-steps and with each curve point's budget
    (robot seed ``seed``); the curve scores each on the held-out robots under the
    priority lift, on its stroke with its reserve. ``wall_s``: the full budget's
    training time."""
    out = LearnResult("search", reward, seed)
    out.settings = run_settings()
    runs = Search(reward, seed, progress)
    scored: dict[Plan, tuple[list[float], dict[str, int]]] = {}
    for target in checkpoints(budget, registry.ROLLOUT[0]):
        plan, spent, wall = runs.within(target)
        if plan not in scored:
            synth = runs.learnt(plan)
            scored[plan] = evaluate_rule_base(
                synth.garic.asn.params[0], reward, lift=synth.config.lift,
                stroke=float(synth.stroke[0]), travel_reserve=float(synth.travel_reserve[0]),
            )  # fmt: skip
        out.final, out.gaits = scored[plan]
        out.curve.append((target, float(np.mean(out.final))))
        out.wall_s, out.robot_steps = wall, spent
    return out
