"""``FixedGaitController.act`` compiled with numba: the group clock robot by robot.

Integer and boolean logic only, so the same result as the NumPy code by construction:
a robot's group advances while its group is done (every member landed after its swing,
or no member in the gait), at most once per group and once more, as the NumPy loop,
which stops when no robot's group is done (a robot whose group is not done is left as
it is by later rounds). ``walk``: many steps of the gait on the simulator in one loop
(``FixedGaitController.compiled_steps``). Compiled on first use and cached beside this
file.
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.robot.compiled_walk_jit import full_stroke, record_state, sim_step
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


@numba.njit(cache=True)
def walk(n_steps, state, masks, group, phase, request_all, sim_t, rec_t, row0, recording):  # noqa: ANN001, ANN201, PLR0913
    """``n_steps`` >= 1 steps of ``act`` and ``Simulator.step`` (no events in them) from
    ``state`` (``compiled_walk_jit``'s tuple), every leg asking for a search if
    ``request_all``, each step's state written into row ``row0`` + k of the recorder's
    arrays ``rec_t`` if ``recording``; the group clock advanced in place. Returns the
    state after the last step."""
    nb, n = state[1].shape
    request = np.full((nb, n), request_all, dtype=np.bool_)
    no_reserve, window = np.zeros(nb), full_stroke(nb, sim_t)
    for step in range(n_steps):
        desired = np.empty((nb, n), dtype=np.int8)
        act(masks, group, phase, state[1], state[2], state[4], desired)
        state = sim_step(state, desired, request, request_all, no_reserve, False, window, sim_t)
        if recording:
            record_state(rec_t, row0 + step, state)
    return state
