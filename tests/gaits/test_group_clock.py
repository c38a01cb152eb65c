"""The fixed gaits' group clock (``FixedGaitController.act``) against a plain NumPy
reference (tests/oracles/fixed_gaits.py): on random legs (modes, contacts, legs out of
the gait, whole groups out) for every pattern."""

from __future__ import annotations

import numpy as np
import pytest

from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.simulator import HexapodState, Simulator
from oracles import fixed_gaits as oracle


@pytest.mark.parametrize("pattern", ["tripod", "tetrapod", "wave"])
def test_group_clock_equals_the_reference(pattern):
    """Random modes and contacts, legs out of the gait, a robot whose every leg is out
    (every group empty), groups and phases anywhere: act after act, the reference's
    actions and clocks; the random legs reach lifts, swings, landings and skipped
    groups."""
    sim = Simulator()
    rng = np.random.default_rng(len(pattern))
    ctrl = FixedGaitController(pattern)
    state = sim.reset(ctrl.initial_tip_x(sim, 64, rng))
    ctrl.reset(sim, state)
    advanced = 0
    for _ in range(60):
        mode = rng.choice(np.array([-2, -1, 1, 2], np.int8), size=state.mode.shape)
        off = rng.random(state.mode.shape) < 0.15
        off[0] = True
        contact = rng.random(mode.shape) < 0.5
        s = HexapodState(
            tip=state.tip, mode=mode, contact=contact, body_x=state.body_x,
            disabled=off, blocked=state.blocked, tip_velocity=state.tip_velocity,
            speed=state.speed, cm=state.cm, sm=state.sm, step=state.step,
        )  # fmt: skip
        before = ctrl._group.copy()
        want = oracle.act(ctrl._masks, ctrl._group, ctrl._phase, mode, contact, off)
        got = ctrl.act(s).modes
        assert got.dtype == np.int8
        np.testing.assert_array_equal(got, want[0])
        np.testing.assert_array_equal(ctrl._group, want[1])
        np.testing.assert_array_equal(ctrl._phase, want[2])
        advanced += int((ctrl._group != before).sum())
    assert advanced > 100
