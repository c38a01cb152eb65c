"""Fixed periodic gaits run as the thesis's classical controllers (section 5.3).

The current group lifts (its legs are asked for mode -1 and become 2 once the
others alone are stable), swings to the AEP (mode 2 -> 1 there), and descends
until contact; as soon as every leg of the group has touched down, the next group
of the pattern lifts.  A tip that finds no ground keeps the pattern waiting: this
is how the fixed tripod gets stuck over a hole deeper than its legs reach.

The stroke is set by the starting tip positions (``stroke``, default Sd, ending at
the AEP): under the velocity law the swing legs' forward travel is the stance legs'
backward travel, so the gait keeps it.
"""

from __future__ import annotations

import numpy as np

from gaitsynth.gaits.patterns import PATTERNS, GaitPattern
from gaitsynth.robot import compiled_walk, stability
from gaitsynth.robot.controller import Action
from gaitsynth.robot.simulator import CANDIDATE, DESCEND, RECOVER, SUPPORT, HexapodState, Simulator

_LIFT, _SWING = 0, 1


class FixedGaitController:
    """A fixed wave gait: tripod, tetrapod or one-leg wave (see ``gaitsynth.gaits.patterns``)."""

    def __init__(
        self, pattern: GaitPattern | str, search_holes: bool = False, stroke: float | None = None
    ) -> None:
        self.pattern = PATTERNS[pattern] if isinstance(pattern, str) else pattern
        self.name = self.pattern.name
        #: stroke of the gait, m (default: the robot's Sd); it ends at the AEP
        self.stroke = stroke
        #: ask the simulator to search for ground when a foot finds none (off: the thesis's
        #: classical controller, which waits for good)
        self.search_holes = search_holes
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
        (``fixed_jit.walk``: the same bits), recorded into ``recorder`` if given, stopping
        before an event: the state after them and how many were taken (0: not covered,
        the caller steps; ``runner.run`` asks)."""
        steps = compiled_walk.room(sim, state, steps)
        ok = type(self) is FixedGaitController and self._group.size == state.batch > 0
        ok = ok and state.swing_end is None  # (a gait stroke's, which it never asks for)
        if steps < 1 or not (ok and compiled_walk.simulator_covered(sim, state)):
            return state, 0
        fixed_jit = stability.kernels("gaitsynth.gaits.fixed_jit")
        sim_jit = stability.kernels("gaitsynth.robot.simulator_jit")

        c = np.ascontiguousarray
        self._group = c(self._group, dtype=np.int64)  # advanced in place, as by ``act``
        self._phase = c(self._phase, dtype=np.int64)
        b, n = state.mode.shape
        row0, rows = (
            (0, compiled_walk.no_rows(b, n, 0)) if recorder is None else recorder.rows(steps, ())
        )
        out = fixed_jit.walk(steps, compiled_walk.state_tuple(state), c(self._masks),
                             self._group, self._phase, self.search_holes, sim_jit._tables(sim),
                             rows, row0, recorder is not None)  # fmt: skip
        return compiled_walk.next_state(out, state, steps), steps

    def act(self, state: HexapodState) -> Action:
        search = np.ones(state.mode.shape, bool) if self.search_holes else None
        if stability.USE_JIT:  # the group clock compiled (gaits.fixed_jit): the same result
            fixed_jit = stability.kernels("gaitsynth.gaits.fixed_jit")

            c = np.ascontiguousarray
            # the group clock is the controller's own: advanced in place
            self._group = c(self._group, dtype=np.int64)
            self._phase = c(self._phase, dtype=np.int64)
            desired = np.empty(state.mode.shape, np.int8)
            fixed_jit.act(self._masks, self._group, self._phase, c(state.mode, dtype=np.int8),
                          c(state.contact, dtype=bool), c(state.disabled, dtype=bool),
                          desired)  # fmt: skip
            return Action(modes=desired, search=search)
        mode, contact, off = state.mode, state.contact, state.disabled
        for _ in range(len(self._groups) + 1):
            members = self._masks[self._group] & ~off  # (B, n)
            lifted = (mode == RECOVER) | (mode == DESCEND)
            landed = members & ((mode == SUPPORT) | (mode == CANDIDATE) | (lifted & contact))
            all_lifted = np.all(~members | (lifted & ~contact), axis=1)
            all_landed = np.all(~members | landed, axis=1)
            # a group with every leg out of the gait is skipped
            empty = ~members.any(axis=1)
            to_swing = (self._phase == _LIFT) & all_lifted & ~empty
            self._phase = np.where(to_swing, _SWING, self._phase)
            done = ((self._phase == _SWING) & all_landed) | empty
            if not done.any():
                break
            self._group = np.where(done, (self._group + 1) % len(self._groups), self._group)
            self._phase = np.where(done, _LIFT, self._phase)
        members = self._masks[self._group] & ~off
        lift_now = members & (self._phase == _LIFT)[:, None]
        stance = (mode == SUPPORT) | (mode == CANDIDATE)
        desired = np.where(stance, np.where(lift_now, CANDIDATE, SUPPORT), mode)
        # a landed tip of the swinging group stays in mode 1 so contact makes it -2
        return Action(modes=desired.astype(np.int8), search=search)
