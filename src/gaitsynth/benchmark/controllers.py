"""The benchmark's controllers: fixed gaits and the synthesizers, trained for the suite.

Fixed gaits (``gaitsynth.gaits``): ``tripod`` (the thesis's classical controller, which
waits for ground), and ``tripod-search``, ``tetrapod-search``, ``wave-search``, whose
feet search for ground when they find none. Synthesizers
(``gaitsynth.experiments.learners``): ``synth`` (the default, the search learner) and
``synth-thesis`` (the thesis learner with the thesis's mechanisms alone),
``synth-thesis-plus`` (the thesis learner with the library's mechanisms), and
``synth-mujoco``: the search learner's searches with every rollout a MuJoCo walk
(``gaitsynth.experiments.physics_search``, at ``learners.MUJOCO_SCALE``), on the same
training grounds, its checkpoint reused while what it was trained with (the package's
sources included) is the same.
Every other learner trains on the kinematic engine, on training courses only
(``suite.TRAIN_SEEDS``; the search learner on ``suite.training_grounds``),
``MEMBERS`` robots each, member k mod ``MEMBERS`` walking evaluation course k. The
other learners (``gaitsynth.agents``, docs/decisions/rl-on-the-task.md) train on
``suite.training_grounds`` too: ``cma``, CMA-ES over the nine shared consequent labels
within the search learner's budget per robot, ``MEMBERS`` synthesizers with the learnt
labels; ``ppo``, one SB3 PPO policy for 10 times that budget, walked by
``agents.common.PolicyController`` from member k mod ``MEMBERS``'s start, its model
saved in the checkpoints folder and reused while its settings and the package's
sources (``source_digest``) are the same.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.benchmark import suite
from gaitsynth.errors import ConfigError
from gaitsynth.experiments import learners
from gaitsynth.fileio import atomic_write_text
from gaitsynth.gaits import FixedGaitController
from gaitsynth.physics.sensing import DEBOUNCE_STEPS, Debounce, debounced
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.controller import Action, Controller
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.synth.checkpoint import load_checkpoint, save_checkpoint
from gaitsynth.synth.search_training import improve, improve_robot_steps
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import train

FIXED = {
    "tripod": ("tripod", False),
    "tripod-search": ("tripod", True),
    "tetrapod-search": ("tetrapod", True),
    "wave-search": ("wave", True),
}
#: synthesizer controller -> learner preset (learners.PRESETS)
SYNTHS = {"synth": learners.DEFAULT, "synth-thesis": learners.key("thesis", "thesis"),
          "synth-thesis-plus": learners.key("thesis"),
          "synth-mujoco": learners.DEFAULT}  # fmt: skip
#: the synthesizers whose search walks MuJoCo (the rest train on the kinematic engine)
ON_PHYSICS = ("synth-mujoco",)
SEARCH_FORMAT = "gaitsynth-benchmark-search/1"
DEFAULT_CONTROLLERS = ("tripod", "tripod-search", "tetrapod-search", "wave-search",
                       "synth-thesis", "synth")  # fmt: skip
#: the learners of ``gaitsynth.agents``, trained on the suite's training grounds
AGENTS = ("cma", "ppo")
#: asked for by the issue, not trained for the suite (never a placeholder figure)
NOT_RUN: dict[str, str] = {}
MEMBERS = 10  #: robots per learner (seeds 0..9)
#: the search learner's budget, robot-steps per robot (improve_robot_steps: its search)
SEARCH_STEPS = improve_robot_steps(registry.SEARCH, registry.ROLLOUT[0], registry.RESERVE[0],
                                   registry.RESERVE[1], registry.STROKES[0],
                                   registry.STROKES[1])  # fmt: skip
PPO_PER_GROUND = 4  #: PPO's environments per training ground (7 grounds: 28 robots)
PPO_SEED = 0
#: PPO's budget: at least 10 times the search learner's per robot, in whole updates
PPO_ROBOT_STEPS = 10 * SEARCH_STEPS
PPO_FORMAT = "gaitsynth-benchmark-ppo/1"
SESSION_STEPS = 2000  #: steps of each online training session
#: the online learners' sessions: flat ground, then rough training courses of these
#: seeds (medium density), lowered posture
TRAIN_COURSES = (0, 1, 2)


def check(names: list[str]) -> list[str]:
    """The controllers named, or ConfigError naming the unknown or not yet run ones."""
    known = (*FIXED, *SYNTHS, *AGENTS)
    for n in names:
        if n in NOT_RUN:
            raise ConfigError(f"controller {n!r} is not in {suite.SUITE} yet: {NOT_RUN[n]}")
        if n not in known:
            raise ConfigError(f"unknown controller {n!r} (expected {', '.join(known)})")
    for n in names:
        if n in AGENTS:
            registry.require(n)  # ConfigError naming the extra to install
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
    return SimulatorConfig(posture=suite.POSTURE)  # the fixed gaits, cma and ppo


def cma_config() -> SynthesizerConfig:
    """The cma members' synthesizer settings: the library's, the cma learner's lift."""
    return SynthesizerConfig(lift=registry.LEARNERS["cma"].lift)


def ppo_updates(robot_steps: int | None = None) -> int:
    """The PPO updates whose robot-steps first reach ``robot_steps`` (default
    PPO_ROBOT_STEPS; each update: the rollouts of every environment, PPO_PER_GROUND x
    training grounds x n_steps)."""
    robot_steps = PPO_ROBOT_STEPS if robot_steps is None else robot_steps
    unit = PPO_PER_GROUND * len(suite.training_grounds()) * registry.PPO["n_steps"]
    return -(-robot_steps // unit)


@dataclass(frozen=True)
class Trained:
    """A learner's checkpoint and what its training cost."""

    name: str
    checkpoint: Path
    budget: str  #: in words, for the report
    robot_steps: int  #: per member (ppo: its one policy's)


@functools.cache
def _own_digest() -> str:
    return source_digest(Path(__file__).resolve().parents[1])  # the gaitsynth folder


def source_digest(root: Path | None = None) -> str:
    """The first 16 hex digits of the SHA-256 of the package's Python sources (``root``:
    a package folder; default gaitsynth's own), file by file in path order. A saved model
    keeps it: one trained by other code walked and learnt on that code, so it is not
    reused."""
    if root is None:
        return _own_digest()
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def _search_meta(name: str) -> dict[str, Any]:
    """What a saved physics-trained checkpoint was trained with (reused only while the
    same)."""
    from gaitsynth.physics.config import PhysicsConfig

    return {"format": SEARCH_FORMAT, "suite": suite.SUITE, "controller": name,
            "engine": "mujoco", "members": MEMBERS, "preset": SYNTHS[name],
            "scale": registry.MUJOCO_SCALE.model_dump(), "posture": suite.POSTURE,
            "physics": PhysicsConfig().model_dump(mode="json"),
            "grounds": len(suite.training_grounds()), "code": source_digest()}  # fmt: skip


def train_on_physics(name: str, folder: Path, progress: bool = False,
                     threads: int = 1) -> Trained:  # fmt: skip
    """The search learner (``MEMBERS`` robots) searched on MuJoCo on the suite's training
    grounds, lowered (``experiments.learning.search``, ``learners.MUJOCO_SCALE``,
    rollouts on ``threads`` threads: the same bits for any number); saved as
    ``folder/NAME.npz`` with what it was trained with in ``NAME.json``, both reused,
    untrained again, while that is the same."""
    from gaitsynth.experiments.learning import search

    meta = _search_meta(name)
    scale = registry.MUJOCO_SCALE
    path, info = folder / f"{name}.npz", folder / f"{name}.json"

    def words(tally: dict[str, int]) -> str:
        return (
            f"the search learner's search on MuJoCo, {MEMBERS} robots, on the suite's "
            f"{meta['grounds']} training grounds (lowered, rollouts on them in turn, each a "
            f"physics walk scored by the body's measured speed, a fall or an instability a "
            f"failure): {scale.search.generations} generations of {scale.search.pairs} "
            f"antithetic pairs, rollouts of {scale.rollout_steps} steps, {scale.stroke_starts} "
            f"starts a stroke and a reserve: at most {scale.robot_steps():,} robot-steps per "
            f"robot ({tally['walks']:,} walks, {tally['walked_steps']:,} control steps walked, "
            f"{tally['falls']} falls, {tally['unstable']} unstable)"
        )

    if path.exists() and info.exists():
        try:
            saved = json.loads(info.read_text())
        except ValueError:
            saved = None
        if isinstance(saved, dict) and saved.get("meta") == meta:
            return Trained(name, path, words(saved["tally"]) + " (saved checkpoint reused)",
                           scale.robot_steps())  # fmt: skip
    preset = SYNTHS[name]
    synth = learners.synthesizers(preset, MEMBERS, learners.Setting())
    tally = search(synth, progress, engine="mujoco", scale=scale, threads=threads,
                   grounds=suite.training_grounds(synth.robot),
                   sim_config=learners.sim_config(preset, posture=suite.POSTURE))  # fmt: skip
    assert tally is not None
    synth.learn, synth.explore = False, False
    folder.mkdir(parents=True, exist_ok=True)
    save_checkpoint(synth, path)
    atomic_write_text(info, json.dumps({"meta": meta, "tally": tally}, indent=2) + "\n")
    return Trained(name, path, words(tally), scale.robot_steps())


def train_learner(name: str, folder: Path, progress: bool = False, threads: int = 1) -> Trained:
    """Train learner ``name`` (a key of ``SYNTHS``) for the suite and save its checkpoint
    in ``folder``. The search learner: its search on the suite's training grounds (on
    MuJoCo for ``ON_PHYSICS``, ``threads`` walks at a time). The online presets: GARIC
    learning through one session on flat ground and one on each of ``TRAIN_COURSES``
    (medium density), lowered posture."""
    if name in ON_PHYSICS:
        return train_on_physics(name, folder, progress, threads)
    if name == "cma":
        return train_cma(folder, progress=progress)
    if name == "ppo":
        return train_ppo(folder, progress=progress)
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


def train_cma(folder: Path, budget: int | None = None, progress: bool = False) -> Trained:
    """CMA-ES (``agents.cma.learn_on_grounds``) for ``MEMBERS`` robots on the suite's
    training grounds, lowered, within ``budget`` robot-steps per robot (default
    SEARCH_STEPS, the search learner's); its synthesizers saved as ``folder/cma.npz``."""
    from gaitsynth.agents import cma

    budget = SEARCH_STEPS if budget is None else budget
    grounds = suite.training_grounds()
    synth, steps, _ = cma.learn_on_grounds(grounds, budget, MEMBERS, sim_config("cma"),
                                           cma_config(), steps=registry.ROLLOUT[0],
                                           warmup=registry.ROLLOUT[1],
                                           progress=progress)  # fmt: skip
    folder.mkdir(parents=True, exist_ok=True)
    path = save_checkpoint(synth, folder / "cma.npz")
    c = registry.CMA
    budget_text = (
        f"CMA-ES over the nine shared consequent labels, {MEMBERS} robots (one CMA-ES each), "
        f"on the suite's {len(grounds)} training grounds in turn, lowered: "
        f"{steps // (c['popsize'] * c['robots'] * registry.ROLLOUT[0])} generations of "
        f"{c['popsize']} candidates x {c['robots']} rollouts of {registry.ROLLOUT[0]} steps, "
        f"{steps:,} robot-steps per robot (the search learner's budget: {budget:,})"
    )
    return Trained("cma", path, budget_text, steps)


def _ppo_meta(updates: int) -> dict[str, Any]:
    """What a saved PPO model was trained with (reused only while it is the same)."""
    from gaitsynth.agents import ppo

    grounds = suite.training_grounds()
    unit = PPO_PER_GROUND * len(grounds) * registry.PPO["n_steps"]
    settings = {**ppo.SETTINGS, "policy": "MlpPolicy (64, 64)", "torch_threads": 1}
    return {"format": PPO_FORMAT, "suite": suite.SUITE, "settings": settings,
            "envs_per_ground": PPO_PER_GROUND, "grounds": len(grounds), "updates": updates,
            "robot_steps": updates * unit, "seed": PPO_SEED, "posture": suite.POSTURE,
            "reward": "speed", "max_steps": 1000, "code": source_digest()}  # fmt: skip


def _ppo_budget(meta: dict[str, Any]) -> str:
    return (
        f"SB3 PPO, one policy, on the suite's {meta['grounds']} training grounds (leg events "
        f"from each episode's start), {meta['envs_per_ground']} environments a ground, "
        f"lowered, episodes of {meta['max_steps']} steps: {meta['updates']} updates of "
        f"{meta['grounds'] * meta['envs_per_ground']} x {meta['settings']['n_steps']} steps, "
        f"{meta['robot_steps']:,} robot-steps ({meta['robot_steps'] / SEARCH_STEPS:.2f} "
        f"times the search learner's {SEARCH_STEPS:,} per robot)"
    )


def train_ppo(folder: Path, updates: int | None = None, progress: bool = False) -> Trained:
    """SB3 PPO (``agents.ppo.learn_on_grounds``) on the suite's training grounds for
    ``updates`` updates (default: ``ppo_updates()``, at least PPO_ROBOT_STEPS); the
    model saved as ``folder/ppo.zip`` with what it was trained with in ``ppo.json``,
    both reused, untrained again, while that is the same."""
    updates = ppo_updates() if updates is None else updates
    meta = _ppo_meta(updates)
    path, info = folder / "ppo.zip", folder / "ppo.json"
    if path.exists() and info.exists():
        try:
            saved = json.loads(info.read_text())
        except ValueError:
            saved = None
        if saved == meta:
            return Trained("ppo", path, _ppo_budget(meta) + " (saved model reused)",
                           meta["robot_steps"])  # fmt: skip
    from gaitsynth.agents import ppo

    callback = _PpoNotes(meta["robot_steps"]) if progress else None
    model, steps = ppo.learn_on_grounds(suite.training_grounds(), updates, PPO_SEED,
                                        PPO_PER_GROUND, posture=suite.POSTURE,
                                        callback=callback)  # fmt: skip
    if steps != meta["robot_steps"]:
        raise RuntimeError(f"PPO trained {steps} robot-steps, not {meta['robot_steps']}")
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / "ppo.partial.zip"
    model.save(tmp)
    os.replace(tmp, path)
    atomic_write_text(info, json.dumps(meta, indent=2) + "\n")
    return Trained("ppo", path, _ppo_budget(meta), steps)


def _PpoNotes(total: int) -> Any:
    """An SB3 callback that shows PPO's robot-steps so far (tqdm)."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    class Notes(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = tqdm(total=total, desc="ppo", unit="robot-step", unit_scale=True)

        def _on_rollout_end(self) -> None:
            self.bar.n = int(self.num_timesteps)
            self.bar.refresh()

        def _on_step(self) -> bool:
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Notes()


def ppo_controller(checkpoint: Path, k: int) -> Controller:
    """The saved PPO policy (the Gaussian's mean) for evaluation course k, from member
    k mod MEMBERS's start (``PolicyController``), torch on one thread."""
    import torch
    from stable_baselines3 import PPO

    from gaitsynth.agents.common import PolicyController

    torch.set_num_threads(1)
    model = PPO.load(checkpoint, device="cpu")
    policy = lambda obs: model.predict(obs, deterministic=True)[0]  # noqa: E731
    ctrl = PolicyController(policy, "speed", [k % MEMBERS])
    ctrl.name = "ppo"
    return ctrl


class NoisyContacts:
    """A controller that reads foot contacts with a share ``error`` of the readings
    (leg by leg, step by step) flipped, from its own seeded stream, passed through the
    robot's ``debounce`` (``physics.sensing.debounced``): the kinematic engine's sensor
    noise. There the simulator's contact is the world itself (a stance foot bears
    because the model says it touches), so only the controller's reading can be wrong;
    on MuJoCo the walk's own ``ContactNoise`` fools the plan and the controller alike,
    through the same debounce, the physics staying true."""

    def __init__(self, inner: Controller, error: float, seed: list[int],
                 debounce: int = DEBOUNCE_STEPS) -> None:  # fmt: skip
        if not 0.0 <= error <= 1.0:
            raise ValueError(f"error must be in [0, 1], got {error}")
        if debounce < 1:
            raise ValueError(f"debounce must be >= 1 step, got {debounce}")
        self.inner, self.error, self.seed, self.debounce = inner, error, seed, debounce
        self.name = inner.name
        self._rng = np.random.default_rng(seed)
        self._bounce: Debounce | None = None
        self.flipped = 0  #: readings flipped so far

    def initial_tip_x(self, sim: Simulator, batch: int, rng: np.random.Generator) -> np.ndarray:
        return self.inner.initial_tip_x(sim, batch, rng)

    def reset(self, sim: Simulator, state: HexapodState) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._bounce = None
        self.flipped = 0
        self.inner.reset(sim, state)

    def act(self, state: HexapodState) -> Action:
        flip = (self._rng.random(state.contact.shape) < self.error) & ~state.disabled
        self.flipped += int(flip.sum())
        if self.error == 0.0:  # a clean switch: read as it is, no debounce
            return self.inner.act(state)
        read, self._bounce = debounced(state.contact ^ flip, self._bounce, self.debounce)
        return self.inner.act(replace(state, contact=read))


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
    elif checkpoint is None:
        raise ValueError(f"{name} needs its checkpoint")
    elif name == "ppo":
        ctrl = ppo_controller(checkpoint, k)
    else:
        explore = name in SYNTHS and learners.online(SYNTHS[name])
        ctrl = load_checkpoint(checkpoint, learn=False, explore=explore, member=k % MEMBERS)
        assert isinstance(ctrl, GaitSynthesizer)
    if scenario.contact_error > 0 and engine == "kinematic":
        ctrl = NoisyContacts(ctrl, scenario.contact_error, [suite.eval_seed(k), 2])
    return ctrl
