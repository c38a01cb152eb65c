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

import numpy as np

from gaitsynth.robot import stability
from gaitsynth.robot.stability import margin_exceeds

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
    if stability.USE_JIT:  # the same bits, compiled (synth.lifting_jit)
        priority_lift_jit = stability.kernels("gaitsynth.synth.lifting_jit").priority_lift_jit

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
            *stability._pairs(n), stability._others(n),
        )  # fmt: skip
    stance = (mode == SUPPORT) | (mode == CANDIDATE)
    base = stance & contact  # the legs that carry the body now
    at_aep = tip_x >= aep - _EPS
    free = base & ~at_aep  # stance legs that have a swing to make
    out = np.where(stance & (wish == CANDIDATE) & at_aep, SUPPORT, wish)
    cand = free & (out == CANDIDATE)
    swinging = ((mode == RECOVER) | (mode == DESCEND)).any(axis=1)
    stuck = ~swinging & ~cand.any(axis=1)
    pool = np.where(stuck[:, None], free, cand)
    if not pool.any():
        return out.astype(np.int8)
    # the thesis's joint check first: if every candidate may lift, the order is moot
    # (each check below runs on the robots it decides for only: a robot's check reads its
    # own row alone, so the result is the same as over the whole batch, bit for bit)
    need = np.broadcast_to(np.asarray(margin, dtype=float), stuck.shape) + GUARD
    has = np.nonzero(pool.any(axis=1))[0]
    joint = margin_exceeds(feet_xy[has], base[has] & ~pool[has], need[has])
    rows = has[~(joint & ~stuck[has])]
    if not rows.size:
        return out.astype(np.int8)
    p, b, f, need = pool[rows], base[rows], feet_xy[rows], need[rows]
    order = np.argsort(-np.where(p, share[rows], -np.inf), axis=1, kind="stable")
    lift = np.zeros_like(p)
    r = np.arange(len(rows))
    for k in range(p.shape[1]):
        leg = order[:, k]
        i = np.nonzero(p[r, leg])[0]  # the robots whose k-th leg in the order may lift
        if not i.size:
            break
        trial = lift[i]
        trial[np.arange(i.size), leg[i]] = True
        lift[i, leg[i]] = margin_exceeds(f[i], b[i] & ~trial, need[i])
    sub = np.where(p & lift, CANDIDATE, np.where(p, SUPPORT, out[rows]))
    out = out.copy()
    out[rows] = sub
    return out.astype(np.int8)
