"""The body's pose in the plane on MuJoCo: feet placed at the plan's world x whatever the
yaw, stance feet that stand still in the world, and the heading and lateral hold."""

import math
from pathlib import Path

import numpy as np
import pytest

from gaitsynth.physics import PhysicsConfig
from gaitsynth.physics.posing import PlanarPose, PlaneHold, hold, placed, world_x
from gaitsynth.robot.config import RobotConfig

mujoco = pytest.importorskip("mujoco")

from gaitsynth.gaits import FixedGaitController  # noqa: E402
from gaitsynth.physics.walk import PhysicsWorld, walk  # noqa: E402
from gaitsynth.robot.simulator import Simulator  # noqa: E402

OFFSET = RobotConfig().foot_xy_offset()
DATA = Path(__file__).parent / "data"


def _tips(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform([-0.2, -0.03, -0.1], [0.2, 0.03, 0.1], (6, 3))


@pytest.mark.parametrize("seed", range(4))
def test_a_placed_foot_is_at_the_plans_world_x_whatever_the_yaw(seed):
    """Data-driven: random tips and yaws; the body-frame y and z are the plan's."""
    rng = np.random.default_rng(seed)
    tip = _tips(rng)
    yaw = rng.uniform(-0.3, 0.3)
    got = placed(tip, OFFSET, yaw)
    assert np.allclose(world_x(got, OFFSET, yaw), OFFSET[:, 0] + tip[:, 0], atol=1e-12)
    assert np.array_equal(got[:, 1:], tip[:, 1:])
    assert np.allclose(placed(tip, OFFSET, 0.0), tip, atol=0)
    # the case of docs/physics.md: 9.3 deg of yaw put a rear left foot 7 cm behind
    # (a rear left foot at the centre of its working space, its tip handed over as is)
    unplaced = world_x(np.zeros((6, 3)), OFFSET, math.radians(9.3))[5] - OFFSET[5, 0]
    assert unplaced == pytest.approx(-0.067, abs=0.001)


def test_the_hold_takes_back_a_bounded_share_of_the_error():
    big = PlanarPose(1.0, 0.05, 0.2)
    to = hold(big, 0.1, 0.002, math.radians(0.25))
    assert (to.x, to.y) == (1.0, pytest.approx(0.048))
    assert to.yaw == pytest.approx(0.2 - math.radians(0.25))
    small = hold(PlanarPose(0.0, -0.01, -0.001), 0.1, 0.002, math.radians(0.25))
    assert (small.y, small.yaw) == (pytest.approx(-0.009), pytest.approx(-0.0009))
    assert hold(big, 0.0, 0.002, 0.1) == big


@pytest.mark.parametrize("seed", range(4))
def test_a_stance_foot_stands_still_in_the_world_through_the_holds_step(seed):
    """Data-driven: the stance feet's world places before and after a step in which the
    body moves by the plan's advance (along world x) and the hold's correction agree;
    the legs not in stance are placed, a leg out of the gait keeps its plan tip."""
    rng = np.random.default_rng(seed)
    last, tip = _tips(rng), _tips(rng)
    pose = PlanarPose(2.0, rng.uniform(-0.05, 0.05), rng.uniform(-0.2, 0.2))
    h = PlaneHold(OFFSET, last, 0.3, 0.01, math.radians(2.0), 1.0)
    stance = np.array([True, False, True, False, True, True])
    keep = np.array([False, False, False, False, False, True])
    advance = 0.01
    out = h.targets(tip, np.full(6, -advance), pose, stance & ~keep, keep)
    to = hold(pose, 0.3, 0.01, math.radians(2.0))

    def world(p, tips):
        b = OFFSET + tips[:, :2]
        c, s = math.cos(p.yaw), math.sin(p.yaw)
        return np.stack([p.x + c * b[:, 0] - s * b[:, 1], p.y + s * b[:, 0] + c * b[:, 1]], 1)

    moved = PlanarPose(pose.x + advance, to.y, to.yaw)
    st = stance & ~keep
    assert np.allclose(world(moved, out)[st], world(pose, last)[st], atol=1e-12)
    assert np.allclose(out[~stance & ~keep], placed(tip, OFFSET, to.yaw)[~stance & ~keep])
    assert np.array_equal(out[keep], tip[keep]) and np.array_equal(h.last, out)
    assert np.array_equal(out[st, 2], tip[st, 2])  # z is the plan's
    # within ``reach`` of the plan's place: a body that cannot follow winds up nothing
    short = PlaneHold(OFFSET, last, 0.3, 0.01, math.radians(2.0), 0.02)
    got = short.targets(tip, np.full(6, -advance), pose, st, keep)
    gap = np.hypot(*(got[:, :2] - placed(tip, OFFSET, to.yaw)[:, :2]).T)
    far = np.hypot(*(out[:, :2] - placed(tip, OFFSET, to.yaw)[:, :2]).T) > 0.02
    assert (st & far).any() and np.allclose(gap[st & far], 0.02)
    assert np.allclose(got[st & ~far], out[st & ~far])


def _standing_yawed(y0: float, yaw0: float) -> tuple[PhysicsWorld, np.ndarray]:
    """A MuJoCo robot standing on six feet at body y0 (m) and yaw0 (rad), its feet on the
    ground where the plan's tips put them with the body at y = 0, yaw = 0."""
    sim = Simulator()
    world = PhysicsWorld(sim, PhysicsConfig())
    tip = sim.reset(
        FixedGaitController("tripod").initial_tip_x(sim, 1, np.random.default_rng(0))
    ).tip[0]
    c, s = math.cos(yaw0), math.sin(yaw0)
    p = OFFSET + tip[:, :2] - np.array([0.0, y0])
    start = tip.copy()
    start[:, 0] = c * p[:, 0] + s * p[:, 1] - OFFSET[:, 0]
    start[:, 1] = -s * p[:, 0] + c * p[:, 1] - OFFSET[:, 1]
    world.place(start, 0.0)
    world.data.qpos[1] = y0
    world.data.qpos[3:7] = (math.cos(yaw0 / 2), 0.0, 0.0, math.sin(yaw0 / 2))
    world.mj.mj_forward(world.model, world.data)
    world.contacts()
    world.advance(start, 0.5, world.feedforward(world.touch))
    return world, start


@pytest.mark.parametrize("gain", [0.0, 0.1])
def test_a_yawed_body_standing_is_steered_back_by_the_hold(gain):
    y0, yaw0 = 0.02, math.radians(4.0)
    world, start = _standing_yawed(y0, yaw0)
    h = PlaneHold(OFFSET, start, gain, 0.002, math.radians(0.25), 0.05)
    six, none = np.ones(6, dtype=bool), np.zeros(6, dtype=bool)
    for _ in range(80):  # 4 s
        world.contacts()
        world.advance(h.targets(start, np.zeros(6), PlanarPose.of(world), six, none),
                      feedforward=world.feedforward(world.touch))  # fmt: skip
    end = PlanarPose.of(world)
    if gain == 0:  # nothing held: the body stays where it stood
        assert abs(end.yaw - yaw0) < math.radians(0.3) and abs(end.y - y0) < 0.003, end
    else:
        assert abs(end.yaw) < math.radians(0.3) and abs(end.y) < 0.003, end


def test_a_walk_records_the_bodys_yaw_and_y():
    run = walk(Simulator(), FixedGaitController("tripod"), 60, PhysicsConfig(plane_hold=True))
    ex = run.trace.extras
    yaw, y = ex["yaw_deg"], ex["body_y"]
    assert run.max_abs_yaw_deg == pytest.approx(np.abs(yaw).max()) and yaw.shape == (60,)
    assert 0 < run.max_abs_yaw_deg < 2
    assert run.mean_abs_yaw_deg == pytest.approx(np.abs(yaw).mean())
    assert run.final_y_m == y[-1] and run.max_abs_y_m == pytest.approx(np.abs(y).max())
    s = run.summary()
    assert s["final_y_m"] == y[-1] and 0 < s["ground_lookup_error_m"] < 0.02


class _Push:
    """A yaw torque (N m) on the body over the walk's first physics steps."""

    def __init__(self, torque: float, steps: int) -> None:
        self.torque, self.steps, self.k = torque, steps, 0

    def __call__(self, world) -> None:  # noqa: ANN001
        self.k += 1
        world.data.xfrc_applied[world.torso, 5] = self.torque if self.k < self.steps else 0.0


@pytest.mark.slow
def test_a_tripod_pushed_off_its_heading_is_steered_back_on_it():
    # 50 N m of yaw on the body over the first 0.4 s turns the tripod 3 deg; nothing
    # held, it walks on turned and drifts sideways; held, it walks straight on its line
    runs = {}
    for on in (False, True):
        yaw = []

        def observe(world, plan, yaw=yaw):
            yaw.append(math.degrees(PlanarPose.of(world).yaw))

        run = walk(Simulator(), FixedGaitController("tripod"), 400, PhysicsConfig(plane_hold=on),
                   record=False, observe=observe, each_physics_step=_Push(50.0, 200))  # fmt: skip
        runs[on] = run, np.abs(yaw)
    (off, yaw_off), (held, yaw_held) = runs[False], runs[True]
    assert yaw_off[-100:].mean() > 2 and abs(off.final_y_m) > 0.05, off.summary()
    assert yaw_held[-100:].mean() < 0.5 and abs(held.final_y_m) < 0.01, held.summary()
    assert held.physics_distance > 0.95 * off.physics_distance > 2.5


def test_the_reach_is_taken_from_the_physical_feet_not_the_turning_placement():
    """A body yawed 10 deg whose stance feet track their commands: front and rear ones'
    held commands lie over 5 cm from ``placed`` (which turns x with the measured
    yaw and keeps y), so
    a reach taken from there moves every stance command towards a place that turns
    with the body (the 38 deg spin, docs/decisions/heading-hold.md); taken from the
    physical feet it holds them where the feet stand."""
    rng = np.random.default_rng(3)
    tip = _tips(rng)
    pose = PlanarPose(1.0, 0.0, math.radians(10.0))
    # the stance feet where a body turned 10 deg finds feet that it put down at yaw 0
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    p = OFFSET + tip[:, :2]
    last = tip.copy()
    last[:, 0] = c * p[:, 0] + s * p[:, 1] - OFFSET[:, 0]
    last[:, 1] = -s * p[:, 0] + c * p[:, 1] - OFFSET[:, 1]
    stance, none = np.ones(6, dtype=bool), np.zeros(6, dtype=bool)
    args = (tip, np.zeros(6), pose, stance, none)
    free = PlaneHold(OFFSET, last, 0.1, 0.002, math.radians(0.25), 1.0).targets(*args)
    to = placed(tip, OFFSET, hold(pose, 0.1, 0.002, math.radians(0.25)).yaw)
    far = np.hypot(*(free[:, :2] - to[:, :2]).T) > 0.05
    assert far.sum() >= 2  # a foot 0.45 m ahead of or behind the middle turns 7.8 cm in y
    from_feet = PlaneHold(OFFSET, last, 0.1, 0.002, math.radians(0.25), 0.05)
    assert np.allclose(from_feet.targets(*args, feet=last), free, atol=1e-12, rtol=0)
    from_plan = PlaneHold(OFFSET, last, 0.1, 0.002, math.radians(0.25), 0.05).targets(*args)
    assert np.allclose(np.hypot(*(from_plan[far, :2] - to[far, :2]).T), 0.05)


def _spinning_synthesizer():
    from gaitsynth.synth.checkpoint import load_checkpoint

    synth = load_checkpoint(DATA / "search_member_3.npz", learn=False, explore=False)
    synth.skip_starts(1)
    return synth


@pytest.mark.parametrize("who", ["tripod", "search member 3"])
def test_a_flat_walk_under_the_hold_keeps_its_heading(who):
    """Regression: the physics study's search learner, member 3 from its second start
    (tests/physics/data, saved from that study's checkpoint), spun to -38 deg within
    100 steps and stood at 0.29 m while the hold's reach kept its stance commands 5 cm
    from a place that turns with the measured yaw (docs/decisions/heading-hold.md). Its
    start kicks the body about 9 deg at step 11 with the hold off too; held, it turns
    back."""
    ctrl = FixedGaitController("tripod") if who == "tripod" else _spinning_synthesizer()
    run = walk(Simulator(), ctrl, 400, PhysicsConfig(), seed=0 if who == "tripod" else 3,
               record=False)  # fmt: skip
    assert not run.fell and run.physics_distance > 1.5, run.summary()
    assert run.max_abs_yaw_deg < 15 and run.mean_abs_yaw_deg < 2, run.summary()
    assert abs(run.final_y_m) < 0.01, run.summary()
