"""The learners: one registry, one name each, read by ``gaitsynth train``, ``gaitsynth
experiment`` and ``gaitsynth compare`` (docs/decisions/learner-registry.md).

* ``search`` (the default): the gait stroke by a grid search, the consequent labels on
  it by parameter-exploring search on noise-free rollouts, then the travel reserve by a
  grid search (``gaitsynth.synth.search_training.improve``), under the priority lift;
  its sessions then walk with learning off.
* ``thesis``: online GARIC with the thesis's update rules (eqs. 2.4-2.7, 3.41-3.43),
  learning in every session, under the thesis's joint lift.
* ``traces``: online GARIC with eligibility traces in both networks, a normalised
  critic step, a longer horizon and a constant exploration scale, at this library's
  rates, under the joint lift.
* ``cma``: CMA-ES over the nine shared consequent parameters (the ``cma`` extra).
* ``ppo``: stable-baselines3's PPO on the vector environment (the ``rl`` extra).

The lift (``SynthesizerConfig.lift``) is an option of its own; each learner names its
default. The mechanisms (``MECHANISMS``) are synthesizer settings, not a learner:
``library`` (every addition of ours on, the default) or ``thesis`` (each addition that
can be switched off, off). Nothing here imports a learner's implementation: the
commands do, and the extras' modules are imported only by the learners that need them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib.util import find_spec
from typing import Any, Literal

from pydantic import BaseModel, Field, model_validator

from gaitsynth.errors import STRICT, ConfigError
from gaitsynth.gaits.patterns import GaitPattern
from gaitsynth.garic.agent import PRESETS, GaricConfig
from gaitsynth.garic.search import SearchConfig
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.rules import GaitRuleBase
from gaitsynth.synth.search_training import (
    RESERVE_GRID,
    RESERVE_STARTS,
    ROLLOUT_STEPS,
    ROLLOUT_WARMUP,
    STROKE_GRID,
    STROKE_STARTS,
    improve_robot_steps,
)
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig

LIFTS = ("joint", "priority")
#: the traces learner's GARIC rates (over the ``traces`` preset of ``garic.PRESETS``)
TRACES_RATES: dict[str, Any] = {"beta": 0.05, "beta_h": 0.01, "eta": 0.002}
SEARCH = SearchConfig()  #: the search learner's parameter-exploring search
ROLLOUT = (ROLLOUT_STEPS, ROLLOUT_WARMUP)  #: its rollouts: steps, steps not scored
RESERVE = (RESERVE_GRID, RESERVE_STARTS)  #: its travel reserves (m), starts scored on each
STROKES = (STROKE_GRID, STROKE_STARTS)  #: its gait strokes (fractions of Sd), starts on each


class SearchScale(BaseModel):
    """How much the search learner searches (``search_training.improve``): its
    parameter-exploring search, its rollouts' steps and unscored steps, and the fresh
    starts each gait stroke and each travel reserve is scored on."""

    model_config = STRICT

    search: SearchConfig = Field(default_factory=SearchConfig)
    rollout_steps: int = Field(ROLLOUT_STEPS, ge=2, le=100_000, description="steps a rollout")
    rollout_warmup: int = Field(
        ROLLOUT_WARMUP, ge=0, le=100_000, description="a rollout's first steps, not scored"
    )
    stroke_starts: int = Field(STROKE_STARTS, ge=1, le=1000, description="starts a stroke")
    reserve_starts: int = Field(RESERVE_STARTS, ge=1, le=1000, description="starts a reserve")

    @model_validator(mode="after")
    def _check(self) -> SearchScale:
        if self.rollout_warmup >= self.rollout_steps:
            raise ValueError("rollout_warmup must be below rollout_steps")
        return self

    def robot_steps(self) -> int:
        """The most robot-steps these searches spend on one robot (a grid's final check
        runs only where another value than the thesis's was picked)."""
        return improve_robot_steps(self.search, self.rollout_steps, RESERVE[0],
                                   self.reserve_starts, STROKES[0],
                                   self.stroke_starts)  # fmt: skip


#: the search learner's searches on the kinematic engine (240,000 robot-steps a robot;
#: ``scale_of("kinematic")``: SEARCH, ROLLOUT, STROKES and RESERVE as they are)
KINEMATIC_SCALE = SearchScale()
#: its searches on MuJoCo (``train --engine mujoco``, the benchmark's synth-mujoco): the
#: same searches, smaller, for a plant that walks about 1,700 control steps a
#: CPU-second (docs/decisions/train-on-physics.md): the kinematic engine's rollouts,
#: fewer generations, pairs and starts: 64,000 robot-steps a robot
MUJOCO_SCALE = SearchScale(search=SearchConfig(generations=6, pairs=2), stroke_starts=2,
                           reserve_starts=2)  # fmt: skip
ENGINES = ("kinematic", "mujoco")  #: the engines the search learner trains on


def scale_of(engine: str) -> SearchScale:
    """The search learner's size on ``engine``: the kinematic one from SEARCH, ROLLOUT,
    STROKES and RESERVE (read now), MuJoCo's ``MUJOCO_SCALE``; ConfigError otherwise."""
    if engine == "kinematic":
        return SearchScale(search=SEARCH, rollout_steps=ROLLOUT[0], rollout_warmup=ROLLOUT[1],
                           stroke_starts=STROKES[1], reserve_starts=RESERVE[1])  # fmt: skip
    if engine == "mujoco":
        return MUJOCO_SCALE
    raise ConfigError(f"unknown --engine {engine!r} (expected {', '.join(ENGINES)})")

#: the cma learner's CMA-ES: candidates a generation, robots per candidate, steps per
#: candidate robot (the first quarter not scored)
CMA: dict[str, int] = {"popsize": 8, "robots": 4, "episode": 1000}
SIGMA0 = 0.5  #: CMA-ES's initial step over the consequent parameters (cma and experiment bound)
#: the ppo learner's environments, and what differs from SB3's PPO defaults (chosen by
#: the tuning pass, docs/results/ppo-tuning.md)
PPO: dict[str, Any] = {"envs": 16, "n_steps": 256, "batch_size": 256, "learning_rate": 1e-3}

#: the held-out score every learner is compared by (``gaitsynth.agents.compare``)
HELD_OUT = (
    "mean reward over steps 500..2000 of 20 held-out robots (seeds 1000000..), new random "
    "starts, learning and exploration off"
)


@dataclass(frozen=True)
class Learner:
    """One learner: how it trains (``online``: GARIC learning in every session;
    ``search``: searches before the sessions, which walk with learning off; ``CMA-ES``;
    ``PPO``), its default lift and why, the GARIC settings of its synthesizer (over
    GaricConfig's defaults), whether it learns a gait synthesizer (``train`` and
    ``experiment`` take only those), the extra it needs, and how it is scored."""

    name: str
    trains: Literal["online", "search", "CMA-ES", "PPO"]
    summary: str
    lift: Literal["joint", "priority"]
    lift_why: str
    scored: str
    garic: dict[str, Any] = field(default_factory=dict)
    synthesizer: bool = True
    extra: str | None = None
    needs: tuple[str, ...] = ()  #: the modules its extra installs

    @property
    def online(self) -> bool:
        """Whether it learns in the sessions (rather than before them)."""
        return self.trains == "online"

    def settings(self) -> dict[str, Any]:
        """What it learns with, JSON-ready: its searches' settings, the online learners'
        GARIC settings (over GaricConfig's defaults), CMA-ES's or PPO's."""
        out: dict[str, Any] = {"trains": self.trains, "lift": self.lift}
        if self.trains == "search":
            out["search"] = SEARCH.model_dump()
            out["rollout_steps"], out["rollout_warmup"] = ROLLOUT
            out["stroke_grid"], out["stroke_starts"] = list(STROKES[0]), STROKES[1]
            out["reserve_grid"], out["reserve_starts"] = list(RESERVE[0]), RESERVE[1]
        elif self.online:
            out["garic"] = dict(self.garic)
        else:
            out.update(CMA if self.trains == "CMA-ES" else PPO)
        return out


_JOINT = "the thesis's lift rule (section 3.2.1): every candidate lifts together if the rest hold the CoG"  # noqa: E501
LEARNERS: dict[str, Learner] = {
    "search": Learner(
        "search",
        "search",
        "the gait stroke and the travel reserve by grid searches, the labels by "
        "parameter-exploring search, before the sessions",
        "priority",
        "its noise-free rollouts meet the joint lift's deadlocks, which no exploration "
        "breaks (docs/decisions/priority-lift.md)",
        "its sessions walk with learning and exploration off; compare: " + HELD_OUT,
    ),
    "thesis": Learner(
        "thesis",
        "online",
        "online GARIC, the thesis's update rules",
        "joint",
        _JOINT,
        "the sessions it learns in; compare: " + HELD_OUT,
        garic=dict(PRESETS["thesis"]),
    ),
    "traces": Learner(
        "traces",
        "online",
        "online GARIC with eligibility traces",
        "joint",
        _JOINT,
        "the sessions it learns in; compare: " + HELD_OUT,
        garic={**PRESETS["traces"], **TRACES_RATES},
    ),
    "cma": Learner(
        "cma",
        "CMA-ES",
        "CMA-ES over the nine shared consequent parameters",
        "joint",
        _JOINT + " (the synthesizer's default)",
        "each candidate on 4 robots from new starts; compare: " + HELD_OUT,
        synthesizer=False,
        extra="cma",
        needs=("cma",),
    ),
    "ppo": Learner(
        "ppo",
        "PPO",
        "stable-baselines3's PPO on the vector environment",
        "joint",
        _JOINT + " (the environment's)",
        "the Gaussian's mean as the action; compare: " + HELD_OUT,
        synthesizer=False,
        extra="rl",
        needs=("stable_baselines3", "torch"),
    ),
}
NAMES = tuple(LEARNERS)
DEFAULT = "search"
#: the learners that learn a gait synthesizer (``train``, ``experiment``)
SYNTHESIZER_LEARNERS = tuple(n for n, x in LEARNERS.items() if x.synthesizer)

#: the thesis's mechanisms alone: each of our additions that can be switched off, off
#: (GaricConfig, SynthesizerConfig and SimulatorConfig settings)
THESIS_OFF: dict[str, dict[str, Any]] = {
    "garic": {"failure_growth": 0.0, "gate_floor": 1.0},
    "synthesizer": {"search_holes": False, "tripod_strokes": (4,)},
    "simulator": {"elevator_reflex": False},
}
#: the synthesizer's mechanisms: ``library`` (the library's defaults: failure growth of
#: sigma, output gating, ground search, elevator reflex, shorter tripods; the default)
#: or ``thesis`` (no failure growth, plain eq. 2.11, no ground search, no elevator
#: reflex, full-stroke tripods only; docs/decisions/thesis-presets.md)
MECHANISMS: dict[str, dict[str, dict[str, Any]]] = {
    "library": {"garic": {}, "synthesizer": {}, "simulator": {}},
    "thesis": THESIS_OFF,
}
DEFAULT_MECHANISMS = "library"


def learner(name: str, among: tuple[str, ...] = NAMES, option: str = "--learner") -> Learner:
    """The learner ``name``, or ConfigError naming ``among`` if it is not one of them."""
    if name not in among:
        if name in LEARNERS:
            raise ConfigError(
                f"{option} {name!r} learns no gait synthesizer (expected {', '.join(among)}; "
                "gaitsynth compare runs it)"
            )
        raise ConfigError(f"unknown {option} {name!r} (expected {', '.join(among)})")
    return LEARNERS[name]


def require(name: str) -> Learner:
    """The learner ``name`` once its extra's modules are there, else ConfigError
    'learner NAME needs the EXTRA extra: pip install ...'."""
    x = learner(name, option="learner")
    if any(find_spec(m) is None for m in x.needs):
        raise ConfigError(
            f"learner {name} needs the {x.extra} extra: pip install 'gaitsynth[{x.extra}]'"
        )
    return x


def lift_of(name: str, lift: str | None = None) -> str:
    """The lift rule learner ``name`` runs under: ``lift`` if given, else its default."""
    if lift is None:
        return LEARNERS[name].lift
    if lift not in LIFTS:
        raise ConfigError(f"unknown --lift {lift!r} (expected joint or priority)")
    return lift


def check_mechanisms(name: str) -> str:
    """``name`` if it names mechanisms of ``MECHANISMS``, else ConfigError."""
    if name not in MECHANISMS:
        raise ConfigError(f"unknown --mechanisms {name!r} (expected {', '.join(MECHANISMS)})")
    return name


# ----- the synthesizers the learners train ------------------------------------------------
def garic_config(
    alpha: float = 0.15, learning: bool = True, garic: dict[str, Any] | None = None
) -> GaricConfig:
    """The GARIC settings of ``synthesizer``: the thesis's, alpha given, ``garic``
    overriding; ``learning=False`` sets every learning rate to zero."""
    g = GaricConfig(**{"alpha": alpha, **(garic or {})})
    if not learning:
        g = g.model_copy(update={"beta": 0.0, "beta_h": 0.0, "eta": 0.0})
    return g


def synthesizer(
    seeds: int,
    alpha: float = 0.15,
    t21: float = 0.1,
    t_21: float = -0.1,
    reward: str = "speed",
    learning: bool = True,
    start: GaitPattern | None = None,
    garic: dict[str, Any] | None = None,
    rule_base: GaitRuleBase | None = None,
    first_seed: int = 0,
    lift: str = "joint",
    lift_margin: float = 0.0,
) -> GaitSynthesizer:
    """``seeds`` gait synthesizers (seeds first_seed, first_seed + 1, ...) with the
    thesis's settings unless given; ``learning=False`` sets every learning rate to zero;
    ``garic`` overrides GARIC settings; ``lift``, ``lift_margin`` (m): SynthesizerConfig's."""
    g = garic_config(alpha, learning, garic)
    cfg = SynthesizerConfig(
        garic=g,
        swing_threshold=t21,
        stance_threshold=t_21,
        reward=reward,
        lift=lift,
        lift_margin=lift_margin,
    )
    seed_list = list(range(first_seed, first_seed + seeds))
    return GaitSynthesizer(RobotConfig(), cfg, seed_list, rule_base, start=start)
