"""The ASN's forward pass compiled with numba, for rule bases with no don't-care input
and a gate on every output (the gait synthesizer's): ``ActionSelectionNetwork.forward``
robot by robot in one loop, bit for bit the NumPy code.

Why it is the same bits: the same operations on the same operands in the same order.
A rule whose smallest membership is 0 takes each term's exponential from its label's,
as the NumPy code does from 16 robots (exp(-k (mu - 0)) is exp(-k mu)). NumPy adds a
sum's terms here one after the other from the first (a softmin's six inputs along the
last axis, an output's 86 rules along axis 1; measured for batches of 2 to 2048), and
so does the loop below (``tests/garic/test_jit.py``); the softmin's numerator starts at 0.0
(0.0 + x is x but for x = -0.0, whose sum NumPy's makes 0.0: a rule whose memberships
are all -0.0 has strength 0.0, not -0.0); for one robot NumPy's gather of the
gate lays the gated weights out rules innermost, and their sum over the rules is NumPy's
pairwise sum, which ``_pairwise`` copies; numba's ``math.exp`` is libm's, as
NumPy's is (``gaitsynth.portable``). Compiled on first use and cached beside this file
(numba's ``cache=True``).
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _pairwise(a):  # noqa: ANN001, ANN202
    """sum(a) as NumPy adds a contiguous run of float64 (``pairwise_sum``): under 8 terms
    one by one from 0; up to 128, eight running sums of every eighth term, added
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
    return _pairwise(a[:half]) + _pairwise(a[half:])


@numba.njit(cache=True, inline="always")
def _gated(x, floor):  # noqa: ANN001, ANN202
    """A gate's membership x with the floor under it: floor + (1 - floor) x (x if 0)."""
    return x if floor == 0.0 else floor + (1.0 - floor) * x


@numba.njit(cache=True, inline="always")
def _label_exps(mu, nk):  # noqa: ANN001, ANN202
    """Each label's exp(-k mu) once (n_in, L, B) (nk = -k): a rule whose smallest
    membership is 0 takes its terms from here (exp(-k 0) = exp(-0.0) is 1.0 exactly: no
    call); and ``_strength_terms``' rows lo, num, den (B,) each, not yet written."""
    n_in, n_lab, nb = mu.shape
    by_label = np.empty((n_in, n_lab, nb))
    for i in range(n_in):
        for lab in range(n_lab):
            for b in range(nb):
                x = mu[i, lab, b]
                by_label[i, lab, b] = 1.0 if x == 0.0 else math.exp(nk * x)
    return by_label, np.empty(nb), np.empty(nb), np.empty(nb)


@numba.njit(cache=True, inline="always")
def _strength_terms(mu, by_label, ant, r, nk, lo, num, den):  # noqa: ANN001, ANN202
    """Into lo, num, den (B,): rule r's smallest membership and its softmin's numerator
    and denominator (eq. 2.9; w = num / den), the robots innermost."""
    n_in, nb = ant.shape[1], mu.shape[2]
    row = mu[0, ant[r, 0]]
    for b in range(nb):
        lo[b] = row[b]
    for i in range(1, n_in):
        row = mu[i, ant[r, i]]
        for b in range(nb):  # NumPy's minimum: NaN wins
            x = row[b]
            lo[b] = x if (x < lo[b] or x != x) else lo[b]
    row, ex = mu[0, ant[r, 0]], by_label[0, ant[r, 0]]
    for b in range(nb):
        num[b] = 0.0 + row[b] * ex[b]  # NumPy's sums start at 0.0: -0.0 terms give 0.0
        den[b] = ex[b]
    for i in range(1, n_in):
        row, ex = mu[i, ant[r, i]], by_label[i, ant[r, i]]
        for b in range(nb):
            num[b] = num[b] + row[b] * ex[b]
            den[b] = den[b] + ex[b]
    for b in range(nb):  # the few rules whose memberships are all positive
        if lo[b] != 0.0:  # exp(-k (mu - 0)) is exp(-k mu), the same bits: else here
            e0 = math.exp(nk * (mu[0, ant[r, 0], b] - lo[b]))
            nu, de = mu[0, ant[r, 0], b] * e0, e0
            for i in range(1, n_in):
                x = mu[i, ant[r, i], b]
                e_i = math.exp(nk * (x - lo[b]))
                nu = nu + x * e_i
                de = de + e_i
            num[b], den[b] = nu, de


@numba.njit(cache=True)
def forward_gated(mu, mu_gate, ant, gate, k, gate_floor, p_t, cons, fallback, keep):  # noqa: ANN001, ANN201
    """Rule strengths w (R, B), outputs (n_out, B), the gated weights (R, n_out, B),
    1 - w (R, B), the weights' sums made safe (n_out, B) and where they are > 1e-12: the
    robot axis last, as NumPy lays the forward pass's arrays out (the caller transposes).
    The gated weights and 1 - w only if ``keep`` (the gradient reads them; else empty
    arrays, 0 rules: for B = 2560 the weights alone are 10 MB written every step).

    ``mu``, ``mu_gate`` (n_in, L, B) memberships, the robot axis last; ``ant`` (R, n_in)
    labels; ``gate`` (n_out,) the input gating each output; ``p_t`` (n_out, L_c, 2, B)
    each consequent label's centre c and half spread difference 0.5 (sR - sL), the robot
    axis innermost (``params_t``), and ``cons`` (R, n_out) the rules' consequent labels:
    a rule's are read from there, as ``ActionSelectionNetwork._consequents`` gathers
    them (no (R, n_out, B) copies: at B = 256 those took longer than the pass)."""
    nb, n_rules = mu.shape[2], ant.shape[0]
    n_out = gate.size
    keep = keep or nb == 1  # one robot's sums read the gated weights
    w = np.empty((n_rules, nb))
    one_minus = np.empty((n_rules if keep else 0, nb))
    weight = np.empty((n_rules if keep else 0, n_out, nb))
    scratch = np.empty(nb)
    om = scratch
    total = np.empty((n_out, nb))
    acc = np.empty((n_out, nb))
    nk = -k
    by_label, lo, num, den = _label_exps(mu, nk)
    for r in range(n_rules):  # loops over the robots innermost: rows of B, vectorised
        _strength_terms(mu, by_label, ant, r, nk, lo, num, den)
        wr = w[r]
        om = one_minus[r] if keep else scratch  # 1 - w: kept for dF/dp, or a scratch row
        for b in range(nb):
            wr[b] = num[b] / den[b]
            om[b] = 1.0 - wr[b]
        for o in range(n_out):
            g = mu_gate[gate[o], ant[r, gate[o]]]
            lab = cons[r, o]
            pc, ph = p_t[o, lab, 0], p_t[o, lab, 1]
            tt, aa = total[o], acc[o]
            wt = weight[r, o] if keep else scratch  # a stand-in, never written here
            first = r == 0
            for b in range(nb):
                wg = wr[b] * _gated(g[b], gate_floor)
                inv = pc[b] + ph[b] * om[b]
                if keep:
                    wt[b] = wg
                tt[b] = wg if first else tt[b] + wg
                aa[b] = wg * inv if first else aa[b] + wg * inv
    if nb == 1:  # one robot: NumPy's gated weights lie rules innermost, summed pairwise
        for o in range(n_out):
            total[o, 0] = 0.0 + _pairwise(weight[:, o, 0])
    out, safe, ok = _outputs(total, acc, fallback)
    return w, out, weight, one_minus, safe, ok


@numba.njit(cache=True)
def forward_summed(mu, mu_gate, ant, gate, k, gate_floor, p_t, cons, fallback, pad):  # noqa: ANN001, ANN201
    """``forward_gated`` with dF/dp's label sums (n_out, L_c, 2, B) in place of the gated
    weights and 1 - w: per output and consequent label, the gated weights w of its rules
    and w 0.5 (1 - w), added in rule order as ``grad_gated`` adds them, then its padding
    rule's + 0.0 where ``pad`` (n_out, L_c) (a label with no rule: 0.0). Returns w, the
    outputs, the sums, the safe sums and where they are > 1e-12 (``grad_from_sums``).
    Faster than keeping the weights from about 128 robots (benchmarks), slower below."""
    nb, n_rules = mu.shape[2], ant.shape[0]
    n_out, n_cl = gate.size, p_t.shape[1]
    w = np.empty((n_rules, nb))
    weight = np.empty((n_rules if nb == 1 else 0, n_out, nb))  # one robot's: pairwise
    sums = np.zeros((n_out, n_cl, 2, nb))
    seen = np.zeros((n_out, n_cl), dtype=np.bool_)  # the label's first rule passed
    om = np.empty(nb)
    total = np.empty((n_out, nb))
    acc = np.empty((n_out, nb))
    nk = -k
    by_label, lo, num, den = _label_exps(mu, nk)
    for r in range(n_rules):
        _strength_terms(mu, by_label, ant, r, nk, lo, num, den)
        wr = w[r]
        for b in range(nb):
            wr[b] = num[b] / den[b]
            om[b] = 1.0 - wr[b]
        for o in range(n_out):
            g = mu_gate[gate[o], ant[r, gate[o]]]
            lab = cons[r, o]
            pc, ph = p_t[o, lab, 0], p_t[o, lab, 1]
            tt, aa = total[o], acc[o]
            gc, gs = sums[o, lab, 0], sums[o, lab, 1]
            first, begun = r == 0, seen[o, lab]
            seen[o, lab] = True
            for b in range(nb):
                wg = wr[b] * _gated(g[b], gate_floor)
                inv = pc[b] + ph[b] * om[b]
                tt[b] = wg if first else tt[b] + wg
                aa[b] = wg * inv if first else aa[b] + wg * inv
                y = wg * (0.5 * om[b])
                gc[b] = gc[b] + wg if begun else wg
                gs[b] = gs[b] + y if begun else y
            if nb == 1:
                weight[r, o, 0] = wr[0] * _gated(g[0], gate_floor)
    if nb == 1:  # one robot: NumPy's gated weights lie rules innermost, summed pairwise
        for o in range(n_out):
            total[o, 0] = 0.0 + _pairwise(weight[:, o, 0])
    for o in range(n_out):  # the padding rule: + 0.0 (zeros stay from np.zeros)
        for lab in range(n_cl):
            if pad[o, lab] and seen[o, lab]:
                for q in range(2):
                    for b in range(nb):
                        sums[o, lab, q, b] = sums[o, lab, q, b] + 0.0
    out, safe, ok = _outputs(total, acc, fallback)
    return w, out, sums, safe, ok


@numba.njit(cache=True, inline="always")
def _outputs(total, acc, fallback):  # noqa: ANN001, ANN202
    """The outputs acc / total where total > 1e-12 (else ``fallback``), the safe sums
    (total there, else 1) and where, (n_out, B) each."""
    n_out, nb = total.shape
    out = np.empty((n_out, nb))
    safe = np.empty((n_out, nb))
    ok = np.empty((n_out, nb), dtype=np.bool_)
    for o in range(n_out):
        for b in range(nb):
            good = total[o, b] > 1e-12
            ok[o, b] = good
            s = total[o, b] if good else 1.0
            safe[o, b] = s
            out[o, b] = acc[o, b] / s if good else fallback
    return out, safe, ok


@numba.njit(cache=True)
def params_t(params):  # noqa: ANN001, ANN201
    """Each consequent label's centre c and half spread difference 0.5 (sR - sL) from the
    parameters (B, n_out, L, 3) = (c, sL, sR), laid out (n_out, L, 2, B), the robot axis
    innermost, for ``forward_gated``."""
    nb, n_out, n_lab = params.shape[0], params.shape[1], params.shape[2]
    p_t = np.empty((n_out, n_lab, 2, nb))
    for b in range(nb):
        for o in range(n_out):
            for lab in range(n_lab):
                p_t[o, lab, 0, b] = params[b, o, lab, 0]
                p_t[o, lab, 1, b] = 0.5 * (params[b, o, lab, 2] - params[b, o, lab, 1])
    return p_t


@numba.njit(cache=True)
def _label_sums(weight, one_minus, rules, o, gc, gs):  # noqa: ANN001, ANN202
    """Into gc, gs (B,): the gated weights w of output o, and w 0.5 (1 - w), summed over
    ``rules`` (S,) in rule order, padded with R (a rule of weight 0: + 0.0)."""
    n_rules, nb = weight.shape[0], weight.shape[2]
    for s in range(rules.size):
        r = rules[s]
        if r < n_rules:
            wt, om = weight[r, o], one_minus[r]
            for b in range(nb):
                x, y = wt[b], wt[b] * (0.5 * om[b])
                gc[b] = x if s == 0 else gc[b] + x
                gs[b] = y if s == 0 else gs[b] + y
        else:  # the padding rule: + 0.0
            for b in range(nb):
                gc[b] = 0.0 if s == 0 else gc[b] + 0.0
                gs[b] = 0.0 if s == 0 else gs[b] + 0.0


@numba.njit(cache=True)
def grad_gated(weight, one_minus, safe, ok, label_rules):  # noqa: ANN001, ANN201
    """dF/dp (B, n_out, L, 3) from ``forward_gated``'s weights (R, n_out, B), 1 - w
    (R, B), safe sums and where they are positive (n_out, B): per output o and label l,
    the weights of the rules with consequent label l added in rule order
    (``label_rules`` (n_out, L, S), padded with R, a rule of weight 0, as the NumPy
    code's gather is), over the safe sum: (c, -s, s) with s the half-spread weights'."""
    n_out, nb = weight.shape[1], weight.shape[2]
    n_lab = label_rules.shape[1]
    out = np.empty((nb, n_out, n_lab, 3))
    gc = np.empty(nb)
    gs = np.empty(nb)
    for o in range(n_out):
        for lab in range(n_lab):
            _label_sums(weight, one_minus, label_rules[o, lab], o, gc, gs)
            for b in range(nb):
                if ok[o, b]:
                    a, h = gc[b] / safe[o, b], gs[b] / safe[o, b]
                    out[b, o, lab, 0], out[b, o, lab, 1], out[b, o, lab, 2] = a, -h, h
                else:
                    out[b, o, lab, 0] = out[b, o, lab, 1] = out[b, o, lab, 2] = 0.0
    return out


@numba.njit(cache=True)
def step_along(params, grad, coef, eta, min_spread):  # noqa: ANN001, ANN201
    """The parameters (B, n_out, L, 3) after ``ActionSelectionNetwork.step_along``:
    p + eta (coef dF/dp) with coef (B, n_out) and dF/dp ``grad`` (B, n_out, L, 3), the
    spreads (q = 1, 2) then kept >= ``min_spread`` as ``np.maximum`` keeps them (NaN
    stays): elementwise, the NumPy code's operations in its order."""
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


@numba.njit(cache=True)
def grad_from_sums(sums, safe, ok):  # noqa: ANN001, ANN201
    """dF/dp (B, n_out, L, 3) from ``forward_summed``'s label sums (n_out, L, 2, B) over
    the safe sums (n_out, B): (c, -s, s), 0 where the weights vanish, as ``grad_gated``."""
    n_out, n_lab, _, nb = sums.shape
    out = np.empty((nb, n_out, n_lab, 3))
    for o in range(n_out):
        for lab in range(n_lab):
            for b in range(nb):
                if ok[o, b]:
                    a, h = sums[o, lab, 0, b] / safe[o, b], sums[o, lab, 1, b] / safe[o, b]
                    out[b, o, lab, 0], out[b, o, lab, 1], out[b, o, lab, 2] = a, -h, h
                else:
                    out[b, o, lab, 0] = out[b, o, lab, 1] = out[b, o, lab, 2] = 0.0
    return out
