"""Action selection network (GARIC's ASN; the thesis's GSM), batch-first.

A five-layer fuzzy network: (1) inputs, (2) antecedent memberships, (3) rules by
softmin, (4) consequent labels with per-rule defuzzification, (5) a weighted
average per output (eqs. 2.8-2.11, 3.40).  It knows nothing of legs: the rule base
is data, and layer 2 comes from an *encoder* that maps a plant's observation to
memberships mu (B, n_inputs, n_antecedent_labels).

The pass is one compiled kernel (:func:`forward_pass`, numba), the robot axis
innermost. Its sums add in NumPy's order, so that its bits are those of the NumPy
formulas in ``tests/oracles/asn.py``: a softmin's terms one after the other from 0.0;
an output's sums over the rules one after the other, but NumPy's pairwise sum
(:func:`pairwise`) where NumPy lays the terms out rules innermost (one output; and the
gated weights of one robot); dF/dp's per-label sums in rule order, from 0.0.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numba
import numpy as np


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


class Tables(NamedTuple):
    """A rule base as :func:`forward_pass` reads it."""

    #: (R, n_in) int64: the antecedent label of each rule for each input (-1: don't care)
    antecedents: np.ndarray
    #: (n_out,) int64: the input whose membership gates each output (-1: none)
    gates: np.ndarray
    #: (R, n_out) int64: the consequent label of each rule for each output
    consequents: np.ndarray
    #: whether the rule base has an output gate at all (the gate floor applies)
    gated: bool

    @classmethod
    def of(cls, rules: RuleBase) -> Tables:
        ant = np.ascontiguousarray(rules.antecedents, dtype=np.int64)
        cons = np.ascontiguousarray(rules.consequents, dtype=np.int64)
        gate = rules.output_gate
        gates = np.full(rules.n_outputs, -1, np.int64) if gate is None else np.array(gate, np.int64)
        return cls(ant, gates, cons, gate is not None)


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
        #: the rule base as the compiled pass reads it
        self.tables = Tables.of(rules)

    @property
    def batch(self) -> int:
        return self.params.shape[0]

    def use_rules(self, rules: RuleBase) -> None:
        """Select by ``rules`` from now on: the same outputs and consequent labels (the
        learnt labels ``params`` carry over), any antecedents; ValueError otherwise."""
        old = self.rules
        if (rules.n_outputs, rules.n_consequent_labels) != (old.n_outputs, old.n_consequent_labels):
            raise ValueError("a rule base swapped in needs the same outputs and consequent labels")
        self.rules = rules
        self.tables = Tables.of(rules)

    def memberships(self, mu: np.ndarray) -> np.ndarray:
        """``mu`` as the pass takes it, (B, n_in, L_a) C-ordered float; ValueError for
        another number of inputs or robots."""
        mu = np.ascontiguousarray(mu, dtype=float)
        n_in, b = self.tables.antecedents.shape[1], self.params.shape[0]
        if mu.ndim != 3 or mu.shape[1] != n_in:
            got = mu.shape[1] if mu.ndim == 3 else f"shape {mu.shape}"
            raise ValueError(f"memberships for {n_in} inputs expected, got {got}")
        if mu.shape[0] != b:
            raise ValueError(f"memberships of {mu.shape[0]} robots for a batch of {b}")
        return mu

    def firing(self, mu: np.ndarray) -> np.ndarray:
        """Rule strengths w (B, R) from antecedent memberships mu (B, n_in, L_a) (eq. 2.9)."""
        return self.forward(mu, grad=False).w

    def forward(
        self, mu: np.ndarray, mu_gate: np.ndarray | None = None, grad: bool = True
    ) -> SelectionOutput:
        """Recommended outputs F (B, n_out) (eqs. 2.10, 2.11 / 3.40) and dF/dp.

        ``mu_gate`` (like ``mu``), optional: the memberships the output gate reads
        (default ``mu``). ``grad=False``: dF/dp will hardly be read (a session that does
        not learn), so the pass leaves it out and is run again if it is read after all."""
        mu = self.memberships(mu)
        gate = mu if mu_gate is None else self.memberships(mu_gate)
        p = np.ascontiguousarray(self.params, dtype=float)
        args = (mu, gate, p, self.tables, self.k, self.gate_floor, self.fallback)
        w, out, dfdp = forward_pass(*args, grad)
        if grad:
            return SelectionOutput(w=w.T, output=out, grad=lambda: dfdp)
        return SelectionOutput(w=w.T, output=out, grad=lambda: forward_pass(*args, True)[2])


# ----- kernels ------------------------------------------------------------------------------
@numba.njit(cache=True)
def pairwise(a):  # noqa: ANN001, ANN201
    """sum(a) of a contiguous float64 run as NumPy adds it (``pairwise_sum``): under 8
    terms one by one from 0; up to 128, eight running sums of every eighth term, added
    ((0 + 1) + (2 + 3)) + ((4 + 5) + (6 + 7)), then the rest one by one; above, the two
    halves (split at a multiple of 8) apart."""
    n = a.size
    if n < 8:
        res = 0.0
        for i in range(n):
            res = res + a[i]
        return res
    if n <= 128:
        r0, r1, r2, r3, r4, r5, r6, r7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
        i = 8
        while i < n - (n % 8):
            r0, r1, r2, r3 = r0 + a[i], r1 + a[i + 1], r2 + a[i + 2], r3 + a[i + 3]
            r4, r5, r6, r7 = r4 + a[i + 4], r5 + a[i + 5], r6 + a[i + 6], r7 + a[i + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res = res + a[i]
            i += 1
        return res
    half = n // 2
    half -= half % 8
    return pairwise(a[:half]) + pairwise(a[half:])


@numba.njit(cache=True)
def _gated(x, floor):  # noqa: ANN001, ANN202
    """A gate's membership x with the floor under it: floor + (1 - floor) x (x if 0)."""
    return x if floor == 0.0 else floor + (1.0 - floor) * x


@numba.njit(cache=True)
def _first(mu_t, e_t, ant, r, i0, b):  # noqa: ANN001, ANN202
    """Rule r's softmin terms from its first input i0 for robot b: the least membership
    so far, the numerator's sum mu e (from 0.0, as NumPy's sums start) and the
    denominator's e, with e = exp(-k mu) (a rule whose least membership is 0)."""
    a = ant[r, i0]
    x = mu_t[i0, a, b]
    return x, 0.0 + x * e_t[i0, a, b], e_t[i0, a, b]


@numba.njit(cache=True)
def _next(mu_t, e_t, i, a, b, lo, num, den):  # noqa: ANN001, ANN202
    """The terms after input i's label a for robot b (NumPy's minimum: NaN wins)."""
    x = mu_t[i, a, b]
    return (x if (x < lo or x != x) else lo), num + x * e_t[i, a, b], den + e_t[i, a, b]


@numba.njit(cache=True)
def _shifted(mu_t, ant, r, i0, b, nk, lo):  # noqa: ANN001, ANN202
    """Rule r's numerator and denominator for robot b with e = exp(-k (mu - lo)), for a
    least membership lo other than 0."""
    nu, de = 0.0, 0.0
    for i in range(i0, ant.shape[1]):
        a = ant[r, i]
        if a >= 0:
            x = mu_t[i, a, b]
            e_i = math.exp(nk * (x - lo))
            nu = nu + x * e_i
            de = de + e_i
    return nu, de


@numba.njit(cache=True)
def _terms(w, g, c, h, om):  # noqa: ANN001, ANN202
    """A rule's gated weight w g for an output, its term w g (c + h (1 - w)) of the
    weighted sum (eqs. 2.10-2.11; h = 0.5 (sR - sL), om = 1 - w) and of dF/dp's spread
    sum, w g 0.5 (1 - w)."""
    wg = w * g
    return wg, wg * (c + h * om), wg * (0.5 * om)


@numba.njit(cache=True)
def _in_order(a):  # noqa: ANN001, ANN202
    """sum(a) one term after the other, from 0.0."""
    s = 0.0
    for i in range(a.size):
        s = s + a[i]
    return s


@numba.njit(cache=True)
def forward_pass(mu, mu_gate, params, tables, k, gate_floor, fallback, grad):  # noqa: ANN001, ANN201, PLR0912, PLR0915, C901
    """The ASN's pass: rule strengths w (R, B) (eq. 2.9), outputs F (B, n_out) (eqs.
    2.10-2.11) and, if ``grad``, dF/dp (B, n_out, L, 3) (else (0, n_out, L, 3)).

    ``mu``, ``mu_gate`` (B, n_in, L_a) memberships, the rules' and the gates'; ``params``
    (B, n_out, L, 3) each output's consequent labels (c, sL, sR); ``tables`` the rule
    base (:class:`Tables`); k the softmin's hardness; ``gate_floor`` the least weight a
    gate leaves; ``fallback`` the output where an output's weights vanish (sum <= 1e-12).
    A rule whose least membership is 0 takes each term's exponential from its label's
    (exp(-k (mu - 0)) is exp(-k mu)); dF/dp of output o's label l is (a, -s, s) with a
    the sum of the gated weights of l's rules and s of their w 0.5 (1 - w), over o's sum
    of gated weights. The loops run the robots innermost; for one robot they run without
    a robot loop (whose entries would cost as much as the arithmetic), output by output,
    the terms kept and summed as NumPy lays them out (in a row)."""
    ant, gates, cons, gated = tables
    nb, n_in, n_lab = mu.shape
    n_rules, n_out, n_cl = ant.shape[0], cons.shape[1], params.shape[2]
    floor = gate_floor if gated else 0.0
    nk = -k
    one = nb == 1
    b0 = nb - 1  # the one robot's index (0) as an int64, not a literal: one signature
    mu_t = np.empty((n_in, n_lab, nb))  # the robot axis innermost
    e_t = np.empty((n_in, n_lab, nb))  # each label's exp(-k mu); exp(-0.0) is 1.0
    g_t = np.empty((n_in * n_lab + 1, nb))  # the gates' weights; last: no gate (1)
    for i in range(n_in):
        for lab in range(n_lab):
            for b in range(nb):
                x = mu[b, i, lab]
                mu_t[i, lab, b] = x
                e_t[i, lab, b] = 1.0 if x == 0.0 else math.exp(nk * x)
                g_t[i * n_lab + lab, b] = _gated(mu_gate[b, i, lab], floor)
    for b in range(nb):
        g_t[n_in * n_lab, b] = _gated(1.0, floor)
    c_t = np.empty((n_out * n_cl, nb))  # row o L + l: output o's label l's c
    h_t = np.empty((n_out * n_cl, nb))  # and its 0.5 (sR - sL)
    for o in range(n_out):
        for lab in range(n_cl):
            for b in range(nb):
                c_t[o * n_cl + lab, b] = params[b, o, lab, 0]
                h_t[o * n_cl + lab, b] = 0.5 * (params[b, o, lab, 2] - params[b, o, lab, 1])
    # ----- rule strengths (eq. 2.9) and 1 - w
    w = np.empty((n_rules, nb))
    om = np.empty((n_rules, nb))
    lo, num, den = np.empty(nb), np.empty(nb), np.empty(nb)
    for r in range(n_rules):
        i0 = 0
        while ant[r, i0] < 0:  # RuleBase: some input is cared about
            i0 += 1
        if one:
            lo0, nu0, de0 = _first(mu_t, e_t, ant, r, i0, b0)
            for i in range(i0 + 1, n_in):
                if ant[r, i] >= 0:
                    lo0, nu0, de0 = _next(mu_t, e_t, i, ant[r, i], b0, lo0, nu0, de0)
            if lo0 != 0.0:  # the few rules whose memberships are all positive
                nu0, de0 = _shifted(mu_t, ant, r, i0, b0, nk, lo0)
            w[r, 0] = nu0 / de0
            om[r, 0] = 1.0 - w[r, 0]
            continue
        for b in range(nb):
            lo[b], num[b], den[b] = _first(mu_t, e_t, ant, r, i0, b)
        for i in range(i0 + 1, n_in):
            a = ant[r, i]
            if a >= 0:
                for b in range(nb):
                    lo[b], num[b], den[b] = _next(mu_t, e_t, i, a, b, lo[b], num[b], den[b])
        for b in range(nb):
            if lo[b] != 0.0:
                num[b], den[b] = _shifted(mu_t, ant, r, i0, b, nk, lo[b])
            w[r, b] = num[b] / den[b]
            om[r, b] = 1.0 - w[r, b]
    # ----- each output's sums over the rules (eqs. 2.10-2.11) and dF/dp's by label
    total = np.zeros((n_out, nb))  # NumPy's sums start at 0.0
    acc = np.zeros((n_out, nb))
    sums = np.zeros((n_out * n_cl, 2 * nb if grad else 0))  # dF/dp's, (c; spread) by row
    w_terms = np.empty(n_rules if one else 0)  # one robot's terms of an output
    a_terms = np.empty(n_rules if one else 0)
    for o in range(n_out if one else 0):
        gi = gates[o]
        for r in range(n_rules):
            cr = o * n_cl + cons[r, o]
            gr = gi * n_lab + ant[r, gi] if gi >= 0 and ant[r, gi] >= 0 else n_in * n_lab
            wg, x, y = _terms(w[r, 0], g_t[gr, 0], c_t[cr, 0], h_t[cr, 0], om[r, 0])
            w_terms[r], a_terms[r] = wg, x
            if grad:
                sums[cr, 0] = sums[cr, 0] + wg
                sums[cr, 1] = sums[cr, 1] + y
        # pairwise where NumPy's terms lie in a row: one output's, or the gated weights
        total[o, 0] = 0.0 + pairwise(w_terms) if n_out == 1 or gated else _in_order(w_terms)
        acc[o, 0] = 0.0 + pairwise(a_terms) if n_out == 1 else _in_order(a_terms)
    for r in range(0 if one else n_rules):
        for o in range(n_out):
            cr, gi = o * n_cl + cons[r, o], gates[o]
            gr = gi * n_lab + ant[r, gi] if gi >= 0 and ant[r, gi] >= 0 else n_in * n_lab
            if grad:
                for b in range(nb):
                    wg, x, y = _terms(w[r, b], g_t[gr, b], c_t[cr, b], h_t[cr, b], om[r, b])
                    total[o, b] = total[o, b] + wg
                    acc[o, b] = acc[o, b] + x
                    sums[cr, b] = sums[cr, b] + wg
                    sums[cr, nb + b] = sums[cr, nb + b] + y
            else:
                for b in range(nb):
                    wg, x, _ = _terms(w[r, b], g_t[gr, b], c_t[cr, b], h_t[cr, b], om[r, b])
                    total[o, b] = total[o, b] + wg
                    acc[o, b] = acc[o, b] + x
    out = np.empty((nb, n_out))
    dfdp = np.empty((nb if grad else 0, n_out, n_cl, 3))
    for b in range(nb):
        for o in range(n_out):
            t = total[o, b]
            good = t > 1e-12
            safe = t if good else 1.0
            out[b, o] = acc[o, b] / safe if good else fallback
            for lab in range(n_cl if grad else 0):
                gc, gs = sums[o * n_cl + lab, b], sums[o * n_cl + lab, nb + b]
                if good:
                    dfdp[b, o, lab, 0], dfdp[b, o, lab, 1] = gc / safe, -(gs / safe)
                    dfdp[b, o, lab, 2] = gs / safe
                else:
                    dfdp[b, o, lab, 0] = dfdp[b, o, lab, 1] = dfdp[b, o, lab, 2] = 0.0
    return w, out, dfdp


@numba.njit(cache=True)
def step_along(params, grad, coef, eta, min_spread):  # noqa: ANN001, ANN201
    """The parameters (B, n_out, L, 3) moved along eq. 3.43's estimate: p + eta (coef
    dF/dp) with coef (B, n_out) and dF/dp ``grad`` (B, n_out, L, 3) (eq. 3.41), the
    spreads (q = 1, 2) then kept >= ``min_spread`` (NaN stays)."""
    nb, n_out, n_lab = params.shape[0], params.shape[1], params.shape[2]
    new = np.empty_like(params)
    for b in range(nb):
        for o in range(n_out):
            cf = coef[b, o]
            for lab in range(n_lab):
                new[b, o, lab, 0] = params[b, o, lab, 0] + eta * (cf * grad[b, o, lab, 0])
                for q in (1, 2):
                    x = params[b, o, lab, q] + eta * (cf * grad[b, o, lab, q])
                    new[b, o, lab, q] = x if (x > min_spread or x != x) else min_spread
    return new
