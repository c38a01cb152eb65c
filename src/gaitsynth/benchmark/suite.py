"""The rescue suite ``rescue-v0``: fixed, versioned scenarios on held-out courses.

A scenario is a kind of ground and a mishap; an evaluation course is scenario x course
index k, built from seed ``EVAL_SEED0 + k`` alone, so every controller walks the very
same courses, leg losses and sensor noise. Learners train on courses from
``TRAIN_SEEDS`` (0..999), disjoint from every evaluation seed (10000 and up).

What v0 holds and what it does not (docs/decisions/rescue-suite.md):

* Today's courses are two tracks, not the plane: the ground varies along x under the
  left feet and under the right feet (``gaitsynth.robot.terrain``), and the robot walks
  straight along +x. Covering the plane waits for the heightfield issue (39).
* The rough courses hold every kind the generator makes (low and high hills, shallow
  and deep holes, pits deeper than any leg reaches, steps up and down) at three
  densities: 0.6, 1.2 (the generator's default) and 2.4 segments per metre.
* The densities are nested: a course's segments are drawn one after the other from its
  seed, so the sparse course of a seed is the start of its medium course, and that of
  its dense one. The mishaps (a leg lost, two legs lost, a manipulator, contact noise)
  walk the medium courses, so each is set against ``rough-medium`` on the same ground.
* Contact noise: on MuJoCo the foot switches that the plan and the controller read are
  wrong (``gaitsynth.physics.sensing.ContactNoise``); on the kinematic engine, whose
  contact is the world itself, only the controller's reading is
  (``controllers.NoisyContacts``). A controller that reads no contacts is untouched
  there.
* The slippery stretch (foot friction 0.3 over x in [3, 5) m) is a MuJoCo scenario: the
  kinematic model has no friction, so there it is not applicable, never a pass.
* Not in v0: a jammed joint. The kinematic simulator moves each leg's tip, not its
  joints (a leg is in the gait, lost or held as a manipulator): a frozen joint is a leg
  whose tip moves on a curve the planner does not know, which neither engine models
  today; on MuJoCo alone it would be a task the kinematic engine cannot be set beside.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.events import LegEvent
from gaitsynth.robot.terrain import Terrain, TerrainConfig, flat_terrain, generate_rough_terrain
from gaitsynth.synth.search_training import Ground

SUITE = "rescue-v0"
ENGINES = ("kinematic", "mujoco")
Engine = Literal["kinematic", "mujoco"]
#: seeds of the training courses; every evaluation seed is EVAL_SEED0 or more
TRAIN_SEEDS = range(0, 1000)
EVAL_SEED0 = 10_000
#: the longest walk: 4000 steps of 0.05 s (200 s), about 3.6 times what the fixed
#: tripod needs on flat ground (0.146 m/s over ``LENGTH``)
TIME_LIMIT_STEPS = 4000
DT = 0.05  #: s, the simulator's control step (SimulatorConfig.dt)
POSTURE = "lowered"  #: every scenario walks lowered (deep holes are reachable only so)
#: course geometry, m: flat start, rough section, smooth end (the goal line at the end)
START_FLAT, ROUGH_LENGTH, SMOOTH_END = 1.0, 6.0, 1.0
LENGTH = START_FLAT + ROUGH_LENGTH + SMOOTH_END
DENSITY = {"sparse": 0.6, "medium": 1.2, "dense": 2.4}  #: rough segments per metre
#: a leg is lost at a step drawn uniformly from this range (the tripod crosses at ~1100)
LOSS_STEPS = (100, 800)
SLIPPERY_X = (3.0, 5.0)  #: m, the slippery stretch
SLIPPERY_FRICTION = 0.3
CONTACT_ERROR = 0.05  #: share of foot-contact readings that are wrong
#: the last steps in which a walk that advanced less than STUCK_ADVANCE is stuck for good
STUCK_STEPS, STUCK_ADVANCE = 300, 0.01


@dataclass(frozen=True)
class Scenario:
    """One scenario: its ground (``density``: None is flat) and mishaps."""

    name: str
    title: str
    density: float | None = None
    lose: int = 0  #: legs lost at a drawn step (two: non-adjacent)
    manipulator: bool = False  #: a front leg held as a manipulator from the start
    slippery: bool = False
    contact_error: float = 0.0
    engines: tuple[str, ...] = ENGINES


SCENARIOS: tuple[Scenario, ...] = (
    Scenario("flat", "flat ground"),
    Scenario("rough-sparse", "rough, 0.6 segments/m", DENSITY["sparse"]),
    Scenario("rough-medium", "rough, 1.2 segments/m", DENSITY["medium"]),
    Scenario("rough-dense", "rough, 2.4 segments/m", DENSITY["dense"]),
    Scenario("leg-lost", "rough (1.2/m), one leg lost at a drawn step", DENSITY["medium"], lose=1),
    Scenario("two-legs-lost", "rough (1.2/m), two non-adjacent legs lost at a drawn step",
             DENSITY["medium"], lose=2),  # fmt: skip
    Scenario("manipulator", "rough (1.2/m), a front leg held as a manipulator",
             DENSITY["medium"], manipulator=True),  # fmt: skip
    Scenario("slippery", f"flat, friction {SLIPPERY_FRICTION} over x in [3, 5) m",
             slippery=True, engines=("mujoco",)),  # fmt: skip
    Scenario("noisy-contacts", f"rough (1.2/m), {CONTACT_ERROR:.0%} of contact readings wrong",
             DENSITY["medium"], contact_error=CONTACT_ERROR),  # fmt: skip
)
BY_NAME = {s.name: s for s in SCENARIOS}
#: what the issue asks for that v0 does not hold, and why
NOT_IN_V0 = {
    "jammed-joint": "the kinematic simulator moves leg tips, not joints: a frozen joint is "
    "a tip on a curve the planner does not know, which neither engine models today",
    "covering the plane": "today's courses are two tracks along x (left and right feet); "
    "ground over the plane waits for the heightfield issue (39)",
}


def eval_seed(k: int) -> int:
    """The seed of evaluation course k (every scenario's course k)."""
    if k < 0:
        raise ValueError(f"course index must be >= 0, got {k}")
    return EVAL_SEED0 + k


def terrain_config(density: float) -> TerrainConfig:
    """The generator's settings of a rough course of ``density`` segments per metre."""
    return TerrainConfig(start_flat=START_FLAT, rough_length=ROUGH_LENGTH,
                         smooth_length=SMOOTH_END, density=density)  # fmt: skip


def course(s: Scenario, seed: int) -> Terrain:
    """The ground of scenario ``s`` from ``seed``."""
    if s.density is None:
        return flat_terrain(LENGTH)
    return generate_rough_terrain(seed, terrain_config(s.density))


def non_adjacent_pairs(robot: RobotConfig) -> list[tuple[str, str]]:
    """Leg pairs that are not neighbours (same side next to each other, or the same
    place on the two sides), in the robot's leg order."""
    legs = robot.legs
    xs = sorted({leg.x for leg in legs}, reverse=True)
    out = []
    for i, a in enumerate(legs):
        for b in legs[i + 1 :]:
            ra, rb = xs.index(a.x), xs.index(b.x)
            adjacent = (a.side == b.side and abs(ra - rb) == 1) or (
                a.side != b.side and ra == rb
            )
            if not adjacent:
                out.append((a.name, b.name))
    return out


def events(s: Scenario, seed: int, robot: RobotConfig | None = None) -> tuple[LegEvent, ...]:
    """The leg events of scenario ``s`` on the course of ``seed``, drawn from the seed
    alone (the same for every controller)."""
    robot = robot or RobotConfig()
    rng = np.random.default_rng([seed, 1])  # a stream of its own, not the terrain's
    if s.lose == 1:
        leg = robot.leg_names[int(rng.integers(robot.n_legs))]
        return (LegEvent(leg=leg, step=int(rng.integers(*LOSS_STEPS))),)
    if s.lose == 2:
        pairs = non_adjacent_pairs(robot)
        a, b = pairs[int(rng.integers(len(pairs)))]
        step = int(rng.integers(*LOSS_STEPS))
        return (LegEvent(leg=a, step=step), LegEvent(leg=b, step=step))
    if s.manipulator:
        front = [leg.name for leg in robot.legs if leg.x == max(g.x for g in robot.legs)]
        return (LegEvent(leg=front[int(rng.integers(len(front)))], kind="manipulator"),)
    return ()


def training_grounds(robot: RobotConfig | None = None) -> list[Ground]:
    """The grounds a learner trains on: scenario i of those the kinematic simulator
    walks by itself (not the contact noise, which is the sensor's, nor the slippery
    stretch, MuJoCo's alone) on training course ``TRAIN_SEEDS[i]``, its leg events drawn
    from that seed as the evaluation's are."""
    kept = [s for s in SCENARIOS if applies(s, "kinematic") and s.contact_error == 0]
    return [Ground(course(s, TRAIN_SEEDS[i]), events(s, TRAIN_SEEDS[i], robot))
            for i, s in enumerate(kept)]  # fmt: skip


def applies(s: Scenario, engine: str) -> bool:
    """Whether scenario ``s`` is run on ``engine`` (else: not applicable)."""
    return engine in s.engines


def check_scenarios(names: list[str] | None, engine: str) -> list[Scenario]:
    """The scenarios a run walks, in the suite's order: every one that applies to
    ``engine`` (``names`` None), or those named; ConfigError names an unknown one or one
    that the engine does not run."""
    if names is None:
        return [s for s in SCENARIOS if applies(s, engine)]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        raise ConfigError(f"unknown scenario {unknown[0]!r} (expected one of "
                          f"{', '.join(BY_NAME)})")  # fmt: skip
    idle = [n for n in names if not applies(BY_NAME[n], engine)]
    if idle:
        raise ConfigError(f"scenario {idle[0]} is not run on the {engine} engine")
    if not names:
        raise ConfigError("no scenario given")
    return [s for s in SCENARIOS if s.name in names]


def check_physics(fields: dict[str, Any], engine: str) -> None:
    """ConfigError (one line) unless ``fields`` are valid ``PhysicsConfig`` fields for a
    run on MuJoCo."""
    if engine != "mujoco":
        raise ConfigError("physics settings are for --engine mujoco")
    from pydantic import ValidationError

    from gaitsynth.physics.config import PhysicsConfig

    try:
        PhysicsConfig(**fields)
    except ValidationError as e:
        err = e.errors()[0]
        where = ".".join(str(x) for x in err["loc"]) or "physics"
        raise ConfigError(f"bad physics setting {where}: {err['msg']}") from None
