"""One learning step of GARIC's thesis preset compiled as one kernel, for small batches:
``Garic.step``'s judgement, the AEN's and the ASN's updates, the critic's hidden sums
under the new weights, the ASN's pass with its gradient, sigma and the SAM's draws, in
the NumPy code's order (``garic.learning_step`` calls it and does the rest). Each part
is the kernel its own module compiles (``aen_jit``, ``sam_jit``, ``asn_jit``), called in
turn, so the bits are theirs; only the ASN's pass is written out here, indexing the
robots' arrays directly: at one robot the views that ``asn_jit.forward_gated`` takes per
rule and output (to keep the robot axis innermost, which pays from a few robots) cost
about as much as its arithmetic. The critic's sigmoid stays outside: NumPy's tanh is
not libm's on every machine. Compiled on first use and cached beside this file.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from gaitsynth.garic import aen_jit, asn_jit, sam_jit


@numba.njit(cache=True)
def forward_direct(mu, mu_gate, ant, gate, k, gate_floor, params, cons, fallback):  # noqa: ANN001, ANN201
    """``asn_jit.forward_gated(..., keep=True)`` on the robot-first arrays: memberships
    ``mu``, ``mu_gate`` (B, n_in, L) and the parameters (B, n_out, L_c, 3) (each label's
    0.5 (sR - sL) formed where read, as ``asn_jit.params_t`` forms it). The same
    operations in the same order, robot by robot; returns what it returns, laid out as
    it lays them out (w (R, B), outputs (n_out, B), gated weights (R, n_out, B), 1 - w
    (R, B), safe sums and where they are > 1e-12 (n_out, B))."""
    nb, n_in, n_lab = mu.shape
    n_rules, n_out = ant.shape[0], gate.size
    w = np.empty((n_rules, nb))
    one_minus = np.empty((n_rules, nb))
    weight = np.empty((n_rules, n_out, nb))
    total = np.empty((n_out, nb))
    acc = np.empty((n_out, nb))
    by_label = np.empty((n_in, n_lab))
    nk = -k
    for b in range(nb):
        for i in range(n_in):  # asn_jit._label_exps
            for lab in range(n_lab):
                x = mu[b, i, lab]
                by_label[i, lab] = 1.0 if x == 0.0 else math.exp(nk * x)
        for r in range(n_rules):  # asn_jit._strength_terms
            lo = mu[b, 0, ant[r, 0]]
            for i in range(1, n_in):
                x = mu[b, i, ant[r, i]]
                lo = x if (x < lo or x != x) else lo
            if lo != 0.0:
                x = mu[b, 0, ant[r, 0]]
                e0 = math.exp(nk * (x - lo))
                nu, de = x * e0, e0
                for i in range(1, n_in):
                    x = mu[b, i, ant[r, i]]
                    e_i = math.exp(nk * (x - lo))
                    nu = nu + x * e_i
                    de = de + e_i
            else:
                nu = 0.0 + mu[b, 0, ant[r, 0]] * by_label[0, ant[r, 0]]
                de = by_label[0, ant[r, 0]]
                for i in range(1, n_in):
                    nu = nu + mu[b, i, ant[r, i]] * by_label[i, ant[r, i]]
                    de = de + by_label[i, ant[r, i]]
            wr = nu / de
            om = 1.0 - wr
            w[r, b], one_minus[r, b] = wr, om
            for o in range(n_out):
                go, lab = gate[o], cons[r, o]
                wg = wr * asn_jit._gated(mu_gate[b, go, ant[r, go]], gate_floor)
                half = 0.5 * (params[b, o, lab, 2] - params[b, o, lab, 1])
                inv = params[b, o, lab, 0] + half * om
                weight[r, o, b] = wg
                if r == 0:
                    total[o, b], acc[o, b] = wg, wg * inv
                else:
                    total[o, b], acc[o, b] = total[o, b] + wg, acc[o, b] + wg * inv
    if nb == 1:  # as forward_gated: one robot's gated weights summed pairwise
        for o in range(n_out):
            total[o, 0] = 0.0 + asn_jit._pairwise(weight[:, o, 0])
    out, safe, ok = asn_jit._outputs(total, acc, fallback)
    return w, out, weight, one_minus, safe, ok


@numba.njit(cache=True)
def grad_direct(weight, one_minus, safe, ok, label_rules):  # noqa: ANN001, ANN201
    """``asn_jit.grad_gated`` (dF/dp (B, n_out, L, 3)) indexing its arrays directly: per
    output and label, the gated weights w of its rules and w 0.5 (1 - w) added in rule
    order (padded with R, + 0.0), over the safe sum; the same operations in its order."""
    n_rules, n_out, nb = weight.shape
    n_lab, width = label_rules.shape[1], label_rules.shape[2]
    out = np.empty((nb, n_out, n_lab, 3))
    for o in range(n_out):
        for lab in range(n_lab):
            for b in range(nb):
                gc, gs = 0.0, 0.0
                for j in range(width):
                    r = label_rules[o, lab, j]
                    x, y = 0.0, 0.0
                    if r < n_rules:
                        x = weight[r, o, b]
                        y = x * (0.5 * one_minus[r, b])
                    if j == 0:
                        gc, gs = x, y
                    else:
                        gc, gs = gc + x, gs + y
                if ok[o, b]:
                    c, h = gc / safe[o, b], gs / safe[o, b]
                    out[b, o, lab, 0], out[b, o, lab, 1], out[b, o, lab, 2] = c, -h, h
                else:
                    out[b, o, lab, 0] = out[b, o, lab, 1] = out[b, o, lab, 2] = 0.0
    return out


@numba.njit(cache=True)
def half_hidden(a, x):  # noqa: ANN001, ANN201
    """0.5 sum_i a_ji x_i (B, h): ``aen.sigmoid``'s argument of tanh for eq. 2.1's sums
    (``aen_jit.hidden_sums``), its 0.5 x taken here."""
    h = aen_jit.hidden_sums(a, x)
    for k in range(h.shape[0]):
        for j in range(h.shape[1]):
            h[k, j] = 0.5 * h[k, j]
    return h


@numba.njit(cache=True, inline="always")
def _sigmoid_from(t):  # noqa: ANN001, ANN202
    """``aen.sigmoid``'s 0.5 (1 + t) of t = tanh(0.5 s) (B, h), elementwise."""
    y = np.empty_like(t)
    for k in range(t.shape[0]):
        for j in range(t.shape[1]):
            y[k, j] = 0.5 * (1.0 + t[k, j])
    return y


@numba.njit(cache=True)
def value_from_tanh(b, x, c, t):  # noqa: ANN001, ANN201
    """The hidden outputs y = 0.5 (1 + t) (``aen.sigmoid`` from t = tanh(0.5 s)) and
    v = sum_i b_i x_i + sum_j c_j y_j (eq. 2.2, ``aen_jit.value_sums``), (B, h), (B,)."""
    y = _sigmoid_from(t)
    return y, aen_jit.value_sums(b, x, c, y)


# fmt: off
@numba.njit(cache=True)
def learn_and_select(  # noqa: ANN201, PLR0913
    reward, fail, x, t, mem_v, mem_v_ref, mem_run, mem_x, mem_y, mem_mod, mem_rec,
    mem_sigma, mem_counts, mem_grad, a, b, c, params, mu, mu_gate, ant, gate, cons,
    label_rules, gens, alpha, scal, hold, constant,
):  # noqa: ANN001
# fmt: on
    """``Garic.step`` from tanh(0.5 s) ``t`` (B, h) of the critic's hidden sums s of the
    state ``x`` (B, n) on: y (``aen.sigmoid``) and v (eq. 2.2), r_hat and the runs of
    failures (``aen_jit.judged``), the AEN's update (eqs. 2.5-2.7) and the ASN's (eq.
    3.43's factor of the last step's dF/dp ``mem_grad``, eq. 3.41) with r_hat 0 inside a
    held run, half the hidden sums of ``x`` under the new A (``half_hidden``), the ASN's
    pass (eqs. 2.8-2.11) with dF/dp, sigma = alpha e^-r_hat (or alpha if ``constant``)
    widened by the run, and F' = F + sigma N(0, 1) from each robot's generator.
    ``scal``: gamma, failure patience, beta, beta_h, eta, the least spread, the
    softmin's k, the gate's floor, the ASN's fallback, failure growth, the clip of
    r_hat. Returns v_ref, r_hat, the run lengths, the new A, B, C and consequent
    parameters, the halved hidden sums, w (R, B), F (B, n_out), dF/dp, sigma, F' and
    whether some alpha is < 0."""
    gamma, patience, beta, beta_h = scal[0], scal[1], scal[2], scal[3]
    eta, min_spread = scal[4], scal[5]
    k, gate_floor, fallback, growth, clip = scal[6], scal[7], scal[8], scal[9], scal[10]
    nb = x.shape[0]
    v = aen_jit.value_sums(b, x, c, _sigmoid_from(t))
    none = np.zeros(0, dtype=np.bool_)
    r_hat, run, in_run, v_ref = aen_jit.judged(reward, v, mem_v, mem_v_ref, mem_run, fail,
                                               gamma, int(patience), hold, none)  # fmt: skip
    r_learn = np.empty(nb)
    for i in range(nb):
        r_learn[i] = 0.0 if in_run[i] else r_hat[i]
    a2, b2, c2 = aen_jit.update(a, b, c, r_learn, mem_x, mem_y, beta, beta_h)
    coef = sam_jit.gradient_coefficient(r_learn, mem_mod, mem_rec, mem_sigma, mem_counts)
    p2 = asn_jit.step_along(params, mem_grad, coef, eta, min_spread)
    h2 = half_hidden(a2, x)
    w, out, weight, one_minus, safe, ok = forward_direct(
        mu, mu_gate, ant, gate, k, gate_floor, p2, cons, fallback
    )
    grad = grad_direct(weight, one_minus, safe, ok, label_rules)
    if constant:
        sigma, negative = alpha.copy(), False
    else:
        sigma, negative = sam_jit.exploration_sigma(alpha, r_hat, clip)
    if growth > 0:
        for i in range(nb):
            sigma[i] = sigma[i] * (1.0 + run[i] / growth)
    n_out = out.shape[0]
    draws = np.empty((nb, n_out))
    sam_jit.standard_normals(gens, draws)
    modified = np.empty((nb, n_out))
    rec = np.empty((nb, n_out))  # F robot first, C order (what the caller reads)
    for i in range(nb):
        for o in range(n_out):
            rec[i, o] = out[o, i]
            modified[i, o] = out[o, i] + sigma[i] * draws[i, o]
    return v_ref, r_hat, run, a2, b2, c2, p2, h2, w, rec, grad, sigma, modified, negative
