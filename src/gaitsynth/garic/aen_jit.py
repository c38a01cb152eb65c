"""The AEN compiled with numba, bit for bit the NumPy code: ``update`` (eqs. 2.5-2.7:
elementwise, the same operations on the same operands in the same order; ``np.sign``
gives +0 for either zero and NaN for NaN, as ``_sign`` does) and the sums of
eqs. 2.1-2.2 (``hidden_sums``, ``value_sums``) in the order ``np.einsum`` adds them;
``judged``, ``Garic.step``'s r_hat (eq. 2.4) and runs of failures, elementwise.

That order (NumPy 2.x's ``sum_of_products_contig_contig_outstride0_two``, compiled for
128-bit vectors on x86-64: two lanes, no fused multiply-add): lane l of an accumulator
adds the products of elements 2j + l, eight elements a round taken in the order
(6, 7), (4, 5), (2, 3), (0, 1), then the rest two at a time (a missing partner adds
0 x 0), and the two lanes are added at the end. ``ActionEvaluationNetwork`` checks the
kernels against ``np.einsum`` on random weights once per shape and keeps einsum where
they differ (a NumPy built otherwise: FMA on ARM, a wider vector). Compiled on first
use and cached beside this file (numba's ``cache=True``).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _sign(v):  # noqa: ANN001, ANN202
    return 1.0 if v > 0 else (-1.0 if v < 0 else (v if v != v else 0.0))


@numba.njit(cache=True)
def update(a, b, c, r_hat, x, y, beta, beta_h):  # noqa: ANN001, ANN201
    """New weights A (B, h, n), B (B, n), C (B, h) after eqs. 2.5-2.7 with r_hat (B,),
    the previous inputs x (B, n) and hidden outputs y (B, h)."""
    nb, nh, nx = a.shape
    a2, b2, c2 = np.empty_like(a), np.empty_like(b), np.empty_like(c)
    for k in range(nb):
        r = r_hat[k]
        br = beta * r
        for i in range(nx):
            b2[k, i] = b[k, i] + br * x[k, i]
        for j in range(nh):
            yj = y[k, j]
            coef = r * yj * (1.0 - yj) * _sign(c[k, j])
            c2[k, j] = c[k, j] + br * yj
            for i in range(nx):
                a2[k, j, i] = a[k, j, i] + beta_h * (coef * x[k, i])
    return a2, b2, c2


@numba.njit(cache=True)
def _einsum_dot(p, q):  # noqa: ANN001, ANN202
    """sum_i p_i q_i of two 1-D contiguous rows in ``np.einsum``'s order (module doc)."""
    n = p.size
    a0 = 0.0
    a1 = 0.0
    i = 0
    while n - i >= 8:
        a0 = p[i + 6] * q[i + 6] + a0
        a1 = p[i + 7] * q[i + 7] + a1
        a0 = p[i + 4] * q[i + 4] + a0
        a1 = p[i + 5] * q[i + 5] + a1
        a0 = p[i + 2] * q[i + 2] + a0
        a1 = p[i + 3] * q[i + 3] + a1
        a0 = p[i] * q[i] + a0
        a1 = p[i + 1] * q[i + 1] + a1
        i += 8
    while i < n:
        a0 = p[i] * q[i] + a0
        a1 = (p[i + 1] * q[i + 1] if i + 1 < n else 0.0) + a1
        i += 2
    return 0.0 + (a0 + a1)


@numba.njit(cache=True)
def hidden_sums(a, x):  # noqa: ANN001, ANN201
    """sum_i a_ji x_i (B, h) of eq. 2.1: ``np.einsum("bhn,bn->bh", a, x)``."""
    nb, nh = a.shape[0], a.shape[1]
    out = np.empty((nb, nh))
    for k in range(nb):
        for j in range(nh):
            out[k, j] = _einsum_dot(a[k, j], x[k])
    return out


@numba.njit(cache=True)
def value_sums(b, x, c, y):  # noqa: ANN001, ANN201
    """v = sum_i b_i x_i + sum_j c_j y_j (B,) of eq. 2.2, each sum as ``np.einsum``'s
    ``"bn,bn->b"``."""
    nb = b.shape[0]
    out = np.empty(nb)
    for k in range(nb):
        out[k] = _einsum_dot(b[k], x[k]) + _einsum_dot(c[k], y[k])
    return out


@numba.njit(cache=True)
def judged(reward, v, v_prev, v_ref_prev, run_prev, failure, gamma, patience, hold, start):  # noqa: ANN001, ANN201
    """``Garic.step``'s judgement of the last step, robot by robot, its NumPy code's
    operations in its order: r_hat (eq. 2.4: r + gamma v - v(t-1); r - v(t-1) at a
    failure), the run of failures (length; inside it, past ``patience`` and if ``hold``,
    r_hat = r - v_ref, v_ref the evaluation before the run began) and the robots whose
    state is a start state (``start`` (B,) bool, or (0,) for none): r_hat 0, no run.
    Returns r_hat, run lengths, whether inside a run, v_ref (B,) each."""
    nb = v.size
    r_hat = np.empty(nb)
    run = np.empty(nb, dtype=np.int64)
    in_run = np.empty(nb, dtype=np.bool_)
    v_ref = np.empty(nb)
    for b in range(nb):
        r = reward[b]
        x = r - v_prev[b] if failure[b] else r + gamma * v[b] - v_prev[b]
        n = run_prev[b] + 1 if failure[b] else 0
        inside = hold and n > patience
        vr = v_ref_prev[b] if n > 1 else v_prev[b]
        if inside:
            x = r - vr
        if start.size and start[b]:
            x, inside, n, vr = 0.0, False, 0, v[b]
        r_hat[b], run[b], in_run[b], v_ref[b] = x, n, inside, vr
    return r_hat, run, in_run, v_ref
