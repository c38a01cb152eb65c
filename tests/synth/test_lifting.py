"""The priority lift (gaitsynth.synth.lifting): conflicts resolved in task-share order,
checked against the support polygon itself, on random robots and on the deadlocks."""

from __future__ import annotations

import numpy as np

from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.stability import support_geometry
from gaitsynth.synth.lifting import priority_lift
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import train

ROBOT = RobotConfig()


def _stable(feet: np.ndarray, support: np.ndarray) -> bool:
    return bool(support_geometry(feet[None], support[None]).stability_margin[0] > 1e-9)


def _random_case(rng: np.random.Generator):
    n = ROBOT.n_legs
    tip_x = rng.uniform(ROBOT.pep, ROBOT.aep, n)
    tip_x[rng.random(n) < 0.15] = ROBOT.aep
    mode = np.full(n, -2, np.int8)
    mode[rng.random(n) < 0.3] = 2
    contact = mode == -2
    wish = np.where(mode == -2, np.where(rng.random(n) < 0.6, -1, -2), mode).astype(np.int8)
    share = rng.uniform(-2, 2, n)
    feet = ROBOT.foot_xy_offset() + np.stack([tip_x, np.zeros(n)], axis=1)
    return wish, share, mode, contact, tip_x, feet


def test_the_lifted_legs_keep_the_cog_and_the_held_ones_could_not_lift():
    """On 300 random robots: every leg lifted leaves a stable support; each candidate
    held back would, lifted with the candidates of higher share that did lift, break
    it; legs at the AEP never lift; swing legs and non-candidates keep their wish."""
    rng = np.random.default_rng(0)
    cases = [_random_case(rng) for _ in range(300)]
    wish, share, mode, contact, tip_x, feet = (np.stack(x) for x in zip(*cases, strict=True))
    out = priority_lift(wish, share, mode, contact, tip_x, feet, ROBOT.aep)
    held_seen = lifted_seen = 0
    for b in range(len(cases)):
        stance = (mode[b] == -2) & contact[b]
        lifted = (out[b] == -1) & stance
        np.testing.assert_array_equal(out[b][~stance], wish[b][~stance])
        assert not (lifted & (tip_x[b] >= ROBOT.aep)).any()
        if lifted.any():
            assert _stable(feet[b], stance & ~lifted)
            lifted_seen += 1
        swinging = ((mode[b] == 2) | (mode[b] == 1)).any()
        wished = (wish[b] == -1) & stance & (tip_x[b] < ROBOT.aep)
        pool = wished if (swinging or wished.any()) else stance & (tip_x[b] < ROBOT.aep)
        for leg in np.nonzero(pool & ~lifted)[0]:
            before = lifted & (share[b] > share[b][leg])
            before[leg] = True
            assert not _stable(feet[b], stance & ~before)
            held_seen += 1
        assert set(out[b][stance]) <= {-2, -1}
    assert held_seen > 50 and lifted_seen > 50  # both cases were exercised


def test_when_every_candidate_may_lift_the_priority_lift_is_the_thesis_rule():
    """A tripod of candidates whose other tripod holds the CoG lifts whole, as the joint
    check lifts it."""
    n = ROBOT.n_legs
    tip_x = np.zeros((1, n))
    wish = np.array([[-1, -2, -1, -2, -1, -2]], np.int8)  # R1, R3, L2 of R1 R2 R3 L1 L2 L3
    mode = np.full((1, n), -2, np.int8)
    feet = ROBOT.foot_xy_offset()[None] + np.stack([tip_x, np.zeros_like(tip_x)], axis=-1)
    out = priority_lift(wish, np.zeros((1, n)), mode, np.ones((1, n), bool), tip_x, feet, ROBOT.aep)
    np.testing.assert_array_equal(out, wish)


def test_the_deadlocks_of_the_joint_lift_are_resolved_without_noise():
    """Untrained, learning and exploration off, 8 random starts: under the joint lift
    some robots stand through 1500 steps; under the priority lift none does."""
    standing = {}
    for lift in ("joint", "priority"):
        synth = GaitSynthesizer(ROBOT, SynthesizerConfig(lift=lift), list(range(8)))
        synth.learn, synth.explore = False, False
        res = train(synth, 1, 1500)
        standing[lift] = sum(float(r[0].trace.speed[500:].max()) == 0.0 for r in res)
    assert standing["joint"] >= 2
    assert standing["priority"] == 0


def test_the_joint_lift_is_the_default_and_leaves_the_synthesizer_as_it_was():
    """lift = "joint" (the default) gives the modes of the thresholds alone."""
    sim = Simulator()
    synth = GaitSynthesizer(ROBOT, SynthesizerConfig(), [3])
    state = sim.reset(synth.initial_tip_x(sim, 1, np.random.default_rng(0)))
    share = np.array([[0.5, -0.5, 0.0, -1.0, 1.0, -0.05]])
    np.testing.assert_array_equal(synth.modes(state, share), [[-1, -2, -1, -2, -1, -1]])


def test_train_on_the_command_line_under_the_priority_lift(tmp_path):
    import json

    from gaitsynth.cli import main

    out = tmp_path / "t"
    args = ["train", "--learner", "thesis", "--lift", "priority", "--sessions", "1", "--steps",
            "200", "--seeds", "2"]  # fmt: skip
    assert main([*args, "--no-traces", "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["lift"] == "priority" and res["learner"] == "thesis" and len(res["seeds"]) == 2
