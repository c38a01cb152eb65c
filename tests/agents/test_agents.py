"""The learners behind one interface at tiny budgets, and `gaitsynth compare`: results,
report, curves, and a rerun that resumes instead of training again."""

import json

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from gaitsynth.agents import LEARNERS, common, learn  # noqa: E402
from gaitsynth.cli import main  # noqa: E402


@pytest.fixture
def small(monkeypatch):
    """Held-out evaluation on 3 robots x 300 steps, 2 curve points."""
    from gaitsynth.experiments import learning

    monkeypatch.setattr(common, "EVAL_ROBOTS", 3)
    monkeypatch.setattr(common, "CURVE_POINTS", 2)
    monkeypatch.setattr(common, "STEPS", 300)
    monkeypatch.setattr(common, "WARMUP", 100)
    monkeypatch.setattr(learning, "WARMUP", 100)


@pytest.mark.parametrize(
    "name", [pytest.param("garic-thesis", marks=pytest.mark.slow), "garic", "cma"]
)
def test_rule_base_learners_give_a_curve_and_held_out_scores(small, name):
    if name == "cma":
        pytest.importorskip("cma")
    r = learn(name, "speed", 40_000, seed=0)
    assert r.learner == name and len(r.final) == 3 and r.curve
    assert all(n > 0 for n, _ in r.curve) and r.curve[-1][1] == pytest.approx(r.final_reward)
    assert np.all((np.array(r.final) >= -1) & (np.array(r.final) <= 1))
    assert sum(r.gaits.values()) == 3 and r.wall_s > 0


@pytest.mark.slow
def test_ppo_learns_at_a_tiny_budget(small):
    pytest.importorskip("stable_baselines3")
    r = learn("ppo", "speed", 8192, seed=0)
    assert r.learner == "ppo" and r.curve[-1][0] >= 8192 and len(r.final) == 3
    again = learn("ppo", "speed", 8192, seed=0)
    assert again.final == r.final  # same seed, same policy, same scores


def test_held_out_starts_are_the_same_for_every_learner(small):
    from gaitsynth.robot.config import RobotConfig
    from gaitsynth.robot.simulator import Simulator
    from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig

    seeds = [common.EVAL_SEED + b for b in range(3)]
    pc = common.PolicyController(lambda o: np.zeros((3, 6)), "speed", seeds)
    synth = GaitSynthesizer(RobotConfig(), SynthesizerConfig(), seeds)
    rng = np.random.default_rng(0)
    assert np.array_equal(
        pc.initial_tip_x(Simulator(), 3, rng), synth.initial_tip_x(Simulator(), 3, rng)
    )


def test_compare_writes_results_and_resumes(small, tmp_path, capsys, monkeypatch):
    out = tmp_path / "cmp"
    args = ["compare", "--learners", "garic-thesis,cma", "--budget", "16000", "--seeds", "2",
            "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    res = json.loads((out / "results.json").read_text())
    assert set(res["learners"]) == {"garic-thesis", "cma"}
    for x in res["learners"].values():
        assert len(x["final_per_seed"]) == 2 and x["curve"][0]["q1"] <= x["curve"][0]["q3"]
    assert (out / "curves.png").stat().st_size > 0
    report = (out / "report.md").read_text()
    assert "| garic-thesis |" in report and "| untrained rule base" in report
    assert -1 <= res["untrained"]["final_reward"] <= 1
    import gaitsynth.agents.compare as cmp

    monkeypatch.setattr(cmp, "learn", lambda *a, **k: pytest.fail("a finished run reran"))
    assert main(args) == 0


def test_compare_refuses_unknown_learners(capsys):
    assert main(["compare", "--learners", "garic,sac"]) == 2
    assert "sac" in capsys.readouterr().err
    assert set(LEARNERS) == {"garic-thesis", "garic", "cma", "ppo"}


@pytest.mark.slow
def test_compare_on_two_processes_gives_the_serial_results(small, tmp_path):
    from gaitsynth.agents.compare import compare

    a = compare(["garic-thesis", "cma"], "speed", 16000, 2, tmp_path / "a")
    b = compare(["garic-thesis", "cma"], "speed", 16000, 2, tmp_path / "b", executor="processes",
                workers=2)  # fmt: skip
    for name in ("garic-thesis", "cma"):
        assert a["learners"][name]["curve"] == b["learners"][name]["curve"]
        assert a["learners"][name]["final_per_seed"] == b["learners"][name]["final_per_seed"]


def test_compare_refuses_a_scheduler_with_a_local_cluster(capsys):
    assert main(["compare", "--scheduler", "tcp://x:1", "--local-cluster", "2"]) == 2
    assert "not both" in capsys.readouterr().err


@pytest.mark.slow
def test_ppo_tuning_pass_writes_its_table_and_resumes(small, tmp_path, monkeypatch):
    pytest.importorskip("stable_baselines3")
    from gaitsynth.agents import ppo_tuning

    monkeypatch.setattr(ppo_tuning, "CANDIDATES", {
        "sb3-defaults": {}, "rollout-256": {"n_steps": 256, "batch_size": 256}})  # fmt: skip
    res = ppo_tuning.tune(4096, 1, tmp_path)
    assert set(res["candidates"]) == {"sb3-defaults", "rollout-256"}
    assert res["chosen"] in res["candidates"]
    best = max(res["candidates"].values(), key=lambda x: x["mean"])
    assert res["candidates"][res["chosen"]]["mean"] == best["mean"]
    assert "| rollout-256" in (tmp_path / "report.md").read_text()
    monkeypatch.setattr(ppo_tuning, "run_one", lambda *a: pytest.fail("a finished run reran"))
    assert ppo_tuning.tune(4096, 1, tmp_path)["chosen"] == res["chosen"]


@pytest.mark.parametrize("name", ["garic-thesis", "garic", "cma", "ppo"])
def test_compare_rereads_a_run_only_with_todays_settings(tmp_path, name):
    import gaitsynth.agents.compare as cmp
    from gaitsynth.agents import run_settings

    stale = {"budget": 100, "reward": "speed", "settings": {"n_steps": 2048}}
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / f"{name}-seed0.json").write_text(json.dumps(stale))
    assert cmp._done(tmp_path, name, "speed", 100, 0) is None
    fresh = {**stale, "settings": run_settings(name)}
    (tmp_path / "runs" / f"{name}-seed0.json").write_text(json.dumps(fresh))
    assert cmp._done(tmp_path, name, "speed", 100, 0) == fresh
    assert cmp._done(tmp_path, name, "speed", 200, 0) is None  # another budget


@pytest.mark.parametrize("name", ["garic-thesis", "cma"])
def test_the_settings_a_run_records_are_those_compare_expects(small, name):
    from gaitsynth.agents import run_settings

    if name == "cma":
        pytest.importorskip("cma")
    r = learn(name, "speed", 16_000 if name != "cma" else 32_000, seed=0)
    assert json.loads(json.dumps(r.settings, default=float)) == run_settings(name)
