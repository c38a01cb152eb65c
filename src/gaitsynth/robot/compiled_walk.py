"""What a compiled loop over many simulator steps (``compiled_walk_jit``) needs from Python
and leaves behind: whether the simulator is covered, how many steps come before the next
event (a lost leg, which the step by step code takes), the state as the kernels hold it
(a tuple of writeable C-ordered copies), the ``HexapodState`` after the loop, and
stand-ins for the recorder's rows where nothing is recorded. Used by the controllers'
``compiled_steps`` (``synth.session``, ``gaits.fixed``), which ``runner.run`` asks.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from gaitsynth.robot import stability
from gaitsynth.robot.simulator import HexapodState, Simulator


class Rows(Protocol):
    """What a compiled loop records into (``trace.Recorder``: its next rows)."""

    def rows(self, n: int, extras: tuple[str, ...]) -> tuple[int, tuple[np.ndarray, ...]]: ...


def simulator_covered(sim: Simulator, state: HexapodState) -> bool:
    """Whether the compiled loops step ``sim`` from ``state`` as ``Simulator.step``
    would: numba there (``GAITSYNTH_JIT`` not 0), a plain ``Simulator``, a state of the
    batch's shape."""
    return stability.USE_JIT and type(sim) is Simulator and state.mode.ndim == 2


def steps_before_event(sim: Simulator, step: int) -> int | None:
    """How many steps from ``step`` on have no event (None: none ever again)."""
    later = [ev.step - step for ev in sim.events if ev.step >= step]
    return min(later) if later else None


def room(sim: Simulator, state: HexapodState, steps: int) -> int:
    """How many of the next ``steps`` steps from ``state`` a compiled loop may take."""
    free = steps_before_event(sim, state.step)
    return steps if free is None else min(steps, free)


def own(a: np.ndarray, dtype: type) -> np.ndarray:
    """A writeable C-ordered copy (the kernels' arrays, typed alike every step)."""
    return np.array(a, dtype=dtype, order="C")


def state_tuple(state: HexapodState) -> tuple:
    """``state`` as the kernels hold it (``compiled_walk_jit``: its fields, then the
    search phases and targets and whether a search is under way), in copies (a loop
    never writes the caller's arrays)."""
    b, n = state.mode.shape
    searching = state.search is not None
    phases = own(state.search, np.int8) if searching else np.zeros((b, n), np.int8)
    targets = own(state.search_x, float) if state.search_x is not None else np.zeros((b, n))
    return (own(state.tip, float), own(state.mode, np.int8), own(state.contact, np.bool_),
            own(state.body_x, float), own(state.disabled, np.bool_),
            own(state.blocked, np.bool_), own(state.tip_velocity, float),
            own(state.speed, float), own(state.cm, float), own(state.sm, float), phases,
            targets, searching)  # fmt: skip


def next_state(out: tuple, state: HexapodState, steps: int) -> HexapodState:
    """The ``HexapodState`` a loop's state tuple ``out`` is, ``steps`` after ``state``
    (its lost legs ``state``'s: no event in a loop), as ``simulator_jit.step_compiled``
    makes it (the search's phases and targets only while one is under way)."""
    tip, mode, contact, body_x, _, blocked, vel, speed, cm, sm, ph, tx, srch = out
    return HexapodState(tip=tip, mode=mode, contact=contact, body_x=body_x,
                        disabled=state.disabled, blocked=blocked, tip_velocity=vel,
                        speed=speed, cm=cm, sm=sm, step=state.step + steps,
                        search=ph if srch else None, search_x=tx if srch else None,
                        swing_end=None)  # fmt: skip


def no_rows(b: int, n: int, signals: int) -> tuple[np.ndarray, ...]:
    """Stand-ins of ``Recorder.rows``'s arrays (one row each) for a loop that records
    nothing, with ``signals`` extras."""
    f, i8, flag = np.empty((1, b)), np.empty((1, b, n), np.int8), np.empty((1, b, n), np.bool_)
    tip = np.empty((1, b, n, 3))
    return (f, f, f, f, i8, flag, tip, tip, flag, flag, np.empty((1, b, n))) + (f,) * signals
