"""Gait analysis on traces whose answer is known by construction."""

from dataclasses import replace

import numpy as np

from gaitsynth.analysis import analyse_gait, first_cycle_end, stalled_mask, summarise


def test_standing_robot(flat_traces):
    tr = flat_traces["tripod"]
    n = 300
    still = replace(
        tr,
        t=tr.t[:n],
        body_x=np.zeros(n),
        speed=np.zeros(n),
        cm=tr.cm[:n],
        sm=tr.sm[:n],
        modes=np.full((n, 6), -2, np.int8),
        contact=np.ones((n, 6), bool),
        tip=np.repeat(tr.tip_initial[None], n, 0),
        tip_velocity=np.zeros((n, 6, 3)),
        joint=tr.joint[:n],
        disabled=np.zeros((n, 6), bool),
        blocked=np.zeros((n, 6), bool),
        task_share=tr.task_share[:n],
        body_x_initial=0.0,
    )
    rep = analyse_gait(still)
    assert rep.name == "standing"
    assert all(d == 1.0 for d in rep.duty_factor.values())
    assert stalled_mask(still).all()
    assert summarise(still)["stalled_steps"] == n  # never moved: every step counts


def test_groups_and_strides_of_the_fixed_gaits(flat_traces):
    rep = analyse_gait(flat_traces["tripod"])
    assert sorted(map(sorted, rep.groups)) == [["L1", "L3", "R2"], ["L2", "R1", "R3"]]
    r = flat_traces["tripod"].robot
    assert abs(rep.stride_length - 2 * r.stroke) < 1e-9  # duty 1/2: the body moves 2 Sd
    assert all(abs(v - r.stroke) < 1e-9 for v in rep.step_length.values())
    tet = analyse_gait(flat_traces["tetrapod"])
    assert sorted(map(sorted, tet.groups)) == [["L1", "R3"], ["L2", "R1"], ["L3", "R2"]]
    assert abs(tet.stride_length - 1.5 * r.stroke) < 1e-9  # duty 2/3


def test_window_and_first_cycle(flat_traces):
    tr = flat_traces["wave"]
    assert first_cycle_end(tr) > 0
    late = analyse_gait(tr, start=1000)
    assert late.window == (1000, 2000) and late.name == "wave"


def test_shuffled_swing_phases_are_irregular(flat_traces):
    tr = flat_traces["tripod"]
    modes = tr.modes.copy()
    modes[:, 0] = np.roll(modes[:, 0], 17)  # R1 out of step with its group
    rep = analyse_gait(replace(tr, modes=modes))
    assert rep.name == "irregular"


def test_a_small_phase_lag_keeps_the_tripod(flat_traces):
    tr = flat_traces["tripod"]
    modes = tr.modes.copy()
    modes[:, 0] = np.roll(modes[:, 0], 4)  # R1 lags its group by 4 of 110 steps
    assert analyse_gait(replace(tr, modes=modes)).name == "tripod"
