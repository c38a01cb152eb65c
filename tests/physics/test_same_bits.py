"""The physics walk's batched and compiled paths give the bits that the plain ones give:
the statics of every link point at once, one SVD for the rank and the pseudo-inverse,
MuJoCo's contacts read in a kernel, the servo ramp's commands computed at once, the
ground looked up on kept profiles, the plane hold and inverse kinematics compiled."""

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from gaitsynth.gaits import FixedGaitController  # noqa: E402
from gaitsynth.physics.config import PhysicsConfig  # noqa: E402
from gaitsynth.physics.dynamics import (  # noqa: E402
    G,
    LinkMasses,
    distribute,
    grasp_map,
    joint_torques,
    leg_gravity_torques,
    leg_jacobian,
    link_points,
    pseudo_inverse,
    skew,
)
from gaitsynth.physics.posing import PlanarPose, PlaneHold, hold, placed  # noqa: E402
from gaitsynth.physics.statics import MeasuredPose, feet_and_cog, leg_origins  # noqa: E402
from gaitsynth.physics.walk import MAX_LEGS, PhysicsWorld, _step_figures, walk  # noqa: E402
from gaitsynth.robot.config import RobotConfig, SimulatorConfig  # noqa: E402
from gaitsynth.robot.kinematics import forward_kinematics, inverse_kinematics  # noqa: E402
from gaitsynth.robot.simulator import Simulator  # noqa: E402
from gaitsynth.robot.terrain import generate_rough_terrain  # noqa: E402
from oracles import posing as plain  # noqa: E402
from oracles.statics import contacts, point  # noqa: E402


def _angles(rng, shape):
    wide = rng.uniform(-math.pi, math.pi, shape)
    walking = rng.uniform(-0.6, 0.6, shape) + [0.0, 0.3, -1.4]
    return np.where(rng.random(shape[:-1] + (1,)) < 0.5, wide, walking)


@pytest.mark.parametrize("seed", range(3))
def test_every_link_point_at_once_is_each_point_alone(seed):
    robot, rng = RobotConfig(), np.random.default_rng(seed)
    links = LinkMasses.of(robot, PhysicsConfig())
    for _ in range(50):
        q = _angles(rng, (6, 3))
        pos, jac = link_points(robot, q, links, tip=True)
        for k, arms in enumerate(links.points):
            want = point(robot, q, *arms)
            assert np.array_equal(pos[k], want[0]) and np.array_equal(jac[k], want[1])
        assert np.array_equal(pos[-1], forward_kinematics(robot, q[None])[0])
        assert np.array_equal(jac[-1], point(robot, q, robot.coxa, robot.femur,
                                                    robot.tibia)[1])  # fmt: skip
        batch = _angles(rng, (4, 6, 3))  # leading axes: one kernel call
        assert np.array_equal(leg_jacobian(robot, batch),
                              point(robot, batch, robot.coxa, robot.femur,
                                           robot.tibia)[1])  # fmt: skip


def test_the_links_weight_and_the_cog_are_each_links_alone():
    robot, p, rng = RobotConfig(), PhysicsConfig(), np.random.default_rng(7)
    links = LinkMasses.of(robot, p)
    origin = leg_origins(robot)
    for _ in range(50):
        q = _angles(rng, (6, 3))
        rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        pos = rng.normal(size=3)
        up = rot.T @ [0.0, 0.0, 1.0]
        tau = np.zeros((6, 3))
        total, moment = p.body_mass, p.body_mass * pos
        for arms, m in zip(links.points, links.masses, strict=True):
            pts, jc = point(robot, q, *arms)
            tau += np.einsum("nij,i->nj", jc, m * G * up)
            total += m * robot.n_legs
            moment = moment + m * ((pts + origin) @ rot.T + pos).sum(axis=0)
        cog = moment / total
        feet = (forward_kinematics(robot, q[None])[0] + origin) @ rot.T + pos - cog
        assert np.array_equal(leg_gravity_torques(robot, q, links, rot), tau)
        got = feet_and_cog(robot, q, rot, pos, links, p)
        assert np.array_equal(got[0], feet) and np.array_equal(got[1], cog)
        assert got[2] == total


def _grasp_maps(rng):
    for t in range(400):
        k = int(rng.integers(1, 7))
        feet = rng.normal(0.0, 0.4, (k, 3))
        if t % 4 == 1 and k >= 2:  # in a line
            feet = feet[:1] + rng.normal(size=(k, 1)) * rng.normal(size=3)
        elif t % 4 == 2:  # zeros, of either sign after the skew
            feet[rng.random((k, 3)) < 0.3] = 0.0
        elif t % 4 == 3 and k >= 3:  # nearly in a line
            line = feet[:1] + rng.normal(size=(k, 1)) * rng.normal(size=3)
            feet = line + rng.normal(0.0, 10.0 ** rng.uniform(-16, -6), (k, 3))
        yield feet


def test_one_svd_gives_numpys_pseudo_inverse_and_rank():
    rng = np.random.default_rng(3)
    decided = {True: 0, False: 0}
    for feet in _grasp_maps(rng):
        g = grasp_map(feet)
        top = np.tile(np.eye(3), (1, len(feet)))
        plain = np.concatenate([top, np.concatenate(list(skew(feet)), axis=1)], axis=0)
        assert g.tobytes() == plain.tobytes()  # -0.0 where the skew makes one
        pinv, full = pseudo_inverse(g)
        assert np.array_equal(pinv, np.linalg.pinv(g))
        assert full == (np.linalg.matrix_rank(g) == 6)
        decided[full] += 1
        w = np.array([0.0, 0.0, 98.1, 0.0, 0.0, 0.0])
        if full:
            assert np.array_equal(distribute(feet, w), (np.linalg.pinv(g) @ w).reshape(-1, 3))
        else:
            with pytest.raises(ValueError, match="rank"):
                distribute(feet, w)
    assert min(decided.values()) > 50  # both kinds of grasp maps were tried


def test_the_contacts_kernel_reads_what_a_loop_over_mujocos_contacts_reads():
    sim = Simulator(terrain=generate_rough_terrain(5), config=SimulatorConfig(posture="lowered"))
    seen = {"steps": 0, "contacts": 0}

    def observe(world, plan):
        touching = plan.contact[0]
        want = contacts(world, touching)
        got = world.contacts(touching)
        assert np.array_equal(got[0], want[0]) and got[1] == want[1]
        assert np.array_equal(world.touch, want[2])
        seen["steps"] += 1
        seen["contacts"] += world.data.ncon

    walk(sim, FixedGaitController("tripod", search_holes=True), 150, record=False,
         observe=observe)  # fmt: skip
    assert seen["steps"] == 150 and seen["contacts"] > 300


def test_the_heightfield_of_a_course_of_tracks_is_its_profiles():
    """``Terrain.ground`` (what the physics walk's feet meet at their measured x and y)
    of a course of tracks: at y >= 0 the left profile's heights, below the right's, to
    the bit (at random x and on every breakpoint)."""
    rng = np.random.default_rng(0)
    for seed in range(3):
        terrain = generate_rough_terrain(seed)
        x = rng.uniform(-1.0, terrain.length + 1.0, (40, 6))
        x[0, :4] = terrain.profile("left")[0][:4]
        left = rng.random((40, 6)) < 0.5
        y = np.where(left, rng.uniform(0.0, 1.0, x.shape), -rng.uniform(1e-9, 1.0, x.shape))
        y[1, :] = 0.0  # the centre line is the left track's
        left[1, :] = True
        want = np.empty(x.shape)
        for flag, side in ((True, "left"), (False, "right")):
            xs, hs = terrain.profile(side)
            want[left == flag] = hs[np.searchsorted(xs, x[left == flag], side="right")]
        assert np.array_equal(terrain.ground.height(x, y), want)
        assert np.array_equal(terrain.height(x, left), want)


def test_the_ramps_commands_are_those_of_one_physics_step_at_a_time():
    sim = Simulator()
    world = PhysicsWorld(sim, PhysicsConfig())
    plan = sim.reset(FixedGaitController("tripod").initial_tip_x(sim, 1, np.random.default_rng(0)))
    world.place(plan.tip[0], 0.0)
    seen = []
    world.each_physics_step = lambda w: seen.append(w.data.ctrl.copy())
    start = world.data.ctrl.copy()
    new = plan.tip[0].copy()
    new[:, 0] += 0.01
    world.advance(new, feedforward=np.full((6, 3), 0.5))
    end = (world.target + 0.5 / world.p.kp).ravel()
    n, p = world.substeps, world.p
    lead = (p.kv / p.kp) * (end - start) / (n * p.timestep)
    want = [start + (end - start) * (j / n) + lead for j in range(1, n + 1)]
    assert np.array_equal(np.array(seen), np.array(want))


def test_a_measured_pose_reads_the_world_as_the_plain_statics_do():
    sim = Simulator()
    world = PhysicsWorld(sim, PhysicsConfig())
    plan = sim.reset(FixedGaitController("tripod").initial_tip_x(sim, 1, np.random.default_rng(0)))
    world.place(plan.tip[0], 0.0)
    world.advance(plan.tip[0], 0.2)
    robot, links = sim.robot, LinkMasses.of(sim.robot, world.p)
    pose = MeasuredPose.of(robot, world, links, world.p)
    q = world.data.qpos[world.qadr.ravel()].reshape(-1, 3)
    rot = world.data.xmat[world.torso].reshape(3, 3)
    assert np.array_equal(pose.q, q) and np.array_equal(pose.rot, rot)
    assert np.array_equal(pose.jac, leg_jacobian(robot, q))
    assert np.array_equal(pose.gravity, leg_gravity_torques(robot, q, links, rot))
    feet, _, mass = feet_and_cog(robot, q, rot, world.data.xpos[world.torso], links, world.p)
    assert np.array_equal(pose.feet, feet) and pose.mass == mass


def test_walks_on_threads_are_the_walks_one_at_a_time():
    # the benchmark's batch: independent models and MjData, mj_step releasing the GIL
    from concurrent.futures import ThreadPoolExecutor

    from gaitsynth.physics.instability import mujoco_module, warnings_kept

    def one(seed):
        lowered = SimulatorConfig(posture="lowered")
        sim = Simulator(terrain=generate_rough_terrain(seed), config=lowered)
        return walk.__wrapped__(sim, FixedGaitController("tripod"), 60, seed=seed)

    alone = [one(s) for s in range(3)]
    with warnings_kept(mujoco_module()), ThreadPoolExecutor(3) as pool:
        threaded = list(pool.map(one, range(3)))
    for a, b in zip(alone, threaded, strict=True):
        assert np.array_equal(a.trace.tip, b.trace.tip)
        assert np.array_equal(a.trace.extras["body_z"], b.trace.extras["body_z"])
        assert a.physics_distance == b.physics_distance


def test_the_contacts_kernel_sees_the_body_down_as_the_loop_does():
    sim = Simulator()
    world = PhysicsWorld(sim, PhysicsConfig())
    plan = sim.reset(FixedGaitController("tripod").initial_tip_x(sim, 1, np.random.default_rng(0)))
    world.place(plan.tip[0], 0.0)
    # the torso sunk 2 mm into the ground (whose top lies a foot radius under z = 0)
    world.data.qpos[2] = 0.5 * world.p.body_thickness - world.p.foot_radius - 0.002
    mujoco.mj_forward(world.model, world.data)
    touching = np.ones(6, bool)
    want = contacts(world, touching)
    got = world.contacts(touching)
    assert want[1] and got[1]
    assert np.array_equal(got[0], want[0]) and np.array_equal(world.touch, want[2])


def test_the_compiled_plane_hold_is_its_numpy_steps():
    rng = np.random.default_rng(11)
    offset = RobotConfig().foot_xy_offset()
    for t in range(300):
        tip, last = rng.uniform(-0.2, 0.2, (2, 6, 3))
        step = rng.uniform(-0.03, 0.03, 6)
        y, yaw = rng.normal(0.0, 0.05), rng.normal(0.0, 0.2)
        gain, max_y, max_yaw = rng.uniform(0, 1), rng.uniform(0, 0.01), rng.uniform(0, 0.02)
        reach = rng.uniform(0.0, 0.1) if t % 5 else 0.0
        stance, keep = rng.random((2, 6)) < [[0.6], [0.15]]
        feet = None if t % 3 == 0 else rng.uniform(-0.2, 0.2, (6, 3))
        if t % 7 == 1:  # a foot right on its held command: the norm's floor
            feet = last.copy()
            step[:] = 0.0
        want = plain.hold_targets(tip, step, y, yaw, gain, max_y, max_yaw, reach, offset,
                                  last, stance, keep, feet)  # fmt: skip
        held = PlaneHold(offset, last, gain, max_y, max_yaw, reach)
        got = held.targets(tip, step, PlanarPose(1.0, y, yaw), stance, keep, feet)
        assert got.tobytes() == want.tobytes()
        assert np.array_equal(held.last, want)
        assert placed(tip, offset, yaw).tobytes() == plain.placed(tip, offset, yaw).tobytes()
        to = hold(PlanarPose(0.0, y, yaw), gain, max_y, max_yaw)
        assert (to.y, to.yaw) == plain.hold(y, yaw, gain, max_y, max_yaw)


def test_the_compiled_inverse_kinematics_is_its_numpy_steps():
    robot, rng = RobotConfig(), np.random.default_rng(12)
    side = robot.sides().astype(float)
    seen = {"reached": 0, "not": 0}
    for shape in ((6,), (40, 6), (2, 30, 6)):
        tip = rng.uniform([-0.3, -0.2, -0.5], [0.3, 0.2, 0.3], shape + (3,))
        tip[..., 0] *= rng.random(shape) < 0.9  # zeros, of both signs after the products
        got = inverse_kinematics(robot, tip, side, check=False)
        want = plain.inverse_kinematics(robot, tip, side)
        assert got.tobytes() == want.tobytes()
        seen["not"] += int(np.isnan(got[..., 0]).sum())
        seen["reached"] += int(np.isfinite(got[..., 0]).sum())
    assert min(seen.values()) > 20, seen  # both kinds were tried


def test_the_joint_torques_kernel_is_numpys_products():
    robot, rng = RobotConfig(), np.random.default_rng(13)
    links = LinkMasses.of(robot, PhysicsConfig())
    for _ in range(200):
        q = _angles(rng, (6, 3))
        rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        forces = rng.normal(0.0, 30.0, (6, 3)) * (rng.random((6, 1)) < 0.6)
        jac, grav = leg_jacobian(robot, q), leg_gravity_torques(robot, q, links, rot)
        want = -np.einsum("nij,ni->nj", jac, forces @ rot) + grav
        got = joint_torques(robot, q, forces, links, rot, jac, grav)
        assert got.tobytes() == want.tobytes()


@pytest.mark.parametrize("n", [3, 6, 7, 8, 9, 17, MAX_LEGS])
def test_a_steps_figures_are_numpys_sums(n):
    """The walk's per-step figures (contact agreement, ground look-up error, foot slip)
    in one kernel: NumPy's masked sums, whose order changes at 8 terms and beyond."""
    rng = np.random.default_rng(n)
    for _ in range(200):
        new, last, planned, stance, active = rng.random((5, n)) < 0.7
        feet, feet0 = rng.normal(0.0, 0.5, (2, n, 3))
        read_x = rng.normal(0.0, 0.5, n)
        x0, kx0 = rng.normal(size=2)
        got = _step_figures(new, last, planned, stance, active, feet, feet0, read_x, x0, kx0)
        on, both = stance & new, last & new
        rx = read_x + x0 - kx0
        want = (int(np.sum((new == planned) & active)), int(active.sum()),
                float(np.abs(feet[on, 0] - rx[on]).sum()), int(on.sum()),
                float(np.hypot(*(feet[both, :2] - feet0[both, :2]).T).sum()), int(both.sum()))
        assert got == want


def test_the_measured_margin_kernel_is_the_support_geometrys():
    from gaitsynth.physics.feet import measured_margin
    from gaitsynth.robot.stability import support_geometry

    rng = np.random.default_rng(14)
    signs = set()
    for n in (4, 6, 8):
        for _ in range(200):
            feet = rng.normal(0.0, 0.4, (n, 3))[:, :2]  # a strided view, as the walk's
            com, loaded = rng.normal(0.0, 0.2, 2), rng.random(n) < 0.6
            want = support_geometry((feet - com)[None], loaded[None]).stability_margin[0]
            got = measured_margin(feet, com, loaded)
            assert got == want  # -inf with fewer than three loaded feet
            signs.add(np.sign(got))
    assert signs >= {-1.0, 1.0}  # inside and outside were both tried
