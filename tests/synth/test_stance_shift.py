"""A stalled gait (gaitsynth.synth.lifting.stalled, steps_back; Simulator.step's push and
relocate): the deadlocks a lost middle leg leaves, taken from a benchmark walk."""

from __future__ import annotations

import numpy as np

from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.events import LegEvent
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.stability import support_geometry
from gaitsynth.synth.lifting import priority_lift, stalled, steps_back
from gaitsynth.synth.synthesizer import SynthesizerConfig

ROBOT = RobotConfig()
L2, L3 = 4, 5
OFF = np.zeros((1, 6), bool)
OFF[0, L2] = True


def _feet(tip_x: np.ndarray) -> np.ndarray:
    return ROBOT.foot_xy_offset()[None] + np.stack([tip_x, np.zeros_like(tip_x)], axis=-1)


def _margin(tip_x: np.ndarray, support: np.ndarray) -> float:
    return float(support_geometry(_feet(tip_x), support).stability_margin[0])


def test_a_wish_that_cannot_lift_lets_the_free_stance_legs_go():
    """L2 lost; only L3 wishes to lift and cannot (the legs left would not hold the CoG),
    no leg swings: the free stance legs join, in share order, each while the rest hold
    the CoG (before, every leg stood for good)."""
    tip_x = np.array([[0.2, 0.068, 0.173, 0.173, 0.0, 0.065]])
    mode = np.array([[-2, -2, -2, -2, 0, -2]], np.int8)
    contact = ~OFF
    wish = np.array([[-2, -2, -2, -2, 0, -1]], np.int8)
    share = np.array([[-0.07, -0.2, -0.71, -1.01, 0.24, 0.21]])
    out = priority_lift(wish, share, mode, contact, tip_x, _feet(tip_x), ROBOT.aep)
    stance = (mode == -2) & contact
    assert out[0, L3] == -2  # it still cannot
    lifted = (out == -1) & stance
    assert lifted.any() and not lifted[0, 0]  # R1 is at its AEP
    assert _margin(tip_x, stance & ~lifted) > 0
    assert not stalled(out, mode, OFF)[0]


def test_every_leg_standing_none_lifting_is_a_stall():
    mode = np.array([[-2, -2, -2, -2, 0, -2], [-2, 2, -2, -2, 0, -2]], np.int8)
    desired = np.array([[-2, -2, -2, -2, 0, -2], [-2, 2, -2, -2, 0, -2]], np.int8)
    off = np.repeat(OFF, 2, axis=0)
    np.testing.assert_array_equal(stalled(desired, mode, off), [True, False])
    desired[0, 1] = -1
    assert not stalled(desired, mode, off)[0]


def test_a_push_moves_a_stalled_body_on_its_stance_legs_within_cm():
    """All six feet down: the thesis's law keeps the body where it is; a push moves it at
    rho over the number of support feet, its feet held in the world, never past Cm."""
    sim = Simulator()
    state = sim.reset(np.array([[0.0, 0.0, -0.19, 0.0, 0.0, -0.19]]))
    still = sim.step(state, np.full((1, 6), -2, np.int8))
    assert still.body_x[0] == state.body_x[0]
    moved = sim.step(state, np.full((1, 6), -2, np.int8), push=np.array([True]))
    step = moved.body_x[0] - state.body_x[0]
    assert step > 0
    assert step <= min(ROBOT.swing_speed / 6 * sim.config.dt, 0.01) + 1e-12  # Cm: 0.01 m
    np.testing.assert_allclose(moved.tip[0, :, 0], state.tip[0, :, 0] - step)
    for _ in range(20):  # at the PEP the body stops
        moved = sim.step(moved, np.full((1, 6), -2, np.int8), push=np.array([True]))
    assert moved.body_x[0] - state.body_x[0] <= 0.01 + 1e-12


def test_a_foot_steps_back_to_its_target_and_lands():
    sim = Simulator()
    state = sim.reset(np.full((1, 6), 0.1))
    x0 = state.body_x[0]
    target = np.full((1, 6), np.nan)
    target[0, 3] = -0.15
    state = sim.step(state, np.full((1, 6), -2, np.int8), relocate=target)
    assert not state.contact[0, 3] and state.mode[0, 3] == 1
    for _ in range(200):
        state = sim.step(state, np.full((1, 6), -2, np.int8))
        if state.contact[0, 3]:
            break
    assert state.contact[0, 3]
    assert abs(state.tip[0, 3, 0] - (-0.15)) < 1e-9
    assert state.body_x[0] == x0  # the body waits: no swing, no push


def test_two_steps_back_free_the_rearmost_leg():
    """The stall a benchmark walk ended in: R1..L1 at the AEP, L2 lost, L3 behind; L3
    cannot lift. Steps back chosen one at a time (each held) bring the CoG inside the
    support of the legs left without L3, until L3 can lift."""
    tip_x = np.array([[0.2, 0.2, 0.2, 0.2, 0.0, -0.12]])
    mode = np.array([[-2, -2, -2, -2, 0, -2]], np.int8)
    contact = ~OFF
    held = np.zeros((1, 6), bool)
    without_l3 = contact & (np.arange(6) != L3)
    before = _margin(tip_x, without_l3)
    assert before < 0
    for _ in range(3):
        back = steps_back(np.array([True]), mode, contact, OFF, tip_x, _feet(tip_x), ROBOT.pep,
                          ROBOT.stroke, 0.0, held)  # fmt: skip
        if back is None:
            break
        (leg,) = np.flatnonzero(np.isfinite(back[0]))
        assert leg != L3 and back[0, leg] < tip_x[0, leg]
        spare = contact.copy()
        spare[0, leg] = False
        assert _margin(tip_x, spare) > 0  # the others hold the CoG while it steps
        tip_x = tip_x.copy()
        tip_x[0, leg] = back[0, leg]
        held[0, leg] = True
        after = _margin(tip_x, without_l3)
        assert after > before
        before = after
    assert before > 0  # L3 may lift now
    wish = np.where(np.arange(6) == L3, -1, -2).astype(np.int8)[None]
    out = priority_lift(wish, np.zeros((1, 6)), mode, contact, tip_x, _feet(tip_x), ROBOT.aep,
                        hold=held)  # fmt: skip
    assert out[0, L3] == -1


def test_the_stance_shift_is_on_by_default_and_left_out_of_the_settings_written():
    assert SynthesizerConfig().stance_shift
    assert "stance_shift" not in SynthesizerConfig().model_dump()
    assert SynthesizerConfig(stance_shift=False).model_dump()["stance_shift"] is False


def test_a_lost_middle_leg_walks_further_with_the_stance_shift():
    """The priority-lift synthesizer, untrained, 1500 steps after L2 is lost at step 100 on
    flat ground, four robots: with the stance shift no robot walks less far, and they
    walk 1.3 times as far on average (measured: 0.79 -> 1.39 m; an intact robot's gait
    never stalls, so its walk keeps its bits: the fingerprint)."""
    from gaitsynth.runner import run
    from gaitsynth.synth.synthesizer import GaitSynthesizer

    dist = {}
    for shift in (False, True):
        cfg = SynthesizerConfig(lift="priority", stance_shift=shift)
        synth = GaitSynthesizer(ROBOT, cfg, seeds=[0, 1, 2, 3], learn=False, explore=False)
        sim = Simulator(events=(LegEvent(leg="L2", step=100),))
        res = run(sim, synth, 1500, batch=4, seed=3, record=False)
        dist[shift] = res.final.body_x
    assert np.all(dist[True] >= dist[False] - 1e-9)
    assert dist[True].mean() > 1.3 * dist[False].mean()
