"""The benchmark's controllers: fixed gaits and the synthesizers, trained for the suite.

Fixed gaits (``gaitsynth.gaits``): ``tripod`` (the thesis's classical controller, which
waits for ground), and ``tripod-search``, ``tetrapod-search``, ``wave-search``, whose
feet search for ground when they find none. Synthesizers
(``gaitsynth.experiments.learners``): ``synth`` (the default, the search learner) and
``synth-thesis`` (the thesis learner with the thesis's mechanisms alone),
``synth-thesis-plus`` (the thesis learner with the library's mechanisms). Every learner
trains on the kinematic engine (the only engine that trains today), on training courses
only (``suite.TRAIN_SEEDS``; the search learner on ``suite.training_grounds``),
``MEMBERS`` robots each, member k mod ``MEMBERS`` walking evaluation course k. ``ppo``
and ``cma`` (``gaitsynth.agents``) are not trained for the suite yet: they are listed as
not run.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.benchmark import suite
from gaitsynth.errors import ConfigError
from gaitsynth.experiments import learners
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.controller import Action, Controller
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.synth.checkpoint import load_checkpoint, save_checkpoint
from gaitsynth.synth.search_training import improve, improve_robot_steps
from gaitsynth.synth.synthesizer import GaitSynthesizer
from gaitsynth.synth.training import train

FIXED = {
    "tripod": ("tripod", False),
    "tripod-search": ("tripod", True),
    "tetrapod-search": ("tetrapod", True),
    "wave-search": ("wave", True),
}
#: synthesizer controller -> learner preset (learners.PRESETS)
SYNTHS = {"synth": learners.DEFAULT, "synth-thesis": learners.key("thesis", "thesis"),
          "synth-thesis-plus": learners.key("thesis")}  # fmt: skip
DEFAULT_CONTROLLERS = ("tripod", "tripod-search", "tetrapod-search", "wave-search",
                       "synth-thesis", "synth")  # fmt: skip
#: asked for by the issue, not trained for the suite in v0 (never a placeholder figure)
NOT_RUN = {
    "ppo": "SB3 PPO is not yet trained on the suite's training scenarios",
    "cma": "CMA-ES is not yet trained on the suite's training scenarios",
}
MEMBERS = 10  #: robots per learner (seeds 0..9)
SESSION_STEPS = 2000  #: steps of each online training session
#: the online learners' sessions: flat ground, then rough training courses of these
#: seeds (medium density), lowered posture
TRAIN_COURSES = (0, 1, 2)


def check(names: list[str]) -> list[str]:
    """The controllers named, or ConfigError naming the unknown or not yet run ones."""
    known = (*FIXED, *SYNTHS)
    for n in names:
        if n in NOT_RUN:
            raise ConfigError(f"controller {n!r} is not in {suite.SUITE} yet: {NOT_RUN[n]}")
        if n not in known:
            raise ConfigError(f"unknown controller {n!r} (expected {', '.join(known)})")
    if len(set(names)) != len(names):
        raise ConfigError("--controllers names a controller twice")
    if not names:
        raise ConfigError("--controllers names no controller")
    return names


def sim_config(name: str) -> SimulatorConfig:
    """The simulator settings controller ``name`` walks under: the suite's posture, and a
    learner preset's own settings (the thesis preset: no elevator reflex)."""
    if name in SYNTHS:
        return learners.sim_config(SYNTHS[name], posture=suite.POSTURE)
    return SimulatorConfig(posture=suite.POSTURE)


@dataclass(frozen=True)
class Trained:
    """A learner's checkpoint and what its training cost."""

    name: str
    checkpoint: Path
    budget: str  #: in words, for the report
    robot_steps: int  #: per member


def train_learner(name: str, folder: Path, progress: bool = False) -> Trained:
    """Train learner ``name`` (a key of ``SYNTHS``) for the suite and save its checkpoint
    in ``folder``. The search learner: its search (flat ground: the only ground its
    search walks today). The online presets: GARIC learning through one session on flat
    ground and one on each of ``TRAIN_COURSES`` (medium density), lowered posture."""
    preset = SYNTHS[name]
    if learners.online(preset):
        synth = learners.synthesizers(preset, MEMBERS, learners.Setting())
        flat = learners.sim_config(preset)
        train(synth, 1, SESSION_STEPS, sim_config=flat, progress=progress)
        rough = learners.sim_config(preset, posture=suite.POSTURE)
        for seed in TRAIN_COURSES:
            assert seed in suite.TRAIN_SEEDS
            ground = suite.course(suite.BY_NAME["rough-medium"], seed)
            train(synth, 1, SESSION_STEPS, terrain=ground, sim_config=rough, progress=progress)
        steps = SESSION_STEPS * (1 + len(TRAIN_COURSES))
        budget = (
            f"online GARIC, {MEMBERS} robots: one {SESSION_STEPS}-step session on flat "
            f"ground, then one on each of training courses {', '.join(map(str, TRAIN_COURSES))}"
            f" (rough, {suite.DENSITY['medium']}/m, lowered): {steps:,} robot-steps per robot"
        )
    else:
        synth = learners.synthesizers(preset, MEMBERS, learners.Setting())
        grounds = suite.training_grounds(synth.robot)
        improve(synth, registry.SEARCH, steps=registry.ROLLOUT[0], warmup=registry.ROLLOUT[1],
                grid=registry.RESERVE[0], starts=registry.RESERVE[1],
                strokes=registry.STROKES[0], stroke_starts=registry.STROKES[1],
                grounds=grounds, sim_config=learners.sim_config(preset, posture=suite.POSTURE),
                progress=progress)  # fmt: skip
        synth.learn, synth.explore = False, False
        steps = improve_robot_steps(
            registry.SEARCH, registry.ROLLOUT[0], registry.RESERVE[0], registry.RESERVE[1],
            registry.STROKES[0], registry.STROKES[1],
        )  # fmt: skip
        budget = (
            f"the search learner's search, {MEMBERS} robots, on the suite's {len(grounds)} "
            f"training grounds (one training course of each scenario the kinematic engine "
            f"walks alone, lowered, rollouts on them in turn): at most {steps:,} robot-steps "
            f"per robot"
        )
    folder.mkdir(parents=True, exist_ok=True)
    path = save_checkpoint(synth, folder / f"{name}.npz")
    return Trained(name, path, budget, steps)


class NoisyContacts:
    """A controller that reads foot contacts with a share ``error`` of the readings
    (leg by leg, step by step) flipped, from its own seeded stream: the kinematic
    engine's sensor noise. There the simulator's contact is the world itself (a stance
    foot bears because the model says it touches), so only the controller's reading can
    be wrong; on MuJoCo the walk's own ``ContactNoise`` fools the plan and the
    controller alike, the physics staying true."""

    def __init__(self, inner: Controller, error: float, seed: list[int]) -> None:
        if not 0.0 <= error <= 1.0:
            raise ValueError(f"error must be in [0, 1], got {error}")
        self.inner, self.error, self.seed = inner, error, seed
        self.name = inner.name
        self._rng = np.random.default_rng(seed)
        self.flipped = 0  #: readings flipped so far

    def initial_tip_x(self, sim: Simulator, batch: int, rng: np.random.Generator) -> np.ndarray:
        return self.inner.initial_tip_x(sim, batch, rng)

    def reset(self, sim: Simulator, state: HexapodState) -> None:
        self._rng = np.random.default_rng(self.seed)
        self.flipped = 0
        self.inner.reset(sim, state)

    def act(self, state: HexapodState) -> Action:
        flip = (self._rng.random(state.contact.shape) < self.error) & ~state.disabled
        self.flipped += int(flip.sum())
        return self.inner.act(replace(state, contact=state.contact ^ flip))


def make(name: str, checkpoint: Path | None, k: int, scenario: suite.Scenario,
         engine: str = "kinematic") -> Controller:  # fmt: skip
    """Controller ``name`` for evaluation course k of ``scenario``: a fixed gait, or member
    k mod ``MEMBERS`` of a learner's checkpoint with learning off (the thesis presets
    with the GMM's exploration on, as `gaitsynth run --controller synth --no-learn`
    walks; the search learner's off); on the kinematic engine wrapped in
    ``NoisyContacts`` where the scenario says."""
    ctrl: Any
    if name in FIXED:
        gait, search = FIXED[name]
        ctrl = FixedGaitController(gait, search_holes=search)
    else:
        if checkpoint is None:
            raise ValueError(f"{name} needs its checkpoint")
        explore = learners.online(SYNTHS[name])
        ctrl = load_checkpoint(checkpoint, learn=False, explore=explore, member=k % MEMBERS)
        assert isinstance(ctrl, GaitSynthesizer)
    if scenario.contact_error > 0 and engine == "kinematic":
        ctrl = NoisyContacts(ctrl, scenario.contact_error, [suite.eval_seed(k), 2])
    return ctrl
