"""The ASN's forward pass compiled with numba, for rule bases with no don't-care input
and a gate on every output (the gait synthesizer's): ``ActionSelectionNetwork.forward``
robot by robot in one loop, bit for bit the NumPy code.

Why it is the same bits: the same operations on the same operands in the same order.
A rule whose smallest membership is 0 takes each term's exponential from its label's,
as the NumPy code does from 16 robots (exp(-k (mu - 0)) is exp(-k mu)). NumPy adds a
sum's terms here one after the other from the first (a softmin's six inputs along the
last axis, an output's 86 rules along axis 1; measured for batches of 2 to 2048), and
so does the loop below (``tests/test_jit.py``); numba's ``math.exp`` is libm's, as
NumPy's is (``gaitsynth.portable``). Compiled on first use and cached beside this file
(numba's ``cache=True``).
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def forward_gated(mu, mu_gate, ant, gate, k, gate_floor, c, half, fallback):  # noqa: ANN001, ANN201
    """Rule strengths w (R, B), outputs (n_out, B), the gated weights (R, n_out, B),
    1 - w (R, B), the weights' sums made safe (n_out, B) and where they are > 1e-12: the
    robot axis last, as NumPy lays the forward pass's arrays out (the caller transposes).

    ``mu``, ``mu_gate`` (n_in, L, B) memberships, the robot axis last; ``ant`` (R, n_in)
    labels; ``gate`` (n_out,) the input gating each output; ``c``, ``half`` (R, n_out, B)
    the rules' consequent centres and half spread differences."""
    _, n_lab, nb = mu.shape
    n_rules, n_in = ant.shape
    n_out = gate.size
    w = np.empty((n_rules, nb))
    one_minus = np.empty((n_rules, nb))
    weight = np.empty((n_rules, n_out, nb))
    total = np.empty((n_out, nb))
    acc = np.empty((n_out, nb))
    by_label = np.empty((n_in, n_lab, nb))
    pr = np.empty(n_in)
    e = np.empty(n_in)
    nk = -k
    for i in range(n_in):  # each label's exp(-k mu) once: a rule whose smallest
        for lab in range(n_lab):  # membership is 0 takes its terms from here
            for b in range(nb):
                by_label[i, lab, b] = math.exp(nk * mu[i, lab, b])
    for r in range(n_rules):
        for b in range(nb):
            lo = np.inf
            for i in range(n_in):
                pr[i] = mu[i, ant[r, i], b]
                if pr[i] < lo or pr[i] != pr[i]:  # NumPy's minimum: NaN wins
                    lo = pr[i]
            for i in range(n_in):  # exp(-k (mu - 0)) is exp(-k mu), the same bits
                e[i] = by_label[i, ant[r, i], b] if lo == 0.0 else math.exp(nk * (pr[i] - lo))
            num, den = pr[0] * e[0], e[0]
            for i in range(1, n_in):
                num = num + pr[i] * e[i]
                den = den + e[i]
            wr = num / den
            w[r, b] = wr
            om = 1.0 - wr
            one_minus[r, b] = om
            for o in range(n_out):
                g = mu_gate[gate[o], ant[r, gate[o]], b]
                if gate_floor != 0.0:
                    g = gate_floor + (1.0 - gate_floor) * g
                wg = wr * g
                weight[r, o, b] = wg
                inv = c[r, o, b] + half[r, o, b] * om
                if r == 0:
                    total[o, b] = wg
                    acc[o, b] = wg * inv
                else:
                    total[o, b] = total[o, b] + wg
                    acc[o, b] = acc[o, b] + wg * inv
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
    return w, out, weight, one_minus, safe, ok
