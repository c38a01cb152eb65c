"""The rule base of the legs left after a loss, re-spread working spaces, and a
manipulator given back (thesis 6.2; docs/decisions/leg-loss-switch.md)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitsynth.analysis import stability_violations
from gaitsynth.errors import ConfigError
from gaitsynth.robot.config import LegMount, RobotConfig
from gaitsynth.robot.events import LegEvent, check_events, legs_out
from gaitsynth.robot.simulator import Simulator
from gaitsynth.runner import run
from gaitsynth.synth.legs_lost import (
    reach_allowance,
    remaining_robot,
    respread_shift,
    rules_without,
)
from gaitsynth.synth.rules import is_statically_stable
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig

SIX = RobotConfig()
R1 = frozenset({"R1"})


def _synth(switch: str, seeds=(0, 1, 2)) -> GaitSynthesizer:
    return GaitSynthesizer(SIX, SynthesizerConfig(leg_switch=switch), list(seeds))


def test_reach_allowance_is_the_robot_configs_reach_check():
    """A working space moved dx off its coxa joint needs the reach of one of half-length
    Sd/2 + dx centred on it: the config accepts that at the allowance, not 2 mm more."""
    dx = reach_allowance(SIX)
    assert 0.1 < dx < 0.2
    far = tuple(LegMount(name=m.name, x=m.x * 3, y=m.y) for m in SIX.legs)  # no overlap
    RobotConfig(legs=far, stroke=SIX.stroke + 2 * dx)
    with pytest.raises(ValueError, match="not reachable"):
        RobotConfig(legs=far, stroke=SIX.stroke + 2 * (dx + 0.002))


def test_after_r1_the_right_side_moves_forward_as_far_as_reach_allows():
    shift = respread_shift(SIX, R1)
    right = [SIX.leg_index(n) for n in ("R2", "R3")]
    assert np.all(shift[right] == reach_allowance(SIX))
    assert np.count_nonzero(shift) == 2  # the left side lost none
    assert np.all(respread_shift(SIX, frozenset({"R2"})) == 0)  # R1, R3 already centred
    assert np.all(respread_shift(SIX, frozenset({"R3"}))[right[:1]] == -reach_allowance(SIX))


def test_the_rule_base_of_the_five_legs_left():
    grb, shift = rules_without(SIX, R1, (4, 3, 2, 1))
    rem = remaining_robot(SIX, R1, shift)
    assert rem.leg_names == ("R2", "R3", "L1", "L2", "L3")
    r = grb.rules
    i = SIX.leg_index("R1")
    assert r.antecedents.shape[1] == 6 and np.all(r.antecedents[:, i] == -1)
    assert np.all(np.delete(r.antecedents, i, axis=1) >= 0)
    assert r.consequent_init.shape == (3, 3) and r.output_gate == tuple(range(6))
    for name, k in grb.variants:  # stable on the legs' own (re-spread) geometry
        p = next(p for p in grb.patterns if p.name == name)
        assert is_statically_stable(p, rem, stroke=k)
    # without the re-spread no five-legged pattern is strictly stable
    assert not any(p.min_margin(remaining_robot(SIX, R1, np.zeros(6))) > 1e-9
                   for p in grb.patterns)  # fmt: skip


def test_no_rule_base_where_the_method_gives_none():
    assert rules_without(SIX, frozenset({"R1", "L3"}), (4,)) is None  # four legs
    assert rules_without(SIX, frozenset({"R1", "R2", "R3"}), (4,)) is None
    assert rules_without(SIX, frozenset(), (4,)) is None
    with pytest.raises(ConfigError, match="unknown legs"):
        rules_without(SIX, frozenset({"X9"}), (4,))


def test_events_returns_and_legs_out():
    ev = (LegEvent(leg="L2", kind="manipulator", step=10),
          LegEvent(leg="L2", kind="return", step=50), LegEvent(leg="R1", step=30))  # fmt: skip
    check_events(ev)
    both = ("disable", "manipulator")
    assert legs_out(ev, 9, both) == frozenset()
    assert legs_out(ev, 30, both) == {"L2", "R1"}
    assert legs_out(ev, 50, both) == {"R1"} and legs_out(ev, 40, ("disable",)) == {"R1"}
    with pytest.raises(ConfigError, match="not held as a manipulator"):
        check_events((LegEvent(leg="L2", kind="return", step=5),))
    with pytest.raises(ConfigError, match="the leg is lost"):
        Simulator(events=(LegEvent(leg="R1", step=5), LegEvent(leg="R1", kind="return",
                                                               step=9)))  # fmt: skip


def test_the_switch_is_off_by_default_and_written_only_when_set():
    assert SynthesizerConfig().leg_switch == "off"
    assert "leg_switch" not in SynthesizerConfig().model_dump()
    on = SynthesizerConfig(leg_switch="lost")
    assert SynthesizerConfig.model_validate_json(on.model_dump_json()) == on


@pytest.mark.parametrize("events", [(), (LegEvent(leg="R1", kind="manipulator", step=40),)])
def test_the_switch_changes_nothing_without_a_loss(events):
    """No leg lost for good: a synthesizer with the switch on walks the bits of one
    without it (learning on)."""
    a = run(Simulator(events=events), _synth("off"), 300, batch=3, record=False).final
    b = run(Simulator(events=events), _synth("lost"), 300, batch=3, record=False).final
    np.testing.assert_array_equal(a.tip, b.tip)
    np.testing.assert_array_equal(a.body_x, b.body_x)


def test_after_a_loss_it_switches_moves_the_working_spaces_and_stays_stable():
    syn = _synth("lost")
    sim = Simulator(events=(LegEvent(leg="R1", step=60),))
    before = syn.garic.asn.params.copy()
    traces = run(sim, syn, 1200, batch=3).traces
    grb, shift = rules_without(SIX, R1, syn.config.tripod_strokes)
    assert syn.gait_rules is grb and syn.legs_out == R1
    moves = traces[0].config["respreads"]
    assert moves[0]["step"] >= 60
    got = np.array([m["shift"] for m in moves])
    assert np.all(np.diff(got, axis=0) >= 0) and np.all(got <= shift + 1e-12)  # forward only
    assert np.allclose(sim.workspace_shift, got[-1])
    for tr in traces:
        assert stability_violations(tr) == 0
        stance = np.isin(tr.modes, (-2, -1)) & ~tr.disabled
        # a move never puts a stance foot behind its working space
        assert np.all(tr.tip[..., 0][stance] >= SIX.pep - 1e-9)
    assert not np.array_equal(syn.garic.asn.params, before)  # it keeps learning


def test_the_switch_walks_the_same_bits_compiled_and_step_by_step():
    ev = (LegEvent(leg="R1", step=40),)
    fast = run(Simulator(events=ev), _synth("lost", (0, 1)), 400, batch=2, record=False).final
    sim, syn = Simulator(events=ev), _synth("lost", (0, 1))
    state = sim.reset(syn.initial_tip_x(sim, 2, np.random.default_rng(0)))
    syn.reset(sim, state)
    for _ in range(400):
        a = syn.act(state)
        state = sim.step(state, a.modes, a.search, a.travel_reserve, a.stroke)
    np.testing.assert_array_equal(fast.tip, state.tip)
    np.testing.assert_array_equal(fast.body_x, state.body_x)


def test_a_compiled_run_moves_the_working_spaces_all_the_way():
    """Learning off (the compiled loop): the steps after a partial move are taken one by
    one until the working spaces are where the rule base was built for (a compiled loop
    would skip the moves: on seed 2 R3 stopped at 0.14 of 0.161 m). Without the guard,
    which keeps this robot's R3 where it is: it stands, and R3 could never lift."""
    cfg = SynthesizerConfig(leg_switch="lost", switch_guard=False)
    syn = GaitSynthesizer(SIX, cfg, [2], learn=False, explore=False)
    sim = Simulator(events=(LegEvent(leg="R1", step=60),))
    run(sim, syn, 1200, batch=1, record=False)
    _, shift = rules_without(SIX, R1, syn.config.tripod_strokes)
    np.testing.assert_array_equal(sim.workspace_shift, shift)
    assert not syn.respreading


def test_a_manipulator_given_back_rejoins_and_the_rule_base_switches_back():
    i = SIX.leg_index("L2")
    ev = (LegEvent(leg="L2", kind="manipulator", step=0), LegEvent(leg="L2", kind="return",
                                                                   step=300))  # fmt: skip
    syn = _synth("out")
    sim = Simulator(events=ev)
    tr = run(sim, syn, 900, batch=3).traces[0]
    assert tr.disabled[:300, i].all() and not tr.disabled[300:, i].any()
    assert tr.modes[300, i] in (1, -2) and tr.contact[300:, i].any()  # it lands
    assert syn.gait_rules is syn.rule_base and syn.legs_out == frozenset()
    assert stability_violations(tr) == 0
    assert np.isin(tr.modes[600:, i], (2, 1)).any()  # and steps in the gait again


@pytest.mark.parametrize("lost", [None, ("R2", "L2"), ("R1", "L3")])
def test_no_four_legged_wave_is_strictly_stable_at_duty_three_quarters(lost):
    """Every cyclic order of four one-leg groups, at the full stroke (duty 3/4 under
    eq. 3.39): the best margin is zero, never positive (McGhee and Frank), on the
    four-legged robot and on the hexapod without two non-adjacent legs."""
    import itertools

    from gaitsynth.gaits.patterns import GaitPattern

    if lost is None:
        robot = RobotConfig.with_legs(4)
    else:
        out = frozenset(lost)
        robot = remaining_robot(SIX, out, respread_shift(SIX, out))
    legs = robot.leg_names
    best = max(
        GaitPattern("crawl", tuple((x,) for x in (legs[0], *rest))).min_margin(robot)
        for rest in itertools.permutations(legs[1:])
    )
    assert best == pytest.approx(0.0, abs=1e-9)


def _five_left(tip_x: list[float], desired: list[int]) -> np.ndarray:
    """``lifting.guarded_lifts`` on one robot of R2..L3 (R1 lost, the right side re-spread),
    every leg standing."""
    from gaitsynth.synth.lifting import guarded_lifts

    _, shift = rules_without(SIX, R1, (4, 3, 2, 1))
    off = SIX.foot_xy_offset()
    off[:, 0] += shift
    x = np.array([tip_x])
    feet = off[None] + np.stack([x, np.zeros_like(x)], axis=-1)
    mode = np.full((1, 6), -2)
    disabled = np.zeros((1, 6), bool)
    disabled[0, 0] = True
    mode[0, 0] = 0
    return guarded_lifts(np.array([desired]), mode, ~disabled, disabled, x, feet, SIX.aep)[0]


def test_the_guard_holds_a_lift_that_would_trap_the_rearmost_leg():
    """R3 near its PEP, the left legs forward: R2 swung to its AEP would leave R3 unable
    to lift (R2, L1..L3 would not hold the CoG), so R2 waits and, no leg left
    asking, the legs are asked rearmost first, R3 among them; R3 itself may go; a lift
    that leaves the rearmost leg free is
    not held."""
    trap = [0.0, 0.05, -0.19, 0.15, 0.15, 0.15]
    held = _five_left(trap, [0, -1, -2, -2, -2, -2])
    assert held[1] == -2 and held[2] == -1  # (and any other leg the rest can spare)
    assert list(_five_left(trap, [0, -2, -1, -2, -2, -2])) == [0, -2, -1, -2, -2, -2]
    free = [0.0, 0.05, 0.1, 0.1, 0.1, -0.19]  # L3 rearmost: R2 forward leaves it free
    assert list(_five_left(free, [0, -1, -2, -2, -2, -2])) == [0, -1, -2, -2, -2, -2]


def _l2_lost(tip_x: list[float], *asked: int) -> list[int]:
    """``guarded_lifts`` of the hexapod with L2 lost, every other leg standing at leg-frame
    ``tip_x`` (its own working spaces), the legs ``asked`` asking to lift."""
    from gaitsynth.synth.lifting import guarded_lifts

    x = np.array([tip_x])
    feet = SIX.foot_xy_offset()[None] + np.stack([x, np.zeros_like(x)], axis=-1)
    mode = np.array([[-2, -2, -2, -2, 0, -2]])
    disabled = mode == 0
    want = np.where(disabled, 0, -2)
    want[0, list(asked)] = -1
    return guarded_lifts(want, mode, ~disabled, disabled, x, feet, SIX.aep)[0].tolist()


def test_two_lifts_at_once_are_guarded_together():
    """L2 lost: R1 (the rearmost) and R3 ask to lift. Each alone would leave the rearmost
    other leg free to lift once landed at its AEP; R1 goes, and with R1 landed at its AEP
    too R3's lift would trap the rearmost leg left: R3 waits."""
    x = [-0.03, 0.13, 0.05, 0.18, 0.0, 0.02]
    assert _l2_lost(x, 0)[0] == -1 and _l2_lost(x, 2)[2] == -1  # each alone may go
    assert _l2_lost(x, 0, 2) == [-1, -2, -2, -2, 0, -2]  # together: the second waits


def test_legs_that_all_stand_lift_rearmost_first_none_that_would_trap_it():
    """The legs all standing and asked rearmost first, those that would leave the rearmost
    unable to lift wait too: here no leg may go, the gait stalls, and the stance shift
    (not the guard) moves the body on until L3 can lift."""
    assert _l2_lost([0.12, 0.2, 0.12, 0.034, 0.0, -0.082]) == [-2, -2, -2, -2, 0, -2]


def test_legs_that_all_stand_lift_rearmost_first():
    """No leg swings and none asks to lift: the rearmost leg that may lift is asked."""
    out = _five_left([0.0, 0.05, 0.1, 0.1, 0.1, -0.19], [0, -2, -2, -2, -2, -2])
    assert out[SIX.leg_index("L3")] == -1 and out[0] == 0


def test_the_guard_is_on_after_a_switch_only_and_written_only_when_off():
    assert SynthesizerConfig().switch_guard
    assert "switch_guard" not in SynthesizerConfig().model_dump()
    off = SynthesizerConfig(switch_guard=False)
    assert SynthesizerConfig.model_validate_json(off.model_dump_json()) == off
    syn = _synth("lost")
    run(Simulator(events=(LegEvent(leg="R1", step=60),)), syn, 100, batch=3, record=False)
    assert syn.guarding
    syn = _synth("off")
    run(Simulator(events=(LegEvent(leg="R1", step=60),)), syn, 100, batch=3, record=False)
    assert not syn.guarding
