"""``FixedGaitController.act`` compiled with numba: the group clock robot by robot.

Integer and boolean logic only, so the same result as the NumPy code by construction:
a robot's group advances while its group is done (every member landed after its swing,
or no member in the gait), at most once per group and once more, as the NumPy loop,
which stops when no robot's group is done (a robot whose group is not done is left as
it is by later rounds). Compiled on first use and cached beside this file.
"""

from __future__ import annotations

import numba

from gaitsynth.robot.simulator import CANDIDATE, DESCEND, RECOVER, SUPPORT

_LIFT, _SWING = 0, 1


@numba.njit(cache=True)
def act(masks, group, phase, mode, contact, off, desired):  # noqa: ANN001, ANN201
    """The desired modes into ``desired`` (B, n) int8, each robot's group (B,) and phase
    (B,) advanced in place, from the pattern's group masks (G, n) and the legs' modes,
    contacts and whether they are out of the gait (B, n). (Filled rather than returned:
    numba boxes a returned array at about a microsecond.)"""
    n_groups = masks.shape[0]
    nb, n = mode.shape
    for b in range(nb):
        for _ in range(n_groups + 1):
            g = group[b]
            all_lifted, all_landed, empty = True, True, True
            for i in range(n):
                if masks[g, i] and not off[b, i]:
                    empty = False
                    m = mode[b, i]
                    lifted = m == RECOVER or m == DESCEND
                    if not (lifted and not contact[b, i]):
                        all_lifted = False
                    if not (m == SUPPORT or m == CANDIDATE or (lifted and contact[b, i])):
                        all_landed = False
            if phase[b] == _LIFT and all_lifted and not empty:
                phase[b] = _SWING
            if not ((phase[b] == _SWING and all_landed) or empty):
                break
            group[b] = (g + 1) % n_groups
            phase[b] = _LIFT
        g = group[b]
        for i in range(n):
            m = mode[b, i]
            if m == SUPPORT or m == CANDIDATE:
                lift_now = masks[g, i] and not off[b, i] and phase[b] == _LIFT
                desired[b, i] = CANDIDATE if lift_now else SUPPORT
            else:
                desired[b, i] = m
