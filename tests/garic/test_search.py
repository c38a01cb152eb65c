"""The parameter-exploring learner (gaitsynth.garic.search) and its use on the gait
(gaitsynth.synth.search_training)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitsynth.garic.search import SearchConfig, antithetic_step, search
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.rules import CONSEQUENT_INIT
from gaitsynth.synth.search_training import consequents, rollout_seed, search_train
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig


def test_the_antithetic_step_in_closed_form():
    """One learner, two pairs: f+ - f- = (2, -1), mean |diff| 1.5, so the step is
    lr * mean(2/1.5 eps_0, -1/1.5 eps_1)."""
    theta = np.zeros((1, 2))
    eps = np.array([[[1.0, 0.0], [0.0, 1.0]]])
    f = np.array([[3.0, 0.0, 1.0, 1.0]])  # f+ = (3, 0), f- = (1, 1)
    new = antithetic_step(theta, eps, f, sigma=1.0, lr=0.6)
    np.testing.assert_allclose(new, [[0.6 * (2 / 1.5) / 2, 0.6 * (-1 / 1.5) / 2]])
    # no difference anywhere: no step
    np.testing.assert_array_equal(antithetic_step(theta, eps, np.ones((1, 4)), 1.0, 0.6), theta)


def _quadratic(target: np.ndarray):
    def score(cand: np.ndarray, g: int) -> np.ndarray:
        return -((cand - target[:, None]) ** 2).sum(axis=-1)

    return score


def test_it_learns_a_quadratic_from_many_seeds():
    """Does it learn: 16 learners, each from 0 towards its own target in 5 dimensions,
    end much closer than they began (every one of them)."""
    rng = np.random.default_rng(1)
    target = rng.uniform(-2, 2, (16, 5))
    rngs = [np.random.default_rng(s) for s in range(16)]
    cfg = SearchConfig(generations=60, pairs=4, sigma=0.3, lr=0.5)
    theta = search(np.zeros((16, 5)), _quadratic(target), cfg, rngs)
    before = np.linalg.norm(target, axis=1)
    after = np.linalg.norm(theta - target, axis=1)
    assert np.all(after < 0.35 * before)


def test_the_final_check_keeps_theta0_where_learning_did_not_pay():
    """A flat score gives normalised steps of zero: theta0 comes back. A score that
    punishes every move away from theta0 (with noise that fools the steps) keeps theta0;
    with validation off the wandering theta is returned."""
    rngs = lambda: [np.random.default_rng(s) for s in range(4)]  # noqa: E731
    theta0 = np.ones((4, 3))
    flat = search(theta0, lambda c, g: np.zeros(c.shape[:2]), SearchConfig(), rngs())
    np.testing.assert_array_equal(flat, theta0)

    noise = np.random.default_rng(9)

    def fooled(cand: np.ndarray, g: int) -> np.ndarray:
        dist = np.linalg.norm(cand - 1.0, axis=-1)
        return -dist + (noise.normal(0, 10, dist.shape) if g < 12 else 0.0)

    kept = search(theta0, fooled, SearchConfig(generations=12), rngs())
    np.testing.assert_array_equal(kept, theta0)
    wandered = search(theta0, fooled, SearchConfig(generations=12, validation=0), rngs())
    assert not np.array_equal(wandered, theta0)


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="one generator each"):
        search(np.zeros((2, 3)), _quadratic(np.zeros((2, 3))), SearchConfig(), [])
    with pytest.raises(ValueError, match="score must return"):
        search(
            np.zeros((1, 3)), lambda c, g: np.zeros(3), SearchConfig(), [np.random.default_rng()]
        )


def test_search_train_is_deterministic_and_leaves_the_start_streams_alone():
    """Two robots, one generation of short rollouts: the same seeds give the same labels
    bit for bit, shared by the legs, spreads >= MIN_SPREAD; the robots' next start is the
    one an untrained synthesizer of the same seeds draws."""
    robot = RobotConfig()
    cfg = SynthesizerConfig(lift="priority")
    small = SearchConfig(generations=1, pairs=2, validation=0)
    runs = []
    for _ in range(2):
        synth = GaitSynthesizer(robot, cfg, [0, 1])
        hist = search_train(synth, small, steps=80, warmup=20)
        runs.append(synth.garic.asn.params.copy())
        assert len(hist) == 1
    np.testing.assert_array_equal(runs[0], runs[1])
    p = runs[0]
    np.testing.assert_array_equal(p, np.broadcast_to(p[:, :1], p.shape))
    assert (p[..., 1:] >= 0.05).all() and not np.array_equal(p[0, 0], CONSEQUENT_INIT)
    fresh = GaitSynthesizer(robot, cfg, [0, 1])
    from gaitsynth.robot.simulator import Simulator

    sim = Simulator()
    rng = np.random.default_rng(0)
    np.testing.assert_array_equal(
        synth.initial_tip_x(sim, 2, rng), fresh.initial_tip_x(sim, 2, rng)
    )


def test_rollout_seeds_are_distinct_and_never_a_learners_seed():
    seen = {rollout_seed(s, g, k) for s in range(5) for g in range(20) for k in range(8)}
    assert len(seen) == 5 * 20 * 8 and not seen & set(range(10_000))
    np.testing.assert_array_equal(consequents(np.array([1.0, -0.01, 2, 0, 0, 0, 0, 0, 0]))[0],
                                  [1.0, 0.05, 2.0])  # fmt: skip


def test_a_rollout_scores_as_a_recorded_session_does():
    """rollout_reward (nothing recorded) equals the recorded trace's mean reward."""
    from gaitsynth.robot.simulator import Simulator
    from gaitsynth.synth.search_training import rollout_reward
    from gaitsynth.synth.training import train

    cfg = SynthesizerConfig(lift="priority", reward="margin")
    a = GaitSynthesizer(RobotConfig(), cfg, [4, 5])
    a.learn, a.explore = False, False
    got = rollout_reward(a, Simulator(), 150, 40)
    b = GaitSynthesizer(RobotConfig(), cfg, [4, 5])
    b.learn, b.explore = False, False
    want = [r[0].trace.extras["reward"][40:].mean() for r in train(b, 1, 150)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert a.critic and np.isfinite(b.last["value"]).all()  # the critic back on after it
    a.explore = True
    with pytest.raises(ValueError, match="exploration off"):
        rollout_reward(a, Simulator(), 150, 40)


def test_reserve_search_picks_the_reserve_whose_rollouts_score_best():
    """Each robot gets the grid value with the best mean score over the same fresh starts;
    a score is what rollout_reward gives that robot's labels with that reserve from those
    starts; the same call twice gives the same; a grid of (0,) is the thesis's law."""
    from gaitsynth.robot.simulator import Simulator
    from gaitsynth.synth.search_training import reserve_search, rollout_reward

    cfg = SynthesizerConfig(lift="priority", reward="margin")
    grid = (0.0, 0.1, 0.2)
    picks = []
    for _ in range(2):
        synth = GaitSynthesizer(RobotConfig(), cfg, [0, 1])
        f = reserve_search(synth, grid, 2, steps=240, warmup=60)
        picks.append(synth.travel_reserve.copy())
    assert f.shape == (2, 3) and picks[0].tobytes() == picks[1].tobytes()
    best = np.asarray(grid)[f.argmax(axis=1)]  # kept where it beat zero on fresh starts
    assert np.all((picks[0] == best) | (picks[0] == 0))
    one = GaitSynthesizer(RobotConfig(), cfg, [rollout_seed(1, 10**5, k) for k in range(2)])
    one.travel_reserve = np.full(2, 0.1)
    one.learn, one.explore = False, False
    mine = rollout_reward(one, Simulator(), 240, 60).mean()
    assert mine == pytest.approx(f[1, 1], abs=1e-12)
    assert len(set(np.round(f[1], 9))) > 1  # the reserve changes the score
    zero = GaitSynthesizer(RobotConfig(), cfg, [0, 1])
    reserve_search(zero, (0.0,), 1, steps=100, warmup=10)
    np.testing.assert_array_equal(zero.travel_reserve, [0.0, 0.0])
    for bad in ((), (0.1, 0.0), (-0.1,), (float("nan"),)):
        with pytest.raises(ValueError, match="reserve grid"):
            reserve_search(zero, bad, 1, steps=100, warmup=10)


def test_stroke_search_picks_the_stroke_whose_rollouts_score_best():
    """Each robot gets Sd x the grid value with the best mean score over the same fresh
    starts, kept only if it beats Sd again; a score is what rollout_reward gives that
    robot with that stroke from those starts; a grid of (1,) is the thesis's stroke."""
    from gaitsynth.robot.simulator import Simulator
    from gaitsynth.synth.search_training import rollout_reward, stroke_search

    cfg = SynthesizerConfig(lift="priority", reward="stability")
    grid = (1.0, 0.5)
    picks = []
    for _ in range(2):
        synth = GaitSynthesizer(RobotConfig(), cfg, [0, 1])
        f = stroke_search(synth, grid, 2, steps=400, warmup=100)
        picks.append(synth.stroke.copy())
    assert f.shape == (2, 2) and picks[0].tobytes() == picks[1].tobytes()
    best = 0.4 * np.asarray(grid)[f.argmax(axis=1)]
    assert np.all((picks[0] == best) | (picks[0] == 0.4))
    one = GaitSynthesizer(RobotConfig(), cfg, [rollout_seed(1, 10**5 + 2, k) for k in range(2)])
    one.stroke = np.full(2, 0.2)
    one.learn, one.explore = False, False
    assert rollout_reward(one, Simulator(), 400, 100).mean() == pytest.approx(f[1, 1], abs=1e-12)
    assert f[0, 0] != f[0, 1]  # the stroke changes the score
    full = GaitSynthesizer(RobotConfig(), cfg, [0, 1])
    stroke_search(full, (1.0,), 1, steps=100, warmup=10)
    np.testing.assert_array_equal(full.stroke, [0.4, 0.4])
    for bad in ((), (0.5, 1.0), (1.0, 1.2), (1.0, 0.0), (0.75,), (1.0, float("nan"))):
        with pytest.raises(ValueError, match="grid"):
            stroke_search(full, bad, 1, steps=100, warmup=10)


def test_rollouts_walk_the_grounds_in_turn():
    """One ground given as flat ground is today's search, bit for bit; a second ground
    on which every robot has lost two legs from the first step takes the odd starts of
    a grid: its rollouts score lower, so the grid's scores fall, to the mean of what the
    same starts score on each ground alone."""
    from gaitsynth.robot.events import LegEvent
    from gaitsynth.robot.terrain import flat_terrain
    from gaitsynth.synth.search_training import Ground, reserve_search

    cfg = SynthesizerConfig(lift="priority")
    small = SearchConfig(generations=1, pairs=2, validation=0)
    flat = Ground(flat_terrain())
    lame = Ground(flat_terrain(), (LegEvent(leg="R1", step=0), LegEvent(leg="L2", step=0)))
    labels = []
    for grounds in (None, [flat]):
        synth = GaitSynthesizer(RobotConfig(), cfg, [0, 1])
        search_train(synth, small, steps=80, warmup=20, grounds=grounds)
        labels.append(synth.garic.asn.params.copy())
    assert labels[0].tobytes() == labels[1].tobytes()

    def grid(grounds: list[Ground]) -> np.ndarray:
        synth = GaitSynthesizer(RobotConfig(), cfg, [0, 1])
        return reserve_search(synth, (0.0,), 2, steps=240, warmup=60, grounds=grounds)

    both, on_flat = grid([flat, lame]), grid([flat])
    assert np.all(both < on_flat)  # the odd starts walk on two legs fewer
    # start 0 of each robot on flat ground, start 1 on the lame ground
    from gaitsynth.robot.simulator import Simulator
    from gaitsynth.synth.search_training import rollout_reward

    per = []
    for k, g in enumerate((flat, lame)):
        one = GaitSynthesizer(RobotConfig(), cfg, [rollout_seed(s, 10**5, k) for s in (0, 1)])
        one.learn = one.explore = False
        per.append(rollout_reward(one, Simulator(terrain=g.terrain, events=g.events), 240, 60))
    np.testing.assert_allclose(both[:, 0], (per[0] + per[1]) / 2, rtol=1e-12)
    with pytest.raises(ValueError, match="at least one ground"):
        grid([])
