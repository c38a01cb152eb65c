"""The search learner on MuJoCo: a rollout's score read from the measured body, falls
and instabilities as failures, walks on threads with the same bits, and
``gaitsynth train --engine mujoco`` end to end."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import pytest

pytest.importorskip("mujoco")

from gaitsynth import learners as registry  # noqa: E402
from gaitsynth.cli import main  # noqa: E402
from gaitsynth.errors import ConfigError  # noqa: E402
from gaitsynth.experiments import physics_search  # noqa: E402
from gaitsynth.experiments.physics_search import PhysicsRollouts, physics_score  # noqa: E402
from gaitsynth.learners import synthesizer  # noqa: E402
from gaitsynth.physics.config import PhysicsConfig  # noqa: E402
from gaitsynth.robot.config import SimulatorConfig  # noqa: E402
from gaitsynth.robot.simulator import Simulator  # noqa: E402
from gaitsynth.robot.terrain import generate_rough_terrain  # noqa: E402
from gaitsynth.synth.search_training import Ground, search_train  # noqa: E402


def _robots(n: int, first_seed: int = 0):
    s = synthesizer(n, lift="priority", first_seed=first_seed)
    s.learn, s.explore = False, False
    return s


# ----- the score, against a stand-in walk ------------------------------------------------
@dataclass
class _Run:  # the PhysicsRun figures physics_score reads
    steps: int
    physics_distance: float
    unstable: bool = False
    fell: bool = False
    first_fall_step: int | None = None


class _World:  # what the observer reads: the torso's x
    torso = 0

    def __init__(self) -> None:
        self.data = type("D", (), {"xpos": np.zeros((1, 3))})()


def _fake_walk(advances, failures, run_kw):
    """A walk whose body advances ``advances`` (m) a step, the plan failing where
    ``failures`` says; the run's other figures from ``run_kw``."""

    def walk(sim, synth, steps, physics, *, record, observe):
        world, x0 = _World(), 0.5
        world.data.xpos[0, 0] = x0
        synth.rewards = lambda plan: (np.zeros(1), np.array([plan]))  # plan = its failure
        n = run_kw.get("steps", len(advances))
        for k in range(n):
            world.data.xpos[0, 0] += advances[k]
            observe(world, failures[k])
        return _Run(steps=n, physics_distance=world.data.xpos[0, 0] - x0,
                    **{k: v for k, v in run_kw.items() if k != "steps"})  # fmt: skip

    return walk


def test_the_score_is_the_measured_speed_reward_with_falls_and_blowups_failures(monkeypatch):
    synth = _robots(1)
    sim = Simulator()
    unit = sim.config.dt * synth.robot.swing_speed  # an advance that earns 1
    adv = np.array([unit, unit, 0.5 * unit, -0.25 * unit, unit, unit])
    fail = np.array([False, False, False, False, True, False])
    monkeypatch.setattr(physics_search, "walk", _fake_walk(adv, fail, {}))
    got = physics_score(synth, sim, 6, 2, PhysicsConfig())
    # steps 2..5: half a unit, a quarter back, the plan's failure, one unit
    assert got.score == pytest.approx((0.5 - 0.25 - 1.0 + 1.0) / 4)
    assert not got.fell and not got.unstable and got.steps == 6
    # a fall at step 3 ends the walk there: steps 3.. are failures
    monkeypatch.setattr(physics_search, "walk", _fake_walk(
        adv, np.zeros(6, bool), {"steps": 4, "fell": True, "first_fall_step": 3}))  # fmt: skip
    got = physics_score(synth, sim, 6, 2, PhysicsConfig())
    assert got.score == pytest.approx((0.5 - 1 - 1 - 1) / 4) and got.fell and got.steps == 4
    # MuJoCo reported an instability: no walk, a failure throughout
    monkeypatch.setattr(physics_search, "walk", _fake_walk(
        adv, np.zeros(6, bool), {"steps": 2, "unstable": True}))  # fmt: skip
    got = physics_score(synth, sim, 6, 2, PhysicsConfig())
    assert got.score == -1.0 and got.unstable


def test_only_the_speed_rewards_train_on_physics():
    synth = synthesizer(1, reward="margin", lift="priority")
    synth.learn, synth.explore = False, False
    with pytest.raises(ConfigError, match="margin"):
        physics_score(synth, Simulator(), 20, 5, PhysicsConfig())
    with pytest.raises(ConfigError, match="threads"):
        PhysicsRollouts(threads=0)


# ----- real physics walks -----------------------------------------------------------------
def test_a_stepping_gait_outscores_one_that_stands_on_physics():
    # the search's signal on MuJoCo: the thesis's labels walk; labels that hold every
    # leg in stance (every centre far below the swing threshold) stand once the legs
    # reach their PEPs, the plan failing
    sim = Simulator(config=SimulatorConfig(posture="lowered"))
    walking, standing = _robots(1), _robots(1)
    standing.garic.asn.params[..., 0] = -5.0
    go = physics_score(walking, sim, 200, 100, PhysicsConfig())
    stand = physics_score(standing, sim, 200, 100, PhysicsConfig())
    assert go.score > 0.3 and stand.score < 0


def test_rollouts_on_threads_are_the_rollouts_one_at_a_time():
    rough = Simulator(config=SimulatorConfig(posture="lowered"),
                      terrain=generate_rough_terrain(3))  # fmt: skip

    def jobs():
        a, b = _robots(2, 5), _robots(1, 9)
        a.garic.asn.params[1] += 0.3  # robots of one job differ
        return [(a, rough), (b, Simulator())]

    one = PhysicsRollouts(threads=1)
    alone = one(jobs(), 40, 10)
    threaded = PhysicsRollouts(threads=3)(jobs(), 40, 10)
    assert [f.shape for f in alone] == [(2,), (1,)]
    for a, b in zip(alone, threaded, strict=True):
        assert np.array_equal(a, b)
    # each robot's score its own: robot 0 of the first job alone scores the same
    solo = PhysicsRollouts()([(_robots(1, 5), rough)], 40, 10)
    assert solo[0][0] == alone[0][0]
    assert one.tally() == {"walks": 3, "robot_steps": 120, "walked_steps": 120, "falls": 0,
                           "unstable": 0}  # fmt: skip


def test_search_train_on_physics_keeps_its_bits_on_any_thread_count():
    grounds = [Ground(generate_rough_terrain(1)), Ground(generate_rough_terrain(2))]
    cfg = registry.SearchConfig(generations=1, pairs=1, validation=1)
    out = []
    for threads in (1, 2):
        synth = _robots(1)
        hist = search_train(synth, cfg, steps=30, warmup=10, grounds=grounds,
                            sim_config=SimulatorConfig(posture="lowered"),
                            rollouts=PhysicsRollouts(threads=threads))  # fmt: skip
        out.append((hist, synth.garic.asn.params.copy()))
    assert out[0][0] == out[1][0] and np.array_equal(out[0][1], out[1][1])


def test_walks_on_threads_keep_each_its_own_warnings():
    import mujoco

    from gaitsynth.gaits import FixedGaitController
    from gaitsynth.physics.walk import walk

    before = mujoco.get_mju_user_warning()
    blows_up = PhysicsConfig(timestep=0.05, kp=1e6, kv=0.0, joint_damping=0.0)

    def one(k: int):
        p = blows_up if k % 2 else PhysicsConfig()
        return walk(Simulator(), FixedGaitController("tripod"), 30, p, record=False)

    with ThreadPoolExecutor(4) as pool:
        runs = list(pool.map(one, range(8)))
    for k, r in enumerate(runs):
        assert r.unstable == bool(k % 2)
        assert bool(r.warning_messages) == bool(k % 2)  # nobody else's text
    assert mujoco.get_mju_user_warning() is before


# ----- the command --------------------------------------------------------------------------
TINY = ["--generations", "1", "--pairs", "1", "--rollout-steps", "30", "--grid-starts", "1",
        "--sessions", "1", "--steps", "40", "--no-traces", "--seeds", "2"]  # fmt: skip


@pytest.mark.slow
def test_train_on_mujoco_runs_states_its_budget_and_keeps_its_bits(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    models = {}
    for name, threads in (("a", 1), ("b", 1), ("c", 2)):
        args = ["train", "--engine", "mujoco", *TINY, "--threads", str(threads), "--out", name]
        assert main(args) == 0
        models[name] = dict(np.load(tmp_path / name / "model.npz"))
    res = json.loads((tmp_path / "a" / "results.json").read_text())
    assert res["engine"] == "mujoco"
    search = res["search"]
    # per robot: 3 generations' pair (2 rollouts), the grids 6 + 10 starts, 30 steps each
    assert search["robot_steps_per_robot"] == (3 * 2 + 6 + 10) * 30
    walks = search["physics_rollouts"]
    assert 2 * (3 * 2 + 4 + 8) <= walks["walks"] <= 2 * (3 * 2 + 6 + 10)
    assert walks["robot_steps"] == 30 * walks["walks"] and walks["unstable"] == 0
    first = res["seeds"][0]["sessions"][0]
    assert np.isfinite(first["physics_distance"]) and first["physics_distance"] > 0
    for other in ("b", "c"):  # same seed, same bits; the thread count changes none
        assert models[other].keys() == models["a"].keys()
        for k in models["a"]:
            assert np.array_equal(models[other][k], models["a"][k]), k
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "c"]  # no MUJOCO_LOG.TXT


def test_train_on_mujoco_refuses_what_it_cannot_train(tmp_path):
    base = ["train", "--engine", "mujoco", "--out", str(tmp_path / "x")]
    assert main([*base, "--learner", "thesis"]) == 2
    assert main([*base, "--reward", "margin"]) == 2
    assert main(["train", "--engine", "bullet", "--out", str(tmp_path / "y")]) == 2
    assert main(["train", "--learner", "thesis", "--pairs", "2", "--out", str(tmp_path / "y")]) == 2
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
