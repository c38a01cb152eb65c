"""Robots of 4 to 8 legs: placement, fixed wave gaits, their names, MJCF."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gaitsynth.analysis import analyse_gait, predicted_speed, stability_violations, summarise
from gaitsynth.errors import ConfigError
from gaitsynth.gaits import FixedGaitController
from gaitsynth.gaits.patterns import (
    PATTERNS,
    TETRAPOD,
    TRIPOD,
    WAVE,
    GaitPattern,
    fixed_gaits,
    metachronal,
)
from gaitsynth.robot.config import RobotConfig, leg_mounts, side_rows
from gaitsynth.robot.simulator import Simulator
from gaitsynth.runner import run

#: the fixed gaits each leg count gets (fastest first)
GAITS = {
    4: ["wave"],
    5: ["three-group", "wave"],
    7: ["three-group", "wave"],
    8: ["two-group", "three-group", "wave"],
}


def _sets(p: GaitPattern) -> list[frozenset[str]]:
    return [frozenset(g) for g in p.groups]


def test_six_legs_by_count_is_the_default_hexapod():
    assert RobotConfig.with_legs(6) == RobotConfig()
    assert fixed_gaits(RobotConfig()) == PATTERNS


@pytest.mark.parametrize("n", [4, 5, 7, 8])
def test_placement_of_n_legs(n):
    r = RobotConfig.with_legs(n)
    right, left = side_rows(r)
    assert (len(right), len(left)) == ((n + 1) // 2, n // 2)
    for row in (right, left):
        xs = [r.legs[r.leg_index(name)].x for name in row]
        assert np.allclose(np.diff(xs), -0.45) and abs(sum(xs)) < 1e-12  # centred, 0.45 apart
    assert r.body_length == pytest.approx(max(m.x for m in r.legs) * 2 + 0.2)


@pytest.mark.parametrize("n", [3, 9, 0, -1])
def test_leg_count_outside_4_to_8_is_refused(n):
    with pytest.raises(ConfigError, match=f"4 to 8 legs, got {n}"):
        leg_mounts(n)


def test_metachronal_waves_on_six_legs_are_the_thesis_gaits():
    six = RobotConfig()
    assert _sets(metachronal(six, 2, 1)) == _sets(TRIPOD)
    assert _sets(metachronal(six, 3, 1)) == _sets(TETRAPOD)
    assert _sets(metachronal(six, 6, 3)) == _sets(WAVE)
    with pytest.raises(ConfigError, match="leaves a group empty"):
        metachronal(RobotConfig.with_legs(4), 3, 0)


@pytest.mark.parametrize("n", [5, 7, 8])
def test_unequal_groups_follow_the_velocity_law_cycle(n):
    """Each group's swing ends where the next one's starts, and a stance leg moves back
    k/(n-k) of the swing travel (eq. 3.39); the smallest group steps the full stroke."""
    r = RobotConfig.with_legs(n)
    p = fixed_gaits(r)["three-group"]
    g = p.group_indices(r)
    sizes = [len(x) for x in g]
    assert len(set(sizes)) > 1  # the case under test
    for q in range(3):
        a, b = p.tip_x(r, q, 0.0), p.tip_x(r, q, 1.0)
        np.testing.assert_allclose(b, p.tip_x(r, (q + 1) % 3, 0.0), atol=1e-12)
        swing = b[g[q]] - a[g[q]]
        stance = np.delete(a - b, g[q])
        np.testing.assert_allclose(stance, swing[0] * sizes[q] / (n - sizes[q]), atol=1e-12)
    strokes = [p.tip_x(r, q, 1.0)[g[q]][0] - p.tip_x(r, q, 0.0)[g[q]][0] for q in range(3)]
    assert max(strokes) == pytest.approx(r.stroke)


@pytest.fixture(scope="module")
def n_traces():
    out = {}
    for n, names in GAITS.items():
        r = RobotConfig.with_legs(n)
        gaits = fixed_gaits(r)
        assert list(gaits) == names
        for name in names:
            out[n, name] = run(Simulator(robot=r), FixedGaitController(gaits[name]), 2000).traces[0]
    return out


@pytest.mark.parametrize(("n", "name"), [(n, g) for n in (5, 7, 8) for g in GAITS[n]])
def test_fixed_gaits_of_n_legs_walk_stably_and_are_named(n_traces, n, name):
    tr = n_traces[n, name]
    s = summarise(tr)
    assert s["stability_violations"] == 0
    assert s["stuck_from"] is None and s["mean_speed"] > 0.02
    rep = analyse_gait(tr, start=200)
    assert rep.periodic and rep.name == name
    groups = len(fixed_gaits(tr.robot)[name].groups)
    assert len(rep.groups) == groups


@pytest.mark.parametrize(("n", "name", "k"), [(8, "two-group", 4), (8, "wave", 1), (5, "wave", 1)])
def test_equal_groups_walk_at_the_cycle_timings_speed(n_traces, n, name, k):
    tr = n_traces[n, name]
    rep = analyse_gait(tr)
    assert rep.stride_length / rep.cycle_time == pytest.approx(predicted_speed(tr, k), rel=1e-9)


def test_regrouped_eight_legged_two_group_gait_is_not_named(n_traces):
    """The analyser names by groups: the eight-legged two-group gait with R1 and R2 (of
    different groups) trading swings has two groups, but not the alternating ones."""
    tr = n_traces[8, "two-group"]
    modes = tr.modes.copy()
    modes[:, [0, 1]] = modes[:, [1, 0]]
    rep = analyse_gait(replace(tr, modes=modes), start=200)
    assert rep.periodic and len(rep.groups) == 2 and rep.name == "irregular"


def test_four_legs_have_no_strictly_stable_wave_and_stand(n_traces):
    """Under the velocity law a quadruped's wave gait has duty 3/4, whose stability
    margin is zero (McGhee and Frank 1968): the hind leg never gets a lift that keeps
    Sm > 0, so the robot stands, never unstable."""
    r = RobotConfig.with_legs(4)
    assert abs(fixed_gaits(r)["wave"].min_margin(r)) < 1e-9
    tr = n_traces[4, "wave"]
    assert stability_violations(tr) == 0
    assert analyse_gait(tr).name == "standing"


@pytest.mark.parametrize("n", [5, 8])
def test_mjcf_of_n_legs_walks_on_mujoco(n):
    mujoco = pytest.importorskip("mujoco")
    from gaitsynth.physics.mjcf import build_mjcf
    from gaitsynth.physics.walk import walk
    from gaitsynth.robot.terrain import flat_terrain

    r = RobotConfig.with_legs(n)
    model = mujoco.MjModel.from_xml_string(build_mjcf(r, flat_terrain()))
    assert model.nu == 3 * n and model.nsensor == n + 2
    p = next(iter(fixed_gaits(r).values()))
    res = walk(Simulator(robot=r), FixedGaitController(p), 200, reference=FixedGaitController(p))
    s = res.summary()
    assert not s["fell"] and s["distance_ratio"] > 0.9
