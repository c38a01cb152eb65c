"""The generic GARIC core: closed forms, finite-difference gradients, update rules."""

from __future__ import annotations

import numpy as np
import pytest

from gaitsynth.garic import (
    ActionEvaluationNetwork,
    ActionSelectionNetwork,
    Garic,
    GaricConfig,
    RuleBase,
    exploration_sigma,
    gradient_estimate,
    internal_reinforcement,
    sigmoid,
    softmin,
    softmin_grad,
    triangular,
    triangular_inverse,
)


def test_triangular_closed_form_and_errors():
    x = np.array([-2.0, -1.0, -0.5, 0.0, 1.0, 2.0, 3.0, 4.0])
    mu = triangular(x, 0.0, 1.0, 2.0)
    np.testing.assert_allclose(mu, [0, 0, 0.5, 1, 0.5, 0, 0, 0])
    with pytest.raises(ValueError, match="spreads"):
        triangular(x, 0.0, 0.0, 1.0)
    np.testing.assert_allclose(triangular_inverse(np.array([1.0, 0.0]), 1.0, 1.0, 3.0), [1, 2])
    with pytest.raises(ValueError, match="firing strengths"):
        triangular_inverse(np.array([1.5]), 0.0, 1.0, 1.0)


def test_softmin_limits_and_gradient():
    mu = np.array([[0.2, 0.9, 0.5], [1.0, 1.0, 1.0]])
    assert abs(softmin(mu, 1e4)[0] - 0.2) < 1e-6  # k -> infinity: min
    np.testing.assert_allclose(softmin(mu, 1e-9)[0], mu[0].mean(), atol=1e-6)  # k -> 0: mean
    assert softmin(mu, 10.0)[1] == pytest.approx(1.0)
    with pytest.raises(ValueError):
        softmin(mu, 0.0)
    g = softmin_grad(mu, 5.0)
    eps = 1e-7
    for i in range(3):
        d = np.zeros_like(mu)
        d[:, i] = eps
        fd = (softmin(mu + d, 5.0) - softmin(mu - d, 5.0)) / (2 * eps)
        np.testing.assert_allclose(g[:, i], fd, atol=1e-6)


def _toy_rules() -> RuleBase:
    # 2 inputs x 3 labels, 2 outputs x 3 consequent labels, 4 rules (one with a don't-care)
    return RuleBase(
        antecedents=np.array([[0, 0], [1, 2], [2, -1], [0, 1]]),
        consequents=np.array([[0, 2], [1, 1], [2, 0], [1, 2]]),
        consequent_init=np.array([[-1.0, 0.5, 0.7], [0.0, 0.4, 0.4], [1.0, 0.9, 0.3]]),
    )


def _mu(rng: np.random.Generator, b: int) -> np.ndarray:
    return rng.uniform(0.05, 1.0, (b, 2, 3))


def test_asn_output_is_eq_2_11_by_hand():
    rules = _toy_rules()
    asn = ActionSelectionNetwork(rules, batch=1, k=7.0)
    mu = _mu(np.random.default_rng(0), 1)
    out = asn.forward(mu)
    # by hand: w_r = softmin over the antecedents, F_o = sum w mu^-1 / sum w
    w = []
    for r in range(4):
        vals = [mu[0, i, rules.antecedents[r, i]] for i in range(2) if rules.antecedents[r, i] >= 0]
        w.append(softmin(np.array(vals), 7.0))
    w = np.array(w)
    np.testing.assert_allclose(out.w[0], w)
    init = rules.consequent_init
    for o in range(2):
        lab = rules.consequents[:, o]
        inv = init[lab, 0] + 0.5 * (init[lab, 2] - init[lab, 1]) * (1 - w)
        assert out.output[0, o] == pytest.approx((w * inv).sum() / w.sum())


@pytest.mark.parametrize("gated", [False, True])
def test_asn_gradient_matches_finite_differences(gated):
    rules = _toy_rules()
    if gated:
        rules = RuleBase(
            rules.antecedents, rules.consequents, rules.consequent_init, output_gate=(0, 1)
        )
    rng = np.random.default_rng(1)
    asn = ActionSelectionNetwork(rules, batch=3, k=4.0)
    asn.params = asn.params + rng.normal(0, 0.05, asn.params.shape)
    mu = _mu(rng, 3)
    grad = asn.forward(mu).grad
    eps = 1e-6
    for idx in np.ndindex(asn.params.shape[1:]):
        o = idx[0]
        base = asn.params.copy()
        asn.params = base.copy()
        asn.params[(slice(None), *idx)] += eps
        up = asn.forward(mu).output[:, o]
        asn.params = base.copy()
        asn.params[(slice(None), *idx)] -= eps
        down = asn.forward(mu).output[:, o]
        asn.params = base
        np.testing.assert_allclose(grad[(slice(None), *idx)], (up - down) / (2 * eps), atol=1e-7)


def test_aen_forward_and_update_rules():
    rngs = [np.random.default_rng(s) for s in (3, 4)]
    aen = ActionEvaluationNetwork(5, 3, rngs, scale=0.5)
    x = np.random.default_rng(5).normal(size=(2, 5))
    v, y = aen.value(x)
    np.testing.assert_allclose(y, sigmoid(np.einsum("bhn,bn->bh", aen.a, x)))
    np.testing.assert_allclose(v, (aen.b * x).sum(1) + (aen.c * y).sum(1))
    a0, b0, c0 = aen.a.copy(), aen.b.copy(), aen.c.copy()
    r_hat = np.array([0.5, -1.0])
    aen.update(r_hat, x, y, beta=0.1, beta_h=0.05)
    np.testing.assert_allclose(aen.b, b0 + 0.1 * r_hat[:, None] * x)  # eq. 2.5
    np.testing.assert_allclose(aen.c, c0 + 0.1 * r_hat[:, None] * y)  # eq. 2.6
    expect_a = a0 + 0.05 * (r_hat[:, None] * y * (1 - y) * np.sign(c0))[:, :, None] * x[:, None, :]
    np.testing.assert_allclose(aen.a, expect_a)  # eq. 2.7
    # a positive r_hat raises the evaluation of that state
    v2, _ = aen.value(x)
    assert v2[0] > v[0] and v2[1] < v[1]


def test_internal_reinforcement_cases():
    r = np.array([0.5, -1.0, 0.2])
    out = internal_reinforcement(
        r,
        np.array([1.0, 1.0, 1.0]),
        np.array([0.3, 0.3, 0.3]),
        0.9,
        start=np.array([False, False, True]),
        failure=np.array([False, True, False]),
    )
    np.testing.assert_allclose(out, [0.5 + 0.9 - 0.3, -1.0 - 0.3, 0.0])


def test_sigma_and_gradient_estimate_masking():
    s = exploration_sigma(0.15, np.array([0.0, 1.0, -50.0]))
    np.testing.assert_allclose(s[:2], [0.15, 0.15 * np.exp(-1)])
    assert np.isfinite(s[2])
    grad = np.ones((2, 2, 3, 3))
    est = gradient_estimate(
        np.array([2.0, 2.0]),
        np.array([[1.0, 1.0], [1.0, 1.0]]),
        np.zeros((2, 2)),
        np.array([0.5, 0.5]),
        grad,
        np.array([[True, False], [False, False]]),
    )
    assert np.all(est[0, 0] == 2.0 * 1.0 / 0.5) and np.all(est[0, 1] == 0) and np.all(est[1] == 0)


def test_garic_learns_a_one_dimensional_plant():
    """Does it learn: x' = x + u; reward for keeping |x| small. The consequents start
    pointing the wrong way and learning must turn them round (many seeds)."""
    labels = np.array([[-1.0, 1.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 1.0]])  # N Z P over x
    # rules "x is N -> u is label 0 (-0.3)", Z -> 0, "x is P -> label 2 (+0.3)": the wrong
    # way round, every push drives x away from 0
    rules = RuleBase(
        antecedents=np.array([[0], [1], [2]]),
        consequents=np.array([[0], [1], [2]]),
        consequent_init=np.array([[-0.3, 0.5, 0.5], [0.0, 0.5, 0.5], [0.3, 0.5, 0.5]]),
    )
    seeds = list(range(16))

    def episode(agent: Garic, learn: bool, steps: int = 400) -> np.ndarray:
        x = np.random.default_rng(99).uniform(-1, 1, len(seeds))
        agent.begin()
        cost = np.zeros(len(seeds))
        r = np.zeros(len(seeds))
        for _ in range(steps):
            mu = triangular(
                np.clip(x, -1, 1)[:, None, None], labels[:, 0], labels[:, 1], labels[:, 2]
            )
            xe = np.stack([x, np.ones_like(x)], axis=1)
            step = agent.step(mu, xe, r, np.zeros(len(seeds), bool), learn=learn)
            x = np.clip(x + 0.2 * step.modified[:, 0], -1.5, 1.5)
            r = -np.abs(x)
            cost += np.abs(x)
        return cost / steps

    cfg = GaricConfig(alpha=0.3, beta=0.05, beta_h=0.01, eta=0.05, hidden=3, softmin_k=10)
    agent = Garic(rules, 2, cfg, seeds)
    before = episode(agent, learn=False)
    for _ in range(10):
        episode(agent, learn=True)
    after = episode(agent, learn=False)
    assert np.median(after) < 0.5 * np.median(before)
    # the learnt consequent for "x is positive" now pushes x down
    assert np.mean(agent.asn.params[:, 0, 2, 0]) < 0 < np.mean(agent.asn.params[:, 0, 0, 0])


def test_asn_sees_parameters_written_in_place():
    """The forward pass reuses its gathered consequents only while the parameters' bits
    are unchanged: a learner that writes ``params[:]`` gets its new labels' outputs."""
    rules = _toy_rules()
    rng = np.random.default_rng(3)
    asn = ActionSelectionNetwork(rules, batch=2, k=4.0)
    mu = _mu(rng, 2)
    before = asn.forward(mu).output
    new = asn.params + rng.normal(0, 0.3, asn.params.shape)
    asn.params[:] = new
    fresh = ActionSelectionNetwork(rules, batch=2, k=4.0)
    fresh.params = new.copy()
    after = asn.forward(mu)
    assert not np.allclose(after.output, before)
    assert np.array_equal(after.output, fresh.forward(mu).output)
    assert np.array_equal(after.grad, fresh.forward(mu).grad)


def test_a_step_without_the_critic_recommends_the_same_and_learns_nothing():
    """critic=False (learning and exploration off): the same outputs bit for bit, r_hat
    and the value NaN, the next step a start state; refused while learning or exploring."""
    labels = np.array([[-1.0, 1.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 1.0]])
    rules = RuleBase(
        antecedents=np.array([[0], [1], [2]]),
        consequents=np.array([[0], [1], [2]]),
        consequent_init=np.array([[-0.3, 0.5, 0.5], [0.0, 0.5, 0.5], [0.3, 0.5, 0.5]]),
    )
    x = np.random.default_rng(3).uniform(-1, 1, 5)
    mu = triangular(x[:, None, None], labels[:, 0], labels[:, 1], labels[:, 2])
    xe = np.stack([x, np.ones_like(x)], axis=1)
    r, fail = np.zeros(5), np.zeros(5, bool)
    on, off = (Garic(rules, 2, GaricConfig(), list(range(5))) for _ in range(2))
    for _ in range(3):
        a = on.step(mu, xe, r, fail, learn=False, explore=False)
        b = off.step(mu, xe, r, fail, learn=False, explore=False, critic=False)
        assert a.modified.view(np.int64).tolist() == b.modified.view(np.int64).tolist()
        assert np.isfinite(a.value).all() and np.isnan(b.value).all() and np.isnan(b.r_hat).all()
    assert off.memory is None
    for learn, explore in ((True, False), (False, True)):
        with pytest.raises(ValueError, match="critic=False"):
            off.step(mu, xe, r, fail, learn=learn, explore=explore, critic=False)
    off.step(mu, None, r, fail, learn=False, explore=False, critic=False)  # not read
    with pytest.raises(ValueError, match="x_eval"):
        off.step(mu, None, r, fail, learn=False, explore=False)
