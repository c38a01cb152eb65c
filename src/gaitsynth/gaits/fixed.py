"""Fixed periodic gaits run as the thesis's classical controllers (section 5.3).

The current group lifts (its legs are asked for mode -1 and become 2 once the
others alone are stable), swings to the AEP (mode 2 -> 1 there), and descends
until contact; as soon as every leg of the group has touched down, the next group
of the pattern lifts.  A tip that finds no ground keeps the pattern waiting: this
is how the fixed tripod gets stuck over a hole deeper than its legs reach.

The stroke is set by the starting tip positions (``stroke``, default Sd, ending at
the AEP): under the velocity law the swing legs' forward travel is the stance legs'
backward travel, so the gait keeps it.

The group clock (``act``) and many steps of the gait on the simulator (``walk``) are
kernels (numba, compiled on first use and cached beside this file).
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.gaits.patterns import PATTERNS, GaitPattern
from gaitsynth.robot import compiled_walk
from gaitsynth.robot.compiled_walk import full_stroke, record_state, sim_step, straight_plan
from gaitsynth.robot.controller import Action
from gaitsynth.robot.simulator import CANDIDATE, DESCEND, RECOVER, SUPPORT, HexapodState, Simulator

_LIFT, _SWING = 0, 1


class FixedGaitController:
    """A fixed wave gait: tripod, tetrapod or one-leg wave (see ``gaitsynth.gaits.patterns``)."""

    def __init__(
        self,
        pattern: GaitPattern | str,
        search_holes: bool = False,
        stroke: float | None = None,
        command: np.ndarray | None = None,
    ) -> None:
        self.pattern = PATTERNS[pattern] if isinstance(pattern, str) else pattern
        self.name = self.pattern.name
        #: stroke of the gait, m (default: the robot's Sd); it ends at the AEP
        self.stroke = stroke
        #: ask the simulator to search for ground when a foot finds none (off: the thesis's
        #: classical controller, which waits for good)
        self.search_holes = search_holes
        #: the body velocity command, (3,) or (B, 3): vx, vy m/s, yaw rate rad/s, body frame
        #: (None: straight ahead, the thesis's walk); a path follower sets it every step
        self.command = None if command is None else np.asarray(command, dtype=float)
        self._groups: list[np.ndarray] = []
        self._group: np.ndarray = np.zeros(0, dtype=int)
        self._phase: np.ndarray = np.zeros(0, dtype=int)

    def initial_tip_x(self, sim: Simulator, batch: int, rng: np.random.Generator) -> np.ndarray:
        return np.tile(self.pattern.initial_tip_x(sim.robot, self.stroke), (batch, 1))

    def reset(self, sim: Simulator, state: HexapodState) -> None:
        n = sim.robot.n_legs
        self._groups = self.pattern.group_indices(sim.robot)
        self._masks = np.zeros((len(self._groups), n), dtype=bool)
        for g, idx in enumerate(self._groups):
            self._masks[g, idx] = True
        self._group = np.zeros(state.batch, dtype=np.int64)
        self._phase = np.full(state.batch, _LIFT, dtype=np.int64)

    def compiled_steps(
        self,
        sim: Simulator,
        state: HexapodState,
        steps: int,
        recorder: compiled_walk.Rows | None = None,
    ) -> tuple[HexapodState, int]:
        """Up to ``steps`` steps of this gait on ``sim`` from ``state`` in one compiled loop
        (``walk``: the bits of ``act`` and ``Simulator.step`` step by step), recorded into
        ``recorder`` if given, stopping before an event: the state after them and how many
        were taken (0: not covered, the caller steps; ``runner.run`` asks)."""
        steps = compiled_walk.room(sim, state, steps)
        ok = type(self) is FixedGaitController and self._group.size == state.batch > 0
        ok = ok and state.swing_end is None  # (a gait stroke's, which it never asks for)
        ok = ok and self.command is None and state.body_y is None and state.body_yaw is None
        if steps < 1 or not ok:
            return state, 0
        c = np.ascontiguousarray
        self._group = c(self._group, dtype=np.int64)  # advanced in place, as by ``act``
        self._phase = c(self._phase, dtype=np.int64)
        b, n = state.mode.shape
        row0, rows = (
            (0, compiled_walk.no_rows(b, n, 0)) if recorder is None else recorder.rows(steps, ())
        )
        out = walk(steps, compiled_walk.state_tuple(state), c(self._masks), self._group,
                   self._phase, self.search_holes, sim.tables(), rows, row0,
                   recorder is not None)  # fmt: skip
        return compiled_walk.next_state(out, state, steps), steps

    def act(self, state: HexapodState) -> Action:
        """The desired modes: the current group's stance legs asked for mode -1 until the
        group has lifted, the others' modes kept; the group clock advanced in place."""
        search = np.ones(state.mode.shape, bool) if self.search_holes else None
        c = np.ascontiguousarray
        self._group = c(self._group, dtype=np.int64)
        self._phase = c(self._phase, dtype=np.int64)
        desired = np.empty(state.mode.shape, np.int8)
        act(self._masks, self._group, self._phase, c(state.mode, dtype=np.int8),
            c(state.contact, dtype=bool), c(state.disabled, dtype=bool), desired)  # fmt: skip
        return Action(modes=desired, search=search, command=self.command)


# ----- the kernels ---------------------------------------------------------------------------
@numba.njit(cache=True)
def act(masks, group, phase, mode, contact, off, desired):  # noqa: ANN001, ANN201
    """The desired modes into ``desired`` (B, n) int8, each robot's group (B,) and phase
    (B,) advanced in place, from the pattern's group masks (G, n) and the legs' modes,
    contacts and whether they are out of the gait (B, n). A robot's group advances while
    it is done (every member landed after its swing, or no member in the gait: a group
    out of the gait is skipped), at most once per group and once more. (Filled rather
    than returned: numba boxes a returned array at about a microsecond.)"""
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
    ``state`` (``compiled_walk.state_tuple``), every leg asking for a search if
    ``request_all``, each step's state written into row ``row0`` + k of the recorder's
    arrays ``rec_t`` if ``recording``; the group clock advanced in place. Returns the
    state after the last step."""
    nb, n = state[1].shape
    request = np.full((nb, n), request_all, dtype=np.bool_)
    no_reserve, window = np.zeros(nb), full_stroke(nb, sim_t)
    no_push, no_relocation = no_reserve, np.full((nb, n), np.nan)  # a fixed gait never stalls
    plan = straight_plan(nb, n)
    for step in range(n_steps):
        desired = np.empty((nb, n), dtype=np.int8)
        act(masks, group, phase, state[1], state[2], state[4], desired)
        state = sim_step(state, desired, request, request_all, no_reserve, window, sim_t, plan,
                         no_push, no_relocation, False)  # fmt: skip
        if recording:
            record_state(rec_t, row0 + step, state)
    return state
