"""Many simulator steps in one compiled loop: what the controllers' loops (``gaits.fixed``'s
``walk``, ``synth.session``'s) share. The state as the loops hold it, a tuple of writeable
C-ordered copies (tip, mode, contact, body x, disabled, blocked, tip velocity, speed, Cm,
Sm, search phases, search targets, whether a search is under way); ``sim_step``, the
simulator's step on it (``Simulator.step`` after its events: the same kernel on the same
operands); ``record_state``, ``Recorder.record``'s copy of it into its arrays' row; how
many steps come before the next event (a lost leg, which the step by step code takes);
and the ``HexapodState`` after a loop. The controllers' ``compiled_steps`` use them, which
``runner.run`` asks. Kernels compiled on first use and cached beside this file.
"""

from __future__ import annotations

from typing import Protocol

import numba
import numpy as np

from gaitsynth.robot.simulator import HexapodState, Simulator, step_jit


class Rows(Protocol):
    """What a compiled loop records into (``trace.Recorder``: its next rows)."""

    def rows(self, n: int, extras: tuple[str, ...]) -> tuple[int, tuple[np.ndarray, ...]]: ...


def steps_before_event(sim: Simulator, step: int) -> int | None:
    """How many steps from ``step`` on have no event (None: none ever again)."""
    later = [ev.step - step for ev in sim.events if ev.step >= step]
    return min(later) if later else None


def room(sim: Simulator, state: HexapodState, steps: int) -> int:
    """How many of the next ``steps`` steps from ``state`` a compiled loop may take (none
    while a working-space move waits for ``Simulator.step``)."""
    if getattr(sim, "respread_pending", False):
        return 0
    free = steps_before_event(sim, state.step)
    return steps if free is None else min(steps, free)


def own(a: np.ndarray, dtype: type) -> np.ndarray:
    """A writeable C-ordered copy (the kernels' arrays, typed alike every step)."""
    return np.array(a, dtype=dtype, order="C")


def state_tuple(state: HexapodState) -> tuple:
    """``state`` as the loops hold it (its fields, then the search phases and targets and
    whether a search is under way), in copies (a loop never writes the caller's
    arrays)."""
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
    (its lost legs ``state``'s: no event in a loop), as ``Simulator.step`` makes it (the
    search's phases and targets only while one is under way)."""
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


@numba.njit(cache=True, inline="always")
def sim_step(state, desired, request, request_all, reserve, window, sim_t, plan, push,  # noqa: ANN001, ANN201, PLR0913
             relocate, relocating):  # fmt: skip
    """The state after one ``Simulator.step`` (no event in it) under the desired modes
    (B, n) int8, every leg's search requests ``request`` (B, n) bool (all True where
    ``request_all``, else none), the travel reserve (B,) (zeros: none) and ``window``:
    each robot's AEP' and PEP' (B,) each (a gait stroke's, or the robot's AEP and PEP:
    ``full_stroke``); ``sim_t`` the simulator's tables (``Simulator.tables``). The search
    state as ``Simulator.step`` carries it: phases and targets read only while a search
    is under way (zeros else), targets written only where a request or search is.
    ``plan``: the body's y and yaw and the command's plan as ``step_jit`` takes them
    (``straight_plan``: the loops walk straight ahead, their poses' y and yaw 0);
    ``push`` (B,) m/s the stance shift's speed (zeros: none) and ``relocate`` (B, n) the
    feet's steps back (NaN: none), read where ``relocating`` (``Simulator.step``)."""
    tip, mode, contact, body_x, disabled, blocked, vel, speed, cm, sm, ph, tx, srch = state
    nb, n = mode.shape
    active = request_all or srch or relocating
    floats, rows = np.empty((2, nb, n, 3)), np.empty((6, nb))
    modes, flags = np.empty((2, nb, n), dtype=np.int8), np.empty((2, nb, n), dtype=np.bool_)
    zeros_f = np.zeros((nb, n))
    targets = np.empty((nb, n)) if active else zeros_f
    ph0 = ph if srch else np.zeros((nb, n), dtype=np.int8)  # (out of the call: numba's
    tx0 = tx if srch else zeros_f  # bytecode handles no conditionals among 42 arguments)
    wish = desired.astype(np.int64)
    aep_row, pep_row = window
    step_jit(
        tip, mode, contact, body_x, disabled, blocked, wish, request, ph0, tx0, active, relocate,
        aep_row, pep_row, reserve, push, plan[0], plan[1], plan[2], plan[3], plan[4], plan[5],
        sim_t[0], sim_t[1], sim_t[2], sim_t[3], sim_t[4], sim_t[5], sim_t[6], sim_t[7],
        sim_t[8], sim_t[9], sim_t[10], sim_t[11], sim_t[12], sim_t[13], sim_t[14], sim_t[15],
        sim_t[16], sim_t[17], sim_t[18], sim_t[19], sim_t[20], sim_t[21],
        floats, rows, modes, flags, targets,
    )  # fmt: skip
    searching = np.False_  # a bool, not the literal False: one type of the state tuple
    if active:  # some phase under way (``Simulator.step``'s test)
        for b in range(nb):
            for i in range(n):
                searching |= modes[1, b, i] != 0
    return (floats[0], modes[0], flags[0], rows[0], disabled, flags[1], floats[1], rows[1],
            rows[2], rows[3], modes[1], targets, searching)  # fmt: skip


@numba.njit(cache=True)
def record_state(rec_t, k, state):  # noqa: ANN001, ANN201
    """``Recorder.record``'s copy of ``state`` into row k of the recorder's arrays
    ``rec_t`` (``Recorder.rows``: body x, speed, Cm, Sm, modes, contact, tip, tip
    velocity, disabled, blocked, ...)."""
    tip, mode, contact, body_x, disabled, blocked, vel, speed, cm, sm, _, _, _ = state
    put_row(rec_t[0], k, body_x)
    put_row(rec_t[1], k, speed)
    put_row(rec_t[2], k, cm)
    put_row(rec_t[3], k, sm)
    put_rows(rec_t[4], k, mode)
    put_rows(rec_t[5], k, contact)
    put_tips(rec_t[6], k, tip)
    put_tips(rec_t[7], k, vel)
    put_rows(rec_t[8], k, disabled)
    put_rows(rec_t[9], k, blocked)


# Row k of a recorder's array from a state's, element by element: ``a[k] = x`` would
# compile numba's broadcasting and its error messages, several seconds a signature.
@numba.njit(cache=True)
def put_row(a, k, x):  # noqa: ANN001, ANN201
    """a[k, :] = x, x (B,)."""
    for b in range(x.shape[0]):
        a[k, b] = x[b]


@numba.njit(cache=True)
def put_rows(a, k, x):  # noqa: ANN001, ANN201
    """a[k, :, :] = x, x (B, n)."""
    for b in range(x.shape[0]):
        for i in range(x.shape[1]):
            a[k, b, i] = x[b, i]


@numba.njit(cache=True)
def put_tips(a, k, x):  # noqa: ANN001, ANN201
    """a[k, :, :, :] = x, x (B, n, 3)."""
    for b in range(x.shape[0]):
        for i in range(x.shape[1]):
            for j in range(x.shape[2]):
                a[k, b, i, j] = x[b, i, j]


@numba.njit(cache=True)
def full_stroke(nb, sim_t):  # noqa: ANN001, ANN201
    """``sim_step``'s ``window`` of robots on the full stroke: the robot's AEP and PEP."""
    return np.full(nb, sim_t[9]), np.full(nb, sim_t[8])


@numba.njit(cache=True)
def straight_plan(nb, n):  # noqa: ANN001, ANN201
    """``sim_step``'s ``plan`` of robots walking straight ahead (``travel.command_plan``
    of no command) from y = 0 and yaw 0: zeros (B,) twice, the twist (1, 0, 0) (B, 3),
    the swing directions (1, 0) (B, n, 2), the stroke ratios 1 (B, n), no speed cap."""
    twist, u = np.zeros((nb, 3)), np.zeros((nb, n, 2))
    for b in range(nb):
        twist[b, 0] = 1.0
        for i in range(n):
            u[b, i, 0] = 1.0
    return (np.zeros(nb), np.zeros(nb), twist, u, np.ones((nb, n)), np.full(nb, np.inf))
