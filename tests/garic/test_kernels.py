"""GARIC's compiled kernels against NumPy references (``tests/oracles``): the ASN's pass
and dF/dp on rule bases with and without don't-cares and gates, the AEN's sums and
updates, the SAM's factors and draws, and whole learning steps under every setting."""

from __future__ import annotations

import copy
import hashlib
import pickle

import numpy as np
import pytest

from gaitsynth.garic import Garic, GaricConfig, RuleBase, cartpole, preset
from gaitsynth.garic.asn import ActionSelectionNetwork, pairwise
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.rules import build_rule_base
from oracles import asn as asn_oracle
from oracles import garic as garic_oracle

GAIT = build_rule_base(RobotConfig()).rules
TOY = RuleBase(  # a don't-care, two outputs
    antecedents=np.array([[0, 0], [1, 2], [2, -1], [0, 1]]),
    consequents=np.array([[0, 2], [1, 1], [2, 0], [1, 2]]),
    consequent_init=np.array([[-1.0, 0.5, 0.7], [0.0, 0.4, 0.4], [1.0, 0.9, 0.3]]),
)


def _gate(rules: RuleBase, gate: tuple[int, ...] | None) -> RuleBase:
    return RuleBase(rules.antecedents, rules.consequents, rules.consequent_init,
                    output_gate=gate)  # fmt: skip


RULE_BASES = {
    "gait": GAIT,  # every output gated, no don't-care
    "gait ungated": _gate(GAIT, None),
    "gait one output": RuleBase(GAIT.antecedents, GAIT.consequents[:, :1], GAIT.consequent_init,
                                output_gate=(0,)),  # fmt: skip
    "cart-pole": cartpole.rule_base(0.5),  # don't-cares, one output, no gate
    "toy": TOY,
    "toy gated": _gate(TOY, (0, 1)),
    "toy partly gated": _gate(TOY, (1, -1)),
}


def _bits(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(str((a.dtype, a.shape)).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _close(got: np.ndarray, want: np.ndarray) -> None:
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def _memberships(rng: np.random.Generator, rules: RuleBase, batch: int) -> tuple:
    """Memberships of 0 and -0.0 (most rules), rules whose every membership is positive,
    a robot whose memberships are all 0 (the fallback where the gate floor is 0) and one
    whose are all -0.0; gates alike."""
    labels = 1 + int(np.max(rules.antecedents))
    mu = rng.random((batch, rules.n_inputs, labels))
    mu[mu < 0.4] = 0.0
    mu[(mu == 0.0) & (rng.random(mu.shape) < 0.3)] = -0.0
    gate = rng.random(mu.shape)
    gate[gate < 0.3] = 0.0
    gate[(gate == 0.0) & (rng.random(mu.shape) < 0.5)] = -0.0
    if batch > 1:
        mu[0] = gate[0] = 0.0
    if batch > 2:
        mu[1] = -0.0
    return mu, gate


@pytest.mark.parametrize("name", list(RULE_BASES))
@pytest.mark.parametrize("batch", [1, 2, 3, 17, 130])
@pytest.mark.parametrize("gate_floor", [0.0, 0.2])
def test_asn_pass_is_the_numpy_formulas(name, batch, gate_floor):
    """w, F and dF/dp of the compiled pass are the reference's (the bits too, on this
    machine), with the gates read from the memberships and from their own, and from a
    pass that left dF/dp out (``grad=False``), which works it out again when read."""
    rules = RULE_BASES[name]
    rng = np.random.default_rng(batch)
    a = ActionSelectionNetwork(rules, batch, k=7.0, fallback=0.3, gate_floor=gate_floor)
    a.params = a.params + rng.normal(0.0, 0.3, a.params.shape)
    mu, gate = _memberships(rng, rules, batch)
    for g in (None, gate):
        want = asn_oracle.forward(rules, a.params, mu, g, 7.0, 0.3, gate_floor)
        for grad in (True, False):
            sel = a.forward(mu, g, grad=grad)
            got = (sel.w, sel.output, sel.grad)
            for x, y in zip(got, want, strict=True):
                _close(x, y)
            assert _bits(*got) == _bits(*want)
    if batch > 1 and gate_floor == 0.0 and rules.output_gate is not None:
        sel = a.forward(mu, gate)
        assert np.all(sel.output[0] == 0.3) and np.all(sel.grad[0] == 0.0)  # the fallback


def test_asn_pass_refuses_wrong_memberships():
    a = ActionSelectionNetwork(GAIT, 4)
    with pytest.raises(ValueError, match=f"memberships for {GAIT.n_inputs} inputs"):
        a.forward(np.zeros((4, GAIT.n_inputs + 1, 9)))
    with pytest.raises(ValueError, match="memberships of 3 robots for a batch of 4"):
        a.forward(np.zeros((3, GAIT.n_inputs, 9)))


def test_pairwise_sum_is_numpys():
    """``asn.pairwise`` adds as NumPy's ``sum`` of a contiguous float64 run: every
    length from 0 to 300 (one by one, the eight running sums, the halves above 128)."""
    rng = np.random.default_rng(3)
    for n in range(301):
        a = rng.standard_normal(n) * np.exp(rng.uniform(-12.0, 12.0, n))
        assert _bits(np.array(pairwise(a))) == _bits(np.array(a.sum())), n
    differ = 0  # the check can fail: in-order addition differs on such runs
    for _ in range(50):
        a = rng.standard_normal(100) * np.exp(rng.uniform(-12.0, 12.0, 100))
        plain = 0.0
        for v in a.tolist():
            plain += v
        differ += plain != a.sum()
    assert differ > 10


@pytest.mark.parametrize("batch", [1, 2, 3, 256])
@pytest.mark.parametrize(("hidden", "inputs"), [(10, 49), (4, 13), (1, 1), (3, 8), (2, 16)])
def test_aen_sums_are_einsums(batch, hidden, inputs):
    """Eqs. 2.1-2.2's sums in einsum's order: the eight-element rounds, the tail two at a
    time with a missing partner, one element; magnitudes over twelve decades, so that
    another order of adding shows (it does: a plain left-to-right sum differs)."""
    from gaitsynth.garic.aen import hidden_sums, value_sums

    rng = np.random.default_rng(batch * 100 + inputs)

    def draw(*shape: int) -> np.ndarray:
        return rng.standard_normal(shape) * np.exp(rng.uniform(-14.0, 14.0, shape))

    a, x = draw(batch, hidden, inputs), draw(batch, inputs)
    b, c, y = draw(batch, inputs), draw(batch, hidden), draw(batch, hidden)
    assert _bits(hidden_sums(a, x)) == _bits(np.einsum("bhn,bn->bh", a, x))
    want = np.einsum("bn,bn->b", b, x) + np.einsum("bh,bh->b", c, y)
    assert _bits(value_sums(b, x, c, y)) == _bits(want)
    if inputs >= 16:  # the check can fail: a left-to-right sum is not einsum's
        plain = np.array([[sum((a[k, j] * x[k]).tolist()) for j in range(hidden)]
                          for k in range(batch)])  # fmt: skip
        assert not np.array_equal(plain, np.einsum("bhn,bn->bh", a, x))


@pytest.mark.parametrize("batch", [1, 2, 40])
def test_aen_update_is_eqs_2_5_to_2_7(batch):
    """Hidden-to-output weights of either zero (np.sign gives +0 for both), r_hat of 0
    and of either sign."""
    from gaitsynth.garic.aen import ActionEvaluationNetwork

    net = ActionEvaluationNetwork(9, 4, [np.random.default_rng(s) for s in range(batch)])
    net.c[:, 0], net.c[:, 1] = 0.0, -0.0
    a, b, c = net.a.copy(), net.b.copy(), net.c.copy()
    r = np.random.default_rng(7)
    for _ in range(5):
        x, y = r.normal(size=(batch, 9)), r.random((batch, 4))
        r_hat = r.normal(size=batch)
        r_hat[0] = 0.0
        net.update(r_hat, x, y, 0.3, 0.05)
        a, b, c = garic_oracle.update(a, b, c, r_hat, x, y, 0.3, 0.05)
        for got, want in ((net.a, a), (net.b, b), (net.c, c)):
            _close(got, want)
            assert _bits(got) == _bits(want)


def test_sam_factors_are_the_formulas():
    """sigma = alpha exp(-r_hat), clipped, and eq. 3.43's factor r_hat (F' - F) / sigma,
    with NaN and -0.0 r_hat, sigma 0, masked outputs; a negative alpha refused."""
    from gaitsynth.garic import sam

    rng = np.random.default_rng(3)
    b, n = 40, 6
    r_hat = rng.normal(0.0, 8.0, b)
    r_hat[:3] = np.nan, -0.0, 25.0
    alpha = rng.random(b)
    sigma = np.where(rng.random(b) < 0.2, 0.0, rng.random(b))
    mod, rec = rng.normal(size=(b, n)), rng.normal(size=(b, n))
    counts = rng.random((b, n)) < 0.6
    for al in (alpha, 0.15):
        got = sam.exploration_sigma(al, r_hat)
        assert _bits(got) == _bits(garic_oracle.sigma_of(al, r_hat))
    got = sam.gradient_coefficient(r_hat, mod, rec, sigma, counts)
    assert _bits(got) == _bits(garic_oracle.coefficient(r_hat, mod, rec, sigma, counts))
    with pytest.raises(ValueError, match="alpha"):
        sam.exploration_sigma(-alpha, r_hat)


def test_perturb_draws_each_robots_normals_in_turn():
    """The SAM's noise written row by row equals each generator's ``standard_normal(n)``
    (and leaves the generators where those calls leave them)."""
    from gaitsynth.garic.sam import perturb

    f = np.arange(12.0).reshape(3, 4)
    sigma = np.array([0.5, 0.0, 2.0])
    mine = [np.random.default_rng(s) for s in range(3)]
    ref = [np.random.default_rng(s) for s in range(3)]
    got = perturb(f, sigma, mine)
    want = f + sigma[:, None] * np.stack([g.standard_normal(4) for g in ref])
    assert _bits(got) == _bits(want)
    assert [g.bit_generator.state for g in mine] == [g.bit_generator.state for g in ref]
    with pytest.raises(ValueError):
        perturb(f, sigma, mine[:2])


def test_compiled_normals_are_numpys_and_follow_the_generators():
    """numba's draws from each robot's generator equal NumPy's (a million, so the
    ziggurat's tail and wedges are reached) and leave the same states; a state set from
    outside (a checkpoint's load) and a swapped generator are followed."""
    from gaitsynth.garic.sam import Generators

    mine = [np.random.default_rng(s) for s in (3, 4, 5)]
    ref = [np.random.default_rng(s) for s in (3, 4, 5)]
    gens = Generators(mine)
    got = gens.normals(333_334)
    want = np.stack([g.standard_normal(333_334) for g in ref])
    assert np.abs(want).max() > 4.5  # the tail beyond the ziggurat's last layer
    assert _bits(got) == _bits(want)
    assert [g.bit_generator.state for g in mine] == [g.bit_generator.state for g in ref]
    mine[1].bit_generator.state = np.random.default_rng(99).bit_generator.state
    ref[1].bit_generator.state = np.random.default_rng(99).bit_generator.state
    mine[2] = np.random.default_rng(7)  # in place: the same list, another generator
    ref[2] = np.random.default_rng(7)
    assert _bits(gens.normals(6)) == _bits(np.stack([g.standard_normal(6) for g in ref]))
    twin = copy.deepcopy(gens)  # a copy draws on from the copied states, as NumPy's
    assert _bits(twin.normals(6)) == _bits(gens.normals(6))
    twin = pickle.loads(pickle.dumps(gens))
    assert _bits(twin.normals(6)) == _bits(gens.normals(6))


LEARNERS = {
    "thesis": {},
    "hold": {"failure_runs": "hold", "failure_patience": 0},
    "constant": {"exploration": "constant", "failure_growth": 0.0},
    "floor": {"gate_floor": 0.2, "alpha": 0.4},
    "traces": dict(preset("traces")),
    "actor trace": {"actor_trace": 0.7},
    "critic trace": {"critic_trace": 0.6},
    "normalised": {"critic_step": "normalised", "hidden": 0},
    "shared": {"shared": True, "critic_trace": 0.5},
}


def _plant(rng: np.random.Generator, rules: RuleBase, batch: int, n_eval: int, t: int):
    mu, gate = _memberships(rng, rules, batch)
    x = rng.normal(0.0, 1.0, (batch, n_eval))
    fail = rng.random(batch) < (0.6 if t % 7 < 3 else 0.1)  # runs of failures
    reward = np.where(fail, -1.0, rng.normal(0.0, 0.5, batch))
    return mu, gate, x, reward, fail


@pytest.mark.parametrize("name", list(LEARNERS))
@pytest.mark.parametrize("rules", ["gait", "cart-pole"])
@pytest.mark.parametrize("batch", [1, 5])
def test_learning_steps_are_the_numpy_step(name, rules, batch):
    """``Garic.step`` under every setting (the presets' traces, a normalised critic, held
    runs of failures, a shared learner, a gate floor) against the NumPy reference: the
    outputs, r_hat, the value and sigma of each step and the networks after, with start
    states, steps that do not learn or explore, counts that mask outputs and a new
    ``begin``."""
    cfg = GaricConfig(**{**LEARNERS[name], "beta": 0.05, "beta_h": 0.02, "eta": 0.05})
    rb = RULE_BASES[rules]
    n_eval = 9
    g = Garic(rb, n_eval, cfg, list(range(batch)))
    g.alpha = np.linspace(0.1, 0.5, batch)
    ref = garic_oracle.Learner(g)
    rng = np.random.default_rng(batch)
    masks = rng.random((60, batch, rb.n_outputs)) < 0.7
    for t in range(60):
        if t == 40:
            g.begin()
            ref.begin()
        mu, gate, x, reward, fail = _plant(rng, rb, batch, n_eval, t)
        kw = {"learn": t % 11 != 5, "explore": t % 13 != 6}
        if t % 9 == 4:
            kw["start"] = rng.random(batch) < 0.5
        counts = lambda f, m, t=t: masks[t]  # noqa: E731
        gate = gate if rb.output_gate is not None else None
        got = g.step(mu, x, reward, fail, counts=counts, mu_gate=gate, **kw)
        want = ref.step(mu, x, reward, fail, counts=counts, mu_gate=gate, **kw)
        for key, w in want.items():
            _close(getattr(got, key), w)
    for got, want in ((g.asn.params, ref.params), (g.aen.a, ref.a), (g.aen.b, ref.b),
                      (g.aen.c, ref.c)):  # fmt: skip
        _close(got, want)
        assert _bits(got) == _bits(want)
    assert [r.bit_generator.state for r in g.rngs] == [r.bit_generator.state for r in ref.rngs]


@pytest.mark.parametrize("shape", [(1, 1), (3, 1), (20, 1), (200, 1), (20, 5), (7, 2, 3)])
def test_shared_learners_mean_is_numpys(shape):
    """A shared learner's parameters become the batch mean as NumPy's ``mean(axis=0)``
    adds it (robot after robot; pairwise where each robot holds one number)."""
    from gaitsynth.garic.learning_step import pooled

    rng = np.random.default_rng(shape[0])
    w = rng.standard_normal(shape) * np.exp(rng.uniform(-12.0, 12.0, shape))
    want = np.broadcast_to(w.mean(axis=0, keepdims=True), shape)
    assert _bits(pooled(w)) == _bits(want)
