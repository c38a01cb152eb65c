"""``lifting.priority_lift`` compiled with numba: robot by robot in one loop, bit for bit
the NumPy code (comparisons and the stability kernel's arithmetic, in the same order; the
legs' order by a stable insertion sort, which gives a stable sort's one result).
Compiled on first use and cached beside this file (numba's ``cache=True``).
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.robot.stability import exceeds_row

SUPPORT, CANDIDATE, DESCEND, RECOVER = -2, -1, 1, 2
_EPS = 1e-12


@numba.njit(cache=True)
def priority_lift_jit(wish, share, mode, contact, tip_x, px, py, aep, need, pi, pj, others):  # noqa: ANN001, ANN201, PLR0913
    """Desired modes (B, n) int8, as ``lifting.priority_lift``: ``aep`` and ``need``
    (the margin plus the guard) (B,) each, the feet's x and y (B, n) each."""
    nb, n = wish.shape
    out = np.empty((nb, n), dtype=np.int8)
    base = np.empty(n, dtype=np.bool_)
    free = np.empty(n, dtype=np.bool_)
    pool = np.empty(n, dtype=np.bool_)
    lift = np.empty(n, dtype=np.bool_)
    sup = np.empty(n, dtype=np.bool_)
    key = np.empty(n)
    order = np.empty(n, dtype=np.int64)
    for b in range(nb):
        any_cand, swinging = False, False
        for i in range(n):
            m = mode[b, i]
            stance = m == SUPPORT or m == CANDIDATE
            swinging |= m == RECOVER or m == DESCEND
            base[i] = stance and contact[b, i]
            at_aep = tip_x[b, i] >= aep[b] - _EPS
            free[i] = base[i] and not at_aep
            o = SUPPORT if stance and wish[b, i] == CANDIDATE and at_aep else wish[b, i]
            out[b, i] = o
            pool[i] = free[i] and o == CANDIDATE
            any_cand |= pool[i]
        stuck = not swinging and not any_cand
        any_pool = False
        for i in range(n):
            if stuck:
                pool[i] = free[i]
            any_pool |= pool[i]
        if not any_pool:
            continue
        for i in range(n):
            sup[i] = base[i] and not pool[i]
        if exceeds_row(px[b], py[b], sup, need[b], pi, pj, others) and not stuck:
            continue  # every candidate may lift: the order is moot
        for i in range(n):  # the pool in descending share, ties by leg (a stable sort)
            key[i] = -share[b, i] if pool[i] else np.inf
            order[i] = i
            lift[i] = False
        for i in range(1, n):
            j = i
            while j > 0 and key[order[j - 1]] > key[order[j]]:
                order[j - 1], order[j] = order[j], order[j - 1]
                j -= 1
        for k in range(n):
            leg = order[k]
            if not pool[leg]:
                continue
            for i in range(n):
                sup[i] = base[i] and not (lift[i] or i == leg)
            lift[leg] = exceeds_row(px[b], py[b], sup, need[b], pi, pj, others)
        for i in range(n):
            if pool[i]:
                out[b, i] = CANDIDATE if lift[i] else SUPPORT
    return out
