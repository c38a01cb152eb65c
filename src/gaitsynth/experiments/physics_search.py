"""The search learner on MuJoCo (``gaitsynth train --engine mujoco``, the benchmark's
``synth-mujoco``; docs/decisions/train-on-physics.md).

``search_training``'s searches (the stroke's grid, the labels' parameter-exploring
search, the reserve's grid: the same starts, grounds and pairs) with every rollout a
physics walk (``gaitsynth.physics.walk``) of one candidate robot: its synthesizer plans
on the kinematic model from the physical state and the servos follow the plan. A
rollout's score is the search's own, the mean speed reward over steps
``warmup..steps`` (eq. 5.1), read from the measured body:

* a step the plan itself fails (the synthesizer's failure rule on the planned state:
  the plan stood, or its critical margin was lost) scores -1, as on the kinematic
  engine;
* any other step scores the body's measured advance over the step / (dt rho), rho the
  tripod's speed (``RobotConfig.swing_speed``): a body that slips back scores below 0;
* from a fall (tilt past 30 deg or the body down: the walk ends there) every step
  scores -1, and a walk that MuJoCo reported unstable scores -1 throughout.

The rollouts of a generation are independent walks (each its own robot copy,
simulator, MjModel and MjData), run on ``threads`` threads: MuJoCo releases the GIL in
``mj_step``, the plan's Python does not. Each score is its walk's alone, so the
thread count changes no bit. The walks' robot-steps are counted as the kinematic
search counts them (``improve_robot_steps``: ``steps`` per rollout)."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.physics.walk import PhysicsRun, walk
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import Terrain, flat_terrain
from gaitsynth.synth.synthesizer import GaitSynthesizer
from gaitsynth.synth.training import SessionResult, session_summary

#: the rewards a physics rollout reads from the measured body (their term is v_B / rho)
SPEED_REWARDS = ("speed", "speed-margin")


def check_reward(names: np.ndarray | list[str]) -> None:
    """ConfigError unless every robot learns from a speed reward (``SPEED_REWARDS``):
    the physics measures the body's speed, not the plan's margins."""
    bad = sorted({str(n) for n in np.asarray(names).tolist()} - set(SPEED_REWARDS))
    if bad:
        raise ConfigError(
            f"training on MuJoCo reads the speed reward from the measured body; reward "
            f"{bad[0]!r} is not one (expected {', '.join(SPEED_REWARDS)})"
        )


@dataclass(frozen=True)
class Rollout:
    """One physics rollout: its score, the steps walked, and how it ended."""

    score: float
    steps: int
    fell: bool
    unstable: bool


def physics_score(synth: GaitSynthesizer, sim: Simulator, steps: int, warmup: int,
                  physics: PhysicsConfig) -> Rollout:  # fmt: skip
    """One robot (``synth`` holds one) walked ``steps`` control steps on physics from its
    next start, scored as the module docstring says."""
    if len(synth.seeds) != 1:
        raise ValueError(f"a physics rollout walks one robot, not {len(synth.seeds)}")
    if not 0 <= warmup < steps:
        raise ValueError(f"warmup must be in [0, steps), got {warmup} of {steps}")
    check_reward(synth.reward_name)
    x = np.empty(steps)  # the body's measured x after each control step, m
    failed = np.zeros(steps, dtype=bool)  # the plan's own failure rule, each step
    done = [0]

    def observe(world, plan) -> None:  # type: ignore[no-untyped-def]  # walk's callback
        k = done[0]
        x[k] = world.data.xpos[world.torso][0]
        failed[k] = bool(synth.rewards(plan)[1][0])
        done[0] = k + 1

    run: PhysicsRun = walk(sim, synth, steps, physics, record=False, observe=observe)
    n = run.steps
    if run.unstable:
        return Rollout(-1.0, n, False, True)
    x0 = x[n - 1] - run.physics_distance  # the body's x when the walk began
    advance = np.diff(x[:n], prepend=x0)
    r = np.full(steps, -1.0)  # the steps after a fall's end stay failures
    r[:n] = np.where(failed[:n], -1.0, advance / (sim.config.dt * synth.robot.swing_speed))
    if run.first_fall_step is not None:
        r[run.first_fall_step :] = -1.0
    return Rollout(float(r[warmup:].mean()), n, run.fell, False)


@dataclass
class PhysicsRollouts:
    """``search_training.Rollouts`` on MuJoCo: each robot of each job walked alone
    (``physics_score``), ``threads`` walks at a time; tallies what the walks did."""

    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    threads: int = 1
    walks: int = 0  #: rollouts walked so far
    robot_steps: int = 0  #: rollout steps budgeted so far (``steps`` each, as counted)
    walked_steps: int = 0  #: control steps walked (a fall ends a walk early)
    falls: int = 0
    unstable: int = 0

    def __post_init__(self) -> None:
        if self.threads < 1:
            raise ConfigError(f"threads must be >= 1, got {self.threads}")

    def __call__(self, jobs: list[tuple[GaitSynthesizer, Simulator]], steps: int,
                 warmup: int) -> list[np.ndarray]:  # fmt: skip
        # one robot copy and one simulator per walk, made here: no walk shares an object
        tasks = [(synth.robots(np.array([b]), [s]), replace(sim))
                 for synth, sim in jobs for b, s in enumerate(synth.seeds)]  # fmt: skip

        def one(task: tuple[GaitSynthesizer, Simulator]) -> Rollout:
            return physics_score(task[0], task[1], steps, warmup, self.physics)

        if self.threads == 1 or len(tasks) == 1:
            done = [one(t) for t in tasks]
        else:
            with ThreadPoolExecutor(min(self.threads, len(tasks))) as pool:
                done = list(pool.map(one, tasks))  # in the tasks' order
        self.walks += len(done)
        self.robot_steps += len(done) * steps
        self.walked_steps += sum(d.steps for d in done)
        self.falls += sum(d.fell for d in done)
        self.unstable += sum(d.unstable for d in done)
        out, i = [], 0
        for synth, _ in jobs:
            out.append(np.array([d.score for d in done[i : i + len(synth.seeds)]]))
            i += len(synth.seeds)
        return out

    def tally(self) -> dict[str, int]:
        """What the walks did so far, JSON-ready."""
        return {"walks": self.walks, "robot_steps": self.robot_steps,
                "walked_steps": self.walked_steps, "falls": self.falls,
                "unstable": self.unstable}  # fmt: skip


def physics_sessions(
    synth: GaitSynthesizer,
    sessions: int,
    steps: int,
    *,
    terrain: Terrain | None = None,
    sim_config: SimulatorConfig | None = None,
    physics: PhysicsConfig | None = None,
    window: int = 500,
    threads: int = 1,
) -> tuple[list[list[SessionResult]], list[list[PhysicsRun]]]:
    """``synth.training.train``'s sessions walked on MuJoCo: robot b's session k from
    its k-th start, learning as the synthesizer does (the search learner's rates are
    zero), traced; returns ``results[robot][session]`` and their physics runs.
    Afterwards each robot's start stream is past its ``sessions`` starts, as after
    ``train``."""
    if sessions < 1 or steps < 1:
        raise ConfigError(f"sessions and steps must be >= 1, got {sessions} and {steps}")
    sim = Simulator(robot=synth.robot, config=sim_config or SimulatorConfig(),
                    terrain=terrain or flat_terrain())  # fmt: skip
    p = physics or PhysicsConfig()

    tasks = [(b, k) for b in range(len(synth.seeds)) for k in range(sessions)]
    copies = []  # each walk's robot and simulator, made here: no walk shares an object
    for b, k in tasks:
        robot = synth.robots(np.array([b]), [synth.seeds[b]])
        robot.start, robot.learn, robot.explore = synth.start, synth.learn, synth.explore
        robot.skip_starts(k)
        extra = {"session": k, "synthesizer": synth.config_of(b).model_dump(mode="json"),
                 "engine": "mujoco"}  # fmt: skip
        copies.append((robot, replace(sim), extra))

    def one(c: tuple[GaitSynthesizer, Simulator, dict]) -> PhysicsRun:
        return walk(c[1], c[0], steps, p, record=True, extra_config=c[2])

    if threads == 1:
        runs = [one(c) for c in copies]
    else:
        with ThreadPoolExecutor(threads) as pool:
            runs = list(pool.map(one, copies))
    out: list[list[SessionResult]] = [[] for _ in synth.seeds]
    walks: list[list[PhysicsRun]] = [[] for _ in synth.seeds]
    for (b, k), r in zip(tasks, runs, strict=True):
        assert r.trace is not None
        name, speed, cm = session_summary(r.trace, window)
        out[b].append(SessionResult(synth.seeds[b], k, r.trace, name, speed, cm))
        walks[b].append(r)
    synth.skip_starts(sessions)
    return out, walks
