"""One benchmark walk: a controller over one evaluation course of one scenario, on the
kinematic simulator or on MuJoCo, reduced to a ``WalkRecord``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gaitsynth.analysis import support_feet
from gaitsynth.benchmark import causes, controllers, suite
from gaitsynth.benchmark.metrics import WalkRecord
from gaitsynth.robot.controller import Controller
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.robot.stability import cog_in_support
from gaitsynth.robot.terrain import Terrain
from gaitsynth.runner import run

if TYPE_CHECKING:
    from gaitsynth.physics.walk import PhysicsRun

G = 9.81  #: m/s^2


def simulator(name: str, s: suite.Scenario, k: int) -> Simulator:
    """The kinematic simulator of evaluation course k of ``s`` for controller ``name``."""
    seed = suite.eval_seed(k)
    return Simulator(terrain=suite.course(s, seed), config=controllers.sim_config(name),
                     events=suite.events(s, seed))  # fmt: skip


def stuck(x: np.ndarray) -> bool:
    """Whether body x (T,) m ends with ``suite.STUCK_STEPS`` steps that advanced it less
    than ``suite.STUCK_ADVANCE`` in all (a walk shorter than that is not judged)."""
    if len(x) <= suite.STUCK_STEPS:
        return False
    return bool(x[-1] - x[-1 - suite.STUCK_STEPS] < suite.STUCK_ADVANCE)


def kinematic_walk(name: str, checkpoint: Path | None, scenario: str, k: int) -> WalkRecord:
    """Controller ``name`` over evaluation course k of ``scenario`` on the kinematic
    simulator, for the suite's time limit. Stability violations count up to the goal."""
    s = suite.BY_NAME[scenario]
    if not suite.applies(s, "kinematic"):
        raise ValueError(f"scenario {scenario} is not run on the kinematic engine")
    sim = simulator(name, s, k)
    seed = suite.eval_seed(k)
    ctrl = controllers.make(name, checkpoint, k, s)
    tr = run(sim, ctrl, suite.TIME_LIMIT_STEPS, seed=seed).traces[0]
    goal = sim.terrain.length
    at = np.flatnonzero(tr.body_x >= goal)
    crossed = bool(at.size)
    end = int(at[0]) + 1 if crossed else tr.steps
    start, stop_, support = support_feet(tr)
    ok = cog_in_support(start, support, 1e-9) & cog_in_support(stop_, support, 1e-9)
    violations = int(np.sum(((tr.speed > 0) & ~ok)[:end]))
    x = tr.body_x[:end]
    is_stuck = not crossed and stuck(x)
    cause, detail = None, {}
    if not crossed:
        log = causes.StepLog(tuple(tr.legs))
        search = tr.extras.get("search")
        for i in range(end):
            log.add(tr.modes[i], tr.contact[i], tr.disabled[i], tr.blocked[i],
                    np.zeros(len(tr.legs), bool) if search is None else search[i] > 0,
                    float(tr.speed[i]) * tr.dt, float(tr.body_x[i]))  # fmt: skip
        cause, detail = _not_crossed(log, is_stuck, False, None, sim.events, x)
    return WalkRecord(
        scenario=scenario, controller=name, course=k, seed=seed, crossed=crossed,
        fell=False, stuck=is_stuck, flagged=False, steps=end, cause=cause, cause_detail=detail,
        time_to_cross_s=float(tr.t[at[0]]) if crossed else None,
        distance_m=float(min(x[-1], goal) - tr.body_x_initial),
        stability_violations=violations,
        events=[e.model_dump(mode="json") for e in sim.events],
    )  # fmt: skip


def _not_crossed(log: causes.StepLog, is_stuck: bool, fell: bool, fall_step: int | None,
                 events: tuple, x: np.ndarray) -> tuple[str, dict]:  # fmt: skip
    """The cause of a walk that did not cross (``causes``) and its figures."""
    steps = [e.step for e in events if e.kind == "disable"]
    if fell and fall_step is not None:
        from gaitsynth.physics.walk import FALL_TILT_DEG

        return causes.fall_cause(log, fall_step, FALL_TILT_DEG, steps)
    if is_stuck:
        return causes.stuck_cause(log, suite.STUCK_STEPS, suite.STUCK_ADVANCE, steps)
    return "time limit: still walking", {"distance_m": float(x[-1] - x[0]) if len(x) else 0.0}


def clearance(world, terrain: Terrain) -> float:  # type: ignore[no-untyped-def]
    """The least height (m) of the torso box's four bottom corners over the ground under
    each (``Terrain.ground`` at the corner's world x and y)."""
    d = world.data
    half = world.model.geom_size[world.torso_geom]
    rot = d.xmat[world.torso].reshape(3, 3)
    corners = np.array([[sx * half[0], sy * half[1], -half[2]]
                        for sx in (-1, 1) for sy in (-1, 1)])  # fmt: skip
    w = d.xpos[world.torso] + corners @ rot.T
    g = terrain.ground.height(w[:, 0], w[:, 1])
    return float(np.min(w[:, 2] - g))


def _body_down(world) -> bool:  # type: ignore[no-untyped-def]
    """Whether MuJoCo has the torso in contact with the ground."""
    d = world.data
    if not d.ncon:
        return False
    g = d.contact.geom[: d.ncon]
    t = world.torso_geom
    return bool(np.any(((g[:, 0] == t) & world.ground[g[:, 1]])
                       | ((g[:, 1] == t) & world.ground[g[:, 0]])))  # fmt: skip


class Probe:
    """What a MuJoCo walk measures beyond ``PhysicsRun``: body x per control step, the
    servos' mechanical work, stability violations; it sets the slippery stretch's foot
    friction each physics step and ends the walk at the goal or a fall."""

    def __init__(self, goal: float, slippery: bool, terrain: Terrain,
                 legs: tuple[str, ...]) -> None:  # fmt: skip
        self.goal, self.slippery, self.terrain = goal, slippery, terrain
        self.log = causes.StepLog(legs)  #: what ``causes`` reads
        self.x: list[float] = []
        self.work = 0.0  #: J: sum over physics steps of |tau . qdot| dt
        self.violations = 0
        self.crossed_step: int | None = None
        self.mass = 0.0  #: kg, the MuJoCo model's (robot) mass
        self._grounded = False

    def physics_step(self, world) -> None:  # type: ignore[no-untyped-def]
        m, d = world.model, world.data
        self.mass = self.mass or float(m.body_mass.sum())
        self.work += float(np.abs(d.actuator_force * d.actuator_velocity).sum()) * m.opt.timestep
        if not self.slippery:
            return
        if not self._grounded:  # the ground's friction at the stretch's, below every foot's
            m.geom_friction[world.ground, 0] = suite.SLIPPERY_FRICTION
            self._normal = float(m.geom_friction[world.foot[0], 0])
            self._grounded = True
        fx = d.geom_xpos[world.foot, 0]
        a, b = suite.SLIPPERY_X
        m.geom_friction[world.foot, 0] = np.where(
            (fx >= a) & (fx < b), suite.SLIPPERY_FRICTION, self._normal
        )  # a contact's friction is the larger of its two geoms'

    def control_step(self, world, plan: HexapodState) -> None:  # type: ignore[no-untyped-def]
        x, tilt, _, tips = world.pose()
        moved = bool(self.x) and x > self.x[-1]
        self.x.append(x)
        loaded = ((plan.mode[0] == -2) | (plan.mode[0] == -1)) & world.touch
        feet = (tips[:, :2] + world.leg_origin[:, :2])[None]
        inside = bool(cog_in_support(feet, loaded[None], 1e-9)[0])
        if moved and not inside:
            self.violations += 1
        n = len(plan.mode[0])
        search = plan.search[0] > 0 if plan.search is not None else np.zeros(n, bool)
        self.log.add(plan.mode[0], world.touch, plan.disabled[0], plan.blocked[0], search,
                     float(plan.speed[0]) * world.sim.config.dt, x)  # fmt: skip
        self.log.add_body(tilt, _body_down(world), clearance(world, self.terrain), inside)
        if self.crossed_step is None and x >= self.goal:
            self.crossed_step = len(self.x) - 1

    def stop(self, world, plan: HexapodState, fell: bool) -> bool:  # type: ignore[no-untyped-def]
        return fell or self.crossed_step is not None


def mujoco_run(ctrl: Controller, sim: Simulator, s: suite.Scenario, seed: int, steps: int,
               observe: Callable[[Any, HexapodState], None] | None = None,
               physics: dict[str, Any] | None = None,
               ) -> tuple[PhysicsRun, Probe]:  # fmt: skip
    """``ctrl`` on ``sim`` (a course of scenario ``s``) on MuJoCo for at most ``steps``
    (default physics but the ``physics`` fields given, contact noise and the slippery
    stretch as ``s`` says, the walk's start and noise from ``seed``), ending at the goal,
    at a fall or at a flagged instability; ``observe(world, plan)`` after each control
    step, after the probe."""
    from gaitsynth.physics.config import PhysicsConfig
    from gaitsynth.physics.sensing import ContactNoise
    from gaitsynth.physics.walk import walk

    probe = Probe(sim.terrain.length, s.slippery, sim.terrain, sim.robot.leg_names)
    noise = ContactNoise(error=s.contact_error, seed=seed)
    see = probe.control_step
    if observe is not None:

        def see(world, plan: HexapodState) -> None:  # type: ignore[no-untyped-def]
            probe.control_step(world, plan)
            observe(world, plan)

    r = walk(sim, ctrl, steps, PhysicsConfig(**(physics or {})), seed=seed, record=False,
             observe=see,
             each_physics_step=probe.physics_step, stop=probe.stop,
             contact_noise=noise)  # fmt: skip
    return r, probe


def mujoco_walk(name: str, checkpoint: Path | None, scenario: str, k: int,
                physics: dict[str, Any] | None = None) -> WalkRecord:  # fmt: skip
    """Controller ``name`` over evaluation course k of ``scenario`` on MuJoCo
    (``gaitsynth.physics.walk``, default physics but the ``physics`` fields given),
    ending at the goal, at a fall, at a flagged instability or at the time limit."""
    s = suite.BY_NAME[scenario]
    sim = simulator(name, s, k)
    seed = suite.eval_seed(k)
    ctrl = controllers.make(name, checkpoint, k, s, "mujoco")
    r, probe = mujoco_run(ctrl, sim, s, seed, suite.TIME_LIMIT_STEPS, physics=physics)
    flagged = r.unstable
    fell = r.fell and not flagged
    # the walk ends at the first fall or crossing: a fall in the crossing step wins
    crossed = probe.crossed_step is not None and not fell and not flagged
    distance = None if flagged else float(r.physics_distance)
    cot = None
    if crossed and distance is not None and distance > 0:
        cot = probe.work / (probe.mass * G * distance)
    is_stuck = not crossed and not fell and not flagged and stuck(np.asarray(probe.x))
    cause, detail = None, {}
    if flagged:
        cause, detail = "flagged", {"step": r.unstable_step}
    elif not crossed:
        cause, detail = _not_crossed(probe.log, is_stuck, fell, r.first_fall_step, sim.events,
                                     np.asarray(probe.x))  # fmt: skip
    return WalkRecord(
        scenario=scenario, controller=name, course=k, seed=seed, crossed=crossed, fell=fell,
        stuck=is_stuck, flagged=flagged, steps=r.steps, cause=cause, cause_detail=detail,
        time_to_cross_s=(probe.crossed_step + 1) * sim.config.dt if crossed else None,
        distance_m=distance, stability_violations=probe.violations, cost_of_transport=cot,
        fall_step=r.first_fall_step if fell else None, warnings=dict(r.warnings),
        events=[e.model_dump(mode="json") for e in sim.events],
    )  # fmt: skip


def walk_task(engine: str, name: str, checkpoint: Path | None, scenario: str, k: int,
              physics: tuple[tuple[str, Any], ...] = ()) -> WalkRecord:  # fmt: skip
    """One task of a benchmark run (module-level: it is pickled to a worker); ``physics``:
    (field, value) pairs of the MuJoCo walks' ``PhysicsConfig`` other than its defaults."""
    if engine == "kinematic":
        if physics:
            raise ValueError("physics settings are for the mujoco engine")
        return kinematic_walk(name, checkpoint, scenario, k)
    if engine == "mujoco":
        return mujoco_walk(name, checkpoint, scenario, k, dict(physics))
    raise ValueError(f"unknown engine {engine!r}")
