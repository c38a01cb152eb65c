"""The compiled kernels (the ``fast`` extra, numba) give the NumPy code's bits: the ASN's
forward pass alone, and whole walks that learn and search with both kernels on."""

from __future__ import annotations

import copy
import hashlib
import pickle
from importlib.util import find_spec

import numpy as np
import pytest

import gaitsynth.garic.asn as asn_mod
from gaitsynth.garic.asn import ActionSelectionNetwork
from gaitsynth.learners import synthesizer
from gaitsynth.synth.training import train

pytestmark = pytest.mark.skipif(find_spec("numba") is None, reason="numba (fast extra) absent")


def _jit(monkeypatch: pytest.MonkeyPatch, on: bool) -> None:
    monkeypatch.setattr(asn_mod, "USE_JIT", on)


def _bits(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(str((a.dtype, a.shape)).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("batch", [1, 2, 3, 17, 64, 130])
@pytest.mark.parametrize("gate_floor", [0.0, 0.2])
@pytest.mark.parametrize("sums_from", [1, None])
def test_asn_forward_compiled_equals_numpy(monkeypatch, batch, gate_floor, sums_from):
    """w, outputs and dF/dp bit for bit, with memberships of 0 and -0.0 (most rules), rules whose
    every membership is positive, outputs whose gated weights vanish (the fallback); for
    one robot too (NumPy's pairwise sum of the gated weights there); from a pass that
    kept no gated weights (``grad=False``), whose dF/dp is the pass again; and with
    dF/dp's label sums formed in the pass (``sums_from`` 1: at every batch; default: from
    ``_SUMS_FROM``, 130 robots above it)."""
    if sums_from is not None:
        monkeypatch.setattr(asn_mod, "_SUMS_FROM", sums_from)
    rules = synthesizer(1).garic.asn.rules
    rng = np.random.default_rng(batch)
    labels = 1 + int(np.max(rules.antecedents))
    a = ActionSelectionNetwork(rules, batch, fallback=0.3, gate_floor=gate_floor)
    a.params = rng.normal(0.0, 1.0, a.params.shape)
    mu = rng.random((batch, rules.n_inputs, labels))
    mu[mu < 0.4] = 0.0
    if batch > 1:  # robot 0: every rule at 0, the fallback wherever the gate floor is 0
        mu[0] = 0.0
    mu[(mu == 0.0) & (rng.random(mu.shape) < 0.3)] = -0.0  # NumPy's sums start at 0.0
    if batch > 2:  # robot 1: every membership -0.0, its rules' strengths 0.0
        mu[1] = -0.0
    gate = rng.random(mu.shape)
    gate[gate < 0.5] = 0.0
    got = []
    for on, grad in ((False, True), (True, True), (True, False)):
        _jit(monkeypatch, on)
        f1, f2 = a.forward(mu, grad=grad), a.forward(mu, gate, grad=grad)
        got.append(_bits(f1.w, f1.output, f1.grad, f2.w, f2.output, f2.grad))
    assert got[0] == got[1] == got[2]  # grad=False: the weights worked out again if read


def test_asn_compiled_pass_follows_parameters_written_in_place(monkeypatch):
    """The compiled pass's consequents are gathered again when the parameters' bits
    change, also when a learner writes them in place (``params[:] = ...``)."""
    rules = synthesizer(1).garic.asn.rules
    rng = np.random.default_rng(7)
    labels = 1 + int(np.max(rules.antecedents))
    mu = rng.random((5, rules.n_inputs, labels))
    a = ActionSelectionNetwork(rules, 5)
    new = rng.normal(0.0, 1.0, a.params.shape)
    outs = {}
    for on in (False, True):
        _jit(monkeypatch, on)
        a.params[:] = 0.0
        before = a.forward(mu).output.copy()
        a.params[:] = new  # in place: the same array, other bits
        outs[on] = (before, a.forward(mu).output)
    assert not np.array_equal(outs[True][0], outs[True][1])  # the new labels were read
    assert _bits(*outs[False]) == _bits(*outs[True])


def test_asn_forward_compiled_refuses_wrong_memberships(monkeypatch):
    rules = synthesizer(1).garic.asn.rules
    a = ActionSelectionNetwork(rules, 4)
    _jit(monkeypatch, True)
    with pytest.raises(ValueError, match=f"memberships for {rules.n_inputs} inputs"):
        a.forward(np.zeros((4, rules.n_inputs + 1, 9)))


@pytest.mark.parametrize("batch", [1, 3, 24])
def test_walks_with_the_kernels_equal_the_numpy_walks(monkeypatch, batch):
    """Synthesizers learning as they walk (joint lift), and walking without exploration
    under the priority lift with a margin (the searches' rollouts): the same traces."""
    runs = []
    for on in (False, True):
        _jit(monkeypatch, on)
        learn = train(synthesizer(batch), 2, 200)
        walk = synthesizer(batch, learning=False, lift="priority", lift_margin=0.02)
        walk.explore = False
        search = train(walk, 1, 300)
        traces = [r.trace for rr in (*learn, *search) for r in rr]
        arrays = [v for t in traces for _, v in sorted(vars(t).items())]
        runs.append(_bits(*[v for v in arrays if isinstance(v, np.ndarray)]))
    assert runs[0] == runs[1]


@pytest.mark.parametrize("batch", [1, 2, 40])
def test_aen_update_compiled_equals_numpy(monkeypatch, batch):
    """Eqs. 2.5-2.7 bit for bit, with hidden-to-output weights of either zero (np.sign
    gives +0 for both) and r_hat of 0 and of either sign."""
    from gaitsynth.garic.aen import ActionEvaluationNetwork

    got = []
    for on in (False, True):
        _jit(monkeypatch, on)
        gens = [np.random.default_rng(s) for s in range(batch)]
        net = ActionEvaluationNetwork(9, 4, gens)
        net.c[:, 0], net.c[:, 1] = 0.0, -0.0
        r = np.random.default_rng(7)
        for _ in range(5):
            x, y = r.normal(size=(batch, 9)), r.random((batch, 4))
            r_hat = r.normal(size=batch)
            r_hat[0] = 0.0
            net.update(r_hat, x, y, 0.3, 0.05)
        got.append(_bits(net.a, net.b, net.c))
    assert got[0] == got[1]


@pytest.mark.parametrize("batch", [1, 2, 3, 256])
@pytest.mark.parametrize(("hidden", "inputs"), [(10, 49), (4, 13), (1, 1), (3, 8), (2, 16)])
def test_aen_sums_compiled_equal_einsum(batch, hidden, inputs):
    """Eqs. 2.1-2.2's sums in einsum's order: the eight-element rounds, the tail two at a
    time with a missing partner, one element; magnitudes over twelve decades, so that
    another order of adding shows (it does: a plain left-to-right sum differs)."""
    from gaitsynth.garic import aen, aen_jit

    rng = np.random.default_rng(batch * 100 + inputs)

    def draw(*shape: int) -> np.ndarray:
        return rng.standard_normal(shape) * np.exp(rng.uniform(-14.0, 14.0, shape))

    a, x = draw(batch, hidden, inputs), draw(batch, inputs)
    b, c, y = draw(batch, inputs), draw(batch, hidden), draw(batch, hidden)
    assert aen._sums_agree(hidden, inputs)
    assert _bits(aen_jit.hidden_sums(a, x)) == _bits(np.einsum("bhn,bn->bh", a, x))
    want = np.einsum("bn,bn->b", b, x) + np.einsum("bh,bh->b", c, y)
    assert _bits(aen_jit.value_sums(b, x, c, y)) == _bits(want)
    if inputs >= 16:  # the check can fail: a left-to-right sum is not einsum's
        plain = np.array([[sum((a[k, j] * x[k]).tolist()) for j in range(hidden)]
                          for k in range(batch)])  # fmt: skip
        assert not np.array_equal(plain, np.einsum("bhn,bn->bh", a, x))


@pytest.mark.parametrize("batch", [2, 5, 64])
def test_asn_compiled_step_equals_update_along_the_gradient(monkeypatch, batch):
    """``step_along`` compiled gives the bits of ``update(eta * (coef dF/dp))``:
    coefficients of 0, either sign, inf and NaN, outputs whose weights vanish (dF/dp 0),
    spreads driven onto and below their floor."""
    rules = synthesizer(1).garic.asn.rules
    rng = np.random.default_rng(batch)
    labels = 1 + int(np.max(rules.antecedents))
    mu = rng.random((batch, rules.n_inputs, labels))
    mu[mu < 0.4] = 0.0
    mu[0] = 0.0
    coef = rng.normal(0.0, 50.0, (batch, rules.n_outputs))
    coef[-1, :] = -0.0
    coef[0, 0], coef[1, 0], coef[1, 1] = 0.0, np.inf, np.nan
    start = rng.normal(0.0, 1.0, (batch, rules.n_outputs, rules.n_consequent_labels, 3))
    start[..., 1:] = np.abs(start[..., 1:]) * 0.01
    got = []
    for on in (False, True):
        _jit(monkeypatch, on)
        a = ActionSelectionNetwork(rules, batch)
        a.params = start.copy()
        sel = a.forward(mu)
        a.step_along(sel, coef, 0.7, min_spread=0.004)
        got.append(a.params.copy())
        if on:  # and the kernel is what the NumPy formula gives for the same pass
            b = ActionSelectionNetwork(rules, batch)
            b.params = start.copy()
            b.update(0.7 * (coef[:, :, None, None] * sel.grad), min_spread=0.004)
            assert _bits(b.params) == _bits(got[-1])
    assert np.isnan(got[1]).any() and (got[1][..., 1:] == 0.004).any()
    assert _bits(got[0]) == _bits(got[1])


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


def test_compiled_normals_are_numpys_and_follow_the_generators(monkeypatch):
    """numba's draws from each robot's generator equal NumPy's (a million, so the
    ziggurat's tail and wedges are reached) and leave the same states; a state set from
    outside (a checkpoint's load) and a swapped generator are followed."""
    from gaitsynth.garic.sam import Generators

    _jit(monkeypatch, True)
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
    _jit(monkeypatch, False)
    assert _bits(gens.normals(6)) == _bits(np.stack([g.standard_normal(18)[12:] for g in ref]))


def test_pairwise_sum_is_numpys():
    """``asn_jit._pairwise`` adds as NumPy's ``sum`` of a contiguous float64 run: every
    length from 0 to 300 (one by one, the eight running sums, the halves above 128)."""
    from gaitsynth.garic import asn_jit

    rng = np.random.default_rng(3)
    for n in range(301):
        a = rng.standard_normal(n) * np.exp(rng.uniform(-12.0, 12.0, n))
        assert _bits(np.array(asn_jit._pairwise(a))) == _bits(np.array(a.sum())), n
    differ = 0  # the check can fail: in-order addition differs on such runs
    for _ in range(50):
        a = rng.standard_normal(100) * np.exp(rng.uniform(-12.0, 12.0, 100))
        plain = 0.0
        for v in a.tolist():
            plain += v
        differ += plain != a.sum()
    assert differ > 10


def test_aen_keeps_einsum_where_the_kernels_disagree(monkeypatch):
    """Where the compiled sums do not match einsum on this machine (another NumPy build),
    the AEN uses einsum: the check's answer decides, per shape."""
    from gaitsynth.garic import aen
    from gaitsynth.garic.aen import ActionEvaluationNetwork

    _jit(monkeypatch, True)
    net = ActionEvaluationNetwork(7, 3, [np.random.default_rng(s) for s in range(4)])
    x = np.random.default_rng(1).normal(size=(4, 7))
    monkeypatch.setattr(aen, "_sums_agree", lambda h, n: False)
    calls = []
    real = np.einsum
    monkeypatch.setattr(aen.np, "einsum", lambda *a, **k: calls.append(a[0]) or real(*a, **k))
    v_einsum, _ = net.value(x)
    assert calls == ["bhn,bn->bh", "bn,bn->b", "bh,bh->b"]
    monkeypatch.setattr(aen, "_sums_agree", lambda h, n: (h, n) == (3, 7))
    calls.clear()
    v_kernel, _ = net.value(x)
    assert calls == []
    assert _bits(v_einsum) == _bits(v_kernel)


@pytest.mark.parametrize("runs", ["hold", "bootstrap"])
@pytest.mark.parametrize("with_start", [False, True])
def test_garic_judgement_compiled_equals_numpy(monkeypatch, runs, with_start):
    """r_hat, the runs of failures and v_ref (``agent._judge``) bit for bit: failures in
    and past the patience, runs just begun (v_ref from the last evaluation), start states."""
    from types import SimpleNamespace

    from gaitsynth.garic import agent

    rng = np.random.default_rng(7)
    b = 60
    cfg = agent.GaricConfig(failure_runs=runs, failure_patience=4)
    fail = rng.random(b) < 0.5
    reward = np.where(fail, -1.0, rng.normal(0.0, 1.0, b))
    mem = SimpleNamespace(v=rng.normal(0, 1, b), v_ref=rng.normal(0, 1, b),
                          run_len=rng.integers(0, 9, b))  # fmt: skip
    v = rng.normal(0.0, 1.0, b)
    start = rng.random(b) < 0.2 if with_start else None
    got = []
    for on in (False, True):
        _jit(monkeypatch, on)
        got.append(_bits(*agent._judge(cfg, reward, v, mem, fail, start)))
    assert got[0] == got[1]


def test_sam_factors_compiled_equal_numpy(monkeypatch):
    """sigma = alpha exp(-r_hat), clipped, and eq. 3.43's
    factor r_hat (F' - F) / sigma bit for bit, with NaN and -0.0 r_hat, sigma 0, masked
    outputs; a negative alpha refused on both paths."""
    from gaitsynth.garic import sam

    rng = np.random.default_rng(3)
    b, n = 40, 6
    r_hat = rng.normal(0.0, 8.0, b)
    r_hat[:3] = np.nan, -0.0, 25.0
    alpha = rng.random(b)
    sigma = np.where(rng.random(b) < 0.2, 0.0, rng.random(b))
    mod, rec = rng.normal(size=(b, n)), rng.normal(size=(b, n))
    counts = rng.random((b, n)) < 0.6
    got = []
    for on in (False, True):
        _jit(monkeypatch, on)
        sig = sam.exploration_sigma(alpha, r_hat)
        got.append(_bits(sig, sam.gradient_coefficient(r_hat, mod, rec, sigma, counts)))
        with pytest.raises(ValueError, match="alpha"):
            sam.exploration_sigma(-alpha, r_hat)
    assert got[0] == got[1]


@pytest.mark.parametrize(
    "garic",
    [
        {},  # the thesis preset
        {"failure_runs": "hold", "failure_patience": 0},
        {"exploration": "constant", "failure_growth": 0.0},
        {"gate_floor": 0.2, "alpha": 0.4},
    ],
)
@pytest.mark.parametrize("batch", [1, 3])
def test_one_call_learning_step_equals_the_kernels_and_numpy(monkeypatch, batch, garic):
    """``learning_step`` (the whole learning step in one kernel, small batches) gives
    the bits of the kernel-by-kernel step and of the NumPy code, and is what runs where
    the compiled session loop (``synth.session``, last here) is switched off."""
    import gaitsynth.garic.learning_step as ls
    from gaitsynth.synth.synthesizer import GaitSynthesizer

    calls = []
    real = ls.step
    monkeypatch.setattr(ls, "step", lambda *a: calls.append(1) or real(*a))
    runs = []
    loop = GaitSynthesizer.compiled_steps
    for on, below, session in ((False, 16, None), (True, 0, None), (True, 16, None),
                               (True, 16, loop)):  # fmt: skip
        _jit(monkeypatch, on)
        monkeypatch.setattr(ls, "FUSED_BELOW", below)
        monkeypatch.setattr(GaitSynthesizer, "compiled_steps", session)
        calls.clear()
        s = synthesizer(batch, reward="margin", garic=garic)
        res = train(s, 2, 150)
        traces = [r.trace for rr in res for r in rr]
        arrays = [v for t in traces for _, v in sorted({**vars(t), **t.extras}.items())]
        state = s.garic.state_dict()  # and the signals r_hat, the value, sigma
        runs.append(_bits(*[v for v in arrays if isinstance(v, np.ndarray)], *state.values()))
        if session is None:
            assert bool(calls) == (on and below > 0)
            steps = len(calls)
        else:
            assert not calls  # the loop took every step it could
    assert runs[0] == runs[1] == runs[2] == runs[3]
    assert steps == 2 * 149  # every step of a session but its first


@pytest.mark.parametrize("batch", [1, 2, 5])
@pytest.mark.parametrize("gate_floor", [0.0, 0.2])
def test_one_call_pass_equals_the_asn_kernels(batch, gate_floor):
    """``step_jit``'s ASN pass and dF/dp (direct indexing, robot-first arrays) give the
    bits of ``asn_jit.forward_gated`` and ``grad_gated``: memberships of 0 and -0.0,
    rules whose every membership is positive, a robot whose gated weights vanish."""
    from gaitsynth.garic import asn_jit, step_jit

    rules = synthesizer(1).garic.asn.rules
    rng = np.random.default_rng(10 + batch)
    a = ActionSelectionNetwork(rules, batch, fallback=0.3, gate_floor=gate_floor)
    a.params = rng.normal(0.0, 1.0, a.params.shape)
    labels = 1 + int(np.max(rules.antecedents))
    mu = rng.random((batch, rules.n_inputs, labels))
    mu[mu < 0.4] = 0.0
    mu[(mu == 0.0) & (rng.random(mu.shape) < 0.3)] = -0.0
    gate = rng.random(mu.shape)
    gate[gate < 0.5] = 0.0
    gate[(gate == 0.0) & (rng.random(mu.shape) < 0.5)] = -0.0  # gated weights of -0.0
    if batch > 1:
        gate[0] = 0.0  # robot 0: no gated weight (with a floor of 0), the fallback
    statics = (a._ant_c, a._gate, a.k, a.gate_floor)
    t = np.ascontiguousarray
    old = asn_jit.forward_gated(t(mu.transpose(1, 2, 0)), t(gate.transpose(1, 2, 0)), *statics,
                                a._params_t(), a._cons_c, a.fallback, True)  # fmt: skip
    new = step_jit.forward_direct(mu, gate, *statics, a.params, a._cons_c, a.fallback)
    assert _bits(*old) == _bits(*new)
    grads = [f(*x[2:], a._label_rules) for f, x in ((asn_jit.grad_gated, old),
                                                      (step_jit.grad_direct, new))]  # fmt: skip
    assert _bits(grads[0]) == _bits(grads[1])
    ok = old[5]  # (n_out, B): where the gated weights' sum is positive
    assert ok[:, -1].any()
    if batch > 1 and gate_floor == 0.0:
        assert not ok[:, 0].any()  # robot 0's outputs: the fallback


def test_one_call_learning_step_with_settings_per_robot(monkeypatch):
    """Five robots of one batch with their own rewards, exploration scales (0 among them),
    thresholds, gait strokes and travel reserves learn the same bits with the one-call
    step as on NumPy."""
    runs = []
    for on in (False, True):
        _jit(monkeypatch, on)
        s = synthesizer(5)
        s.reward_name = np.array(["speed", "margin", "speed-margin", "stability", "speed"],
                                 dtype=s.reward_name.dtype)  # fmt: skip
        s.alpha = np.array([0.05, 0.15, 0.4, 0.0, 1.0])
        s.swing_threshold = np.array([0.1, 0.2, 0.0, 0.1, 0.3])
        s.stroke = np.array([0.4, 0.3, 0.2, 0.4, 0.35])
        s.travel_reserve = np.array([0.0, 0.02, 0.0, 0.05, 0.0])
        res = train(s, 2, 150)
        traces = [r.trace for rr in res for r in rr]
        arrays = [v for t in traces for _, v in sorted({**vars(t), **t.extras}.items())]
        arrays = [v for v in arrays if isinstance(v, np.ndarray)]
        runs.append(_bits(*arrays, *s.garic.state_dict().values()))
    assert runs[0] == runs[1]
