"""Which legs lift: the thesis's joint check, or one leg at a time in task-share order.

The thesis (section 3.2.1) lifts every swing candidate (mode -1) together if the mode
-2 legs alone keep static stability, and none otherwise. Without the GMM's noise that
rule deadlocks: three or four legs wish to lift, the others alone would not hold the
CoG, so none lifts, the body stops (eq. 3.39) and the rules keep wishing the same.
``priority_lift`` resolves the conflict in the synthesizer, before the simulator's
check: the candidates lift one at a time in descending task share M (the most urgent
wish first), each only if the stance legs left still hold the CoG; the others keep
supporting (-2). Two more cases the thesis leaves to the noise:

* a stance leg at its AEP does not lift: its swing would have length zero, and it
  lands where it rose, over and over (mode 2 turns 1 at the AEP at once);
* when no leg swings and none wishes to lift (every M below T(-2,-1)), the body does
  not move and no rule changes its wish, so every stance leg becomes a candidate and
  the same order decides.

The task shares still decide everything; they now decide an order as well as a
threshold, so the learned consequents shape which legs go first. docs/decisions/priority-lift.md.
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.robot import stability
from gaitsynth.robot.stability import exceeds_row

SUPPORT, CANDIDATE, DESCEND, RECOVER = -2, -1, 1, 2
GUARD = 1e-9  #: the simulator's guard: a CoG on the boundary (to rounding) is not stable
_EPS = 1e-12


def priority_lift(
    wish: np.ndarray,
    share: np.ndarray,
    mode: np.ndarray,
    contact: np.ndarray,
    tip_x: np.ndarray,
    feet_xy: np.ndarray,
    aep: float | np.ndarray,
    margin: float | np.ndarray = 0.0,
) -> np.ndarray:
    """Desired modes (B, n) with lift conflicts resolved in task-share order.

    ``wish`` (B, n): the modes the task shares ``share`` (B, n) ask for; ``mode``,
    ``contact``, ``tip_x`` (B, n): the legs' state (tip x in leg frames, m);
    ``feet_xy`` (B, n, 2): horizontal body-frame foot positions, m; ``aep``: where
    swings end, m (scalar, or (B, 1): one per robot);
    ``margin`` (scalar or (B,)): the stability margin Sm (m) the stance legs left must
    keep (> margin).
    Only stance legs in contact are changed; they come out -2 or -1.
    """
    wish = np.asarray(wish)
    b, n = wish.shape
    m, a = np.asarray(margin, dtype=float), np.asarray(aep, dtype=float).reshape(-1)
    # scalars as rows by np.full (np.broadcast_to costs 4 us a call): the same values
    need = np.full(b, float(m) + GUARD) if m.ndim == 0 else np.broadcast_to(m, (b,)) + GUARD
    aep_b = np.full(b, float(a[0])) if a.size == 1 else np.broadcast_to(a, (b,))
    c = np.ascontiguousarray
    return priority_lift_jit(
        c(wish, dtype=np.int8), c(share, dtype=float), c(mode, dtype=np.int8),
        c(contact, dtype=bool), c(tip_x, dtype=float), c(feet_xy[..., 0], dtype=float),
        c(feet_xy[..., 1], dtype=float), c(aep_b), need,
        *stability.pairs(n), stability.others(n),
    )  # fmt: skip


@numba.njit(cache=True)
def priority_lift_jit(wish, share, mode, contact, tip_x, px, py, aep, need, pi, pj, others):  # noqa: ANN001, ANN201, PLR0913
    """Desired modes (B, n) int8, as ``priority_lift`` decides them, robot by robot: ``aep``
    and ``need`` (the margin plus the guard) (B,) each, m; the feet's body-frame x and y
    (B, n) each, m; ``pi``, ``pj``, ``others``: the feet's ordered pairs (the stability
    kernel's tables). The legs' order by a stable insertion sort (a stable sort's one
    result)."""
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


def guarded_lifts(
    desired: np.ndarray,
    mode: np.ndarray,
    contact: np.ndarray,
    disabled: np.ndarray,
    tip_x: np.ndarray,
    feet_xy: np.ndarray,
    aep: float | np.ndarray,
) -> np.ndarray:
    """Desired modes (B, n) after a switch to the rule base of the legs left
    (docs/decisions/switch-lift-guard.md): a stance leg asked to lift (-1) that is not
    the rearmost stance leg keeps supporting (-2) if, with it and every swinging leg
    landed at the AEP and the other stance legs where they are, the rearmost other
    stance leg could not lift (the legs left without it would not hold the CoG: it
    would reach its PEP, the body would stop, and no leg could swing it free); then a
    robot whose legs all stand and none asks to lift lifts its stance legs rearmost
    first, each while the others hold the CoG (``priority_lift`` in the order -x).
    ``feet_xy`` (B, n, 2): body-frame foot positions, m; ``tip_x`` (B, n): leg-frame
    tip x, m; ``aep``: where swings end, m (scalar or (B,) / (B, 1))."""
    b, n = desired.shape
    a = np.asarray(aep, dtype=float).reshape(-1)
    aep_b = np.full(b, float(a[0])) if a.size == 1 else np.ascontiguousarray(a)
    c = np.ascontiguousarray
    out = guard_jit(c(desired, dtype=np.int8), c(mode, dtype=np.int8), c(contact, dtype=bool),
                    c(disabled, dtype=bool), c(tip_x, dtype=float),
                    c(feet_xy[..., 0] - tip_x, dtype=float), c(feet_xy[..., 1], dtype=float),
                    aep_b, np.full(b, GUARD), *stability.pairs(n), stability.others(n))  # fmt: skip
    on = ~np.asarray(disabled, dtype=bool)
    stance = ((mode == SUPPORT) | (mode == CANDIDATE)) & contact & on
    stalled = np.all(~on | stance, axis=1) & np.all(~on | (out == SUPPORT), axis=1)
    if not stalled.any():
        return out
    wish = np.where(stance, CANDIDATE, out).astype(np.int8)
    first = priority_lift(wish, -np.asarray(tip_x, dtype=float), mode, contact, tip_x, feet_xy,
                          aep_b)  # fmt: skip
    return np.where(stalled[:, None], first, out).astype(np.int8)


@numba.njit(cache=True)
def guard_jit(desired, mode, contact, off, tip_x, ox, py, aep, need, pi, pj, others):  # noqa: ANN001, ANN201, PLR0913
    """``guarded_lifts``' lookahead, robot by robot: ``ox`` (B, n) the feet's body-frame
    x less their tip x (the leg frames' x), ``py`` (B, n) their body-frame y, ``aep`` and
    ``need`` (B,), m; ``pi``, ``pj``, ``others``: the stability kernel's tables."""
    nb, n = desired.shape
    out = desired.copy()
    stance = np.empty(n, dtype=np.bool_)
    sup = np.empty(n, dtype=np.bool_)
    px = np.empty(n)
    for b in range(nb):
        for i in range(n):
            m = mode[b, i]
            stance[i] = (m == SUPPORT or m == CANDIDATE) and contact[b, i] and not off[b, i]
        for i in range(n):
            if not (stance[i] and desired[b, i] == CANDIDATE):
                continue
            j, xj = -1, np.inf
            for k in range(n):
                if stance[k] and k != i and tip_x[b, k] < xj:
                    j, xj = k, tip_x[b, k]
            if j < 0 or tip_x[b, i] <= xj:
                continue  # the rearmost may always go
            for k in range(n):
                landed = k == i or not stance[k]
                px[k] = ox[b, k] + (aep[b] if landed else tip_x[b, k])
                sup[k] = not off[b, k] and k != j
            if not exceeds_row(px, py[b], sup, need[b], pi, pj, others):
                out[b, i] = SUPPORT
    return out
