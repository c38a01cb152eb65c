"""Acceptance of the walking robot: fixed gaits on flat ground, rough ground, lost legs."""

from __future__ import annotations

import numpy as np
import pytest

from gaitsynth.analysis import (
    analyse_gait,
    hung_in_hole,
    predicted_speed,
    stability_violations,
    summarise,
    velocity_law_check,
)
from gaitsynth.errors import ConfigError
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.terrain import Segment, Terrain
from gaitsynth.runner import run

EXPECTED = {"tripod": (0.5, 3), "tetrapod": (2 / 3, 2), "wave": (5 / 6, 1)}


@pytest.mark.parametrize("gait", list(EXPECTED))
def test_flat_ground_gait_name_and_duty_factor(flat_traces, gait):
    duty, _ = EXPECTED[gait]
    rep = analyse_gait(flat_traces[gait])
    assert rep.name == gait
    assert rep.periodic
    for leg, d in rep.duty_factor.items():
        assert d is not None and abs(d - duty) <= 0.03, leg
    assert stability_violations(flat_traces[gait]) == 0


@pytest.mark.parametrize("gait", list(EXPECTED))
@pytest.mark.parametrize("stroke", [0.3, 0.2, 0.1])
def test_a_fixed_gait_keeps_the_stroke_it_starts_with(gait, stroke):
    sim = Simulator()
    sd = sim.robot.stroke
    tr = run(sim, FixedGaitController(gait, stroke=stroke), 1500).traces[0]
    rep = analyse_gait(tr, start=500)
    assert rep.name == gait and rep.periodic
    for leg, s in rep.step_length.items():
        assert s is not None and abs(s - stroke) < 1e-6, leg
    # the stroke ends at the AEP: the rearmost stance foot gets no nearer the PEP than
    # Sd - stroke, which bounds the critical margin; the body still reaches it
    assert tr.cm[500:].min() == pytest.approx(sd - stroke, abs=1e-9)
    assert stability_violations(tr) == 0


def test_stroke_outside_the_working_space_is_refused():
    with pytest.raises(ConfigError, match=r"stroke must be in \(0, Sd = 0.4\] m, got 0.5"):
        run(Simulator(), FixedGaitController("tripod", stroke=0.5), 10)


@pytest.mark.parametrize("gait", list(EXPECTED))
def test_velocity_law_eq_3_39_at_every_step(flat_traces, gait):
    chk = velocity_law_check(flat_traces[gait])
    assert chk["steps_checked"] > 1000  # every step with swinging legs moving at rho
    assert chk["max_residual"] < 1e-9
    tr = flat_traces[gait]
    _, k = EXPECTED[gait]
    rho = tr.robot.swing_speed
    moving = tr.speed > 0
    # while k legs swing at rho and 6 - k support: v_B = k rho / (6 - k)
    np.testing.assert_allclose(tr.speed[moving], k * rho / (6 - k), rtol=0, atol=1e-12)


@pytest.mark.parametrize("gait", list(EXPECTED))
def test_mean_speed_matches_cycle_timing(flat_traces, gait):
    tr = flat_traces[gait]
    _, k = EXPECTED[gait]
    pred = predicted_speed(tr, k)
    rep = analyse_gait(tr)
    # over whole cycles the body travel per cycle over the cycle time is the prediction
    assert rep.stride_length / rep.cycle_time == pytest.approx(pred, rel=1e-9)
    s = summarise(tr)
    assert s["mean_speed"] == pytest.approx(pred, rel=0.02)
    assert s["stalled_steps"] == 0


def _landing_x(tr, leg: str, nth: int) -> float:
    """World x of a leg's nth touchdown in a trace."""
    i = tr.legs.index(leg)
    lands = np.flatnonzero(tr.contact[1:, i] & ~tr.contact[:-1, i]) + 1
    k = lands[nth]
    off = tr.robot.foot_xy_offset()[i, 0]
    return float(tr.body_x[k] + off + tr.tip[k, i, 0])


def test_fixed_tripod_stalls_for_good_over_a_pit_and_never_on_flat(flat_traces):
    assert summarise(flat_traces["tripod"])["stalled_steps"] == 0
    lowered = SimulatorConfig(posture="lowered")
    flat = run(Simulator(config=lowered), FixedGaitController("tripod"), 2000).traces[0]
    assert summarise(flat)["stalled_steps"] == 0
    x = _landing_x(flat, "L1", 4)  # where L1's fifth step lands on flat ground
    pit = Segment(kind="pit", x=x - 0.05, length=0.1, height=-1.0, side="left")
    ground = Terrain(name="pit-under-L1", length=20.0, segments=(pit,))
    sim = Simulator(terrain=ground, config=lowered)
    tr = run(sim, FixedGaitController("tripod"), 2000).traces[0]
    s = summarise(tr)
    stuck_at = int(np.flatnonzero(tr.speed > 0)[-1]) + 1
    assert stuck_at < 1000
    assert np.all(tr.body_x[stuck_at:] == tr.body_x[stuck_at])  # stuck for good
    i = tr.legs.index("L1")
    assert not tr.contact[-1, i] and tr.tip[-1, i, 2] == tr.robot.z_bottom  # L1 in the pit
    assert s["stalled_steps"] > 1000
    assert s["distance"] < x
    assert hung_in_hole(tr) and not hung_in_hole(flat)
    # the same pit with the search for ground: L1 is lifted, moved back, lowered behind
    # the pit, and the tripod walks on (a search is what the fixed tripod lacks)
    searched = run(sim, FixedGaitController("tripod", search_holes=True), 2000).traces[0]
    ss = summarise(searched)
    assert ss["stuck_from"] is None and ss["distance"] > x + 1.0
    assert np.any(searched.tip[stuck_at:, i, 0] < tr.robot.aep - 0.05)  # L1 went back
    # the fixed tetrapod on the same ground: its feet land elsewhere; reported in the note
    tet = summarise(run(sim, FixedGaitController("tetrapod"), 2000).traces[0])
    assert tet["steps"] == 2000


def test_fixed_tripod_cannot_keep_its_pattern_without_R1():
    sim = Simulator(events=(LegEvent(leg="R1"),))
    tr = run(sim, FixedGaitController("tripod"), 2000).traces[0]
    s = summarise(tr)
    assert s["gait"]["name"] != "tripod"
    assert s["gait"]["duty_factor"]["R1"] is None
    assert s["stalled_steps"] > 1500
    assert s["stability_violations"] == 0


def test_manipulator_leg_is_held_in_a_swing_pose():
    sim = Simulator(events=(LegEvent(leg="R1", kind="manipulator", step=100),))
    tr = run(sim, FixedGaitController("wave"), 600).traces[0]
    i = tr.legs.index("R1")
    assert np.all(tr.modes[100:, i] == 0) and np.all(tr.modes[:100, i] != 0)
    np.testing.assert_allclose(tr.tip[-1, i], [tr.robot.aep, 0.0, tr.robot.z_top])
    assert not tr.contact[100:, i].any()
    # the wave gait goes on with five legs
    assert tr.body_x[-1] > tr.body_x[150]
    assert stability_violations(tr) == 0
