"""The simulator's step and the recorder's row for compiled loops over many steps
(``synth.session_jit``, ``gaits.fixed_jit.walk``): ``Simulator.step`` after its events as
``simulator_jit.step_compiled`` calls its kernel, on a state held as a tuple (tip, mode,
contact, body x, disabled, blocked, tip velocity, speed, Cm, Sm, search phases, search
targets, whether a search is under way), and ``Recorder.record``'s copy of a state into
its arrays' row. The same kernel on the same operands, so the same bits. Compiled on
first use and cached beside this file (numba's ``cache=True``).
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.robot.simulator_jit import step_jit


@numba.njit(cache=True)
def sim_step(state, desired, request, request_all, reserve, has_reserve, window, sim_t):  # noqa: ANN001, ANN201, PLR0913
    """The state after one ``Simulator.step`` (no event in it) under the desired modes
    (B, n) int8, every leg's search requests ``request`` (B, n) bool (all True where
    ``request_all``, else none), the travel reserve (B,) if ``has_reserve``, and
    ``window``: each robot's AEP' and PEP' (B,) each and whether they are a gait
    stroke's (else the robot's AEP and PEP); ``sim_t`` the simulator's tables
    (``simulator_jit._tables``). The search
    state as ``step_compiled`` carries it: phases and targets read only while a search
    is under way (zeros else), targets written only where a request or search is."""
    tip, mode, contact, body_x, disabled, blocked, vel, speed, cm, sm, ph, tx, srch = state
    nb, n = mode.shape
    active = request_all or srch
    floats, rows = np.empty((2, nb, n, 3)), np.empty((4, nb))
    modes, flags = np.empty((2, nb, n), dtype=np.int8), np.empty((2, nb, n), dtype=np.bool_)
    zeros_f = np.zeros((nb, n))
    targets = np.empty((nb, n)) if active else zeros_f
    ph0 = ph if srch else np.zeros((nb, n), dtype=np.int8)  # (out of the call: numba's
    tx0 = tx if srch else zeros_f  # bytecode handles no conditionals among 46 arguments)
    wish = desired.astype(np.int64)
    aep_row, pep_row, has_stroke = window
    step_jit(
        tip, mode, contact, body_x, disabled, blocked, wish, request, ph0, tx0, active,
        aep_row, pep_row, has_stroke, reserve, has_reserve, sim_t[0], sim_t[1], sim_t[2],
        sim_t[3], sim_t[4], sim_t[5], sim_t[6], sim_t[7], sim_t[8], sim_t[9], sim_t[10],
        sim_t[11], sim_t[12], sim_t[13], sim_t[14], sim_t[15], sim_t[16], sim_t[17],
        sim_t[18], sim_t[19], sim_t[20], sim_t[21], sim_t[22], floats, rows, modes, flags,
        targets,
    )  # fmt: skip
    searching = False
    if active:  # some phase under way (``step_compiled``'s test)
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
    return np.full(nb, sim_t[11]), np.full(nb, sim_t[10]), False
