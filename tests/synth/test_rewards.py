"""The built-in rewards (one compiled ``mixed_rewards``) against their NumPy reference
(``tests/oracles/rewards.py``): the failure rule on the AEP's 1e-12 edge, NaN, Cm on the
speed-margin bound, gait strokes; robots of several rewards in one batch, a caller's
plug-in among them."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.task import rewards
from gaitsynth.task.rewards import (
    REWARD_NAMES,
    RewardsByName,
    SpeedMarginReward,
    SpeedReward,
    make_reward,
    waiting_at_aep,
)
from oracles import rewards as oracle

ROBOT = RobotConfig()


def _state(seed: int, b: int, stroke: bool) -> HexapodState:
    """A state of ``b`` robots with tips on and near the AEP (or each robot's AEP'),
    random tip velocities and modes, and Cm, v_B, Sm on the edges (0, NaN, the bound)."""
    rng = np.random.default_rng(seed)
    n = ROBOT.n_legs
    state = Simulator().reset(rng.uniform(ROBOT.pep, ROBOT.aep, (b, n)))
    end = rng.uniform(ROBOT.aep - 0.1, ROBOT.aep, b) if stroke else np.full(b, ROBOT.aep)
    tip = state.tip.copy()
    tip[..., 0] = np.where(
        rng.random((b, n)) < 0.5,
        end[:, None] - rng.choice([0, 1e-12, 2e-12, 1e-3], (b, n)),
        tip[..., 0],
    )
    return replace(state, tip=tip, tip_velocity=rng.normal(0.0, 0.1, (b, n, 3)),
                   cm=rng.choice([0.0, -0.01, 0.05, 0.049, 0.1, 0.3, np.nan], b),
                   speed=rng.choice([0.0, 0.05, 0.11, np.nan], b),
                   sm=rng.choice([-0.02, 0.0, 0.04, 0.12, np.inf, np.nan], b),
                   mode=rng.choice(np.array([-2, -1, 1, 2], np.int8), (b, n)),
                   contact=rng.random((b, n)) < 0.7,
                   swing_end=end if stroke else None)  # fmt: skip


def _close(got: tuple[np.ndarray, np.ndarray], want: tuple[np.ndarray, np.ndarray]) -> None:
    np.testing.assert_allclose(got[0], want[0], rtol=1e-12, atol=0)  # NaN where NaN
    np.testing.assert_array_equal(got[1], want[1])


@pytest.mark.parametrize("stroke", [False, True])
def test_the_failure_rule_equals_the_reference(stroke):
    """Standing (Cm or v_B <= 0, NaN neither) is a failure unless a descending swing leg
    waits at its AEP (or its gait stroke's AEP'), tips on the AEP's 1e-12 edge."""
    s = _state(11, 48, stroke)
    waiting = waiting_at_aep(s, ROBOT)
    np.testing.assert_array_equal(waiting, oracle.waiting_at_aep(s, ROBOT))
    failure = SpeedReward()(s, ROBOT)[1]
    np.testing.assert_array_equal(failure, oracle.stopped(s, ROBOT))
    assert waiting.any() and not waiting.all() and failure.any() and not failure.all()


@pytest.mark.parametrize("stroke", [False, True])
@pytest.mark.parametrize("name", REWARD_NAMES)
def test_each_builtin_reward_equals_the_reference(stroke, name):
    s = _state(12, 64, stroke)
    r, failure = make_reward(name, 0.05)(s, ROBOT)
    _close((r, failure), oracle.reward(name, s, ROBOT, 0.05))
    assert failure.any() and not failure.all() and len(np.unique(r)) > 3


@pytest.mark.parametrize("stroke", [False, True])
def test_robots_of_several_rewards_in_one_batch(monkeypatch, stroke):
    """A batch whose robots learn from all four built-in rewards (``RewardsByName``):
    one ``mixed_rewards`` gives each robot its own reward, the stability margin
    included; with a caller's plug-in for the default name, or a speed-margin default of
    another bound, each reward is taken over the batch and each robot's picked."""
    s = _state(21, 40, stroke)
    names = np.array(list(REWARD_NAMES) * 10, dtype="<U12")

    class Doubled(SpeedReward):  # a plug-in: its own call
        def __call__(self, state, robot):
            r, f = super().__call__(state, robot)
            return 2 * r, f

    calls = []
    real = rewards._mixed
    monkeypatch.setattr(rewards, "_mixed", lambda *a: calls.append(a[0]) or real(*a))
    for default, own, mixed in (
        (SpeedReward(), oracle.reward("speed", s, ROBOT), True),
        (Doubled(), (2 * oracle.reward("speed", s, ROBOT)[0], oracle.stopped(s, ROBOT)), False),
        (SpeedMarginReward(0.049), oracle.reward("speed-margin", s, ROBOT, 0.049), False),
    ):
        calls.clear()
        r, f = RewardsByName("speed", 0.05)(names, s, ROBOT, default)
        kinds_seen = {int(k) for c in calls for k in np.unique(c)}
        assert (len(calls) == 1 and kinds_seen == {0, 1, 2, 3}) == mixed
        for name in REWARD_NAMES:
            m = names == name
            want = own if name == "speed" else oracle.reward(name, s, ROBOT, 0.05)
            _close((r[m], f[m]), (want[0][m], want[1][m]))
        assert f.any() and not f.all()
