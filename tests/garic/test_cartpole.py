"""The cart-pole example plant and the learners of gaitsynth.garic: physics by closed
forms, the thesis preset unchanged bit for bit, traces that reach back, and a small
"does it learn" test (the full one: python -m gaitsynth.garic.cartpole --seeds 20)."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from gaitsynth.garic import Garic, GaricConfig, RuleBase, cartpole, preset
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import train


def test_the_cart_pole_follows_its_equations():
    p = cartpole.CartPole()
    rest = np.zeros((1, 4))
    np.testing.assert_array_equal(p.step(rest, np.zeros(1)), rest)  # upright, at rest
    # a push of F from rest: x_acc = F / (M + m), theta_acc = -F / (l (4/3 - m/(M+m)) (M+m))
    s = p.step(rest, np.array([5.0]))
    total = p.cart_mass + p.pole_mass
    th_acc = -5.0 / total / (p.half_length * (4 / 3 - p.pole_mass / total))
    x_acc = (5.0 - p.pole_mass * p.half_length * th_acc) / total
    np.testing.assert_allclose(s[0], [0, p.dt * x_acc, 0, p.dt * th_acc])
    # the force is clipped to +-10 N; a leaning pole falls further with no force
    np.testing.assert_array_equal(p.step(rest, np.array([50.0])), p.step(rest, np.array([10.0])))
    lean = np.array([[0.0, 0.0, 0.1, 0.0]])
    assert p.step(lean, np.zeros(1))[0, 3] > 0
    assert p.failed(np.array([[0, 0, 0.21, 0], [2.5, 0, 0, 0], [0, 0, 0.2, 0]])).tolist() == [
        True,
        True,
        False,
    ]


def test_rule_base_memberships_and_critic_inputs():
    rb = cartpole.rule_base(0.3)
    assert rb.n_rules == 13 and rb.n_inputs == 4 and rb.n_outputs == 1
    np.testing.assert_allclose(rb.consequent_init[:, 0], 0.3 * cartpole.FORCE_CENTRES)
    states = np.random.default_rng(0).uniform(-3, 3, (50, 4))
    mu = cartpole.memberships(states)
    assert mu.shape == (50, 4, 4) and mu.min() >= 0 and mu.max() <= 1
    np.testing.assert_allclose(mu[:, :, :3].sum(axis=2), 1.0)  # NE, ZE, PO: a partition
    x = cartpole.critic_inputs(states)
    assert x.shape == (50, cartpole.N_CRITIC_INPUTS)
    np.testing.assert_allclose(x[:, :-1].sum(axis=1), 1.0)  # the boxes, too
    with pytest.raises(ValueError, match="scale"):
        cartpole.rule_base(0.0)


def _fingerprint() -> str:
    synth = GaitSynthesizer(RobotConfig(), SynthesizerConfig(), [0, 1])
    res = train(synth, 2, 300)
    h = hashlib.sha256()
    for k, v in sorted(synth.garic.state_dict().items()):
        h.update(k.encode())
        h.update(np.ascontiguousarray(v).tobytes())
    for runs in res:
        for r in runs:
            h.update(np.ascontiguousarray(r.trace.tip).tobytes())
            h.update(np.ascontiguousarray(r.trace.extras["r_hat"]).tobytes())
    return h.hexdigest()


def test_the_thesis_preset_is_bit_identical_to_the_core_before_traces():
    """The hash was taken with the core as it stood before traces were added (commit
    after 6ce760d); the thesis preset is the default configuration."""
    assert preset("thesis") == GaricConfig()
    assert _fingerprint() == "a3ae3208f60e412e12cf4d7c9d35639dc9ad412c1fb28d86cc21d08b23be0de9"
    with pytest.raises(ValueError, match="unknown GARIC preset"):
        preset("nope")


def test_the_actor_trace_credits_earlier_actions():
    """One rule, one output: a reward two steps after a perturbation reaches its label
    through the trace (gamma lambda per step), and not without it."""
    rules = RuleBase(np.array([[0]]), np.array([[0]]), np.array([[0.0, 1.0, 1.0]]))
    mu = np.ones((1, 1, 1))
    x = np.ones((1, 1))
    moved = {}
    for lam in (0.0, 0.5):
        cfg = GaricConfig(
            alpha=1.0,
            beta=0.0,
            beta_h=0.0,
            eta=1.0,
            hidden=0,
            gamma=1.0,
            actor_trace=lam,
            exploration="constant",
            failure_growth=0.0,
            init_scale=0.0,
        )
        g = Garic(rules, 1, cfg, [3])
        first = g.step(mu, x, np.zeros(1), np.zeros(1, bool))
        g.step(mu, x, np.zeros(1), np.zeros(1, bool), explore=False)
        g.step(mu, x, np.zeros(1), np.zeros(1, bool), explore=False)  # r_hat 0: no change
        c_before = g.asn.params[0, 0, 0, 0]
        g.step(mu, x, np.ones(1), np.zeros(1, bool), explore=False)  # r_hat = 1 now
        moved[lam] = g.asn.params[0, 0, 0, 0] - c_before
        noise = (first.modified - first.recommended)[0, 0] / first.sigma[0]
    assert moved[0.0] == 0.0  # the last action was not perturbed: nothing to credit
    assert moved[0.5] == pytest.approx(noise * 0.5**2)  # the first one's, two steps back


@pytest.mark.slow
def test_does_it_learn_from_a_weak_rule_base():
    """Four learners from consequents at 30 % of scale, up to 100 trials of at most 2000
    steps: with the traces preset at least three balance 2000 steps; the same starts and
    noise with learning off, none does (its longest trial is far shorter)."""
    ids = [0, 1, 2, 3]
    on = cartpole.run_trials(cartpole.learner("traces", 0.3, ids), 100, 2000)
    off = cartpole.run_trials(cartpole.learner("traces", 0.3, ids), 100, 2000, learn=False)
    assert sum(off.balanced) == 0 and max(max(n) for n in off.lengths) < 1000
    assert sum(on.balanced) >= 3


def test_the_command_prints_one_json_object(capsys):
    small = ["--balance", "300", "--keep-trials", "2", "--learn-trials", "3", "--zero-trials", "2"]
    assert cartpole.main(["--seeds", "2", "--json", *small]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(out) >= {"keep_balanced", "learned_balanced", "off_balanced", "zero_init_trials"}
    assert 0 <= out["keep_balanced"] <= 2 and len(out["zero_init_trials"]) == 2
    assert cartpole.main(["--seeds", "0"]) == 2
    assert "error: --seeds must be >= 1" in capsys.readouterr().err
