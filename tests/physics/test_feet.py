"""The plan's feet closed on the body (physics.feet): the plan follows the physical
feet, a stance leg without ground descends again, the stance legs level the body, and a
fall ends the walk."""

import numpy as np
import pytest

from gaitsynth.physics import PhysicsConfig
from gaitsynth.physics.feet import (
    catch,
    count_unsupported,
    follow_feet,
    level_offsets,
    level_update,
    measured_margin,
    pose_error,
)
from gaitsynth.robot.simulator import DESCEND, SUPPORT, Simulator


def test_the_plan_follows_a_foot_only_beyond_the_band():
    plan = np.array([0.10, 0.10, 0.10, -0.05])
    foot = np.array([0.11, 0.20, 0.00, 0.30])
    follow = np.array([True, True, True, False])
    out = follow_feet(plan, foot, follow, 0.02)
    # inside the band untouched; beyond it held at the band's edge; not followed: as planned
    np.testing.assert_allclose(out, [0.10, 0.18, 0.02, -0.05])
    assert np.abs(out - foot)[follow].max() <= 0.02 + 1e-12


def test_unsupported_steps_count_in_a_row():
    c = np.zeros(3, dtype=np.int64)
    for u in ([True, False, True], [True, True, False], [True, True, True]):
        c = count_unsupported(c, np.array(u))
    np.testing.assert_array_equal(c, [3, 2, 1])


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_a_level_body_at_its_height_has_no_error():
    np.testing.assert_allclose(pose_error(0.3, np.eye(3), 0.3), 0.0)
    assert pose_error(0.28, np.eye(3), 0.3)[0] == pytest.approx(0.02)


def test_levelling_extends_the_legs_under_the_low_side():
    # rolled 5 deg about x: the body's -y side (right) is low
    err = pose_error(0.3, _rot_x(np.radians(5)), 0.3)
    feet = np.array([[0.0, 0.4], [0.0, -0.4]])
    c = level_update(np.zeros(3), err, 0.5, 0.05, np.array([0.8, 0.4]))
    dz = level_offsets(feet, c, 0.05)
    assert dz[1] < 0 < dz[0]  # the low side's foot reaches down, the high side's draws up
    assert dz[0] == pytest.approx(-dz[1])


def test_the_levelling_integrates_to_the_limit_and_no_further():
    err = np.array([0.01, 0.0, 0.0])  # 1 cm low
    c, seen = np.zeros(3), []
    for _ in range(40):
        c = level_update(c, err, 0.2, 0.02, np.array([0.8, 0.4]))
        seen.append(c[0])
    assert seen[0] == pytest.approx(0.002) and seen[4] == pytest.approx(0.01)
    assert max(seen) == pytest.approx(0.02)  # the windup is bounded
    feet = np.array([[0.8, 0.4], [-0.8, -0.4]])
    c = level_update(np.zeros(3), np.array([0.0, 1.0, 1.0]), 1.0, 0.02, np.array([0.8, 0.4]))
    assert np.abs(level_offsets(feet, c, 0.02)).max() <= 0.02 + 1e-12


def test_release_makes_stance_legs_descend_without_contact():
    sim = Simulator()
    s = sim.reset(np.zeros((1, 6)))
    assert (s.mode == SUPPORT).all() and s.contact.all()
    legs = np.array([[True, False, False, False, False, False]])
    r = sim.release(s, legs)
    assert r.mode[0, 0] == DESCEND and not r.contact[0, 0]
    assert (r.mode[0, 1:] == SUPPORT).all() and r.contact[0, 1:].all()
    assert sim.release(s, np.zeros((1, 6), bool)) is s
    # a leg in swing is not a stance leg: untouched
    swing = type(s)(**{**s.__dict__, "mode": np.full((1, 6), 2, np.int8)})
    assert (sim.release(swing, legs).mode == 2).all()


def test_stance_legs_are_released_by_default_and_the_rest_is_asked_for():
    p = PhysicsConfig()
    assert p.release_steps == 10 and p.end_on_fall
    assert p.follow_band == 0.0 and p.level_gain == 0.0


def test_the_new_options_are_validated():
    from pydantic import ValidationError

    for bad in ({"follow_band": -0.01}, {"release_steps": -1}, {"level_gain": -1.0},
                {"level_limit": 1.0}):  # fmt: skip
        with pytest.raises(ValidationError):
            PhysicsConfig(**bad)


# ----- on MuJoCo --------------------------------------------------------------------------
mujoco = pytest.importorskip("mujoco")

from gaitsynth.gaits import FixedGaitController  # noqa: E402
from gaitsynth.physics.walk import walk  # noqa: E402


@pytest.mark.parametrize("end", [True, False])
def test_a_fall_ends_the_walk_there(end):
    # servos too weak to carry the body: it comes down on the ground, a fall
    weak = PhysicsConfig(max_torque=2.0, end_on_fall=end)
    run = walk(Simulator(), FixedGaitController("tripod"), 60, weak)
    assert run.fell and run.first_fall_step is not None
    if end:  # the walk stops in the step of the fall; the trace and figures say so
        assert run.steps == run.first_fall_step + 1 == run.trace.steps < 60
    else:
        assert run.steps == 60 == run.trace.steps


def _rough_walk(physics: PhysicsConfig, steps: int, observe=None):
    """The fixed tripod with ground search over the rescue suite's rough-medium course 1
    (its stance feet lose their ground from about step 900 and, unreleased, stand so)."""
    from gaitsynth.benchmark import runs, suite

    s = suite.BY_NAME["rough-medium"]
    sim = runs.simulator("tripod-search", s, 1)
    return walk(sim, FixedGaitController("tripod", search_holes=True), steps, physics,
                seed=suite.eval_seed(1), record=False, observe=observe)  # fmt: skip


@pytest.mark.slow
def test_a_released_stance_leg_does_not_stand_without_ground():
    # the release alone (the heading hold, on by default, also takes most of these
    # unsupported steps away on this course: 37 of them with it and no release; so
    # does pressing stance feet at the physical feet, the default: see below)
    plain = {"follow_band": 0.0, "plane_hold": False, "press_at_feet": False}
    alone = _rough_walk(PhysicsConfig(release_steps=0, **plain), 1500)
    longest = np.zeros(6, dtype=np.int64)
    run_ = np.zeros(6, dtype=np.int64)

    def observe(world, plan):
        nonlocal run_
        lost = ((plan.mode[0] == -2) | (plan.mode[0] == -1)) & ~world.touch
        run_ = np.where(lost, run_ + 1, 0)
        np.maximum(longest, run_, out=longest)

    n = 10
    closed = _rough_walk(PhysicsConfig(release_steps=n, **plain), 1500, observe)
    assert alone.unsupported_stance_steps > 500  # the plan stands on a foot in the air
    assert closed.unsupported_stance_steps < alone.unsupported_stance_steps / 10
    # no leg stays in stance without its ground for more than the release's steps (+1:
    # the release acts on the next step's plan)
    assert longest.max() <= n + 1


@pytest.mark.slow
def test_stance_feet_pressed_where_they_stand_keep_their_ground():
    # the same walk: pressed under the plan's drifted tips, stance feet are pushed off
    # the ground they stand on (692 steps with one unsupported); pressed under the
    # physical feet, with no release, they keep it (51)
    plain = {"follow_band": 0.0, "plane_hold": False, "release_steps": 0}
    at_plan = _rough_walk(PhysicsConfig(press_at_feet=False, **plain), 1500)
    at_feet = _rough_walk(PhysicsConfig(press_at_feet=True, **plain), 1500)
    assert at_plan.unsupported_stance_steps > 500
    assert at_feet.unsupported_stance_steps < at_plan.unsupported_stance_steps / 5


def test_levelling_holds_the_body_at_its_posture_height():
    # without the feedforward the servos carry the body ~5 mm low: levelling takes it out
    h = Simulator().robot.height("normal")
    err = {}
    for gain in (0.0, 0.2):
        zs = []
        walk(Simulator(), FixedGaitController("tetrapod"), 200,
             PhysicsConfig(feedforward=False, level_gain=gain), record=False,
             observe=lambda w, plan, zs=zs: zs.append(w.data.xpos[w.torso][2]))  # fmt: skip
        err[gain] = h - float(np.mean(zs[100:]))
    assert err[0.0] > 0.003  # the sag
    assert abs(err[0.2]) < 0.001


def test_on_flat_ground_following_and_release_leave_the_walk_to_the_bit():
    # the tripod's stance feet stay within the band of the plan, and its rocking lets a
    # stance foot off the ground for 5 steps at most: neither option acts
    plain = PhysicsConfig(follow_band=0.0, release_steps=0)
    closed = PhysicsConfig(follow_band=0.02, release_steps=10)
    a = walk(Simulator(), FixedGaitController("tripod"), 300, plain)
    b = walk(Simulator(), FixedGaitController("tripod"), 300, closed)
    assert a.unsupported_stance_steps > 0  # the rock is there
    assert np.array_equal(a.trace.tip, b.trace.tip)
    assert np.array_equal(a.trace.body_x, b.trace.body_x)


def test_pressing_at_the_physical_feet_leaves_a_flat_walk_to_the_bit():
    # on flat ground the ground under a foot is 0 wherever the foot is
    at_plan, at_feet = PhysicsConfig(press_at_feet=False), PhysicsConfig(press_at_feet=True)
    a = walk(Simulator(), FixedGaitController("tripod"), 300, at_plan)
    b = walk(Simulator(), FixedGaitController("tripod"), 300, at_feet)
    assert np.array_equal(a.trace.tip, b.trace.tip)
    assert np.array_equal(a.trace.body_x, b.trace.body_x)


def test_the_measured_margin_is_the_support_polygons():
    """The signed margin of the centre of mass against the loaded feet's polygon: inside
    a square of side 0.4 m at its centre 0.2 m; outside (two feet or off the side) < 0."""
    feet = np.array([[0.2, 0.2], [0.2, -0.2], [-0.2, -0.2], [-0.2, 0.2], [0.0, 0.5], [0, -0.5]])
    four = np.array([True, True, True, True, False, False])
    assert measured_margin(feet, np.zeros(2), four) == pytest.approx(0.2)
    assert measured_margin(feet, np.array([0.3, 0.0]), four) < 0
    two = np.array([True, False, True, False, False, False])
    assert measured_margin(feet, np.zeros(2), two) <= 0


def test_the_support_reflex_keeps_stance_legs_down_and_lowers_rising_ones():
    mode = np.array([-2, -1, 2, 1, 2, 0], dtype=np.int8)
    desired = np.array([-1, -1, 2, 1, 2, 0], dtype=np.int8)  # two stance legs wish to lift
    assert np.array_equal(catch(desired, mode, False), desired)
    got = catch(desired, mode, True)
    assert got.tolist() == [-2, -2, 1, 1, 1, 0]
    assert np.array_equal(desired, [-1, -1, 2, 1, 2, 0])  # not changed in place


@pytest.mark.parametrize("posture", ["normal", "lowered"])
def test_on_flat_ground_the_support_reflex_leaves_the_tripod_to_the_bit(posture):
    # the flat tripod rocks onto two loaded feet of its stance group (its CoG then off
    # their polygon) but tilts under 2 deg, below the reflex's 3: it never acts
    from gaitsynth.robot.config import SimulatorConfig

    sim = Simulator(config=SimulatorConfig(posture=posture))
    a = walk(sim, FixedGaitController("tripod"), 300, PhysicsConfig(catch=False))
    b = walk(sim, FixedGaitController("tripod"), 300, PhysicsConfig(catch=True))
    assert b.caught_steps == 0 and a.max_tilt_deg < 2
    assert np.array_equal(a.trace.tip, b.trace.tip)
    assert np.array_equal(a.trace.body_x, b.trace.body_x)


def test_the_support_reflex_acts_on_a_body_tipping_off_its_feet():
    # servos too weak for the body, on six feet at the start: it sags and tips while the
    # tripod lifts; the reflex acts (it cannot save a robot that cannot stand)
    weak = PhysicsConfig(catch=True, max_torque=3.0, end_on_fall=False)
    run = walk(Simulator(), FixedGaitController("tripod"), 60, weak, record=False)
    assert run.caught_steps > 0


def test_a_lift_margin_on_physics_holds_back_only_lifts_that_would_break_it():
    # on flat ground no fixed gait lifts with less than 2 cm left: their walks keep every
    # bit; the tripod's lifting group leaves its other tripod less than 10 cm, so a 10 cm
    # margin holds every lift back and the robot stands
    for gait in ("tripod", "tetrapod", "wave"):
        a = walk(Simulator(), FixedGaitController(gait), 200, PhysicsConfig())
        b = walk(Simulator(), FixedGaitController(gait), 200, PhysicsConfig(lift_margin=0.02))
        assert np.array_equal(a.trace.tip, b.trace.tip), gait
        assert b.trace.config["simulator"]["stability_threshold"] == 0.02
        assert a.trace.config["simulator"]["stability_threshold"] == 0.0
    held = walk(Simulator(), FixedGaitController("tripod"), 200, PhysicsConfig(lift_margin=0.1))
    assert held.physics_distance < 0.01 < a.physics_distance
    assert not (held.trace.modes == 2).any()  # no leg ever swung
