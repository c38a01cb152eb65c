"""Action selection network (GARIC's ASN; the thesis's GSM), batch-first.

A five-layer fuzzy network: (1) inputs, (2) antecedent memberships, (3) rules by
softmin, (4) consequent labels with per-rule defuzzification, (5) a weighted
average per output (eqs. 2.8-2.11, 3.40).  It knows nothing of legs: the rule base
is data, and layer 2 comes from an *encoder* that maps a plant's observation to
memberships mu (B, n_inputs, n_antecedent_labels).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from importlib import import_module
from importlib.util import find_spec
from types import ModuleType

import numpy as np

from gaitsynth.garic.fuzzy import softmin_masked, softmin_unchecked

#: below this batch ``np.einsum`` sums the gradient's labels faster than the gather
_GATHER_FROM = 16
#: from this batch the rule strengths take each label's exponential once (faster there)
_BY_LABEL_FROM = 16
#: the compiled forward pass (``asn_jit``, the ``fast`` extra: numba) where numba is
#: installed, unless GAITSYNTH_JIT=0; the same bits either way (tests/garic/test_jit.py)
USE_JIT = find_spec("numba") is not None and os.environ.get("GAITSYNTH_JIT", "1") != "0"
#: the compiled pass from this batch (all: for one robot NumPy lays the gated weights out
#: rules innermost and sums them pairwise, which the loop copies, ``asn_jit._pairwise``)
_JIT_FROM = 1
#: from this batch the compiled pass forms dF/dp's label sums as it goes (faster there
#: than keeping the gated weights and summing them after; slower below: benchmarks)
_SUMS_FROM = 128


def kernels(name: str) -> ModuleType:
    """The learner's compiled module ``name`` (``asn_jit``, ``aen_jit``, ``sam_jit``) on
    first use, then from ``sys.modules`` (``robot.stability.kernels``'s twin: the core
    imports nothing of the robot); an import inside a function costs 1.6 us a call."""
    return sys.modules.get(name) or import_module(name)


@dataclass(frozen=True)
class RuleBase:
    """Fuzzy rules as index tables.

    ``antecedents`` (R, n_inputs): the antecedent label each rule asks of each input
    (-1: the rule does not care about that input).  ``consequents`` (R, n_outputs):
    the consequent label each rule recommends for each output.  ``consequent_init``
    (n_consequent_labels, 3): initial (c, sL, sR) of each consequent label, shared by
    every output.  Names are for printing only.

    ``output_gate`` (n_outputs,), optional: output o listens to rule r only as much as
    input ``output_gate[o]`` matches rule r's antecedent for it (weight w_r mu_{r,o}
    instead of w_r in eq. 2.11; -1: no gate).  For gaits, leg o's task share comes from
    the rules that describe leg o's own phase and position.
    """

    antecedents: np.ndarray
    consequents: np.ndarray
    consequent_init: np.ndarray
    antecedent_names: tuple[str, ...] = ()
    consequent_names: tuple[str, ...] = ()
    rule_sources: tuple[str, ...] = ()
    output_gate: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        a, c = np.asarray(self.antecedents), np.asarray(self.consequents)
        if a.ndim != 2 or c.ndim != 2 or a.shape[0] != c.shape[0]:
            raise ValueError("antecedents and consequents must be (R, n) tables of equal R")
        if a.shape[0] == 0:
            raise ValueError("a rule base needs at least one rule")
        if np.any((a < 0).all(axis=1)):
            raise ValueError("every rule needs at least one antecedent (not all -1)")
        init = np.asarray(self.consequent_init, dtype=float)
        if init.ndim != 2 or init.shape[1] != 3:
            raise ValueError("consequent_init must be (n_labels, 3) = (c, sL, sR)")
        if c.min() < 0 or c.max() >= init.shape[0]:
            raise ValueError("consequent label index out of range")
        if np.any(init[:, 1:] <= 0):
            raise ValueError("consequent spreads must be > 0")
        if self.output_gate is not None and (
            len(self.output_gate) != c.shape[1] or max(self.output_gate) >= a.shape[1]
        ):
            raise ValueError("output_gate needs one input index (or -1) per output")

    @property
    def n_rules(self) -> int:
        return int(np.shape(self.antecedents)[0])

    @property
    def n_inputs(self) -> int:
        return int(np.shape(self.antecedents)[1])

    @property
    def n_outputs(self) -> int:
        return int(np.shape(self.consequents)[1])

    @property
    def n_consequent_labels(self) -> int:
        return int(np.shape(self.consequent_init)[0])


class SelectionOutput:
    """One forward pass: firing strengths w (B, R), outputs F (B, n_out), and the
    gradient dF/dp (B, n_out, L, 3) of each output with respect to its own consequent
    labels' (c, sL, sR), computed when first read (a run that learns nothing never
    reads it)."""

    def __init__(self, w: np.ndarray, output: np.ndarray, grad: Callable[[], np.ndarray]) -> None:
        self.w, self.output = w, output
        self._grad = grad

    @cached_property
    def grad(self) -> np.ndarray:
        return self._grad()


class ActionSelectionNetwork:
    """GARIC's ASN over a batch: learnable consequent parameters (B, n_out, L, 3)."""

    def __init__(
        self,
        rules: RuleBase,
        batch: int,
        k: float = 10.0,
        fallback: float = 0.0,
        gate_floor: float = 0.0,
    ) -> None:
        if not k > 0:
            raise ValueError(f"softmin hardness k must be > 0, got {k}")
        self.rules = rules
        self.k = float(k)
        self.fallback = float(fallback)
        self.gate_floor = float(gate_floor)
        init = np.asarray(rules.consequent_init, dtype=float)
        self.params = np.broadcast_to(init, (batch, rules.n_outputs, *init.shape)).copy()
        ant = np.asarray(rules.antecedents)
        self._ant = np.where(ant < 0, 0, ant)
        self._care = ant >= 0
        self._care_all = bool(self._care.all())  # no don't-cares: softmin needs no mask
        self._inputs = np.arange(rules.n_inputs)[None, :]
        cons = np.asarray(rules.consequents)
        self._onehot = np.zeros((rules.n_rules, rules.n_outputs, rules.n_consequent_labels))
        r_idx, o_idx = np.indices(cons.shape)
        self._onehot[r_idx, o_idx, cons] = 1.0
        self._cons = cons
        gate = rules.output_gate
        self._gate = None if gate is None else np.asarray(gate, dtype=np.int64)
        self._gate_all = gate is not None and min(gate) >= 0
        self._label_rules = _label_rule_table(cons, rules.n_consequent_labels)
        self._padded = self._label_rules[..., -1] == rules.n_rules  # (n_out, L): padded
        self._o_idx = np.arange(rules.n_outputs)
        self._cached: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._cached_t: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def batch(self) -> int:
        return self.params.shape[0]

    def _per_rule(self, mu: np.ndarray) -> np.ndarray:
        mu = np.asarray(mu, dtype=float)
        b, n_in, _ = mu.shape
        if n_in != self.rules.n_inputs:
            raise ValueError(f"memberships for {self.rules.n_inputs} inputs expected, got {n_in}")
        per_rule = mu[:, self._inputs, self._ant]  # (B, R, n_in)
        if self._care_all:
            return per_rule
        return np.where(self._care[None], per_rule, 1.0)  # don't-care: 1 (ignored by softmin)

    def _softmin(self, per_rule: np.ndarray, mu: np.ndarray | None = None) -> np.ndarray:
        """Rule strengths from ``per_rule`` (B, R, n_in); given the memberships ``mu``
        that ``per_rule`` was gathered from, by ``_softmin_by_label`` from B = 16."""
        if not self._care_all:
            return softmin_masked(per_rule, self.k, self._care[None])  # RuleBase checked it
        if mu is None or per_rule.shape[0] < _BY_LABEL_FROM:  # the masked form's arithmetic
            return softmin_unchecked(per_rule, self.k)  # with every entry taking part
        return self._softmin_by_label(per_rule, mu)

    def _softmin_by_label(self, per_rule: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """``softmin_unchecked(per_rule, k)`` bit for bit, with each label's exponential
        taken once: a rule whose smallest membership is 0 (most rules, the labels being
        triangles of compact support) has e_i = exp(-k (mu_i - 0)) = exp(-k mu_i), the
        exponential of its label's membership; only the other rules' are taken per rule.
        ``e`` is gathered as ``per_rule`` is, so it is laid out alike and the sums below
        add in the same order."""
        k = self.k
        lo = per_rule.min(axis=-1, keepdims=True)
        e = np.exp(-k * mu)[:, self._inputs, self._ant]
        b, r = np.nonzero(lo[..., 0] != 0.0)
        if b.size:
            e[b, r] = np.exp(-k * (per_rule[b, r] - lo[b, r]))
        return (per_rule * e).sum(axis=-1) / e.sum(axis=-1)

    def firing(self, mu: np.ndarray) -> np.ndarray:
        """Rule strengths w (B, R) from antecedent memberships mu (B, n_in, L_a) (eq. 2.9)."""
        return self._softmin(self._per_rule(mu), np.asarray(mu, dtype=float))

    def _consequents(self) -> tuple[np.ndarray, np.ndarray]:
        """Each rule's consequent centre c and half spread difference 0.5 (sR - sL) per
        output (B, R, n_out), gathered again only when the parameters' bits changed
        (they are written in place by learners, so compared, not tracked)."""
        p = self.params
        hit = self._cached
        if self._params_stand(hit):
            return hit[1], hit[2]
        c = p[:, self._o_idx[None, :], self._cons, 0]  # (B, R, n_out)
        sl = p[:, self._o_idx[None, :], self._cons, 1]
        sr = p[:, self._o_idx[None, :], self._cons, 2]
        half = 0.5 * (sr - sl)
        c.flags.writeable = half.flags.writeable = False  # reused while the bits stand
        self._cached = (p.copy(), c, half)
        return c, half

    def _params_stand(self, hit: tuple[np.ndarray, ...] | None) -> bool:
        """Whether the parameters have the bits of ``hit[0]``, a cache's copy of them."""
        p = self.params
        return (
            hit is not None
            and hit[0].shape == p.shape
            and p.flags.c_contiguous
            and np.array_equal(hit[0].view(np.int64), p.view(np.int64))
        )

    def _label_sums(self, x: np.ndarray) -> np.ndarray:
        """sum over the rules r of x (B, R, n_out) with consequent label l for output o,
        (B, n_out, L): ``einsum('bro,rol->bol', x, onehot)``, bit for bit (both add the
        rules in order), by a gather where that is faster."""
        b = x.shape[0]
        if b < _GATHER_FROM:
            return np.einsum("bro,rol->bol", x, self._onehot)
        r, o = x.shape[1], x.shape[2]
        xt = np.empty((r + 1, o, b))
        xt[:r] = x.transpose(1, 2, 0)
        xt[r] = 0.0  # the padding rule
        return xt[self._label_rules, self._o_idx[:, None, None]].sum(axis=2).transpose(2, 0, 1)

    def forward(
        self, mu: np.ndarray, mu_gate: np.ndarray | None = None, grad: bool = True
    ) -> SelectionOutput:
        """Recommended outputs F (B, n_out) (eqs. 2.10, 2.11 / 3.40) and dF/dp.

        ``mu_gate`` (like ``mu``), optional: the memberships the output gate reads
        (default ``mu``). ``grad=False``: dF/dp will hardly be read (a session that does
        not learn), so the compiled pass keeps no gated weights for it and works them
        out again if it is read after all; the same bits either way."""
        if USE_JIT and self._care_all and self._gate_all and len(mu) >= _JIT_FROM:
            return self._forward_jit(mu, mu if mu_gate is None else mu_gate, grad)
        per_rule = self._per_rule(mu)
        gate_rule = per_rule if mu_gate is None else self._per_rule(mu_gate)
        w = self._softmin(per_rule, np.asarray(mu, dtype=float))  # (B, R)
        c, half = self._consequents()  # (B, R, n_out)
        one_minus = (1.0 - w)[..., None]
        inv = c + half * one_minus  # (B, R, n_out): eq. 2.10, c + 0.5 (sR - sL)(1 - w)
        weight = np.broadcast_to(w[..., None], inv.shape)  # (B, R, n_out)
        if self._gate is not None:
            # the layout of the gathered gate is part of the arithmetic (the sums below
            # add in memory order): keep the gather, drop only what adds nothing
            if self._gate_all:  # every output gated: no defaults to fill in
                gate = gate_rule[:, :, self._gate]
            else:
                g = np.where(self._gate >= 0, self._gate, 0)
                gate = np.where(self._gate >= 0, gate_rule[:, :, g], 1.0)
            if self.gate_floor != 0.0:  # 0 + 1 x is x for memberships (never -0.0)
                gate = self.gate_floor + (1.0 - self.gate_floor) * gate
            weight = weight * gate
        total = weight.sum(axis=1)  # (B, n_out)
        ok = total > 1e-12
        safe = np.where(ok, total, 1.0)
        out = (weight * inv).sum(axis=1) / safe
        out = np.where(ok, out, self.fallback)
        return SelectionOutput(w=w, output=out, grad=self._grad(weight, one_minus, safe, ok))

    def _forward_jit(self, mu: np.ndarray, mu_gate: np.ndarray, keep: bool) -> SelectionOutput:
        """``forward`` by the compiled loop (``asn_jit``): rules without don't-cares, every
        output gated; the same bits."""
        asn_jit = kernels("gaitsynth.garic.asn_jit")

        mu, mu_gate = np.asarray(mu, dtype=float), np.asarray(mu_gate, dtype=float)
        for m in (mu, mu_gate):
            if m.ndim != 3 or m.shape[1] != self.rules.n_inputs:
                got = m.shape[1] if m.ndim == 3 else f"shape {m.shape}"
                n_in = self.rules.n_inputs
                raise ValueError(f"memberships for {n_in} inputs expected, got {got}")
        p_t = self._params_t()  # (n_out, L, 2, B)
        mu_t = np.ascontiguousarray(mu.transpose(1, 2, 0))  # the robot axis innermost
        gate_t = mu_t if mu_gate is mu else np.ascontiguousarray(mu_gate.transpose(1, 2, 0))
        args = (mu_t, gate_t, self._ant_c, self._gate, self.k, self.gate_floor, p_t,
                self._cons_c, self.fallback)  # fmt: skip
        summed = len(mu) >= _SUMS_FROM  # dF/dp's label sums formed in the pass
        if keep and summed:
            w, out, sums, safe, ok = asn_jit.forward_summed(*args, self._padded)
            weight = None
        else:
            w, out, weight, one_minus, safe, ok = asn_jit.forward_gated(*args, keep)

        def grad() -> np.ndarray:
            if weight is None:
                return asn_jit.grad_from_sums(sums, safe, ok)
            if weight.shape[0] == self.rules.n_rules:
                return asn_jit.grad_gated(weight, one_minus, safe, ok, self._label_rules)
            if summed:  # nothing kept: the pass again, keeping what dF/dp reads
                return asn_jit.grad_from_sums(asn_jit.forward_summed(*args, self._padded)[2],
                                              safe, ok)  # fmt: skip
            _, _, wt, om, _, _ = asn_jit.forward_gated(*args, True)
            return asn_jit.grad_gated(wt, om, safe, ok, self._label_rules)

        w, out = w.T, out.T  # (B, R), (B, n_out): laid out as NumPy's, the robot axis last
        return SelectionOutput(w=w, output=out, grad=grad)

    @cached_property
    def _ant_c(self) -> np.ndarray:
        return np.ascontiguousarray(self._ant, dtype=np.int64)

    def _params_t(self) -> np.ndarray:
        """Each consequent label's c and 0.5 (sR - sL), (n_out, L, 2, B), for the compiled
        pass (``asn_jit.params_t``); kept while the parameters' bits stand, as
        ``_consequents`` keeps its gather."""
        asn_jit = kernels("gaitsynth.garic.asn_jit")

        hit = self._cached_t
        if self._params_stand(hit):
            return hit[1]
        p = self.params
        p_t = asn_jit.params_t(np.ascontiguousarray(p, dtype=float))
        self._cached_t = (p.copy(), p_t)
        return p_t

    @cached_property
    def _cons_c(self) -> np.ndarray:
        return np.ascontiguousarray(self._cons, dtype=np.int64)

    def _grad(self, weight: np.ndarray, one_minus: np.ndarray, safe: np.ndarray,
              ok: np.ndarray) -> Callable[[], np.ndarray]:  # fmt: skip
        """dF/dp (B, n_out, L, 3) from a forward pass's gated weights, 1 - w (B, R, 1), the
        weights' safe sums and where they are positive, worked out when called."""

        def grad() -> np.ndarray:
            gc = self._label_sums(weight) / safe[..., None]
            gs = self._label_sums(weight * (0.5 * one_minus))
            gs = gs / safe[..., None]
            return np.where(ok[..., None, None], np.stack([gc, -gs, gs], axis=-1), 0.0)

        return grad

    def step_along(
        self, sel: SelectionOutput, coef: np.ndarray, eta: float, min_spread: float = 1e-3
    ) -> None:
        """``update(eta * (coef[..., None, None] * sel.grad), min_spread)``, coef (B, n_out)
        eq. 3.43's factor of dF/dp; compiled (``asn_jit.step_along``) in one pass, the
        same bits."""
        coef = np.asarray(coef, dtype=float)
        grad, p = sel.grad, self.params
        if USE_JIT and coef.shape == p.shape[:2] and grad.shape == p.shape:
            asn_jit = kernels("gaitsynth.garic.asn_jit")

            c = np.ascontiguousarray
            self.params = asn_jit.step_along(
                c(p, dtype=float), c(grad, dtype=float), c(coef), float(eta), float(min_spread)
            )
            return
        self.update(eta * (coef[:, :, None, None] * grad), min_spread)

    def update(self, delta: np.ndarray, min_spread: float = 1e-3) -> None:
        """Add delta (B, n_out, L, 3) to the consequent parameters; spreads stay >= min."""
        self.params = self.params + delta
        self.params[..., 1:] = np.maximum(self.params[..., 1:], min_spread)


def _label_rule_table(cons: np.ndarray, n_labels: int) -> np.ndarray:
    """(n_out, L, S) rule indices with consequent label l for output o, in rule order,
    padded with R (a row of zeros in :meth:`ActionSelectionNetwork._label_sums`)."""
    n_rules, n_out = cons.shape
    lists = [[np.flatnonzero(cons[:, o] == lab) for lab in range(n_labels)] for o in range(n_out)]
    width = max(1, max(len(x) for row in lists for x in row))
    table = np.full((n_out, n_labels, width), n_rules, dtype=np.int64)
    for o, row in enumerate(lists):
        for lab, rules in enumerate(row):
            table[o, lab, : len(rules)] = rules
    return table
