"""Walk any controller on MuJoCo physics: the kinematic simulator plans each step from
the *physical* state (MuJoCo's foot contacts and body x; the plan's own tips, modes and
searches), inverse kinematics turns the planned tips into joint targets, position
servos track them for ``dt`` of physics (with the stance legs' static torques added:
``PhysicsConfig.feedforward``).

The kinematic plan's promises against physics: distance walked, falls (body tilt over
30 deg or the body touching the ground; with ``PhysicsConfig.end_on_fall``, on, a fall
ends the walk), foot slip and contact agreement.

The plan closed on the body (``physics.feet``; each a ``PhysicsConfig`` option,
docs/decisions/plan-follows-feet.md, body-levelling.md): the plan's stance and landing
tips follow the physical feet beyond a band (``follow_band``), a leg held in stance
without contact for ``release_steps`` steps descends again, the stance legs level
the body (``level_gain``, ``level_limit``), and a support reflex (``catch``) keeps the
stance legs down and lowers the rising ones while the measured centre of mass is off
the loaded feet and the body tilts (docs/decisions/support-reflex.md).

Every walk reads MuJoCo's warning counters (``mjData.warning``) after each control step:
a simulation that went unstable (a non-finite or huge position, velocity or
acceleration; MuJoCo then resets the state) ends the walk there and is flagged
(``PhysicsRun.unstable``), its distance not a number. MuJoCo's warning text is kept in
the run (``PhysicsRun.warning_messages``) and nothing is written to the working folder
(docs/decisions/mujoco-warnings.md)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numba
import numpy as np
from tqdm.auto import tqdm

from gaitsynth.analysis import longest_run
from gaitsynth.errors import ConfigError
from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.physics.dynamics import LinkMasses
from gaitsynth.physics.feet import (
    catch,
    count_unsupported,
    follow_feet,
    level_offsets,
    level_update,
    measured_margin,
    pose_error,
)
from gaitsynth.physics.instability import keeping_warnings, mujoco_module, unstable, warning_counts
from gaitsynth.physics.mjcf import build_mjcf
from gaitsynth.physics.posing import PlanarPose, PlaneHold
from gaitsynth.physics.sensing import ContactNoise, Debounce, debounced
from gaitsynth.physics.statics import MeasuredPose, servo_feedforward
from gaitsynth.robot.controller import Controller
from gaitsynth.robot.kinematics import inverse_kinematics
from gaitsynth.robot.simulator import DESCEND, HexapodState, Simulator
from gaitsynth.robot.stability import support_geometry
from gaitsynth.runner import run, run_config
from gaitsynth.trace import Recorder, Trace

FALL_TILT_DEG = 30.0
STAND_STEP_M = 1e-4  #: a step whose plan advances the body less than this stands (m)


@dataclass
class PhysicsRun:
    """Figures of one physics walk, and its trace (physical tips, contacts, body x)."""

    kinematic_distance: float  #: the kinematic model alone (a separate run), else the plan
    physics_distance: float
    plan_distance: float  #: the plan's advances summed (it waits for contacts)
    fell: bool
    max_tilt_deg: float
    mean_foot_slip: float  #: m per step, feet in contact at both ends of the step
    contact_agreement: float  #: share of active leg-steps, MuJoCo contact == planned
    steps: int
    wall_s: float
    trace: Trace | None = None
    first_fall_step: int | None = None
    #: the longest run of steps in which the plan stood (advanced < ``STAND_STEP_M``),
    #: and the kinematic model's alone (the reference run's; None without one)
    longest_stand: int = 0
    kinematic_longest_stand: int | None = None
    #: steps with a leg in a stance mode (-2/-1) that does not touch: it can neither lift
    #: (only touching stance legs lift) nor land
    unsupported_stance_steps: int = 0
    extras: dict[str, Any] = field(default_factory=dict)
    #: MuJoCo reported an instability (``UNSTABLE``): the walk ended at
    #: ``unstable_step`` and is no walk (``physics_distance`` is nan)
    unstable: bool = False
    unstable_step: int | None = None
    #: MuJoCo's warning counters over the walk, by name (those that fired)
    warnings: dict[str, int] = field(default_factory=dict)
    #: the warning text MuJoCo gave (it prints only a warning's first occurrence)
    warning_messages: list[str] = field(default_factory=list)
    #: the body's pose in the plane after each control step: |yaw| (deg) at most and on
    #: average, and y (m) at most and at the end (the course runs along +x at y = 0)
    max_abs_yaw_deg: float = 0.0
    mean_abs_yaw_deg: float = 0.0
    max_abs_y_m: float = 0.0
    final_y_m: float = 0.0
    #: mean |world x of a loaded stance foot - where the plan reads its ground|, m
    ground_lookup_error_m: float = 0.0
    #: steps in which the support reflex acted (``PhysicsConfig.catch``)
    caught_steps: int = 0

    @property
    def ratio(self) -> float:
        k = self.kinematic_distance
        return self.physics_distance / k if abs(k) > 1e-9 else float("nan")

    def summary(self) -> dict[str, Any]:
        return {
            "kinematic_distance": self.kinematic_distance,
            "physics_distance": self.physics_distance,
            "plan_distance": self.plan_distance,
            "distance_ratio": self.ratio,
            "fell": self.fell,
            "first_fall_step": self.first_fall_step,
            "longest_stand": self.longest_stand,
            "kinematic_longest_stand": self.kinematic_longest_stand,
            "unsupported_stance_steps": self.unsupported_stance_steps,
            "max_tilt_deg": self.max_tilt_deg,
            "mean_foot_slip": self.mean_foot_slip,
            "contact_agreement": self.contact_agreement,
            "steps": self.steps,
            "wall_s": self.wall_s,
            "unstable": self.unstable,
            "unstable_step": self.unstable_step,
            "warnings": dict(self.warnings),
            "max_abs_yaw_deg": self.max_abs_yaw_deg,
            "mean_abs_yaw_deg": self.mean_abs_yaw_deg,
            "max_abs_y_m": self.max_abs_y_m,
            "final_y_m": self.final_y_m,
            "ground_lookup_error_m": self.ground_lookup_error_m,
            "caught_steps": self.caught_steps,
        }


class PhysicsWorld:
    """One robot in MuJoCo: set joint targets, advance ``dt``, read the physical state."""

    def __init__(self, sim: Simulator, physics: PhysicsConfig, actuators: str = "position") -> None:
        mj = mujoco_module()
        self.mj, self.sim, self.p = mj, sim, physics
        r = sim.robot
        if r.n_legs > MAX_LEGS:
            raise ConfigError(f"a physics walk takes at most {MAX_LEGS} legs, got {r.n_legs}")
        self.xml = build_mjcf(r, sim.terrain, sim.config.posture, physics, actuators)
        self.model = mj.MjModel.from_xml_string(self.xml)
        self.data = mj.MjData(self.model)
        self.substeps = max(1, round(sim.config.dt / physics.timestep))
        if abs(self.substeps * physics.timestep - sim.config.dt) > 1e-9:
            raise ConfigError(
                f"the simulator's dt {sim.config.dt} s is not a multiple of the physics "
                f"time step {physics.timestep} s"
            )
        self.foot = np.array([self.model.geom(f"{n}_foot").id for n in r.leg_names])
        #: each geom's leg where it is a foot, else -1
        self._foot_leg = np.full(self.model.ngeom, -1)
        self._foot_leg[self.foot] = np.arange(r.n_legs)
        self._side = r.sides().astype(float)
        self._ground = sim.terrain.ground
        self.torso_geom = self.model.geom("torso").id
        self.tip_site = np.array([self.model.site(f"{n}_tip").id for n in r.leg_names])
        self.ground = self.model.geom_bodyid == 0
        self.torso = self.model.body("torso").id
        self.qadr = np.array([[self.model.joint(f"{n}_q{j}").qposadr[0] for j in (1, 2, 3)]
                              for n in r.leg_names])  # fmt: skip
        self.leg_origin = np.concatenate(
            [r.foot_xy_offset(), np.full((r.n_legs, 1), -r.hip_height)], axis=1
        )
        self.target = np.zeros((r.n_legs, 3))
        #: (n,) m: how far the plan's leg frames are moved forward from ``leg_origin``
        #: (``Simulator.respread``; ``move_frames``); ``pose`` and ``leg_origin`` stay
        #: the robot's frames, ``targets_of`` takes the plan's
        self.frame_shift = np.zeros(r.n_legs)
        self.touch = np.zeros(r.n_legs, dtype=bool)
        self._command = np.zeros(3 * r.n_legs)  #: the servos' last command (rad)
        self._links = LinkMasses.of(r, physics)
        self.side = self._side  #: (n,) +1.0 left legs, -1.0 right (what the statics read)
        #: (substeps,): the servo ramp's share of a control step after each physics step
        self._ramp = np.arange(1, self.substeps + 1) / self.substeps
        #: called after every physics step of ``advance`` (measurements at 2 ms)
        self.each_physics_step: Callable[[PhysicsWorld], None] | None = None

    def move_frames(self, shift: np.ndarray) -> None:
        """The plan's leg frames from now on: moved forward by ``shift`` (n,) m."""
        self.frame_shift = np.array(shift, dtype=float)

    def in_plan(self, tips: np.ndarray) -> np.ndarray:
        """Leg-frame tips (n, 3) of ``pose`` in the plan's frames (``move_frames``)."""
        if not np.any(self.frame_shift):
            return tips
        out = tips.copy()
        out[:, 0] -= self.frame_shift
        return out

    def targets_of(self, tip: np.ndarray) -> np.ndarray:
        """Joint targets (n, 3) of planned leg-frame tips (n, 3), in the plan's frames
        (``move_frames``); unreachable: kept."""
        if np.any(self.frame_shift):  # inverse kinematics is in the robot's own frames
            tip = np.array(tip, dtype=float, copy=True)
            tip[:, 0] += self.frame_shift
        q = inverse_kinematics(self.sim.robot, tip, self._side, check=False)
        return np.where(np.isfinite(q), q, self.target)

    def place(self, tip: np.ndarray, body_x: float) -> None:
        """Put the robot in the planned pose (body level at its posture's height)."""
        d = self.data
        d.qpos[:3] = (body_x, 0.0, self.sim.robot.height(self.sim.config.posture))
        d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        self.target = self.targets_of(tip)
        d.qpos[self.qadr.ravel()] = self.target.ravel()
        d.ctrl[:] = self.target.ravel()
        self._command = self.target.ravel().copy()
        self.mj.mj_forward(self.model, d)

    def feedforward(self, loaded: np.ndarray) -> np.ndarray | None:
        """Joint torques (n, 3), N m, for the servos to add while the ``loaded`` (n,) feet
        carry the body (``statics.servo_feedforward``, from the pose now); None with
        ``PhysicsConfig.feedforward`` off."""
        if not self.p.feedforward:
            return None
        pose = MeasuredPose.of(self.sim.robot, self, self._links, self.p)
        return servo_feedforward(self.sim.robot, pose, self._links, loaded)

    def advance(self, tip: np.ndarray, seconds: float | None = None,
                feedforward: np.ndarray | None = None) -> None:  # fmt: skip
        """Servo towards the tips (n, 3) for one control step, or hold them for
        ``seconds``, calling ``each_physics_step`` after every physics step where it is
        set; ``feedforward`` (n, 3), N m: torques the servos add (their command moved by
        tau / kp). With ``PhysicsConfig.servo_ramp`` a control step's command moves
        linearly from the last one to the new, plus the damping's velocity feedforward
        kv / kp * (new - last) / dt (a servo's damping acts on the joint's rate, which
        the ramp asks to be (new - last) / dt); else it jumps to the new one."""
        self.target = self.targets_of(tip)
        ctrl = self.target if feedforward is None else self.target + feedforward / self.p.kp
        end = ctrl.ravel()
        n = self.substeps if seconds is None else max(1, round(seconds / self.p.timestep))
        ramp = seconds is None and self.p.servo_ramp
        if not ramp and self.each_physics_step is None:
            self.data.ctrl[:] = end
            self._command = end.copy()
            self.mj.mj_step(self.model, self.data, nstep=n)
            return
        start = self._command if ramp else end  # not ramped: the command is end throughout
        # every physics step's command at once: row j - 1 is start + (end - start) * (j / n)
        # + lead, the same operations on the same numbers as one at a time
        share = self._ramp if n == self.substeps else np.arange(1, n + 1) / n
        commands = np.empty((n, end.size))
        _ramp_jit(start, end, share, self.p.kv / self.p.kp, n * self.p.timestep, commands)
        model, data, step, each = self.model, self.data, self.mj.mj_step, self.each_physics_step
        ctrl = data.ctrl  # a view of the MjData's own buffer
        if each is None:
            for command in commands:
                ctrl[:] = command
                step(model, data)
        else:
            for command in commands:
                ctrl[:] = command
                step(model, data)
                each(self)
        self._command = end.copy()

    def contacts(self, touching: np.ndarray | None = None) -> tuple[np.ndarray, bool]:
        """(n,) bool foot on the ground, and whether the body touches the ground. A foot
        touches within ``contact_tolerance`` of the ground and, if it ``touching`` already,
        until it is ``contact_release`` away (a foot switch with hysteresis)."""
        d = self.data
        # the sole's height over the ground under the foot centre (what a foot switch
        # senses), or MuJoCo's contact distance where it reports one
        feet = d.site_xpos[self.tip_site]
        dist = feet[:, 2] - self._ground.height(feet[:, 0], feet[:, 1])
        con = d.contact
        body_down = bool(_read_contacts(con.geom, con.dist, self.ground, self._foot_leg,
                                        self.torso_geom, dist)) if d.ncon else False  # fmt: skip
        on = dist <= self.p.contact_tolerance
        #: the last reading without the hysteresis: the feet that touch (the feedforward's)
        self.touch = on.copy()
        if touching is not None:
            on |= touching & (dist <= self.p.contact_release)
        return on, body_down

    def pose(self) -> tuple[float, float, np.ndarray, np.ndarray]:
        """Body x (m), tilt (deg), feet in world (n, 3) and in leg frames (n, 3)."""
        d = self.data
        x = d.xpos[self.torso]
        rot = d.xmat[self.torso].reshape(3, 3)
        tilt = math.degrees(math.acos(min(1.0, max(-1.0, float(rot[2, 2])))))  # libm's acos
        feet_w = d.site_xpos[self.tip_site]  # an index array's copy
        feet_b = (feet_w - x) @ rot  # body frame: R^T (p - x)
        return float(x[0]), tilt, feet_w, feet_b - self.leg_origin


@numba.njit(cache=True)
def _ramp_jit(start, end, share, kv_kp, seconds, out):  # noqa: ANN001, ANN202 - numba types
    """The servo ramp's commands (``PhysicsWorld.advance``) into out (n, m): row j is
    start + (end - start) share[j] + lead, the lead kv_kp (end - start) / seconds (the
    damping's velocity feedforward over the control step's ``seconds``)."""
    for i in range(end.size):
        d = end[i] - start[i]
        lead = kv_kp * d / seconds
        for j in range(share.size):
            out[j, i] = start[i] + d * share[j] + lead


@numba.njit(cache=True)
def _read_contacts(geom, cdist, ground, foot_leg, torso, dist):  # noqa: ANN001, ANN202 - numba
    """MuJoCo's contacts (pairs of geoms (c, 2), distances (c,)) against the ground:
    each foot's ``dist`` (n,) lowered to a contact's distance where that is less, in
    MuJoCo's order (as ``min`` of the two); returns whether the torso touches it."""
    body_down = False
    for c in range(geom.shape[0]):
        g1, g2 = geom[c, 0], geom[c, 1]
        other = g2 if ground[g1] else g1 if ground[g2] else -1
        if other < 0:
            continue
        if other == torso:
            body_down = True
        leg = foot_leg[other]
        if leg >= 0 and cdist[c] < dist[leg]:
            dist[leg] = cdist[c]
    return body_down


MAX_LEGS = 128  #: the most legs a physics walk takes (``_sum``'s reach)


@numba.njit(cache=True)
def _sum(a, n):  # noqa: ANN001, ANN202 - numba types
    """``np.sum`` of a[:n] (float64, contiguous, n <= ``MAX_LEGS``) in NumPy's order: one
    at a time below 8, else eight partial sums (its pairwise summation's last level)."""
    if n < 8:
        out = -0.0
        for i in range(n):
            out += a[i]
        return out
    r = a[:8].copy()
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += a[i + j]
        i += 8
    out = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        out += a[i]
        i += 1
    return out


@numba.njit(cache=True)
def _step_figures(new, last, plan, stance, active, feet, feet0, read_x, x0, kx0):  # noqa: ANN001, ANN202
    """One control step's figures of n legs: the ``active`` legs whose contact ``new``
    is the ``plan``'s, the active legs; the summed |foot x - (``read_x`` + x0 - kx0)| of
    the ``stance`` feet in contact (the ground look-up's error) and their count; the
    summed horizontal slip of the feet in contact at both ends (``last``, ``new``; at
    ``feet0``, ``feet`` (n, 3)) and their count."""
    n = new.size
    agree = total = n_on = n_both = 0
    on = np.empty(n)
    both = np.empty(n)
    for i in range(n):
        if active[i]:
            total += 1
            agree += new[i] == plan[i]
        if stance[i] and new[i]:
            on[n_on] = abs(feet[i, 0] - (read_x[i] + x0 - kx0))
            n_on += 1
        if last[i] and new[i]:
            both[n_both] = math.hypot(feet[i, 0] - feet0[i, 0], feet[i, 1] - feet0[i, 1])
            n_both += 1
    return agree, total, _sum(on, n_on), n_on, _sum(both, n_both), n_both


def longest_stand(advance: np.ndarray) -> int:
    """The longest run of steps whose plan advanced the body (T,) m by less than
    ``STAND_STEP_M``."""
    return longest_run(np.abs(advance) < STAND_STEP_M)


def _stance(plan: HexapodState) -> np.ndarray:
    """(n,) robot 0's legs in a stance mode (-2 or -1)."""
    return ((plan.mode == -2) | (plan.mode == -1))[0]


def stance_targets(sim: Simulator, plan: HexapodState,
                   feet: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """Tip targets (n, 3) of robot 0: the plan's tips, with each foot in a stance mode
    pressed to the ground under it (where reachable): under the physical foot where
    ``feet`` (n, 3), its measured leg-frame tips, are given, else under the plan's tip.
    A foot that touched down early (the servos' sag, the foot switch's travel) is held
    in the plan at its touchdown height, and the body would sink by that much every
    cycle; a stance foot that the body's roll has lifted off the ground would hang
    there, and the plan wait for it (seen: a robot that stood from its start). The
    kinematic model's stance feet are on the ground, so are these. The ground is the
    physical foot's because a plan's tip drifts from it (the body moves otherwise than
    planned): pressed to the ground under the plan's tip, a foot standing on a hill the
    plan has left behind pushes its side of the body up by the hill's height
    (docs/decisions/stance-feet-pressed.md)."""
    r = sim.robot
    tip = plan.tip[0].copy()
    stance = _stance(plan)
    g = sim.ground_z(
        plan.tip[:1] if feet is None else feet[None],
        plan.body_x[:1],
        None if plan.body_y is None else plan.body_y[:1],
        None if plan.body_yaw is None else plan.body_yaw[:1],
    )[0]
    press = stance & (g >= r.z_bottom) & (g <= r.z_top)
    tip[press, 2] = g[press]
    return tip


def followed(plan: HexapodState, tips: np.ndarray, band: float) -> HexapodState:
    """``plan`` with robot 0's stance and landing legs' tips (mode -2, -1, or 1 outside a
    search) held within ``band`` m of the physical tips ``tips`` (n, 3) in x
    (``feet.follow_feet``; ``PhysicsConfig.follow_band``)."""
    mode = plan.mode[0]
    searching = plan.search[0] > 0 if plan.search is not None else np.zeros_like(mode, bool)
    follow = (_stance(plan) | ((mode == DESCEND) & ~searching)) & ~plan.disabled[0]
    if not follow.any():
        return plan
    tip = plan.tip.copy()
    tip[0, :, 0] = follow_feet(tip[0, :, 0], tips[:, 0], follow, band)
    return replace(plan, tip=tip)


class Levelling:
    """Body levelling over the stance feet (``PhysicsConfig.level_gain``,
    ``level_limit``): an integral loop on the measured body height, roll and pitch
    against the posture's height, level (``feet.pose_error``, ``level_update``), whose
    correction moves the stance legs' target z (``feet.level_offsets``)."""

    def __init__(self, world: PhysicsWorld) -> None:
        self.world = world
        self.height = world.sim.robot.height(world.sim.config.posture)
        feet = world.leg_origin[:, :2]
        r = world.sim.robot
        self.reach = np.array([np.abs(feet[:, 0]).max() + r.aep, np.abs(feet[:, 1]).max()])
        self.correction = np.zeros(3)

    def targets(self, plan: HexapodState, target: np.ndarray, tips: np.ndarray) -> np.ndarray:
        """Tip targets (n, 3) with robot 0's stance legs' z moved by the correction
        after this step's measurement (``tips`` (n, 3): the physical feet, leg frames)."""
        w, p = self.world, self.world.p
        d = w.data
        err = pose_error(float(d.xpos[w.torso][2]), d.xmat[w.torso].reshape(3, 3), self.height)
        self.correction = level_update(self.correction, err, p.level_gain, p.level_limit,
                                       self.reach)  # fmt: skip
        stance = _stance(plan) & ~plan.disabled[0]
        dz = level_offsets(tips[:, :2] + w.leg_origin[:, :2], self.correction, p.level_limit)
        out = target.copy()
        out[stance, 2] += dz[stance]
        return out


@keeping_warnings
def walk(
    sim: Simulator,
    controller: Controller,
    steps: int,
    physics: PhysicsConfig | None = None,
    *,
    seed: int = 0,
    record: bool = True,
    progress: bool = False,
    extra_config: dict[str, Any] | None = None,
    reference: Controller | None = None,
    observe: Callable[[PhysicsWorld, HexapodState], None] | None = None,
    each_physics_step: Callable[[PhysicsWorld], None] | None = None,
    stop: Callable[[PhysicsWorld, HexapodState, bool], bool] | None = None,
    contact_noise: ContactNoise | None = None,
    planar: bool = False,
) -> PhysicsRun:
    """Walk one robot ``steps`` control steps on physics (module docstring).

    ``reference``: a second controller, set up like ``controller``, that walks the
    kinematic simulator alone for the same steps and seed: its distance is the
    kinematic model's promise (``kinematic_distance``). Without it the plan's own
    distance stands in, which hides a plan that stalls waiting for contacts.
    ``observe(world, plan)``: called after every control step (measurements such as
    ``gaitsynth dynamics``'s); ``each_physics_step(world)``: after every physics step of
    the walk (not of the settling before it); ``stop(world, plan, fell)``: after every
    control step, True ends the walk there (``steps`` then counts the steps walked);
    ``contact_noise``: the foot switches that the plan and the controller read are wrong
    so often, passed through its debounce (default: right, no debounce). An instability
    that MuJoCo reports ends the walk too (module docstring). ``planar``: the controller
    walks the plane (a body velocity command or a path, ``robot.paths.PathFollower``):
    the plan takes MuJoCo's measured body x, y and yaw each step, so that the command
    follows the physical body, and the plane hold is off (the plan's leg-frame tips are
    already those of the measured body's pose; docs/decisions/heading-hold.md)."""
    if steps < 1:
        raise ConfigError(f"steps must be >= 1, got {steps}")
    p = physics or PhysicsConfig()
    t0 = time.perf_counter()
    promised, kin_stand = None, None
    if reference is not None:
        alone = run(sim, reference, steps, seed=seed).traces[0]
        promised = float(alone.body_x[-1])
        kin_stand = longest_stand(np.diff(alone.body_x, prepend=alone.body_x_initial))
    if p.lift_margin > sim.config.stability_threshold:  # the plan lifts with a margin
        sim = replace(sim, config=sim.config.model_copy(
            update={"stability_threshold": p.lift_margin}))  # fmt: skip
    world = PhysicsWorld(sim, p)
    rng = np.random.default_rng(seed)
    plan = sim.reset(controller.initial_tip_x(sim, 1, rng))
    controller.reset(sim, plan)
    world.place(plan.tip[0], float(plan.body_x[0]))
    if p.settle_s > 0:
        world.contacts()
        world.advance(plan.tip[0], p.settle_s, world.feedforward(_stance(plan) & world.touch))
    world.each_physics_step = each_physics_step
    x0, _, feet_w, tips = world.pose()
    y0 = PlanarPose.of(world).y
    kin_x0 = float(plan.body_x[0])
    x, commanded = x0, 0.0  # MuJoCo's body x; the sum of the plan's advances
    contact, _ = world.contacts()
    rec = Recorder(plan, steps) if record else None
    agree, active_total, slip, slip_n, max_tilt = 0, 0, 0.0, 0, 0.0
    first_fall: int | None = None
    advances, unsupported = np.zeros(steps), 0
    yaws, ys, lookup, lookup_n = np.zeros(steps), np.zeros(steps), 0.0, 0
    held = None
    if p.plane_hold and not planar:
        held = PlaneHold(world.leg_origin[:, :2], plan.tip[0], p.hold_gain, p.hold_max_y,
                         math.radians(p.hold_max_yaw_deg), p.hold_reach)  # fmt: skip
    unstable_step: int | None = None
    walked = steps
    noise = contact_noise if contact_noise is not None and contact_noise.error > 0 else None
    errors = noise.stream() if noise is not None else None
    bounce: Debounce | None = None
    lost = np.zeros(sim.robot.n_legs, dtype=np.int64)  # steps in a row in stance, no contact
    level = Levelling(world) if p.level_gain > 0 else None
    caught, tilt = 0, 0.0  # steps in which the support reflex acted; the last tilt, deg
    it = range(steps)
    if progress:
        it = tqdm(it, desc=f"{controller.name} on physics", unit="step", leave=False)
    for k in it:
        # the plan goes on from the physical state: MuJoCo's contacts and body x (on
        # rough ground the ground under the feet is where the body is, not the plan)
        read = contact
        if noise is not None:  # the switches read wrong, the robot debounces them
            raw = noise.read(contact, errors)  # type: ignore[arg-type]
            read, bounce = debounced(raw, bounce, noise.debounce)
        seen = replace(plan, contact=read[None] & ~plan.disabled,
                       body_x=np.array([kin_x0 + x - x0]))  # fmt: skip
        if planar:  # the plan walks from the measured pose in the plane
            pose = PlanarPose.of(world)
            seen = replace(seen, body_y=np.array([pose.y - y0]), body_yaw=np.array([pose.yaw]))
        if p.follow_band > 0:  # the plan's stance and landing tips where the feet are
            seen = followed(seen, world.in_plan(tips), p.follow_band)
        seen_stance, seen_active = _stance(seen), ~seen.disabled[0]
        if p.release_steps > 0:  # a stance leg long without ground descends again
            lost = count_unsupported(lost, seen_stance & ~seen.contact[0] & seen_active)
            release = lost >= p.release_steps
            if release.any():
                seen = sim.release(seen, release[None])
                lost[release] = 0
                seen_stance, seen_active = _stance(seen), ~seen.disabled[0]
        action = controller.act(seen)
        modes, push = action.modes, action.push
        if p.catch:  # the support reflex on the measured centre of mass (links in)
            loaded = seen_stance & world.touch & seen_active
            com = world.data.subtree_com[world.torso][:2]
            failing = (measured_margin(feet_w[:, :2], com, loaded) < p.catch_margin
                       and tilt > p.catch_tilt_deg)  # fmt: skip
            caught += int(failing)
            modes = catch(np.asarray(modes)[0], seen.mode[0], failing)[None]
            push = None if failing else push  # a falling body is not shifted on
        back = None if push is None else action.relocate
        plan = sim.step(seen, modes, action.search, action.travel_reserve, action.stroke,
                        action.command, push, back)  # fmt: skip
        moved = None
        if sim.respread_log and not np.array_equal(sim.workspace_shift, world.frame_shift):
            moved = sim.workspace_shift - world.frame_shift  # the plan moved its leg frames
            world.move_frames(sim.workspace_shift)
            if held is not None:
                held.move_frames(moved)
        advances[k] = plan.body_x[0] - seen.body_x[0]
        commanded += float(advances[k])
        stance, active = _stance(plan), ~plan.disabled[0]
        unsupported += int((stance & ~plan.contact[0] & active).any())
        # the legs in a stance mode that touch now (read at the last step's end) carry it
        ff = world.feedforward(stance & world.touch)
        tip = stance_targets(sim, plan, world.in_plan(tips) if p.press_at_feet else None)
        if held is not None:  # the feet placed in the world by the body's pose in the plane
            step_x = plan.tip[0, :, 0] - seen.tip[0, :, 0]
            if moved is not None:  # the tips' step in one frame: the move is no step
                step_x = step_x + moved
            tip = held.targets(tip, step_x, PlanarPose.of(world), stance & active,
                               plan.disabled[0], world.in_plan(tips))  # fmt: skip
        if level is not None:
            tip = level.targets(plan, tip, tips)
        world.advance(tip, feedforward=ff)
        x, tilt, new_feet_w, tips = world.pose()
        now = PlanarPose.of(world)
        yaws[k], ys[k] = math.degrees(now.yaw), now.y
        new_contact, body_down = world.contacts(contact)
        if observe is not None:
            observe(world, plan)
        max_tilt = max(max_tilt, tilt)
        if first_fall is None and (tilt > FALL_TILT_DEG or body_down):
            first_fall = k
        # where the plan reads its stance feet's ground, in MuJoCo's x
        read_x = sim.world_x(plan.tip[:, :, 0], plan.body_x)[0]
        figures = _step_figures(new_contact, contact, plan.contact[0], stance, active,
                                new_feet_w, feet_w, read_x, x0, kin_x0)  # fmt: skip
        agree += figures[0]
        active_total += figures[1]
        if figures[3]:
            lookup += figures[2]
            lookup_n += figures[3]
        if figures[5]:
            slip += figures[4]
            slip_n += figures[5]
        if rec is not None:
            loaded = stance & new_contact
            feet_xy = (tips[:, :2] + world.leg_origin[:, :2])[None]
            sm = support_geometry(feet_xy, loaded[None]).stability_margin
            phys = replace(
                plan, tip=world.in_plan(tips)[None], contact=new_contact[None],
                body_x=np.array([x]),
                speed=np.array([(x - (rec.body_x[k - 1, 0] if k else x0)) / sim.config.dt]),
                sm=sm,
            )  # fmt: skip
            if planar:
                phys = replace(phys, body_y=np.array([ys[k] - y0]),
                               body_yaw=np.array([now.yaw]))  # fmt: skip
            err = np.abs(world.data.qpos[world.qadr.ravel()] - world.target.ravel()).max()
            rec.record(phys, action.task_share, {
                "kinematic_body_x": np.array([kin_x0 + commanded]), "tilt_deg": np.array([tilt]),
                "body_z": np.array([world.data.xpos[world.torso][2]]),
                "tracking_error_rad": np.array([err]),
                "yaw_deg": np.array([yaws[k]]), "body_y": np.array([ys[k]]),
            })  # fmt: skip
        contact, feet_w = new_contact, new_feet_w
        if unstable(world.mj, world.data):
            unstable_step, walked = k, k + 1
            break
        if stop is not None and stop(world, plan, first_fall is not None):
            walked = k + 1
            break
        if p.end_on_fall and first_fall is not None:
            walked = k + 1
            break
    advances, yaws, ys = advances[:walked], np.abs(yaws[:walked]), ys[:walked]
    trace = None
    if rec is not None:
        extra = {"physics": p.model_dump(mode="json"), **(extra_config or {})}
        config = run_config(sim, controller, seed, walked, extra)
        trace = rec.trace(0, sim.robot, sim.config.dt, sim.terrain, config)
    plan_distance = commanded
    return PhysicsRun(
        kinematic_distance=plan_distance if promised is None else promised - kin_x0,
        plan_distance=plan_distance,
        physics_distance=float("nan") if unstable_step is not None else world.pose()[0] - x0,
        fell=first_fall is not None,
        max_tilt_deg=max_tilt,
        mean_foot_slip=slip / slip_n if slip_n else 0.0,
        contact_agreement=agree / active_total if active_total else float("nan"),
        steps=walked,
        wall_s=time.perf_counter() - t0,
        trace=trace,
        first_fall_step=first_fall,
        longest_stand=longest_stand(advances),
        kinematic_longest_stand=kin_stand,
        unsupported_stance_steps=unsupported,
        unstable=unstable_step is not None,
        unstable_step=unstable_step,
        warnings=warning_counts(world.mj, world.data),
        max_abs_yaw_deg=float(yaws.max()),
        mean_abs_yaw_deg=float(yaws.mean()),
        max_abs_y_m=float(np.abs(ys).max()),
        final_y_m=float(ys[-1]),
        ground_lookup_error_m=lookup / lookup_n if lookup_n else 0.0,
        caught_steps=caught,
        extras={"start_x_m": x0} if planar else {},
    )
