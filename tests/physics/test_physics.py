"""MuJoCo physics: the model from the configuration, its kinematics equal to ours, and
the fixed gaits walked on it within 15 % of the kinematic model's distance."""

import json
from dataclasses import replace

import numpy as np
import pytest

from gaitsynth.physics import PhysicsConfig

mujoco = pytest.importorskip("mujoco")

from gaitsynth.cli import main  # noqa: E402
from gaitsynth.gaits import FixedGaitController  # noqa: E402
from gaitsynth.physics.mjcf import build_mjcf, joint_ranges  # noqa: E402
from gaitsynth.physics.walk import stance_targets, walk  # noqa: E402
from gaitsynth.robot.config import LegMount, RobotConfig, SimulatorConfig  # noqa: E402
from gaitsynth.robot.kinematics import forward_kinematics, inverse_kinematics  # noqa: E402
from gaitsynth.robot.simulator import LegEvent, Simulator  # noqa: E402
from gaitsynth.robot.terrain import (  # noqa: E402
    PIT_DEPTH,
    Segment,
    Terrain,
    flat_terrain,
    generate_rough_terrain,
)
from gaitsynth.trace import Trace  # noqa: E402

FIVE_LEGS = RobotConfig(legs=tuple(m for m in RobotConfig().legs if m.name != "R1"))


@pytest.mark.parametrize(
    "robot, terrain, posture",
    [(RobotConfig(), flat_terrain(), "normal"),
     (RobotConfig(), generate_rough_terrain(3), "lowered"),
     (FIVE_LEGS, flat_terrain(), "normal")],
)  # fmt: skip
def test_the_model_compiles_with_a_servo_per_joint(robot, terrain, posture):
    m = mujoco.MjModel.from_xml_string(build_mjcf(robot, terrain, posture))
    assert m.nu == 3 * robot.n_legs and m.njnt == 1 + 3 * robot.n_legs
    assert m.nq == 7 + 3 * robot.n_legs
    assert np.all(m.jnt_limited[1:]) and np.all(m.actuator_forcelimited)


@pytest.mark.parametrize("seed", range(4))
def test_mujoco_places_the_tips_where_our_forward_kinematics_does(seed):
    """Data-driven: random joint angles within the joint ranges, every leg at once."""
    robot = RobotConfig(legs=(*RobotConfig().legs[:5], LegMount(name="L3", x=-0.5, y=0.2)))
    m = mujoco.MjModel.from_xml_string(build_mjcf(robot, flat_terrain()))
    d = mujoco.MjData(m)
    rng = joint_ranges(robot, 0.0)
    q = np.random.default_rng(seed).uniform(rng[:, 0], rng[:, 1], (robot.n_legs, 3))
    d.qpos[7:] = q.ravel()
    mujoco.mj_kinematics(m, d)
    got = np.array([d.site(f"{n}_tip").xpos for n in robot.leg_names])
    want = forward_kinematics(robot, q[None])[0]
    want[:, :2] += robot.foot_xy_offset()
    want[:, 2] += robot.body_height - robot.hip_height  # leg frame -> world, body level
    assert np.allclose(got, want, atol=1e-12)


def test_every_stance_foot_is_pressed_to_the_ground_touching_or_not():
    """A stance-mode foot goes to the ground under it, whether or not it touches (a foot
    the body's roll lifted would otherwise hang and the plan wait for it); a swing foot
    keeps its planned tip; a stance foot over a hole deeper than reach is not pressed."""
    from dataclasses import replace

    sim = Simulator()
    plan = sim.reset(np.zeros((1, 6)))
    tip = plan.tip.copy()
    tip[0, :, 2] += 0.03  # every tip 3 cm above the ground
    mode = np.array([[-2, -1, -2, 2, 1, -2]], dtype=np.int8)
    contact = np.array([[True, True, False, False, False, False]])
    got = stance_targets(sim, replace(plan, tip=tip, mode=mode, contact=contact))
    ground = sim.ground_z(tip[:, :, 0], plan.body_x)[0]
    stance = np.array([True, True, True, False, False, True])
    assert np.allclose(got[stance, 2], ground[stance])
    assert np.allclose(got[~stance], tip[0, ~stance]) and np.allclose(got[:, :2], tip[0, :, :2])
    pit = Segment(kind="pit", x=0.0, length=5.0, height=PIT_DEPTH)
    deep = Simulator(terrain=Terrain(segments=(pit,)))
    over = stance_targets(deep, replace(plan, tip=tip, mode=mode, contact=contact,
                                        body_x=np.array([2.5])))  # fmt: skip
    assert np.allclose(over, tip[0])  # no ground within reach: nothing pressed


def test_a_stance_foot_is_pressed_to_the_ground_under_the_physical_foot():
    """The plan's tip drifts from the physical foot when the body moves otherwise than
    planned: a foot standing on a 4 cm hill whose planned tip has left the hill is
    pressed to the hill (its measured tip's ground), not 4 cm down into the body's
    side; without the measured tips, to the ground under the plan's tip."""
    from dataclasses import replace

    hill = Segment(kind="bump_low", x=0.0, length=1.0, height=0.04)
    sim = Simulator(terrain=Terrain(segments=(hill,)))
    plan = sim.reset(np.zeros((1, 6)))
    mode = np.full((1, 6), -2, dtype=np.int8)
    body_x = np.array([0.85 - float(sim.world_x(np.zeros((1, 6)), np.zeros(1))[0, 0])])
    plan = replace(plan, mode=mode, body_x=body_x)  # leg 0 centred at x = 0.85
    tip = plan.tip.copy()
    tip[0, 0, 0] = 0.17  # the plan has leg 0 off the hill (it ends at x = 1.0) ...
    feet = tip[0].copy()
    feet[0, 0] = 0.12  # ... where the physical foot still stands on it
    planned = replace(plan, tip=tip)
    assert sim.ground_z(tip[:, :, 0], body_x)[0, 0] < sim.ground_z(feet[None, :, 0], body_x)[0, 0]
    at_plan = stance_targets(sim, planned)
    at_feet = stance_targets(sim, planned, feet)
    assert at_feet[0, 2] == pytest.approx(sim.ground_z(feet[None, :, 0], body_x)[0, 0])
    assert at_plan[0, 2] == pytest.approx(sim.ground_z(tip[:, :, 0], body_x)[0, 0])
    assert at_feet[0, 2] - at_plan[0, 2] == pytest.approx(0.04)
    assert np.allclose(at_feet[:, :2], tip[0, :, :2])  # only z: x and y stay the plan's


def test_joint_ranges_hold_every_tip_of_the_working_space():
    rng = joint_ranges(RobotConfig(), 0.0)
    assert np.all(rng[:, 0] < rng[:, 1])
    wide = joint_ranges(RobotConfig(), 15.0)
    assert np.allclose(wide - rng, np.radians([[-15, 15]] * 3))


@pytest.mark.slow
@pytest.mark.parametrize("gait", ["tripod", "tetrapod", "wave"])
def test_fixed_gaits_walk_on_physics_as_far_as_the_kinematic_model_promises(gait):
    run = walk(Simulator(), FixedGaitController(gait), 1000,
               reference=FixedGaitController(gait))  # fmt: skip
    assert run.kinematic_distance > 1.0
    assert 0.85 <= run.ratio <= 1.15, run.summary()
    assert not run.fell and run.max_tilt_deg < 10
    assert run.contact_agreement > 0.9
    tr = run.trace
    assert tr is not None and tr.steps == 1000 and np.isfinite(tr.tip).all()
    assert tr.body_x[-1] - tr.body_x[0] == pytest.approx(run.physics_distance, abs=0.05)


@pytest.mark.slow
def test_a_lost_leg_leaves_the_ground_and_the_walk_goes_on():
    sim = Simulator(events=(LegEvent(leg="R1", step=100),))
    run = walk(sim, FixedGaitController("wave"), 400, reference=FixedGaitController("wave"))
    tr = run.trace
    assert not tr.contact[150:, 0].any()  # R1 held up at its rest pose
    assert tr.body_x[-1] - tr.body_x[150] > 0.1 and not run.fell


def test_the_physics_walk_follows_the_plans_moved_leg_frames():
    """A synthesizer that re-spreads its working spaces after a loss (``leg_switch``)
    walks on physics: the world's frames follow the plan's every step, its joint
    targets are the robot's own inverse kinematics of the tips in the robot's frames,
    and the measured tips come back in the plan's frames. The plan's stance feet stay
    where the physical feet stand: the plane hold bounds its targets about the feet in
    the plan's frames (in the robot's: 0.28 m apart on the mean, 0.36 m at most)."""
    from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig

    syn = GaitSynthesizer(RobotConfig(), SynthesizerConfig(leg_switch="lost"), [0])
    sim = Simulator(events=(LegEvent(leg="R1", step=20),))
    seen, apart = [], []

    def observe(world, plan):
        assert np.array_equal(world.frame_shift, sim.workspace_shift)
        if np.any(world.frame_shift):
            tip = plan.tip[0]
            home = tip.copy()
            home[:, 0] += world.frame_shift
            q = inverse_kinematics(sim.robot, home[None], sim.robot.sides().astype(float),
                                   check=False)[0]  # fmt: skip
            got = world.targets_of(tip)
            ok = np.isfinite(q)
            assert np.array_equal(got[ok], q[ok])
            _, _, _, tips = world.pose()
            back = world.in_plan(tips)
            assert np.allclose(back[:, 0], tips[:, 0] - world.frame_shift)
            seen.append(True)
            down = ((plan.mode[0] == -2) | (plan.mode[0] == -1)) & world.touch
            apart.append(float(np.abs(tip[down, 0] - back[down, 0]).max(initial=0.0)))

    run = walk(sim, syn, 400, observe=observe)
    assert run.trace.config["respreads"] and seen and not run.fell
    assert max(apart) < 0.1 and np.mean(apart) < 0.05, (max(apart), np.mean(apart))


@pytest.mark.slow
def test_the_same_seed_gives_the_same_physics_bit_for_bit():
    a = walk(Simulator(), FixedGaitController("tripod"), 200)
    b = walk(Simulator(), FixedGaitController("tripod"), 200)
    assert np.array_equal(a.trace.tip, b.trace.tip)
    assert np.array_equal(a.trace.body_x, b.trace.body_x)


def test_physics_command_writes_a_trace_that_loads_and_prints_json(tmp_path, capsys):
    out = tmp_path / "p"
    assert main(["physics", "--controller", "wave", "--steps", "200", "--out", str(out),
                 "--json", "--no-plots"]) == 0  # fmt: skip
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for key in ("kinematic_distance", "physics_distance", "fell", "max_tilt_deg",
                "mean_foot_slip", "contact_agreement"):  # fmt: skip
        assert key in s
    tr = Trace.load(out / "trace.npz")
    assert tr.steps == 200 and json.loads((out / "summary.json").read_text())["steps"] == 200


@pytest.mark.parametrize(
    "args, message",
    [(["--physics", "nofile.json"], "no such file"),
     (["--controller", "gallop"], "unknown controller"),
     (["--steps", "0"], "--steps")],
)  # fmt: skip
def test_physics_command_refuses_bad_input_in_one_line(tmp_path, capsys, args, message):
    assert main(["physics", "--out", str(tmp_path / "x"), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and not (tmp_path / "x").exists()


def test_physics_settings_are_validated():
    with pytest.raises(ValueError):
        PhysicsConfig(friction=float("nan"))
    with pytest.raises(ValueError, match="contact_release"):
        PhysicsConfig(contact_tolerance=0.02, contact_release=0.01)


@pytest.mark.slow
def test_mujoco_engine_replays_a_physics_trace(tmp_path, capsys):
    out = tmp_path / "p"
    assert main(["physics", "--steps", "60", "--out", str(out), "--no-plots"]) == 0
    gif = tmp_path / "r" / "replay.gif"
    rc = main(["render", str(out / "trace.npz"), "--out", str(gif.parent), "--format", "gif",
               "--engine", "mujoco", "--stride", "20", "--size", "160x120"])  # fmt: skip
    err = capsys.readouterr().err
    if rc == 2 and "cannot render here" in err:
        pytest.skip(f"no offscreen GL on this machine: {err.strip()}")
    assert rc == 0
    from PIL import Image

    with Image.open(gif) as im:
        assert im.size == (160, 120) and im.n_frames == 3
        colours = np.unique(np.asarray(im.convert("RGB")).reshape(-1, 3), axis=0)
        assert len(colours) > 10  # a picture, not a blank


def test_mujoco_engine_refuses_html(tmp_path, capsys):
    out = tmp_path / "p"
    assert main(["physics", "--steps", "20", "--out", str(out), "--no-plots"]) == 0
    assert main(["render", str(out / "trace.npz"), "--out", str(tmp_path / "x"),
                 "--format", "html", "--engine", "mujoco"]) == 2  # fmt: skip
    assert "--engine mujoco" in capsys.readouterr().err


def test_the_leg_jacobian_is_the_derivative_of_forward_kinematics():
    from gaitsynth.physics.dynamics import leg_jacobian

    robot = RobotConfig()
    q = np.random.default_rng(5).uniform(joint_ranges(robot, 0)[:, 0],
                                         joint_ranges(robot, 0)[:, 1], (6, 3))  # fmt: skip
    num = np.zeros((6, 3, 3))
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = 1e-6
        num[..., j] = (forward_kinematics(robot, (q + dq)[None])[0]
                       - forward_kinematics(robot, (q - dq)[None])[0]) / 2e-6  # fmt: skip
    assert np.allclose(leg_jacobian(robot, q), num, atol=1e-8)


def test_foot_forces_balance_the_wrench_with_no_internal_part():
    from gaitsynth.physics.dynamics import distribute, grasp_map

    rng = np.random.default_rng(2)
    feet = np.array([[0.45, 0.45, -0.2], [-0.45, 0.45, -0.2], [0.0, -0.45, -0.2],
                     [0.4, -0.4, -0.21]])  # fmt: skip
    w = rng.normal(size=6)
    f = distribute(feet, w)
    g = grasp_map(feet)
    assert np.allclose(g @ f.ravel(), w)
    null = np.linalg.svd(g)[2][6:]  # internal forces: the null space of G
    assert np.allclose(null @ f.ravel(), 0, atol=1e-12)
    # three feet holding the weight: forces in proportion to the lever arms, all upward
    tri = distribute(feet[:3], np.array([0, 0, 98.1, 0, 0, 0]))
    assert np.all(tri[:, 2] > 0) and tri[:, 2].sum() == pytest.approx(98.1)
    with pytest.raises(ValueError, match="rank"):
        distribute(feet[:2], w)


def test_the_grasp_map_closed_form():
    from gaitsynth.physics.dynamics import grasp_map, skew

    p = np.array([[1.0, 2.0, 3.0]])
    g = grasp_map(p)
    f = np.array([0.5, -1.0, 2.0])
    assert np.allclose(g @ f, np.concatenate([f, np.cross(p[0], f)]))
    assert np.allclose(skew(p[0]) @ f, np.cross(p[0], f))


@pytest.mark.slow
def test_dynamics_command_tracks_the_body_and_predicts_the_torques(capsys):
    assert main(["dynamics", "--steps", "300", "--seconds", "2", "--json"]) == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert res["tracking_rms_m"] < 0.005 and min(res["body_travel_xz_m"]) > 0.02
    assert res["torque_rel_rms"] < 0.15 and res["torque_samples"] > 1000
    assert res["steps_compared"] == 300  # every control step had three loaded feet
    # both runs read MuJoCo's warnings: none fired
    assert res["torque_walk_unstable"] is False and res["tracking_unstable"] is False
    assert res["tracking_warnings"] == {} and res["tracking_warning_messages"] == []


def _standing_world(feedforward: bool, **physics):
    from gaitsynth.physics.walk import PhysicsWorld

    sim = Simulator()
    world = PhysicsWorld(sim, PhysicsConfig(feedforward=feedforward, **physics))
    plan = sim.reset(FixedGaitController("tripod").initial_tip_x(sim, 1, np.random.default_rng(0)))
    world.place(plan.tip[0], 0.0)
    world.contacts()
    return sim, world, plan.tip[0]


def test_the_feedforward_holds_the_body_at_its_planned_height():
    # position servos alone sag under the weight; with the static joint torques added
    # (the six feet carrying it, section 3.1) the body stands where the plan puts it
    sag = {}
    for ff in (False, True):
        sim, world, tip = _standing_world(ff)
        world.advance(tip, 1.0, world.feedforward(world.touch))
        assert world.touch.all()
        sag[ff] = sim.robot.height("normal") - world.data.xpos[world.torso][2]
    assert sag[False] > 0.003 and abs(sag[True]) < 0.0015, sag


def test_the_feedforward_asks_no_foot_to_pull():
    from gaitsynth.physics.statics import MeasuredPose, servo_feedforward, static_torques

    sim, world, _ = _standing_world(True)
    robot, links = sim.robot, world._links
    pose = MeasuredPose.of(robot, world, links, world.p)
    every = np.ones(6, bool)
    assert np.array_equal(servo_feedforward(robot, pose, links, every),
                          static_torques(robot, pose, links, every))  # fmt: skip
    assert not np.array_equal(servo_feedforward(robot, pose, links, every), pose.gravity)
    # legs R1, R2, R3, L1, L2, L3: the CoG lies behind the triangle R1-L1-R2, so its
    # weight distribution pulls on a foot; the right side's feet lie in a line
    for loaded in ([0, 3, 1], [0, 1, 2], [0, 3]):
        mask = np.isin(np.arange(6), loaded)
        assert np.array_equal(servo_feedforward(robot, pose, links, mask), pose.gravity)
    forces = pose.weight_forces(np.isin(np.arange(6), [0, 3, 1]))
    assert forces is not None and forces[:, 2].min() < 0
    assert world.feedforward(every) is not None
    off = _standing_world(False)[1]
    assert off.feedforward(every) is None


@pytest.mark.slow
def test_the_torque_check_compares_the_servos_alone():
    from gaitsynth.experiments.dynamics_check import torque_check

    on = torque_check(steps=40, physics=PhysicsConfig(feedforward=True, servo_ramp=True))
    assert on == torque_check(steps=40, physics=PhysicsConfig(feedforward=False, servo_ramp=False))
    assert on["torque_rel_rms"] > 0.01  # the prediction is not handed to the servos


@pytest.mark.slow
def test_the_plan_goes_on_from_the_physical_body_x():
    # the body slips behind the plan's advances; each step's plan starts where MuJoCo's
    # body is (so on rough ground it looks up the ground under the physical feet)
    sim = Simulator(terrain=generate_rough_terrain(9), config=SimulatorConfig(posture="lowered"))
    body, start, advance = [], [], []

    def observe(world, plan):
        body.append(world.pose()[0])
        advance.append(plan.speed[0] * sim.config.dt)
        start.append(plan.body_x[0] - advance[-1])

    # without the heading hold, whose stance steering changes how much the body slips
    # (here 6.5 mm over the walk with it)
    run = walk(sim, FixedGaitController("tripod"), 300, PhysicsConfig(plane_hold=False),
               observe=observe, record=False)  # fmt: skip
    offset = np.array(start[1:]) - np.array(body[:-1])
    assert np.abs(offset - offset[0]).max() < 1e-9
    assert run.plan_distance == pytest.approx(sum(advance), abs=1e-9)
    assert run.plan_distance - run.physics_distance > 0.01  # slip: what the offset absorbs


def test_the_physics_report_states_the_kinematic_spread_over_starts():
    from gaitsynth.experiments.physics import report

    # two members from three starts: ratios to the median 0.9 1 1.2 | 1 0.8 1.5 (member 2:
    # median 10), to the first start 10/9 12/9 | 8/10 15/10
    starts = [[9.0, 10.0, 12.0], [10.0, 8.0, 15.0]]
    res = {"steps": 10, "flat": [], "rough": [], "summary": {"flat": {}, "rough": {}},
           "kinematic_starts": {"synthesizer": starts}}  # fmt: skip
    text = "\n".join(report(res, seeds=2, terrains=1))
    assert "| synthesizer | 1.000 [0.800, 1.500] | 3/6 | 1.222 [0.800, 1.500] | 1/4 |" in text


def test_the_study_walks_a_member_from_its_nth_start_beside_its_kinematic_starts(
    tmp_path, monkeypatch
):
    """experiment physics: a flat walk of member k from its s-th start, on physics beside
    the kinematic model from the same start; the kinematic model's distances from each
    member's first starts come from one batch of copies, the same bits as each alone."""
    from gaitsynth.experiments import physics as study
    from gaitsynth.synth.checkpoint import save_checkpoint
    from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig

    monkeypatch.setattr(study, "STEPS", 80)
    synth = GaitSynthesizer(RobotConfig(), SynthesizerConfig(), [4, 9])  # explores
    ckpt = save_checkpoint(synth, tmp_path / "s.npz")
    spread = study.kinematic_starts(ckpt, "synthesizer", 3)
    assert spread.shape == (2, 3) and len(np.unique(spread)) == 6
    row, trace = study._flat_walk(ckpt, "synthesizer", 1, 2, False)
    assert (row["member"], row["start"], trace) == (1, 2, None)
    assert row["kinematic_distance"] == spread[1, 2]
    assert row["physics_distance"] > 0.5 * row["kinematic_distance"] > 0


class _Standing(FixedGaitController):
    """The tripod's start, every leg asked to support: the plan never advances."""

    def act(self, state):
        action = super().act(state)
        return replace(action, modes=np.full_like(action.modes, -2))


def test_a_walk_counts_the_steps_its_plan_stands_on_physics_and_alone():
    from gaitsynth.physics.walk import longest_stand

    assert longest_stand(np.array([0.0, 0.0, 0.01, 0.0, -5e-5, 0.0, 0.02])) == 3
    assert longest_stand(np.full(4, 0.01)) == 0
    run = walk(Simulator(), _Standing("tripod"), 40, reference=_Standing("tripod"), record=False)
    assert (run.longest_stand, run.kinematic_longest_stand) == (40, 40)
    assert run.unsupported_stance_steps == 0  # every stance foot on flat ground touches
    run = walk(Simulator(), FixedGaitController("tripod"), 40,
               reference=FixedGaitController("tripod"), record=False)  # fmt: skip
    assert run.longest_stand < 5 and run.kinematic_longest_stand < 5


def test_a_physics_group_counts_both_ratios_in_the_band():
    from gaitsynth.experiments.physics import _group

    rows = [{"kinematic_distance": 10.0, "physics_distance": p, "plan_distance": p,
             "distance_ratio": p / 10.0, "ratio_to_median": p / m, "fell": False,
             "max_tilt_deg": 1.0, "mean_foot_slip": 0.001, "contact_agreement": 0.98,
             "longest_stand": st, "kinematic_longest_stand": kst,
             "unsupported_stance_steps": un}
            for p, m, st, kst, un in ((8.0, 9.0, 10, None, 0), (11.0, 12.0, 300, 299, 300),
                                      (12.0, 10.0, 1500, 400, 12))]  # fmt: skip
    g = _group(rows)
    assert g["in_band"] == 1 and g["in_band_median"] == 2  # 0.8 1.1 1.2 | 0.889 0.917 1.2
    assert (g["stood"], g["kinematic_stood"], g["unsupported"]) == (2, 1, 1)  # >= 300 steps
    assert g["to_median_max"] == pytest.approx(1.2) and g["ratio_min"] == pytest.approx(0.8)
    rows = [{**r, "ratio_to_median": float("nan")} for r in rows]  # a rough group: none
    assert _group(rows)["in_band_median"] == 0


@pytest.mark.parametrize("ramp", [False, True])
def test_a_control_steps_command_ramps_to_the_new_target_or_jumps(ramp):
    sim, world, tip = _standing_world(False, servo_ramp=ramp)
    p = world.p
    seen = []
    world.each_physics_step = lambda w: seen.append(w.data.ctrl.copy())
    start = world.data.ctrl.copy()
    new = tip.copy()
    new[:, 0] += 0.01  # every tip 1 cm ahead
    world.advance(new)
    end = world.target.ravel()
    seen = np.array(seen)
    assert len(seen) == world.substeps and not np.allclose(end, start)
    if not ramp:
        assert np.allclose(seen, end)
        return
    lead = p.kv / p.kp * (end - start) / sim.config.dt  # the damping's velocity feedforward
    assert np.allclose(seen[-1], end + lead)
    assert np.allclose(seen[0], start + (end - start) / 25 + lead)
    assert np.allclose(np.diff(seen, axis=0), (end - start) / 25)


@pytest.mark.slow
def test_the_ramp_keeps_the_tripods_feet_from_slipping():
    # a command stepped every 0.05 s yanks the stance legs; ramped, the feet hold (the
    # ramp alone, as its decision measured it: the heading hold adds slip of its own,
    # docs/decisions/heading-hold.md)
    runs = {r: walk(Simulator(), FixedGaitController("tripod"), 400,
                    PhysicsConfig(servo_ramp=r, plane_hold=False), record=False)
            for r in (False, True)}  # fmt: skip
    assert runs[True].mean_foot_slip < 0.8 * runs[False].mean_foot_slip, runs
    assert runs[True].physics_distance > runs[False].physics_distance
