"""The improved learner (``improve``): each robot's gait stroke by a grid search, then
its consequent labels by parameter-exploring search, then its travel reserve by a grid
search.

``stroke_search`` picks each robot's gait stroke (the part of the legs' working range
it steps in, centred; ``Simulator.step``) from ``STROKE_GRID``: the value whose
rollouts, from the same STROKE_STARTS fresh starts for every value, score best (ties
to the longer), kept if it beats Sd on as many fresh starts again. A stroke is how a
gait trades speed for stability margin, which no label moves: the support polygon's
edges and the legs' margins to the PEP are set by where the legs stand (docs/garic.md).

Each robot of a ``GaitSynthesizer`` is one learner (seeded by its seed). A generation
of ``search_train`` scores every learner's 2P candidates (``gaitsynth.garic.search``)
on rollouts of ``steps`` steps from fresh random starts, learning and exploration off,
by the mean reward over steps ``warmup``..``steps`` -- the score of the learning
study, on starts the evaluation never uses -- and all learners' rollouts run as one
batch, each on its robot's stroke. What is learnt: the nine (c, sL, sR) of the labels
St, Tr, Sw, shared by the legs as in the thesis (spreads kept >= MIN_SPREAD); at the
end each robot's ASN holds its labels.

``reserve_search`` then picks each robot's travel reserve (the critical margin its body
keeps while it travels, ``Simulator.step``) from ``RESERVE_GRID`` as the stroke is
picked (ties to the smaller; 0 is the thesis's law). The labels cannot move the gait's
critical margin much: the legs' mean tip x, which sets it, drifts only forward and only
while Cm stops the body, so it is left to the start; a reserve makes the body wait for
the swing legs and sets it (docs/garic.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from gaitsynth.garic.search import SearchConfig, search
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.events import LegEvent
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import Terrain, flat_terrain
from gaitsynth.synth import session
from gaitsynth.synth.synthesizer import GaitSynthesizer

MIN_SPREAD = 0.05  #: the smallest consequent spread a candidate gets (task share)
ROLLOUT_STEPS = 1000  #: steps of one rollout
ROLLOUT_WARMUP = 300  #: rollout steps not scored (the walk from the random start)
_STREAM = 3  #: SeedSequence(seed).spawn child for the search's perturbations (0-2 are taken)
#: travel reserves (m) reserve_search chooses among: 0 (the thesis's law) to 0.35 Sd
RESERVE_GRID = (0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14)
RESERVE_STARTS = 8  #: fresh starts each reserve is scored on
_RESERVE_GENERATION = 10**5  #: rollout_seed generation of those starts (no search reaches it)
#: gait strokes (fractions of Sd) stroke_search chooses among: Sd (the thesis's) down to
#: 0.375 Sd, centred in the working range
STROKE_GRID = (1.0, 0.75, 0.5, 0.375)
STROKE_STARTS = 8  #: fresh starts each stroke is scored on
_STROKE_GENERATION = 10**5 + 2  #: rollout_seed generation of those (+1: the final check's)


#: scores of rollouts: ``rollouts(jobs, steps, warmup)`` with jobs [(synth, sim), ...]
#: gives, for each job, the (B,) scores of its synthesizer's robots on its simulator
#: from their next starts, learning and exploration off (``rollout_reward``'s figure,
#: or an engine's own); each robot's score its own, whatever else the job holds
Rollouts = Callable[[list[tuple[GaitSynthesizer, Simulator]], int, int], list[np.ndarray]]


@dataclass(frozen=True)
class Ground:
    """Where a rollout walks: a course and the leg events on it (lost legs, manipulators)."""

    terrain: Terrain
    events: tuple[LegEvent, ...] = ()


def simulators(
    robot: RobotConfig, grounds: Sequence[Ground] | None, sim_config: SimulatorConfig | None
) -> list[Simulator]:
    """One simulator of ``robot`` per ground (flat ground without ``grounds``), the
    rollouts' simulators of every learner that trains on grounds."""
    if grounds is not None and len(grounds) == 0:
        raise ValueError("grounds must name at least one ground")
    return [
        Simulator(robot=robot, config=sim_config or SimulatorConfig(),
                  terrain=g.terrain, events=g.events)
        for g in (grounds or [Ground(flat_terrain())])
    ]  # fmt: skip


def _by_ground(
    ground: np.ndarray,
    sims: list[Simulator],
    make: Callable[[np.ndarray], GaitSynthesizer],
    steps: int,
    warmup: int,
    rollouts: Rollouts | None = None,
) -> np.ndarray:
    """(N,) ``rollout_reward`` (or ``rollouts``' scores) of rollouts 0..N-1, rollout i on
    ``sims[ground[i]]``: each ground's rollouts as one batch of ``make(indices)``; with
    ``rollouts``, every ground's batch in one call."""
    out = np.empty(ground.size)
    parts = [(g, np.flatnonzero(ground == g)) for g in range(len(sims))]
    parts = [(g, idx) for g, idx in parts if idx.size]
    if rollouts is None:
        for g, idx in parts:
            out[idx] = rollout_reward(make(idx), sims[g], steps, warmup)
        return out
    scores = rollouts([(make(idx), sims[g]) for g, idx in parts], steps, warmup)
    for (_, idx), f in zip(parts, scores, strict=True):
        out[idx] = f
    return out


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
    their next starts, learning and exploration off, nothing recorded, the critic not
    evaluated (the figure ``trace.extras["reward"][warmup:]`` of a recorded session gives)."""
    if synth.learn or synth.explore:
        raise ValueError("rollouts are scored with learning and exploration off")
    state = sim.reset(synth.initial_tip_x(sim, len(synth.seeds), np.random.default_rng(0)))
    synth.reset(sim, state)
    total = np.zeros(len(synth.seeds))
    critic, synth.critic = synth.critic, False  # nothing here reads r_hat or the value
    try:
        t, refused = 0, 0  # in compiled stretches where they cover it (the same bits;
        while t < steps:  # two refusals in a row: not covered, as in ``runner.run``)
            if refused < 2:
                state, k = session.evaluating_steps(synth, sim, state, steps - t, None, total,
                                                    warmup - t)  # fmt: skip
                refused = 0 if k else refused + 1
                if k:
                    t += k
                    continue
            action = synth.act(state)
            if t >= warmup:
                total += action.extras["reward"]
            state = sim.step(
                state, action.modes, action.search, action.travel_reserve, action.stroke,
                push=action.push, relocate=action.relocate,
            )
            t += 1
    finally:
        synth.critic = critic
    return total / (steps - warmup)


def search_train(
    synth: GaitSynthesizer,
    config: SearchConfig | None = None,
    *,
    steps: int = ROLLOUT_STEPS,
    warmup: int = ROLLOUT_WARMUP,
    grounds: Sequence[Ground] | None = None,
    sim_config: SimulatorConfig | None = None,
    progress: bool = False,
    rollouts: Rollouts | None = None,
) -> list[float]:
    """Learn every robot's consequent labels; returns the mean candidate score of each
    generation (the last ``config.validation`` entries: the final check's). The robots'
    ASNs hold the learnt labels afterwards; their start streams are not touched.
    ``rollouts``: the engine that scores them (default: the kinematic simulator's)."""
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
    sims = simulators(synth.robot, grounds, sim_config)
    pair = np.tile(np.concatenate([np.arange(p), np.arange(p)]), len(seeds))

    def score(cand: np.ndarray, g: int) -> np.ndarray:
        starts = [rollout_seed(s, g, k) for s in seeds for k in (*range(p), *range(p))]
        rows = np.repeat(np.arange(len(seeds)), 2 * p)
        labels = consequents(cand.reshape(len(starts), -1))

        def make(idx: np.ndarray) -> GaitSynthesizer:
            # every candidate keeps its robot's per-robot settings (stroke, reserve, ...)
            roll = synth.robots(rows[idx], [starts[i] for i in idx])
            roll.garic.asn.params[:] = labels[idx][:, None]
            return roll

        ground = (g * 2 * p + pair) % len(sims)
        return _by_ground(ground, sims, make, steps, warmup, rollouts).reshape(len(seeds), 2 * p)

    def note(g: int, f: np.ndarray) -> None:
        history.append(float(f.mean()))
        bar.update(1)

    theta = search(theta0, score, config, rngs, note)
    bar.close()
    synth.garic.asn.params[:] = consequents(theta)[:, None]
    return history


def _grid_search(
    synth: GaitSynthesizer,
    attr: str,
    grid: np.ndarray,
    default: float,
    starts: int,
    generation: int,
    steps: int,
    warmup: int,
    sims: list[Simulator],
    rollouts: Rollouts | None = None,
) -> np.ndarray:
    """Set every robot's ``attr`` (travel_reserve or stroke) to the value of ``grid``
    whose rollouts from ``starts`` fresh starts (the same for every value) score the best
    mean reward, ties to the earlier value, if it then beats ``default`` on ``starts``
    more fresh starts (else ``default``); the robots' other settings as they are.
    Start j walks ``sims[j mod len(sims)]``. Returns the grid's scores (B, len(grid))."""
    seeds = synth.seeds

    def score(rows: np.ndarray, values: np.ndarray, ids: list[int], j: np.ndarray) -> np.ndarray:
        # rollouts of robots ``rows`` (one per id, in order) with ``attr`` = ``values``,
        # start j of each on ground j mod len(sims)
        def make(idx: np.ndarray) -> GaitSynthesizer:
            roll = synth.robots(rows[idx], [ids[i] for i in idx])
            setattr(roll, attr, values[idx])
            return roll

        return _by_ground(j % len(sims), sims, make, steps, warmup, rollouts)

    b, k = len(seeds), starts
    rows = np.repeat(np.arange(b), grid.size * k)
    ids = [rollout_seed(s, generation, j) for s in seeds for _ in grid for j in range(k)]
    j = np.tile(np.arange(k), b * grid.size)
    f = score(rows, np.tile(np.repeat(grid, k), b), ids, j).reshape(b, grid.size, k).mean(axis=2)
    pick = grid[f.argmax(axis=1)]
    # the final check, for the robots that picked another value than the default: the
    # pick against the default on as many starts again (the best of several noisy scores
    # overrates its value), the default kept unless beaten
    keep = np.full(b, float(default))
    who = np.nonzero(pick != default)[0]
    if who.size:
        ids = [rollout_seed(seeds[i], generation + 1, j) for i in who for j in range(k)] * 2
        rows = np.tile(np.repeat(who, k), 2)
        picked = np.repeat(pick[who], k)
        values = np.concatenate([picked, np.full_like(picked, default)])
        c = score(rows, values, ids, np.tile(np.arange(k), 2 * who.size))
        c = c.reshape(2, who.size, k).mean(axis=2)
        keep[who] = np.where(c[0] > c[1], pick[who], default)
    setattr(synth, attr, keep)
    return f


def _check_grid(
    grid: tuple[float, ...], starts: int, steps: int, warmup: int, name: str
) -> np.ndarray:
    g = np.asarray(grid, dtype=float)
    if g.ndim != 1 or g.size < 1 or not np.all(np.isfinite(g)):
        raise ValueError(f"the {name} grid must be one or more finite values")
    if starts < 1:
        raise ValueError(f"starts must be >= 1, got {starts}")
    if not 0 <= warmup < steps:
        raise ValueError(f"warmup must be in [0, steps), got {warmup} of {steps}")
    return g


def reserve_search(
    synth: GaitSynthesizer,
    grid: tuple[float, ...] = RESERVE_GRID,
    starts: int = RESERVE_STARTS,
    *,
    steps: int = ROLLOUT_STEPS,
    warmup: int = ROLLOUT_WARMUP,
    grounds: Sequence[Ground] | None = None,
    sim_config: SimulatorConfig | None = None,
    rollouts: Rollouts | None = None,
) -> np.ndarray:
    """Set every robot's ``travel_reserve`` to the value of ``grid`` (m, ascending) whose
    rollouts (its labels and stroke as they are, learning and exploration off) from
    ``starts`` fresh starts score the best mean reward, ties to the smaller, if it then
    beats zero on ``starts`` more fresh starts (else zero); returns the grid's scores
    (B, len(grid)). All robots' rollouts run as one batch; start streams not touched."""
    g = _check_grid(grid, starts, steps, warmup, "reserve")
    if np.any(g < 0):
        raise ValueError("the reserve grid must be values >= 0 (m)")
    if np.any(np.diff(g) <= 0):
        raise ValueError("the reserve grid must be ascending")
    sims = simulators(synth.robot, grounds, sim_config)
    return _grid_search(
        synth, "travel_reserve", g, 0.0, starts, _RESERVE_GENERATION, steps, warmup, sims,
        rollouts,
    )


def stroke_search(
    synth: GaitSynthesizer,
    grid: tuple[float, ...] = STROKE_GRID,
    starts: int = STROKE_STARTS,
    *,
    steps: int = ROLLOUT_STEPS,
    warmup: int = ROLLOUT_WARMUP,
    grounds: Sequence[Ground] | None = None,
    sim_config: SimulatorConfig | None = None,
    rollouts: Rollouts | None = None,
) -> np.ndarray:
    """Set every robot's gait ``stroke`` to the value of Sd x ``grid`` (fractions of Sd,
    descending from 1) whose rollouts (its labels and reserve as they are, learning and
    exploration off) from ``starts`` fresh starts score the best mean reward, ties to the
    longer, if it then beats Sd on ``starts`` more fresh starts (else Sd); returns the
    grid's scores (B, len(grid)). All robots' rollouts run as one batch."""
    g = _check_grid(grid, starts, steps, warmup, "stroke")
    if not np.all((g > 0) & (g <= 1)):
        raise ValueError("the stroke grid must be fractions of Sd in (0, 1]")
    if g[0] != 1 or np.any(np.diff(g) >= 0):
        raise ValueError("the stroke grid must descend from 1 (Sd, the thesis's stroke)")
    sd = synth.robot.stroke
    sims = simulators(synth.robot, grounds, sim_config)
    return _grid_search(
        synth, "stroke", g * sd, sd, starts, _STROKE_GENERATION, steps, warmup, sims, rollouts
    )


def improve_robot_steps(
    config: SearchConfig | None = None,
    steps: int = ROLLOUT_STEPS,
    grid: tuple[float, ...] = RESERVE_GRID,
    starts: int = RESERVE_STARTS,
    strokes: tuple[float, ...] = STROKE_GRID,
    stroke_starts: int = STROKE_STARTS,
) -> int:
    """The most robot-steps ``improve`` spends on one robot (a grid's final check only
    runs when another value than the thesis's was picked)."""
    config = config or SearchConfig()
    rollouts = (config.generations + config.validation) * 2 * config.pairs
    grids = (len(strokes) + 2) * stroke_starts + (len(grid) + 2) * starts
    return (rollouts + grids) * steps


def improve(
    synth: GaitSynthesizer,
    config: SearchConfig | None = None,
    *,
    steps: int = ROLLOUT_STEPS,
    warmup: int = ROLLOUT_WARMUP,
    grid: tuple[float, ...] = RESERVE_GRID,
    starts: int = RESERVE_STARTS,
    strokes: tuple[float, ...] = STROKE_GRID,
    stroke_starts: int = STROKE_STARTS,
    grounds: Sequence[Ground] | None = None,
    sim_config: SimulatorConfig | None = None,
    progress: bool = False,
    rollouts: Rollouts | None = None,
) -> None:
    """The improved learner (flat ground, or ``grounds`` under ``sim_config``):
    ``stroke_search`` (``strokes``, ``stroke_starts``; the thesis's labels), then
    ``search_train`` on that stroke, then ``reserve_search`` (``grid``, ``starts``),
    every rollout scored by ``rollouts`` (default: the kinematic simulator)."""
    on = {"grounds": grounds, "sim_config": sim_config, "rollouts": rollouts}
    stroke_search(synth, strokes, stroke_starts, steps=steps, warmup=warmup, **on)
    search_train(synth, config, steps=steps, warmup=warmup, progress=progress, **on)
    reserve_search(synth, grid, starts, steps=steps, warmup=warmup, **on)
