"""``gaitsynth dynamics``: the section-3.1 code (``gaitsynth.physics.dynamics``) checked
against MuJoCo.

* ``torque_check``: a slow tripod walk on position servos; at every physics step the
  stance legs' joint torques predicted from the measured pose (joint angles, body
  orientation, which feet touch) by the force distribution without internal forces
  and the static leg balance, averaged over each control step against the servos'
  forces in MuJoCo averaged so: ``torque_rel_rms`` = rms(predicted - MuJoCo) /
  rms(MuJoCo) over those joints.
* ``tracking_check``: torque actuators driven by the computed-torque law (eq. 3.38 with
  eq. 3.36's PD-corrected body acceleration) at every physics step, all six feet on
  flat ground, the body commanded along a slow sway in x and z, level:
  ``tracking_rms_m`` = rms distance of the body from its command."""

from __future__ import annotations

from typing import Any

import numpy as np

from gaitsynth.gaits import FixedGaitController
from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.physics.dynamics import LinkMasses, computed_torque, grasp_map
from gaitsynth.physics.instability import unstable, warning_counts, warnings_kept
from gaitsynth.physics.statics import MeasuredPose, feet_and_cog, joint_state, static_torques
from gaitsynth.physics.walk import PhysicsWorld, walk
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import HexapodState, Simulator


def _loaded(world: PhysicsWorld) -> np.ndarray:
    """(n,) feet with an active MuJoCo contact (penetration), i.e. carrying load."""
    on = np.zeros(len(world.foot), dtype=bool)
    d = world.data
    for c in d.contact[: d.ncon] if d.ncon else ():
        for g in (int(c.geom1), int(c.geom2)):
            hit = np.flatnonzero(world.foot == g)
            if hit.size and c.dist < 0:
                on[hit[0]] = True
    return on


def _without_internal(robot: RobotConfig, pose: MeasuredPose, links: LinkMasses, act: np.ndarray,
                      loaded: np.ndarray) -> np.ndarray:  # fmt: skip
    """Joint torques (n, 3) of MuJoCo's own foot forces (recovered from its actuator
    forces ``act`` (n, 3)) less their internal part (their projection on G's row space
    kept)."""
    f_meas = np.zeros((robot.n_legs, 3))
    for i in np.flatnonzero(loaded):
        f_meas[i] = pose.rot @ np.linalg.solve(-pose.jac[i].T, act[i] - pose.gravity[i])
    g = grasp_map(pose.feet[loaded])
    f_proj = np.zeros_like(f_meas)
    f_proj[loaded] = (np.linalg.pinv(g) @ (g @ f_meas[loaded].ravel())).reshape(-1, 3)
    return pose.torques(robot, links, f_proj)


def torque_check(steps: int = 1200, physics: PhysicsConfig | None = None,
                 progress: bool = False) -> dict[str, Any]:  # fmt: skip
    """Predicted against MuJoCo's stance joint torques on a slow tripod walk (swing and
    lift at 0.05 m/s). Both are averaged over each 0.05 s control step (a torque sensor
    read at the control rate): at every physics step the prediction from the measured
    pose and the feet loaded then, and the servos' forces, over the physics steps where
    three or more feet carry load; compared for the legs loaded in any of them. The
    instantaneous figure, at the step's end alone, is reported beside.
    ``internal_rel_rms``: the part of the error that internal forces make (MuJoCo's foot
    forces, recovered from its torques, less their projection on G's row space), which
    no distribution without them can predict. The rig is the servos alone, their command
    stepped each control step (``PhysicsConfig.feedforward`` and ``servo_ramp`` off,
    whatever ``physics`` says): with the feedforward they would be handed the prediction
    itself; with the ramp the same check gives 0.116 (docs/physics.md)."""
    p = (physics or PhysicsConfig()).model_copy(update={"feedforward": False, "servo_ramp": False})
    robot = RobotConfig(swing_speed=0.05, vertical_speed=0.05)
    links = LinkMasses.of(robot, p)
    n = robot.n_legs
    pred, meas, inst_p, inst_m, no_int, loads = [], [], [], [], [], []
    window = {"k": 0, "pred": np.zeros((n, 3)), "meas": np.zeros((n, 3)),
              "no_int": np.zeros((n, 3)), "legs": np.zeros(n, bool), "loads": 0,
              "last": None}  # fmt: skip

    def each_physics_step(world: PhysicsWorld) -> None:
        window["last"] = None  # this physics step's prediction, where there is one
        loaded = _loaded(world)
        if loaded.sum() < 3:
            return
        pose = MeasuredPose.of(robot, world, links, p)
        tau = static_torques(robot, pose, links, loaded)
        if tau is None:
            return
        act = world.data.actuator_force.reshape(-1, 3)
        window["last"] = (tau[loaded], act[loaded])
        window["k"] += 1
        window["pred"] += tau
        window["meas"] += act
        window["no_int"] += _without_internal(robot, pose, links, act, loaded)
        window["legs"] |= loaded
        window["loads"] += int(loaded.sum())

    def observe(world: PhysicsWorld, plan: HexapodState) -> None:
        k, legs = window["k"], window["legs"]
        if k:
            pred.append(window["pred"][legs] / k)
            meas.append(window["meas"][legs] / k)
            no_int.append(window["no_int"][legs] / k)
            loads.append(window["loads"] / k)
        if window["last"] is not None:  # the step's last physics step: its end
            inst_p.append(window["last"][0])
            inst_m.append(window["last"][1].copy())
        window.update(k=0, legs=np.zeros(n, bool), loads=0, last=None)
        for key in ("pred", "meas", "no_int"):
            window[key] = np.zeros((n, 3))

    run = walk(Simulator(robot=robot), FixedGaitController("tripod"), steps, p, record=False,
               progress=progress, observe=observe,
               each_physics_step=each_physics_step)  # fmt: skip
    pr, me, ni, ip, im = (np.concatenate(a) for a in (pred, meas, no_int, inst_p, inst_m))

    def rel(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))

    return {
        "torque_rel_rms": rel(pr, me),
        "torque_rel_rms_per_joint": [rel(pr[:, j], me[:, j]) for j in range(3)],
        "torque_rel_rms_instantaneous": rel(ip, im),
        "internal_rel_rms": rel(ni, me),
        "torque_rms_nm": float(np.sqrt(np.mean(me**2))),
        "torque_samples": int(pr.size),
        "steps_compared": len(pred),
        "mean_loaded_feet": float(np.mean(loads)),
        "torque_walk_unstable": run.unstable,  # MuJoCo reported an instability: no figure
    }


def tracking_check(seconds: float = 6.0, physics: PhysicsConfig | None = None,
                   amplitude: tuple[float, float] = (0.03, 0.02), period: float = 2.0,
                   kp: float = 400.0, kv: float = 40.0) -> dict[str, Any]:  # fmt: skip
    """The computed-torque law tracking a body sway on six feet (torque actuators)."""
    import mujoco

    p = physics or PhysicsConfig()
    robot = RobotConfig()
    sim = Simulator(robot=robot)
    world = PhysicsWorld(sim, p, actuators="motor")
    links = LinkMasses.of(robot, p)
    tip = np.zeros((robot.n_legs, 3))
    tip[:, 2] = sim.ground_z(np.zeros((1, robot.n_legs)), np.zeros(1))[0]
    world.place(tip, 0.0)
    m, d = world.model, world.data
    h0 = robot.height("normal")
    bl, bw, bt = robot.body_length, robot.body_width, p.body_thickness
    mb = p.body_mass
    inertia = mb / 12 * np.diag([bw**2 + bt**2, bl**2 + bt**2, bl**2 + bw**2])
    w = 2 * np.pi / period
    errs, start, xs = [], None, []
    n = int(round(seconds / p.timestep))
    with warnings_kept(mujoco) as kept:  # the text kept, no MUJOCO_LOG.TXT
        for k in range(n):
            t = k * p.timestep
            x_d = np.array([amplitude[0] * np.sin(w * t), 0.0, h0 + amplitude[1] * np.sin(w * t)])
            v_d = np.array([amplitude[0] * w * np.cos(w * t), 0.0,
                            amplitude[1] * w * np.cos(w * t)])
            a_d = -(w**2) * (x_d - [0.0, 0.0, h0])
            q, rot, pos = joint_state(world)
            vel = d.qvel[:3].copy()
            omega = d.qvel[3:6].copy()  # free joint: angular velocity in the body frame
            acc = a_d + kv * (v_d - vel) + kp * (x_d - pos)  # eq. 3.36
            # level: the rotation error as the axis-angle of rot (small angles: vee(R - R^T)/2)
            err_r = 0.5 * np.array(
                [rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]]
            )
            ang = -kp * err_r - kv * (rot @ omega)
            feet, _, mass = feet_and_cog(robot, q, rot, pos, links, p)
            tau, _ = computed_torque(robot, q, feet, np.ones(robot.n_legs, bool), mass,
                                     rot @ inertia @ rot.T, acc, ang, links, rot)  # fmt: skip
            d.ctrl[:] = np.clip(tau.ravel(), -p.max_torque, p.max_torque)
            mujoco.mj_step(m, d)
            if t >= 0.5:
                start = start or k
                errs.append(np.linalg.norm(d.xpos[world.torso] - x_d))
                xs.append(d.xpos[world.torso].copy())
    e, xs_ = np.array(errs), np.array(xs)
    travel = (xs_.max(axis=0) - xs_.min(axis=0))[[0, 2]]
    return {"tracking_rms_m": float(np.sqrt(np.mean(e**2))), "tracking_max_m": float(e.max()),
            "body_travel_xz_m": [float(v) for v in travel],
            "tracking_seconds": seconds, "sway_amplitude_m": list(amplitude),
            "sway_period_s": period, "tracking_unstable": unstable(mujoco, d),
            "tracking_warnings": warning_counts(mujoco, d),
            "tracking_warning_messages": kept}  # fmt: skip
