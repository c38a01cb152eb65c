"""A plain NumPy reference of the fixed gaits' group clock (``gaits.fixed.act``), for
tests only: every robot's clock advanced in rounds, the batch at once, until no robot's
group is done."""

from __future__ import annotations

import numpy as np

SUPPORT, CANDIDATE, DESCEND, RECOVER = -2, -1, 1, 2
LIFT, SWING = 0, 1


def act(
    masks: np.ndarray,
    group: np.ndarray,
    phase: np.ndarray,
    mode: np.ndarray,
    contact: np.ndarray,
    off: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The desired modes (B, n) int8 and each robot's group and phase (B,) after them,
    from the pattern's group masks (G, n), the groups and phases (B,) before, and the
    legs' modes, contacts and whether they are out of the gait (B, n). A group is done
    when every member landed after its swing, or has no member in the gait (skipped)."""
    group, phase = group.copy(), phase.copy()
    for _ in range(len(masks) + 1):
        members = masks[group] & ~off
        lifted = (mode == RECOVER) | (mode == DESCEND)
        landed = members & ((mode == SUPPORT) | (mode == CANDIDATE) | (lifted & contact))
        all_lifted = np.all(~members | (lifted & ~contact), axis=1)
        all_landed = np.all(~members | landed, axis=1)
        empty = ~members.any(axis=1)
        phase = np.where((phase == LIFT) & all_lifted & ~empty, SWING, phase)
        done = ((phase == SWING) & all_landed) | empty
        if not done.any():
            break
        group = np.where(done, (group + 1) % len(masks), group)
        phase = np.where(done, LIFT, phase)
    lift_now = masks[group] & ~off & (phase == LIFT)[:, None]
    stance = (mode == SUPPORT) | (mode == CANDIDATE)
    desired = np.where(stance, np.where(lift_now, CANDIDATE, SUPPORT), mode)
    return desired.astype(np.int8), group, phase
