"""The synthesizer's compiled elementwise steps (the ``fast`` extra, numba) give the
NumPy code's bits: label memberships (tips on a label's centre and corners, lost legs,
every mode), modes from task shares (thresholds scalar, per robot, and per leg, which
stays NumPy), the GEM's inputs and the rewards' failure rule."""

from __future__ import annotations

from importlib.util import find_spec

import numpy as np
import pytest

import gaitsynth.robot.stability as stab
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.synth.rules import leg_memberships_both, position_labels
from gaitsynth.synth.synthesizer import evaluation_inputs, modes_from_share

pytestmark = pytest.mark.skipif(find_spec("numba") is None, reason="numba (fast extra) absent")

ROBOT = RobotConfig()
MODES = np.array([-2, -1, 1, 2, 0], np.int8)


def _both(monkeypatch, f, *args):
    out = []
    for on in (False, True):
        monkeypatch.setattr(stab, "USE_JIT", on, raising=False)  # no switch: compiled
        out.append(f(*args))
    return out


def _same(a, b) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("batch", [1, 2, 9, 64])
def test_compiled_memberships_equal_numpy(monkeypatch, batch):
    labels = position_labels(ROBOT)
    rng = np.random.default_rng(batch)
    n = ROBOT.n_legs
    x = rng.uniform(ROBOT.pep - 0.02, ROBOT.aep + 0.02, (batch, n))
    corners = np.array(
        [v for lab in labels for v in (lab.c, lab.c - lab.s_left, lab.c + lab.s_right)]
    )
    pick = rng.random((batch, n)) < 0.4
    x[pick] = rng.choice(corners, int(pick.sum()))  # memberships of exactly 1 and 0
    x[:, 0], x[:, 1] = labels[2].c, labels[2].c + labels[2].s_right  # 1 and 0 for sure
    mode = rng.choice(MODES, (batch, n))
    mode[:, :2] = -2
    disabled = mode == 0
    (g0, f0), (g1, f1) = _both(monkeypatch, leg_memberships_both, labels, x, mode, disabled)
    assert _same(g0, g1) and _same(f0, f1)
    assert (f0 == 1.0).any() and (f0 == 0.0).any()  # the corners were met


@pytest.mark.parametrize("kind", ["scalar", "robot", "leg"])
def test_compiled_modes_from_share_equal_numpy(monkeypatch, kind):
    rng = np.random.default_rng(3)
    b, n = 40, ROBOT.n_legs
    mode = rng.choice(MODES, (b, n))
    share = rng.normal(0, 0.2, (b, n))
    on = rng.random((b, n)) < 0.3
    share[on] = rng.choice([0.1, -0.1, 0.2, -0.2], int(on.sum()))  # on the thresholds
    t21 = {"scalar": 0.1, "robot": rng.choice([0.1, 0.2], (b, 1)), "leg": np.full(n, 0.1)}[kind]
    t_21 = {"scalar": -0.1, "robot": -rng.choice([0.1, 0.2], (b, 1)), "leg": -np.full(n, 0.1)}[kind]
    a, c = _both(monkeypatch, modes_from_share, mode, share, t21, t_21)
    assert _same(a, c)
    assert set(np.unique(a)) == {-2, -1, 0, 1, 2}


def test_compiled_evaluation_inputs_equal_numpy(monkeypatch):
    sim = Simulator()
    rng = np.random.default_rng(5)
    state = sim.reset(rng.uniform(ROBOT.pep, ROBOT.aep, (7, ROBOT.n_legs)))
    for _ in range(30):
        state = sim.step(state, rng.choice(np.array([-2, -1, 1, 2]), (7, ROBOT.n_legs)))
    a, c = _both(monkeypatch, evaluation_inputs, state, ROBOT)
    assert _same(a, c)
    assert a.shape == (7, 8 * ROBOT.n_legs + 1) and np.all(a[:, -1] == 1.0)


@pytest.mark.parametrize("stroke", [False, True])
def test_compiled_stopped_equals_numpy(monkeypatch, stroke):
    """The rewards' failure rule (``rewards._stopped``): standing (Cm or v_B <= 0, NaN
    too) unless a descending swing leg waits at its AEP (or its gait stroke's AEP'), tips
    on the AEP's 1e-12 edge."""
    from dataclasses import replace

    from gaitsynth.synth.rewards import _stopped

    rng = np.random.default_rng(11)
    b, n = 48, ROBOT.n_legs
    state = Simulator().reset(rng.uniform(ROBOT.pep, ROBOT.aep, (b, n)))
    end = rng.uniform(ROBOT.aep - 0.1, ROBOT.aep, b) if stroke else np.full(b, ROBOT.aep)
    tip = state.tip.copy()
    tip[..., 0] = np.where(
        rng.random((b, n)) < 0.5,
        end[:, None] - rng.choice([0, 1e-12, 2e-12, 1e-3], (b, n)),
        tip[..., 0],
    )
    vel = rng.normal(0.0, 0.1, (b, n, 3))
    cm = rng.choice([0.0, -0.01, 0.1, np.nan], b)
    speed = rng.choice([0.0, 0.05, np.nan], b)
    mode = rng.choice(np.array([-2, -1, 1, 2], np.int8), (b, n), p=[0.3, 0.2, 0.3, 0.2])
    s = replace(state, tip=tip, tip_velocity=vel, cm=cm, speed=speed, mode=mode,
                swing_end=end if stroke else None)  # fmt: skip
    a, c = _both(monkeypatch, _stopped, s, ROBOT)
    assert _same(a, c)
    assert a.any() and not a.all()


@pytest.mark.parametrize("stroke", [False, True])
@pytest.mark.parametrize("name", ["speed", "margin", "speed-margin", "stability"])
def test_compiled_rewards_equal_numpy(monkeypatch, stroke, name):
    """The built-in rewards in one kernel (``synth_jit.mixed_rewards``): r and the
    failure flags of the NumPy code, NaN and Cm on the speed-margin bound included; a
    subclass with its own ``given`` keeps its own."""
    from dataclasses import replace

    from gaitsynth.synth.rewards import SpeedReward, make_reward

    rng = np.random.default_rng(12)
    b, n = 64, ROBOT.n_legs
    state = Simulator().reset(rng.uniform(ROBOT.pep, ROBOT.aep, (b, n)))
    end = rng.uniform(ROBOT.aep - 0.1, ROBOT.aep, b) if stroke else np.full(b, ROBOT.aep)
    tip = state.tip.copy()
    tip[..., 0] = np.where(rng.random((b, n)) < 0.5, end[:, None] - rng.choice([0, 1e-3], (b, n)),
                           tip[..., 0])  # fmt: skip
    s = replace(state, tip=tip, tip_velocity=rng.normal(0.0, 0.1, (b, n, 3)),
                cm=rng.choice([0.0, -0.01, 0.05, 0.049, 0.1, 0.3, np.nan], b),
                speed=rng.choice([0.0, 0.05, 0.11, np.nan], b),
                sm=rng.choice([-0.02, 0.0, 0.04, 0.12, np.inf, np.nan], b),
                mode=rng.choice(np.array([-2, -1, 1, 2], np.int8), (b, n)),
                contact=rng.random((b, n)) < 0.7,
                swing_end=end if stroke else None)  # fmt: skip
    reward = make_reward(name, 0.05)
    (r0, f0), (r1, f1) = _both(monkeypatch, reward, s, ROBOT)
    assert _same(r0, r1) and _same(f0, f1)
    assert f0.any() and not f0.all() and len(np.unique(r0)) > 3

    class Doubled(SpeedReward):
        def given(self, state, robot, stopped):
            r, f = super().given(state, robot, stopped)
            return 2 * r, f

    monkeypatch.setattr(stab, "USE_JIT", True, raising=False)  # no switch: compiled
    assert _same(Doubled()(s, ROBOT)[0], 2 * make_reward("speed")(s, ROBOT)[0])


def test_compiled_counts_equal_numpy(monkeypatch):
    """The joint lift's applied modes and the outputs whose perturbation changed a mode
    (``GaitSynthesizer.act``'s counts) from one kernel, as from two ``modes_from_share``."""
    from gaitsynth.synth.synth_jit import counted_of

    rng = np.random.default_rng(4)
    b, n = 30, ROBOT.n_legs
    mode = rng.choice(MODES, (b, n))
    rec, mod = rng.normal(0, 0.2, (b, n)), rng.normal(0, 0.2, (b, n))
    t21, t_21 = rng.choice([0.1, 0.2], b), -rng.choice([0.1, 0.2], b)
    disabled = rng.random((b, n)) < 0.2
    monkeypatch.setattr(stab, "USE_JIT", False, raising=False)  # no switch: compiled
    applied = modes_from_share(mode, mod, t21[:, None], t_21[:, None])
    mask = (modes_from_share(mode, rec, t21[:, None], t_21[:, None]) != applied) & ~disabled
    got_applied, got_mask = counted_of(mode, rec.T.copy().T, mod, t21, t_21, disabled)
    assert _same(got_applied, applied) and _same(got_mask, mask)
    assert mask.any() and not mask.all()


def test_memberships_and_inputs_in_one_kernel_equal_numpy(monkeypatch):
    """``synth_jit.observed``: the label memberships (phase gated and not) and the GEM's
    inputs of a walked state, lost legs too, as ``leg_memberships_both`` and
    ``evaluation_inputs`` give them on NumPy."""
    from dataclasses import replace

    from gaitsynth.synth.rules import label_arrays
    from gaitsynth.synth.synth_jit import observed

    rng = np.random.default_rng(6)
    sim = Simulator()
    state = sim.reset(rng.uniform(ROBOT.pep, ROBOT.aep, (5, ROBOT.n_legs)))
    for _ in range(25):
        state = sim.step(state, rng.choice(np.array([-2, -1, 1, 2]), (5, ROBOT.n_legs)))
    state = replace(state, disabled=rng.random((5, ROBOT.n_legs)) < 0.2)
    labels = position_labels(ROBOT)
    x = state.tip[..., 0]
    monkeypatch.setattr(stab, "USE_JIT", False, raising=False)  # no switch: compiled
    want = (*leg_memberships_both(labels, x, state.mode, state.disabled),
            evaluation_inputs(state, ROBOT))  # fmt: skip
    got = observed(label_arrays(labels), x, state, ROBOT)
    assert all(_same(a, b) for a, b in zip(want, got, strict=True))
    assert (want[0] != want[1]).any()  # the phase gate mattered


def test_action_made_is_the_dataclass_and_needs_every_field():
    from gaitsynth.robot.controller import Action

    m = np.zeros((1, 6), np.int8)
    fields = dict(modes=m, task_share=None, extras={"r": np.ones(1)}, search=None,
                  travel_reserve=None, stroke=None)  # fmt: skip
    assert Action.made(**fields) == Action(**fields)
    with pytest.raises(TypeError, match="every field"):
        Action.made(modes=m)


@pytest.mark.parametrize("stroke", [False, True])
def test_mixed_rewards_in_one_kernel_equal_numpy(monkeypatch, stroke):
    """A batch whose robots learn from all four built-in rewards (``RewardsByName``):
    one kernel gives each robot the bits of its own reward, the stability margin
    included; a caller's plug-in among them, or a speed-margin default of another
    bound, keeps the rewards group by group."""
    from dataclasses import replace

    from gaitsynth.synth.rewards import RewardsByName, SpeedMarginReward, SpeedReward

    rng = np.random.default_rng(21)
    b, n = 40, ROBOT.n_legs
    sim = Simulator()
    state = sim.reset(rng.uniform(ROBOT.pep, ROBOT.aep, (b, n)))
    for _ in range(20):
        state = sim.step(state, rng.choice(np.array([-2, -1, 1, 2]), (b, n)))
    end = rng.uniform(ROBOT.aep - 0.1, ROBOT.aep, b) if stroke else None
    state = replace(state, cm=rng.choice([0.0, 0.05, 0.049, 0.2, np.nan], b),
                    speed=rng.choice([0.0, 0.05, 0.11], b), swing_end=end)  # fmt: skip
    names = np.array(["speed", "margin", "speed-margin", "stability"] * (b // 4), dtype="<U12")

    class Doubled(SpeedReward):
        def given(self, state, robot, stopped):
            r, f = super().given(state, robot, stopped)
            return 2 * r, f

    import gaitsynth.synth.rewards as rewards

    calls = []
    real = rewards._mixed
    monkeypatch.setattr(rewards, "_mixed", lambda *a: calls.append(1) or real(*a))
    for default, kernel in ((SpeedReward(), True), (Doubled(), False),
                            (SpeedMarginReward(0.049), False)):  # fmt: skip
        got = []
        for on in (False, True):
            monkeypatch.setattr(stab, "USE_JIT", on, raising=False)  # no switch: compiled
            calls.clear()
            r, f = RewardsByName("speed", 0.05)(names, state, ROBOT, default)
            got.append((r, f))
        assert bool(calls) == kernel
        assert _same(got[0][0], got[1][0]) and _same(got[0][1], got[1][1])
        assert got[0][1].any() and not got[0][1].all()
