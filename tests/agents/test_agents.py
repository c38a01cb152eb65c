"""The learners behind one interface at tiny budgets, and `gaitsynth compare`: results,
report, curves, and a rerun that resumes instead of training again; the search learner
(the default) under a robot-step budget."""

import json

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from gaitsynth.agents import LEARNERS, common, learn  # noqa: E402
from gaitsynth.cli import main  # noqa: E402


@pytest.fixture
def small(monkeypatch):
    """Held-out evaluation on 3 robots x 300 steps, 2 curve points."""
    from gaitsynth import scoring

    monkeypatch.setattr(common, "EVAL_ROBOTS", 3)
    monkeypatch.setattr(common, "CURVE_POINTS", 2)
    monkeypatch.setattr(common, "STEPS", 300)
    monkeypatch.setattr(common, "WARMUP", 100)
    monkeypatch.setattr(scoring, "WARMUP", 100)


@pytest.mark.parametrize(
    "name", [pytest.param("thesis", marks=pytest.mark.slow), "traces", "cma"]
)
def test_rule_base_learners_give_a_curve_and_held_out_scores(small, name):
    if name == "cma":
        pytest.importorskip("cma")
    r = learn(name, "speed", 40_000, seed=0)
    assert r.learner == name and len(r.final) == 3 and r.curve
    assert all(n > 0 for n, _ in r.curve) and r.curve[-1][1] == pytest.approx(r.final_reward)
    assert np.all((np.array(r.final) >= -1) & (np.array(r.final) <= 1))
    assert sum(r.gaits.values()) == 3 and r.wall_s > 0
    assert r.robot_steps == r.curve[-1][0] > 0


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
    args = ["compare", "--learners", "thesis,cma", "--budget", "16000", "--seeds", "2",
            "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    res = json.loads((out / "results.json").read_text())
    assert set(res["learners"]) == {"thesis", "cma"}
    for x in res["learners"].values():
        assert len(x["final_per_seed"]) == 2 and x["curve"][0]["q1"] <= x["curve"][0]["q3"]
    assert (out / "curves.png").stat().st_size > 0
    report = (out / "report.md").read_text()
    assert "| thesis | online, joint lift |" in report and "| untrained rule base" in report
    assert -1 <= res["untrained"]["final_reward"] <= 1
    import gaitsynth.agents.compare as cmp

    monkeypatch.setattr(cmp, "learn", lambda *a, **k: pytest.fail("a finished run reran"))
    assert main(args) == 0


def test_compare_refuses_unknown_learners(capsys):
    assert main(["compare", "--learners", "traces,sac"]) == 2
    assert "sac" in capsys.readouterr().err
    assert LEARNERS == ("search", "thesis", "traces", "cma", "ppo")


@pytest.mark.slow
def test_compare_on_two_processes_gives_the_serial_results(small, tmp_path):
    from gaitsynth.agents.compare import compare

    a = compare(["thesis", "cma"], "speed", 16000, 2, tmp_path / "a")
    b = compare(["thesis", "cma"], "speed", 16000, 2, tmp_path / "b", executor="processes",
                workers=2)  # fmt: skip
    for name in ("thesis", "cma"):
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


@pytest.mark.parametrize("name", ["search", "thesis", "traces", "cma", "ppo"])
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


@pytest.mark.parametrize("name", ["search", "thesis", "cma"])
def test_the_settings_a_run_records_are_those_compare_expects(small, name):
    from gaitsynth.agents import run_settings

    if name == "cma":
        pytest.importorskip("cma")
    r = learn(name, "speed", 16_000 if name != "cma" else 32_000, seed=0)
    assert json.loads(json.dumps(r.settings, default=float)) == run_settings(name)


@pytest.fixture
def tiny(monkeypatch):
    """The search learner's settings (the registry's) at a tiny scale: rollouts of 60
    steps, strokes 1 and 0.5 Sd, reserves 0 and 0.1 m, one start each, a search of two
    generations of one pair and a final check of one (4 x 60 + 3 x 120 + 4 x 60 = 840
    robot-steps at most)."""
    from gaitsynth import learners as registry
    from gaitsynth.garic.search import SearchConfig

    monkeypatch.setattr(registry, "SEARCH", SearchConfig(generations=2, pairs=1, validation=1))
    monkeypatch.setattr(registry, "ROLLOUT", (60, 20))
    monkeypatch.setattr(registry, "RESERVE", ((0.0, 0.1), 1))
    monkeypatch.setattr(registry, "STROKES", ((1.0, 0.5), 1))


def _counted(monkeypatch) -> list[int]:
    """Robot-steps of every rollout the searches run, one entry per call."""
    from gaitsynth.synth import search_training

    calls: list[int] = []
    real = search_training.rollout_reward

    def spy(synth, sim, steps, warmup):
        calls.append(len(synth.seeds) * steps)
        return real(synth, sim, steps, warmup)

    monkeypatch.setattr(search_training, "rollout_reward", spy)
    return calls


def test_the_search_learner_spends_at_most_its_budget(tiny, monkeypatch):
    """Every rollout's robot-steps count, the grids' final checks included: a budget's
    run spends what its rollouts walked, never more than the budget; a phase whose most
    robot-steps do not fit is not started, the search's generations are cut to fit."""
    from gaitsynth import learners as registry
    from gaitsynth.agents.search import Search, phase_steps
    from gaitsynth.synth.search_training import improve_robot_steps

    assert phase_steps() == (240, 120, 240)
    full = improve_robot_steps(registry.SEARCH, 60, *registry.RESERVE, *registry.STROKES)
    assert sum(phase_steps()[::2]) + 3 * 120 == full == 840
    calls = _counted(monkeypatch)
    seen = set()
    for budget in (0, 200, 240, 400, 480, 600, 839, 840, 5000):
        calls.clear()
        plan, spent, wall = Search("speed", 3).within(budget)
        assert spent == sum(calls) <= budget, budget
        seen.add(plan)
        stroked, g, reserved = plan
        assert stroked == (budget >= 240) and g <= 2
        if budget >= full:
            assert plan == (True, 2, True)
    assert (False, 0, False) in seen and (True, 0, False) in seen and (True, 1, False) in seen


def test_the_search_learner_with_the_full_budget_is_the_default_learner(tiny):
    """With the full search's budget the learner is ``improve`` on its robot (the
    learning study's search of seed ``seed``), bit for bit; a shorter budget shares the
    phases it has in common (the stroke's grid search)."""
    from gaitsynth.agents.search import Search
    from gaitsynth.experiments import learning

    runs = Search("speed", 3)
    plan, _, _ = runs.within(10_000)
    mine = runs.learnt(plan)
    study = learning.trained("speed", 1, "search", first_seed=3)
    for a, b in ((mine.garic.asn.params, study.garic.asn.params), (mine.stroke, study.stroke),
                 (mine.travel_reserve, study.travel_reserve)):  # fmt: skip
        assert np.array_equal(a.view(np.int64), b.view(np.int64))
    assert mine.config == study.config and mine.config.lift == "priority"
    short, _, _ = runs.within(240)
    assert short == (True, 0, False)
    assert np.array_equal(runs.learnt(short).stroke, mine.stroke)


def test_the_search_learner_is_scored_as_the_others(small, tiny, monkeypatch):
    """A curve point per budget, each scored on the held-out robots under the priority
    lift on the learnt stroke and reserve; its robot-steps at most the budget."""
    from gaitsynth.agents import common

    scored = []
    real = common.evaluate_rule_base

    def spy(params, reward, **kw):
        scored.append(kw)
        return real(params, reward, **kw)

    monkeypatch.setattr("gaitsynth.agents.search.evaluate_rule_base", spy)
    r = learn("search", "speed", 900, seed=0)
    assert r.learner == "search" and len(r.final) == 3 and sum(r.gaits.values()) == 3
    assert [n for n, _ in r.curve] == common.checkpoints(900, 60) == [480, 900]
    assert r.robot_steps <= 900
    assert r.curve[-1][1] == pytest.approx(r.final_reward)
    assert all(kw["lift"] == "priority" for kw in scored) and len(scored) == 2


def test_compare_sets_the_default_learner_beside_the_others(small, tmp_path):
    """``compare --learners search,thesis`` at a tiny budget: the default learner's row
    with its robot-steps, beside the online GARIC's."""
    out = tmp_path / "cmp"
    args = ["compare", "--learners", "search,thesis", "--budget", "20000", "--seeds", "1",
            "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    res = json.loads((out / "results.json").read_text())
    assert list(res["learners"]) == ["search", "thesis"]
    x = res["learners"]["search"]
    assert x["robot_steps"] <= 20000 and len(x["final_per_seed"]) == 1
    report = (out / "report.md").read_text()
    assert "| search | search, priority lift |" in report


@pytest.mark.slow
def test_compare_runs_the_default_learner_beside_ppo(tmp_path):
    """The issue's command at a tiny budget, on the held-out protocol as it is: every
    learner's row, the search learner within its budget."""
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("cma")
    out = tmp_path / "cmp"
    args = ["compare", "--learners", "search,thesis,cma,ppo", "--reward", "speed", "--budget",
            "20000", "--seeds", "1", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    res = json.loads((out / "results.json").read_text())
    assert list(res["learners"]) == ["search", "thesis", "cma", "ppo"]
    assert res["learners"]["search"]["robot_steps"] <= 20000
    for x in res["learners"].values():
        assert len(x["final_per_seed"]) == 1 and -1 <= x["final_reward"] <= 1
    report = (out / "report.md").read_text()
    for name in ("search", "thesis", "cma", "ppo"):
        assert f"| {name} |" in report


def test_a_missing_extra_is_one_line_naming_it(tmp_path, capsys, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr("gaitsynth.learners.find_spec",
                        lambda m: None if m == "torch" else real(m))  # fmt: skip
    out = tmp_path / "o"
    assert main(["compare", "--learners", "search,ppo", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: learner ppo needs the rl extra: pip install 'gaitsynth[rl]'"]
    assert not out.exists()


def test_every_learner_says_how_it_trains_its_settings_and_its_score():
    """Each entry of the registry: how it trains, its default lift, its settings
    (JSON-ready, and those a compare run records), how it is scored, and the extra it
    needs; the extras' learners need theirs, the others none."""
    from gaitsynth import learners as registry
    from gaitsynth.agents import run_settings

    trains = {"search": "search", "thesis": "online", "traces": "online", "cma": "CMA-ES",
              "ppo": "PPO"}  # fmt: skip
    assert {n: x.trains for n, x in registry.LEARNERS.items()} == trains
    for name, x in registry.LEARNERS.items():
        s = json.loads(json.dumps(x.settings(), default=float))
        assert (s["trains"], s["lift"]) == (x.trains, x.lift) and x.lift in registry.LIFTS
        assert x.lift == ("priority" if name == "search" else "joint") and x.lift_why
        assert "held-out robots" in x.scored
        recorded = run_settings(name)
        own = {k: v for k, v in s.items() if k not in ("trains", "lift", "garic")}
        assert own.items() <= recorded.items(), name
        assert (x.extra is None) == (not x.needs) == x.synthesizer
    assert registry.LEARNERS["traces"].settings()["garic"]["actor_trace"] == 0.95
    assert registry.LEARNERS["thesis"].settings()["garic"] == {}


def _two_grounds():
    from gaitsynth.robot.events import LegEvent
    from gaitsynth.robot.terrain import flat_terrain, generate_rough_terrain
    from gaitsynth.synth.search_training import Ground

    return [Ground(flat_terrain(8.0)),
            Ground(generate_rough_terrain(3), (LegEvent(leg="R1", step=400),))]  # fmt: skip


def test_cma_on_grounds_learns_each_members_labels_in_its_budget():
    pytest.importorskip("cma")
    from gaitsynth.agents import cma
    from gaitsynth.robot.config import SimulatorConfig
    from gaitsynth.synth.rules import CONSEQUENT_INIT
    from gaitsynth.synth.synthesizer import SynthesizerConfig

    grounds, sim = _two_grounds(), SimulatorConfig(posture="lowered")
    per_gen = cma.POPSIZE * cma.ROBOTS * 200
    with pytest.raises(ValueError, match="under one generation"):
        cma.learn_on_grounds(grounds, per_gen - 1, 2, sim, SynthesizerConfig(), steps=200,
                             warmup=50)
    got = [cma.learn_on_grounds(grounds, 2 * per_gen + 1, 2, sim, SynthesizerConfig(),
                                steps=200, warmup=50) for _ in range(2)]  # fmt: skip
    synth, steps, history = got[0]
    assert steps == 2 * per_gen and len(history) == 2  # whole generations within the budget
    assert synth.seeds == [0, 1] and not synth.learn and not synth.explore
    p = synth.garic.asn.params
    assert np.array_equal(p, np.broadcast_to(p[:, :1], p.shape))  # shared by the legs
    assert not np.allclose(p[0, 0], CONSEQUENT_INIT) and not np.allclose(p[0], p[1])
    assert np.array_equal(p, got[1][0].garic.asn.params) and history == got[1][2]


def test_ppo_envs_split_over_the_grounds_legs_lost_from_the_start():
    pytest.importorskip("stable_baselines3")
    from gaitsynth.agents import ppo

    venvs = ppo.ground_envs(_two_grounds(), 3, posture="lowered")
    assert [v.num_envs for v in venvs] == [3, 3]
    assert [e.step for e in venvs[1].core.sim.events] == [0]
    env = ppo._vec_env("speed", 7, venvs=venvs)
    obs = env.reset()
    assert obs.shape == (6, 48) and env.num_envs == 6
    env.step_async(np.ones((6, 6), np.float32))
    obs, r, done, infos = env.step_wait()
    assert obs.shape == (6, 48) and r.shape == (6,) and len(infos) == 6
    # robots 3..5 walk the second ground, its R1 lost from the first step
    first = np.concatenate([venvs[0].reset(seed=7)[0], venvs[1].reset(seed=1007)[0]])
    assert np.array_equal(env.reset(), first)
    assert not venvs[0].core.sim.events and venvs[1].core.sim.events[0].leg == "R1"
