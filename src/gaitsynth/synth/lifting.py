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
* when no leg swings and none wishes to lift (every M below T(-2,-1)), or none of
  those that wish can, the body does not move and no rule changes its wish, so every
  stance leg becomes a candidate and the same order decides;
* when even then no leg can lift, the gait has stalled (``stalled``): the synthesizer
  asks the simulator to move the body on its stance legs (a stance shift,
  ``SynthesizerConfig.stance_shift``) until one can.

The task shares still decide everything; they now decide an order as well as a
threshold, so the learned consequents shape which legs go first. docs/decisions/priority-lift.md.
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.robot import stability
from gaitsynth.robot.stability import edge_margin_row, exceeds_row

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
    hold: np.ndarray | None = None,
) -> np.ndarray:
    """Desired modes (B, n) with lift conflicts resolved in task-share order.

    ``wish`` (B, n): the modes the task shares ``share`` (B, n) ask for; ``mode``,
    ``contact``, ``tip_x`` (B, n): the legs' state (tip x in leg frames, m);
    ``feet_xy`` (B, n, 2): horizontal body-frame foot positions, m; ``aep``: where
    swings end, m (scalar, or (B, 1): one per robot);
    ``margin`` (scalar or (B,)): the stability margin Sm (m) the stance legs left must
    keep (> margin); ``hold`` (B, n) bool, optional: legs that keep supporting
    (a stalled gait's feet that stepped back, ``hold_after_steps``: they land, -> 1).
    Only stance legs in contact and held legs are changed; stance legs come out -2 or -1.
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
        np.zeros((b, n), np.bool_) if hold is None else c(hold, dtype=np.bool_),
    )  # fmt: skip


@numba.njit(cache=True)
def priority_lift_jit(wish, share, mode, contact, tip_x, px, py, aep, need, pi, pj, others,  # noqa: ANN001, ANN201, PLR0913
                      hold):  # fmt: skip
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
            at_aep = tip_x[b, i] >= aep[b] - _EPS or hold[b, i]  # (held: as if at the AEP)
            free[i] = base[i] and not at_aep
            o = SUPPORT if stance and wish[b, i] == CANDIDATE and at_aep else wish[b, i]
            if hold[b, i] and (m == RECOVER or m == DESCEND):
                o = DESCEND  # a held foot stepping back lands and stays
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
        lifted = _lift_in_order(px[b], py[b], base, pool, share[b], need[b], pi, pj, others,
                                key, order, lift, sup)
        if not lifted and not swinging and not stuck:
            # the legs that wish to lift cannot, and none swings: the body stands for
            # good (eq. 3.39 moves it only with swings), so every free stance leg joins
            for i in range(n):
                pool[i] = free[i]
            _lift_in_order(px[b], py[b], base, pool, share[b], need[b], pi, pj, others,
                           key, order, lift, sup)
        for i in range(n):
            if pool[i]:
                out[b, i] = CANDIDATE if lift[i] else SUPPORT
    return out


@numba.njit(cache=True)
def _lift_in_order(px, py, base, pool, share, need, pi, pj, others, key, order, lift, sup):  # noqa: ANN001, ANN202, PLR0913
    """Lift the ``pool`` legs one at a time in descending ``share`` (ties by leg: a stable
    insertion sort), each while the stance legs left keep the CoG by ``need`` m; sets
    ``lift`` (n,) and returns whether any leg lifts. ``key``, ``order``, ``sup``: scratch."""
    n = pool.size
    for i in range(n):
        key[i] = -share[i] if pool[i] else np.inf
        order[i] = i
        lift[i] = False
    for i in range(1, n):
        j = i
        while j > 0 and key[order[j - 1]] > key[order[j]]:
            order[j - 1], order[j] = order[j], order[j - 1]
            j -= 1
    anyl = False
    for k in range(n):
        leg = order[k]
        if not pool[leg]:
            continue
        for i in range(n):
            sup[i] = base[i] and not (lift[i] or i == leg)
        lift[leg] = exceeds_row(px, py, sup, need, pi, pj, others)
        anyl |= lift[leg]
    return anyl


def stalled(desired: np.ndarray, mode: np.ndarray, disabled: np.ndarray) -> np.ndarray:
    """(B,) bool: the robots whose gait stalled: every leg in the gait in a stance mode
    and none asked to lift (``desired`` (B, n) after ``priority_lift``, which lifts any
    free stance leg the others can spare): by eq. 3.39 the body moves only with swings,
    so it would stand for good. ``Simulator.step``'s ``push`` then moves the body on its
    stance legs until a leg may lift (docs/decisions/stance-shift.md)."""
    out = np.empty(desired.shape[0], dtype=np.bool_)
    c = np.ascontiguousarray
    stalled_jit(c(desired, dtype=np.int8), c(mode, dtype=np.int8), c(disabled, dtype=np.bool_), out)
    return out


@numba.njit(cache=True)
def stalled_jit(desired, mode, disabled, out):  # noqa: ANN001, ANN201
    """``stalled`` into ``out`` (B,), robot by robot."""
    nb, n = desired.shape
    for b in range(nb):
        s, legs = True, 0
        for i in range(n):
            if disabled[b, i]:
                continue
            legs += 1
            m = mode[b, i]
            s &= (m == SUPPORT or m == CANDIDATE) and desired[b, i] != CANDIDATE
        out[b] = s and legs > 0


def steps_back(
    stall: np.ndarray,
    mode: np.ndarray,
    contact: np.ndarray,
    disabled: np.ndarray,
    tip_x: np.ndarray,
    feet_xy: np.ndarray,
    pep: float,
    stroke: float,
    margin: float = 0.0,
    held: np.ndarray | None = None,
) -> np.ndarray | None:
    """Where a stalled robot's feet step back (``Simulator.step``'s ``relocate``): (B, n)
    leg-frame x, m, NaN where none (None: no robot steps back). In each robot of
    ``stall`` (B,) whose body cannot move on, the rearmost stance leg (the least
    kinematic margin) must swing but the legs left would not hold the CoG; one other
    stance leg that the rest can spare steps back (by Sd/4, Sd/2 or to the PEP), the one
    and the distance that bring the CoG furthest inside the support of the legs left
    without the rearmost, if that is further than now (docs/decisions/stance-shift.md).
    ``feet_xy`` (B, n, 2) body-frame feet, m; ``margin``: the lift margin, m; ``held``
    (B, n): feet that stepped back already (neither the rearmost nor stepping again)."""
    if not stall.any():
        return None
    b, n = mode.shape
    out = np.full((b, n), np.nan)
    c = np.ascontiguousarray
    steps_back_jit(c(stall, dtype=np.bool_), c(mode, dtype=np.int8), c(contact, dtype=np.bool_),
                   c(disabled, dtype=np.bool_), c(tip_x, dtype=float),
                   c(feet_xy[..., 0], dtype=float), c(feet_xy[..., 1], dtype=float), float(pep),
                   float(stroke), float(margin) + GUARD, *stability.pairs(n),
                   stability.others(n),
                   np.zeros((b, n), np.bool_) if held is None else c(held, dtype=np.bool_),
                   out)  # fmt: skip
    return out if np.isfinite(out).any() else None


@numba.njit(cache=True)
def steps_back_jit(stall, mode, contact, off, tip_x, px, py, pep, stroke, need, pi, pj, others,  # noqa: ANN001, ANN201, PLR0913
                   held, out):  # fmt: skip
    """``steps_back`` into ``out`` (B, n) (NaN where none), robot by robot."""
    nb, n = mode.shape
    sup = np.empty(n, dtype=np.bool_)
    stance = np.empty(n, dtype=np.bool_)
    qx = np.empty(n)
    for b in range(nb):
        if not stall[b]:
            continue
        rear, xr = -1, np.inf
        for i in range(n):
            m = mode[b, i]
            stance[i] = (m == SUPPORT or m == CANDIDATE) and contact[b, i] and not off[b, i]
            if stance[i] and not held[b, i] and tip_x[b, i] < xr:
                rear, xr = i, tip_x[b, i]
        if rear < 0:
            continue
        for i in range(n):
            sup[i] = stance[i] and i != rear
            qx[i] = px[b, i]
        best = edge_margin_row(qx, py[b], sup, pi, pj, others) + 1e-6
        leg, to = -1, np.nan
        for k in range(n):
            if not stance[k] or k == rear or held[b, k] or tip_x[b, k] - pep < stroke / 8:
                continue
            for i in range(n):  # the rest must spare k while it steps
                sup[i] = stance[i] and i != k
            if not exceeds_row(px[b], py[b], sup, need, pi, pj, others):
                continue
            for i in range(n):
                sup[i] = stance[i] and i != rear
            for q in range(3):
                t = max(pep, tip_x[b, k] - stroke / 4) if q == 0 else pep
                if q == 1:
                    t = max(pep, tip_x[b, k] - stroke / 2)
                qx[k] = px[b, k] + (t - tip_x[b, k])
                s = edge_margin_row(qx, py[b], sup, pi, pj, others)
                qx[k] = px[b, k]
                if s > best:
                    best, leg, to = s, k, t
        if leg >= 0:
            out[b, leg] = to


@numba.njit(cache=True)
def stall_response(desired, mode, contact, off, tip, off_x, off_y, speed, held, pep, stroke,  # noqa: ANN001, ANN201, PLR0913
                   need, rho, pi, pj, others, push, relocate):  # fmt: skip
    """The stance shift of the robots whose gait stalled (``stalled``), one kernel for the
    synthesizer's step and its compiled loop: ``push`` (B,) set to ``rho`` m/s there (0
    elsewhere); where the last step's body ``speed`` (B,) was 0, the steps back
    (``steps_back``) into ``relocate`` (B, n) (NaN elsewhere, always reset) and ``held``
    (B, n) updated (``hold_after_steps``). ``tip`` (B, n, 3) leg-frame tips; ``off_x``,
    ``off_y`` (n,) the legs' body-frame offsets, m; ``need`` the lift margin plus the
    guard. Returns whether some foot steps back."""
    nb, n = desired.shape
    stall, still = np.empty(nb, dtype=np.bool_), np.empty(nb, dtype=np.bool_)
    stalled_jit(desired, mode, off, stall)
    relocate[:] = np.nan
    any_still = False
    for b in range(nb):
        push[b] = rho if stall[b] else 0.0
        still[b] = stall[b] and not speed[b] > 0.0  # the last shift went nowhere
        any_still |= still[b]
    if not any_still:
        return False
    tip_x, px, py = np.empty((nb, n)), np.empty((nb, n)), np.empty((nb, n))
    for b in range(nb):
        for i in range(n):  # the synthesizer's feet: offset + tip, as NumPy adds them
            tip_x[b, i] = tip[b, i, 0]
            px[b, i], py[b, i] = off_x[i] + tip[b, i, 0], off_y[i] + tip[b, i, 1]
    steps_back_jit(still, mode, contact, off, tip_x, px, py, pep, stroke, need, pi, pj, others,
                   held, relocate)  # fmt: skip
    hold_after_steps(held, still, relocate)
    stepping = False
    for b in range(nb):
        for i in range(n):
            stepping |= relocate[b, i] == relocate[b, i]
    return stepping


@numba.njit(cache=True)
def hold_after_steps(held, still, relocate):  # noqa: ANN001, ANN201
    """Update ``held`` (B, n) bool in place: a foot that steps back (``relocate`` finite)
    keeps supporting until another leg swings (the rearmost one it made room for); a
    robot whose body went nowhere (``still``) and whose feet find no step back lets its
    held feet go. ``still`` (B,) bool, ``relocate`` (B, n) (NaN: none)."""
    nb, n = held.shape
    for b in range(nb):
        for i in range(n):
            if relocate[b, i] == relocate[b, i]:
                held[b, i] = True
        if still[b]:
            found = False
            for i in range(n):
                found |= relocate[b, i] == relocate[b, i]
            if not found:
                for i in range(n):
                    held[b, i] = False


@numba.njit(cache=True)
def release_held(held, mode, disabled):  # noqa: ANN001, ANN201
    """Let a robot's held feet (``held`` (B, n) bool, in place) go once a leg that is not
    held swings (mode 2 or 1) or a held leg leaves the gait."""
    nb, n = held.shape
    for b in range(nb):
        go = False
        for i in range(n):
            m = mode[b, i]
            go |= (m == RECOVER or m == DESCEND) and not held[b, i] and not disabled[b, i]
            go |= held[b, i] and disabled[b, i]
        if go:
            for i in range(n):
                held[b, i] = False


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
    tables = (c(mode, dtype=np.int8), c(contact, dtype=bool), c(disabled, dtype=bool),
              c(tip_x, dtype=float), c(feet_xy[..., 0] - tip_x, dtype=float),
              c(feet_xy[..., 1], dtype=float), aep_b, np.full(b, GUARD),
              *stability.pairs(n), stability.others(n))  # fmt: skip
    out = guard_jit(c(desired, dtype=np.int8), *tables)
    on = ~np.asarray(disabled, dtype=bool)
    stance = ((mode == SUPPORT) | (mode == CANDIDATE)) & contact & on
    stalled = np.all(~on | stance, axis=1) & np.all(~on | (out == SUPPORT), axis=1)
    if not stalled.any():
        return out
    wish = np.where(stance, CANDIDATE, out).astype(np.int8)
    first = priority_lift(wish, -np.asarray(tip_x, dtype=float), mode, contact, tip_x, feet_xy,
                          aep_b)  # fmt: skip
    first = guard_jit(c(first, dtype=np.int8), *tables)  # none that would trap the rearmost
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
    going = np.empty(n, dtype=np.bool_)
    for b in range(nb):
        for i in range(n):
            m = mode[b, i]
            stance[i] = (m == SUPPORT or m == CANDIDATE) and contact[b, i] and not off[b, i]
            going[i] = False
        for i in range(n):
            if not (stance[i] and desired[b, i] == CANDIDATE):
                continue
            j, xj = -1, np.inf
            for k in range(n):
                if stance[k] and k != i and not going[k] and tip_x[b, k] < xj:
                    j, xj = k, tip_x[b, k]
            if j < 0 or tip_x[b, i] <= xj:
                going[i] = True
                continue  # the rearmost may always go
            for k in range(n):  # the legs already let go land at the AEP too
                landed = k == i or not stance[k] or going[k]
                px[k] = ox[b, k] + (aep[b] if landed else tip_x[b, k])
                sup[k] = not off[b, k] and k != j
            if not exceeds_row(px, py[b], sup, need[b], pi, pj, others):
                out[b, i] = SUPPORT
            else:
                going[i] = True
    return out
