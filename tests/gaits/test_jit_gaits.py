"""The compiled group clock of the fixed gaits (the ``fast`` extra, numba) gives the
NumPy code's desired modes, groups and phases: on random legs (modes, contacts, legs out
of the gait, whole groups out) for every pattern, and on whole walks."""

from __future__ import annotations

from importlib.util import find_spec

import numpy as np
import pytest

import gaitsynth.robot.stability as stab
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.events import LegEvent
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.runner import run

pytestmark = pytest.mark.skipif(find_spec("numba") is None, reason="numba (fast extra) absent")


@pytest.mark.parametrize("pattern", ["tripod", "tetrapod", "wave"])
def test_group_clock_compiled_equals_numpy(monkeypatch, pattern):
    """Random modes and contacts, legs out of the gait, a robot whose every leg is out
    (every group empty), groups and phases anywhere: act after act, the same actions and
    the same clocks; the random legs reach lifts, swings, landings and skipped groups."""
    sim = Simulator()
    rng = np.random.default_rng(len(pattern))
    ctrls = {on: FixedGaitController(pattern) for on in (False, True)}
    state = sim.reset(ctrls[False].initial_tip_x(sim, 64, rng))
    for c in ctrls.values():
        c.reset(sim, state)
    advanced = 0
    for _ in range(60):
        mode = rng.choice(np.array([-2, -1, 1, 2], np.int8), size=state.mode.shape)
        off = rng.random(state.mode.shape) < 0.15
        off[0] = True
        s = HexapodState(
            tip=state.tip, mode=mode, contact=rng.random(mode.shape) < 0.5, body_x=state.body_x,
            disabled=off, blocked=state.blocked, tip_velocity=state.tip_velocity,
            speed=state.speed, cm=state.cm, sm=state.sm, step=state.step,
        )  # fmt: skip
        got = {}
        for on, c in ctrls.items():
            monkeypatch.setattr(stab, "USE_JIT", on)
            before = c._group.copy()
            a = c.act(s)
            got[on] = (a.modes.tobytes(), a.modes.dtype, c._group.tobytes(), c._phase.tobytes())
            advanced += int((c._group != before).sum())
        assert got[False] == got[True]
    assert advanced > 100


@pytest.mark.parametrize("pattern", ["tripod", "wave"])
def test_fixed_gait_walks_compiled_equal_numpy(monkeypatch, pattern):
    """Whole walks with a leg lost on the way: the same traces."""
    traces = []
    for on in (False, True):
        monkeypatch.setattr(stab, "USE_JIT", on)
        sim = Simulator(events=[LegEvent(step=150, leg="R1")])
        tr = run(sim, FixedGaitController(pattern), 400, batch=3).traces
        arrays = [v for t in tr for _, v in sorted(vars(t).items())]
        traces.append(
            [np.ascontiguousarray(v).tobytes() for v in arrays if isinstance(v, np.ndarray)]
        )
    assert traces[0] == traces[1]
