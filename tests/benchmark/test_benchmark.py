"""The rescue benchmark (gaitsynth.benchmark): metrics and score on made-up walks, the
suite's held-out courses, MuJoCo's instability flag; smoke runs of the CLI (slow)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gaitsynth.benchmark import controllers, runs, suite
from gaitsynth.benchmark.metrics import (
    WalkRecord,
    aggregate,
    cell,
    scenario_table,
    score_intervals,
    wilson,
)
from gaitsynth.cli import main
from gaitsynth.errors import ConfigError
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import flat_terrain
from gaitsynth.runner import run


def rec(scenario: str = "flat", controller: str = "a", **kw) -> WalkRecord:
    """A made-up walk: by default one that crossed in 50 s."""
    base = dict(scenario=scenario, controller=controller, course=0, seed=10_000,
                crossed=True, fell=False, stuck=False, flagged=False, steps=1000,
                time_to_cross_s=50.0, distance_m=8.0, stability_violations=0)  # fmt: skip
    base.update(kw)
    if not base["crossed"] and "time_to_cross_s" not in kw:
        base["time_to_cross_s"] = None
    return WalkRecord(**base)  # type: ignore[arg-type]


def test_a_fallen_run_is_not_crossed_and_a_flagged_run_is_no_walk():
    with pytest.raises(ValueError, match="crossed run"):
        rec(crossed=True, fell=True)
    with pytest.raises(ValueError, match="flagged"):
        rec(crossed=False, flagged=True, fell=True, distance_m=None)
    with pytest.raises(ValueError, match="no distance"):
        rec(crossed=False, flagged=True, distance_m=3.0)
    fell = rec(crossed=False, fell=True, distance_m=2.0)
    flagged = rec(crossed=False, flagged=True, distance_m=None)
    c = cell([rec(), fell, flagged, rec(time_to_cross_s=70.0)])
    assert (c["runs"], c["crossed"], c["fell"], c["stuck"], c["flagged"]) == (4, 2, 1, 0, 1)
    assert c["crossed_share"] == 0.5 and c["fell_share"] == 0.25  # over all runs
    assert c["score"] == 0.25  # crossed share minus fell share
    assert c["time_to_cross_s"] == 60.0  # crossed runs only
    assert c["distance_m"] == pytest.approx((8 + 2 + 8) / 3)  # the flagged run has none


def test_the_aggregate_is_the_mean_of_the_scenarios_scores_ties_to_the_faster():
    walks = [
        rec("flat", "a"), rec("flat", "a"),
        rec("rough", "a", crossed=False, fell=True), rec("rough", "a", crossed=False, stuck=True),
        rec("flat", "b", time_to_cross_s=40.0), rec("flat", "b", crossed=False, stuck=True),
        rec("rough", "b", time_to_cross_s=40.0), rec("rough", "b", crossed=False, stuck=True),
        rec("flat", "c", time_to_cross_s=90.0), rec("flat", "c", crossed=False, stuck=True),
        rec("rough", "c", time_to_cross_s=90.0), rec("rough", "c", crossed=False, stuck=True),
    ]  # fmt: skip
    table = scenario_table(walks)
    assert list(table) == ["flat", "rough"] and list(table["flat"]) == ["a", "b", "c"]
    agg = aggregate(table)
    assert agg["a"]["score"] == pytest.approx((1.0 + (0 - 0.5)) / 2)
    assert agg["b"]["score"] == agg["c"]["score"] == 0.5
    assert agg["a"]["crossed_share"] == 0.5 and agg["a"]["fell_share"] == 0.25
    # b and c tie on the score; b crosses faster
    assert [agg[c]["rank"] for c in "abc"] == [3, 1, 2]


def test_a_shares_wilson_interval_stays_in_zero_to_one_and_holds_the_share():
    assert wilson(0, 10) == (0.0, pytest.approx(0.2775, abs=1e-4))
    lo, hi = wilson(10, 10)
    assert lo == pytest.approx(0.7225, abs=1e-4) and hi == pytest.approx(1.0)
    lo, hi = wilson(20, 70)
    assert lo < 20 / 70 < hi and (lo, hi) == (pytest.approx(0.1932, abs=1e-4),
                                              pytest.approx(0.4005, abs=1e-4))  # fmt: skip
    with pytest.raises(ValueError, match="0 <= k <= n"):
        wilson(3, 2)


def _walks(controller: str, outcomes: str, scenario: str = "rough") -> list[WalkRecord]:
    """One run a course k: c crossed, f fell, s stuck."""
    return [rec(scenario, controller, course=k, seed=10_000 + k, crossed=o == "c",
                fell=o == "f", stuck=o == "s") for k, o in enumerate(outcomes)]  # fmt: skip


def test_score_intervals_are_a_paired_bootstrap_over_the_courses():
    walks = (_walks("a", "cccccccccc") + _walks("b", "ffffffffff")
             + _walks("twin", "cccccccccc") + _walks("half", "cfcfcfcfcs")
             + _walks("a", "cccccsssss", "flat") + _walks("b", "ssssssssss", "flat")
             + _walks("twin", "cccccsssss", "flat")
             + _walks("half", "cccccsssss", "flat"))  # fmt: skip
    agg = aggregate(scenario_table(walks))
    iv = score_intervals(walks, agg)
    assert (iv["level"], iv["resamples"], iv["seed"]) == (0.95, 2000, 0)
    got = iv["controllers"]
    for c in "a", "b", "twin", "half":
        lo, hi = got[c]["score_ci"]
        assert lo <= agg[c]["score"] <= hi
    # a walks the courses as its twin does: the same draws give the same scores, so the
    # paired difference is 0 in every resample, though each score's own interval is wide
    first = got["a"]["vs_first"]["controller"]
    assert first in ("a", "twin") and got["twin"]["vs_first"]["ci"] == [0.0, 0.0]
    assert got["a"]["score_ci"][1] - got["a"]["score_ci"][0] > 0.2
    # always crossed against always fell: told apart in every draw; (-1 + 0)/2 - (1 + 0.5)/2
    assert got["b"]["vs_first"]["difference"] == pytest.approx(-1.25)
    assert got["b"]["vs_first"]["ci"][1] < 0
    # the same runs, the same bits; another seed, another draw
    assert score_intervals(walks, agg) == iv
    assert score_intervals(walks, agg, seed=1)["controllers"]["half"] != got["half"]
    with pytest.raises(ValueError, match="did not walk every course"):
        score_intervals(walks[:-1], agg)


def test_training_and_evaluation_courses_come_from_disjoint_seeds():
    evaluation = {suite.eval_seed(k) for k in range(1000)}
    assert not evaluation & set(suite.TRAIN_SEEDS)
    assert set(controllers.TRAIN_COURSES) <= set(suite.TRAIN_SEEDS)
    medium = suite.BY_NAME["rough-medium"]
    assert suite.course(medium, suite.eval_seed(0)) != suite.course(medium, 0)
    with pytest.raises(ValueError):
        suite.eval_seed(-1)


def test_every_controller_walks_the_same_courses_and_mishaps():
    for s in suite.SCENARIOS:
        for k in range(3):
            sims = [runs.simulator(n, s, k) for n in ("tripod", "synth", "synth-thesis")]
            assert all(x.terrain == sims[0].terrain for x in sims)
            assert all(x.events == sims[0].events for x in sims)
            assert sims[0].terrain.length == suite.LENGTH
    lost = [suite.events(suite.BY_NAME["leg-lost"], suite.eval_seed(k)) for k in range(20)]
    assert len({e[0].leg for e in lost}) > 1  # any leg, drawn from the course seed
    assert all(suite.LOSS_STEPS[0] <= e[0].step < suite.LOSS_STEPS[1] for e in lost)


def test_two_lost_legs_are_never_neighbours():
    pairs = suite.non_adjacent_pairs(RobotConfig())
    assert ("R1", "R2") not in pairs and ("R1", "L1") not in pairs and ("R2", "L2") not in pairs
    assert ("R1", "R3") in pairs and ("R1", "L2") in pairs
    assert len(pairs) == 15 - 7  # 6 legs: 15 pairs, 7 of them neighbours
    for k in range(20):
        a, b = suite.events(suite.BY_NAME["two-legs-lost"], suite.eval_seed(k))
        assert (a.leg, b.leg) in pairs and a.step == b.step


def test_the_kinematic_engine_runs_no_slippery_stretch():
    assert not suite.applies(suite.BY_NAME["slippery"], "kinematic")
    with pytest.raises(ValueError, match="not run on the kinematic"):
        runs.kinematic_walk("tripod", None, "slippery", 0)


def test_noisy_contacts_flip_a_share_of_the_readings_seeded():
    sim = Simulator(terrain=flat_terrain(), config=controllers.sim_config("tripod"))
    walks = []
    for error in (0.0, 0.05, 0.05):
        c = controllers.NoisyContacts(FixedGaitController("tripod"), error, [7, 2])
        tr = run(sim, c, 400).traces[0]
        walks.append((c.flipped, tr.body_x.copy()))
    plain = run(sim, FixedGaitController("tripod"), 400).traces[0]
    assert walks[0][0] == 0 and np.array_equal(walks[0][1], plain.body_x)  # off: no change
    assert 0.03 * 400 * 6 < walks[1][0] < 0.07 * 400 * 6
    assert walks[1][0] == walks[2][0] and np.array_equal(walks[1][1], walks[2][1])


class _Seeing(FixedGaitController):
    """The tripod, keeping the contacts it was shown beside the simulator's."""

    def __init__(self) -> None:
        super().__init__("tripod")
        self.shown: list[np.ndarray] = []

    def act(self, state):  # noqa: ANN001, ANN201
        self.shown.append(state.contact[0].copy())
        return super().act(state)


@pytest.mark.parametrize(("debounce", "lo", "hi"), [(1, 0.035, 0.07), (2, 0.0, 0.02)])
def test_the_controller_reads_noisy_contacts_through_the_debounce(debounce, lo, hi):
    sim = Simulator(terrain=flat_terrain(), config=controllers.sim_config("tripod"))
    inner = _Seeing()
    c = controllers.NoisyContacts(inner, 0.05, [7, 2], debounce=debounce)
    tr = run(sim, c, 600).traces[0]
    shown = np.array(inner.shown)[1:]  # step k shows the contacts at step k - 1's end
    truth = tr.contact[: len(shown)]
    # readings of a contact that held since the step before: wrong only by the noise (a
    # change itself passes a step late through the debounce)
    held = truth[1:] == truth[:-1]
    assert lo < (shown[1:] != truth[1:])[held].mean() < hi


def test_unknown_and_not_yet_run_controllers_are_one_error_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(controllers.NOT_RUN, "later", "not trained yet")
    for name, what in (("later", "not in rescue-v0 yet"), ("nope", "unknown controller")):
        assert main(["benchmark", "--controllers", name, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: ") and what in err[0]
    assert main(["benchmark", "--engine", "bullet", "--out", str(tmp_path)]) == 2
    assert not (tmp_path / "benchmark").exists()


def test_cma_and_ppo_are_controllers_of_the_suite():
    pytest.importorskip("cma")
    pytest.importorskip("stable_baselines3")
    assert controllers.check(["cma", "ppo", "synth"]) == ["cma", "ppo", "synth"]
    assert "cma" not in controllers.NOT_RUN and "ppo" not in controllers.NOT_RUN
    # PPO's budget: whole updates of 4 robots on each of the 7 grounds x 256 steps, at
    # least ten times the search learner's 240,000 robot-steps per robot
    assert controllers.SEARCH_STEPS == 240_000
    assert controllers.ppo_updates() == 335 and 335 * 28 * 256 >= 10 * 240_000
    assert controllers.ppo_updates(28 * 256) == 1 and controllers.ppo_updates(28 * 256 + 1) == 2


def _check_results(out, engine: str, names: list[str], courses: int) -> dict:
    res = json.loads((out / "benchmark" / "results.json").read_text())
    assert (res["suite"], res["engine"]) == (suite.SUITE, engine)
    ran = [s.name for s in suite.SCENARIOS if suite.applies(s, engine)]
    assert list(res["scenarios"]) == ran
    for by in res["scenarios"].values():
        assert list(by) == names
        for v in by.values():
            assert {"runs", "crossed", "fell", "stuck", "time_to_cross_s",
                    "cost_of_transport", "flagged", "stability_violations"} <= set(v)  # fmt: skip
            assert v["runs"] == courses
            assert v["crossed"] + v["fell"] + v["stuck"] + v["flagged"] <= v["runs"]
    assert set(res["aggregate"]) == set(names)
    for a in res["aggregate"].values():
        assert {"crossed_share", "fell_share", "score"} <= set(a)
    lines = (out / "benchmark" / "report.md").read_text().splitlines()
    assert lines[2].startswith("Regenerate: `gaitsynth benchmark --suite rescue --engine")
    assert (out / "benchmark" / "leaderboard.png").read_bytes()[:4] == b"\x89PNG"
    return res


@pytest.mark.slow
def test_benchmark_cli_on_the_kinematic_engine(tmp_path, capsys):
    names = ["tripod", "tripod-search"]
    args = ["benchmark", "--engine", "kinematic", "--controllers", ",".join(names),
            "--courses", "1", "--out", str(tmp_path), "--json"]  # fmt: skip
    assert main(args) == 0
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    res = _check_results(tmp_path, "kinematic", names, 1)
    assert printed["aggregate"] == res["aggregate"]
    assert res["falls_modelled"] is False and res["not_applicable"] == ["slippery"]
    assert all(v["fell"] == 0 for by in res["scenarios"].values() for v in by.values())
    # the fixed tripod crosses flat ground: 8 m at 0.146 m/s
    assert res["scenarios"]["flat"]["tripod"]["crossed"] == 1


@pytest.mark.slow
def test_benchmark_cli_on_mujoco(tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    monkeypatch.chdir(tmp_path)
    args = ["benchmark", "--engine", "mujoco", "--controllers", "tripod-search",
            "--courses", "1", "--out", "out"]  # fmt: skip
    assert main(args) == 0
    res = _check_results(tmp_path / "out", "mujoco", ["tripod-search"], 1)
    assert res["falls_modelled"] is True and "slippery" in res["scenarios"]
    flat = res["scenarios"]["flat"]["tripod-search"]
    assert flat["crossed"] == 1 and flat["cost_of_transport"] > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no MUJOCO_LOG.TXT


def test_a_benchmark_of_some_scenarios_under_other_physics_says_so(tmp_path):
    pytest.importorskip("mujoco")
    # the fixed tripod on one flat course: a 10 cm lift margin holds every lift back
    out = tmp_path / "out"
    args = ["benchmark", "--engine", "mujoco", "--controllers", "tripod", "--courses", "1",
            "--scenarios", "flat", "--out", str(out)]  # fmt: skip
    assert main([*args, "--physics", "lift_margin=0.1"]) == 0
    res = json.loads((out / "benchmark" / "results.json").read_text())
    assert list(res["scenarios"]) == ["flat"] and res["physics"] == {"lift_margin": 0.1}
    assert res["command"].endswith("--scenarios flat --physics lift_margin=0.1 --out OUT")
    assert "defaults but lift_margin = 0.1." in (out / "benchmark" / "report.md").read_text()
    held = res["scenarios"]["flat"]["tripod"]
    assert held["crossed"] == 0 and held["distance_m"] < 0.01
    assert main(args) == 0  # the same walk at the default physics crosses
    plain = json.loads((out / "benchmark" / "results.json").read_text())
    assert plain["physics"] == {} and plain["scenarios"]["flat"]["tripod"]["crossed"] == 1


@pytest.mark.parametrize(("extra", "message"), [
    (["--physics", "lift_margin=0.5"], "bad physics setting lift_margin"),
    (["--physics", "nope=1"], "bad physics setting nope"),
    (["--physics", "lift_margin"], "KEY=VALUE"),
    (["--scenarios", "nope"], "unknown scenario 'nope'"),
    (["--engine", "kinematic", "--scenarios", "slippery"], "not run on the kinematic"),
    (["--engine", "kinematic", "--physics", "catch=false"], "for --engine mujoco"),
])  # fmt: skip
def test_bad_scenarios_and_physics_settings_are_one_error_line(tmp_path, capsys, extra, message):
    args = ["benchmark", "--controllers", "tripod", "--courses", "1", "--out", str(tmp_path)]
    if "--engine" not in extra:
        args += ["--engine", "mujoco"]
    assert main(args + extra) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "benchmark").exists()


def test_an_unstable_simulation_is_flagged_and_writes_no_file(tmp_path, monkeypatch, capfd):
    mujoco = pytest.importorskip("mujoco")
    from gaitsynth.physics import PhysicsConfig
    from gaitsynth.physics.walk import walk

    monkeypatch.chdir(tmp_path)
    before = mujoco.get_mju_user_warning()
    # one physics step per control step, stiff servos without damping: it blows up
    unstable = PhysicsConfig(timestep=0.05, kp=1e6, kv=0.0, joint_damping=0.0)
    r = walk(Simulator(), FixedGaitController("tripod"), 100, unstable, record=False)
    assert r.unstable and r.unstable_step is not None and r.steps == r.unstable_step + 1
    assert np.isnan(r.physics_distance)
    assert r.warnings.get("mjWARN_BADQACC", 0) + r.warnings.get("mjWARN_BADQVEL", 0) >= 1
    assert r.warning_messages and "unstable" in r.warning_messages[0]
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT
    assert "unstable" not in capfd.readouterr().out  # nor printed
    assert mujoco.get_mju_user_warning() is before  # the handler put back
    fine = walk(Simulator(), FixedGaitController("tripod"), 20, record=False)
    assert not fine.unstable and fine.warnings == {} and np.isfinite(fine.physics_distance)


def test_a_saved_model_is_reused_only_by_the_code_that_trained_it(tmp_path):
    """The checkpoints' key holds a digest of the package's sources: the same sources give
    the same digest, any changed byte or file another, and the PPO and physics-trained
    keys carry the package's own."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    first = controllers.source_digest(pkg)
    assert controllers.source_digest(pkg) == first and len(first) == 16
    (pkg / "sub" / "b.py").write_text("y = 3\n")
    changed = controllers.source_digest(pkg)
    assert changed != first
    (pkg / "sub" / "c.py").write_text("")
    assert controllers.source_digest(pkg) not in (first, changed)
    own = controllers.source_digest()
    assert controllers._search_meta("synth-mujoco")["code"] == own
    pytest.importorskip("stable_baselines3")
    assert controllers._ppo_meta(1)["code"] == own


@pytest.mark.slow
def test_cma_and_ppo_train_on_the_grounds_walk_and_state_their_budget(tmp_path, monkeypatch):
    """With tiny budgets (one CMA-ES generation, one PPO update): both train, their files
    are written, PPO's model is reused while its settings hold, and report.md states
    both budgets."""
    pytest.importorskip("cma")
    pytest.importorskip("stable_baselines3")
    monkeypatch.setattr(controllers, "SEARCH_STEPS", 8 * 4 * 1000)
    monkeypatch.setattr(controllers, "PPO_ROBOT_STEPS", 28 * 256)
    args = ["benchmark", "--engine", "kinematic", "--controllers", "cma,ppo",
            "--courses", "1", "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    res = _check_results(tmp_path, "kinematic", ["cma", "ppo"], 1)
    ckpt = tmp_path / "benchmark" / "checkpoints"
    assert sorted(p.name for p in ckpt.iterdir()) == ["cma.npz", "ppo.json", "ppo.zip"]
    assert res["training"]["cma"]["robot_steps_per_robot"] == 32_000
    assert res["training"]["ppo"]["robot_steps_per_robot"] == 28 * 256
    report = (tmp_path / "benchmark" / "report.md").read_text()
    assert "- cma: CMA-ES over the nine shared consequent labels, 10 robots" in report
    assert "1 updates of 28 x 256 steps, 7,168 robot-steps" in report
    assert res["not_run"] == {}
    # every walk of both ran to the goal or the time limit
    for r in res["runs"]:
        assert r["crossed"] or r["steps"] == suite.TIME_LIMIT_STEPS
    # the saved PPO model is reused (same file, same walk); a changed budget retrains
    zip_bytes = (ckpt / "ppo.zip").read_bytes()
    again = controllers.train_ppo(ckpt)
    assert again.budget.endswith("(saved model reused)")
    assert (ckpt / "ppo.zip").read_bytes() == zip_bytes
    walks = [runs.kinematic_walk("ppo", again.checkpoint, "rough-medium", 0) for _ in range(2)]
    assert walks[0] == walks[1]
    benchmarked = [r for r in res["runs"] if (r["controller"], r["scenario"]) ==
                   ("ppo", "rough-medium")]  # fmt: skip
    assert json.loads(json.dumps(walks[0].as_dict())) == benchmarked[0]
    assert not controllers.train_ppo(ckpt, updates=2).budget.endswith("reused)")


@pytest.mark.slow
def test_synth_mujoco_trains_on_physics_states_its_budget_and_is_reused(tmp_path, monkeypatch):
    """At a tiny scale: the search learner's search on MuJoCo for the suite, its budget
    in robot-steps and its walks stated, its checkpoint reused while its settings hold."""
    pytest.importorskip("mujoco")
    from gaitsynth import learners as registry
    from gaitsynth.synth.checkpoint import load_checkpoint

    tiny = registry.SearchScale(search=registry.SearchConfig(generations=1, pairs=1,
                                                             validation=0),
                                rollout_steps=20, rollout_warmup=5, stroke_starts=1,
                                reserve_starts=1)  # fmt: skip
    monkeypatch.setattr(registry, "MUJOCO_SCALE", tiny)
    monkeypatch.setattr(controllers, "MEMBERS", 2)
    folder = tmp_path / "checkpoints"
    first = controllers.train_learner("synth-mujoco", folder, threads=2)
    assert first.robot_steps == tiny.robot_steps() == (2 + 6 + 10) * 20
    assert "on MuJoCo" in first.budget and "reused" not in first.budget
    assert load_checkpoint(first.checkpoint, learn=False, explore=False, member=1) is not None
    saved = first.checkpoint.read_bytes()
    again = controllers.train_learner("synth-mujoco", folder)
    assert "saved checkpoint reused" in again.budget and again.checkpoint.read_bytes() == saved
    monkeypatch.setattr(controllers, "MEMBERS", 3)  # other settings: trained again
    third = controllers.train_learner("synth-mujoco", folder)
    assert "reused" not in third.budget


def _log(modes, touch, advance=0.0, x=None, **body):
    """A made-up step log: rows of modes and touches, one per step."""
    from gaitsynth.benchmark.causes import StepLog

    log = StepLog(tuple(RobotConfig().leg_names))
    xs = np.zeros(len(modes)) if x is None else x
    for i, (m, t) in enumerate(zip(modes, touch, strict=True)):
        log.add(np.array(m), np.array(t, bool), np.zeros(6, bool), np.zeros(6, bool),
                np.zeros(6, bool), advance, float(xs[i]))  # fmt: skip
        if body:
            log.add_body(body["tilt"][i], body["down"][i], body["clear"][i], body["inside"][i])
    return log


def test_causes_of_a_stuck_walk_are_read_from_its_last_steps():
    from gaitsynth.benchmark import causes

    n = 40
    stance, down = [-2] * 6, [True] * 6
    standing = _log([stance] * n, [down] * n)
    assert causes.stuck_cause(standing, 20, 0.01, [])[0] == "stuck: standing, no leg lifts"
    # one leg descends without ground: a hole under it (the lost leg's loss is noted)
    hole = _log([[-2, -2, 1, -2, -2, -2]] * n, [[True, True, False, True, True, True]] * n)
    cause, fig = causes.stuck_cause(hole, 20, 0.01, [5])
    assert cause == "stuck: a swing finds no ground" and fig["legs"] == ["R3"]
    assert fig["leg_lost_before"] is True
    # a stance foot without contact
    air = _log([stance] * n, [[True, False, True, True, True, True]] * n)
    cause, fig = causes.stuck_cause(air, 20, 0.01, [])
    assert cause == "stuck: a stance foot without ground" and fig["legs"] == ["R2"]
    # the plan advances 1 cm in 20 steps, the body not: slip, or a body held
    slip = _log([stance] * n, [down] * n, advance=0.001)
    assert causes.stuck_cause(slip, 20, 0.01, [])[0] == "stuck: plan walks, body does not"


def test_a_stalled_gaits_steps_back_are_not_read_as_a_hole():
    """The kinematic leg-lost walks that stood for good: L1 lands at its AEP, steps back
    (stance -> descending, rising, back, lowering), swings to the AEP again, over and
    over on flat ground. Its descents are steps back, not a foot that finds no ground."""
    from gaitsynth.benchmark import causes

    stance, down = [-2, -2, -2, -2, -2, 0], [True] * 5 + [False]
    cycle_m, cycle_t = [], []
    for _ in range(3):
        cycle_m += [stance] * 4 + [[-2, -2, -2, 1, -2, 0]] * 40 + [[-2, -2, -2, 2, -2, 0]] * 10
        cycle_t += [down] * 4 + [[True] * 3 + [False, True, False]] * 50
    log = _log(cycle_m, cycle_t)
    cause, fig = causes.stuck_cause(log, len(cycle_m) - 1, 0.01, [0])
    assert cause == "stuck: stalled, feet step back"
    assert fig["legs"] == ["L1"] and fig["steps_back"] == 3
    # the same descents from a swing (mode 2 -> 1: a foot over a hole) are a hole
    hole_m = [[-2, -2, -2, 2, -2, 0]] * 4 + [[-2, -2, -2, 1, -2, 0]] * 150
    hole = _log(hole_m, [[True] * 3 + [False, True, False]] * len(hole_m))
    assert causes.stuck_cause(hole, 150, 0.01, [0])[0] == "stuck: a swing finds no ground"


def test_causes_of_a_fall_give_its_tilt_support_and_lifts():
    from gaitsynth.benchmark import causes

    n = 30
    modes = [[-2] * 6] * 20 + [[-2, 2, -2, 2, -2, 2]] * 10  # a tripod lifts at step 20
    touch = [[True] * 6] * 20 + [[False, False, True, False, True, False]] * 10
    tilt = list(np.linspace(0, 12, n))
    log = _log(modes, touch, tilt=tilt, down=[False] * (n - 1) + [True],
               clear=list(np.linspace(0.1, -0.01, n)), inside=[True] * 20 + [False] * 10)
    cause, fig = causes.fall_cause(log, n - 1, 30.0, [])
    assert cause == "fall: body down"
    assert fig["tilt_deg"] == pytest.approx(12) and fig["loaded_feet"] == 2
    assert fig["lifts"] == 3 and fig["cog_outside_steps"] == 10 and fig["window_steps"] == 20
    assert fig["min_clearance_m"] == pytest.approx(-0.01)
    assert fig["swinging"] == ["R2", "L1", "L3"] and fig["steps_since_leg_event"] is None
    steep = _log(modes, touch, tilt=[35.0] * n, down=[False] * n, clear=[0.1] * n,
                 inside=[True] * n)  # fmt: skip
    assert causes.fall_cause(steep, n - 1, 30.0, [25])[1]["steps_since_leg_event"] == 4
    assert causes.fall_cause(steep, n - 1, 30.0, [])[0] == "fall: tilt past limit"


def test_the_report_says_where_the_default_synthesizer_misses_and_why():
    from gaitsynth.benchmark.report import causes_section

    recs = [rec("flat", "synth"), rec("rough-medium", "synth", crossed=False, fell=True,
                                      cause="fall: body down", cause_detail={
                                          "tilt_deg": 10.0, "loaded_feet": 2, "lifts": 1,
                                          "stance_to_descend": 0, "cog_outside_steps": 12,
                                          "window_steps": 20, "min_clearance_m": -0.02,
                                          "steps_since_leg_event": None}),
            rec("rough-medium", "synth"), rec("flat", "tripod"),
            rec("rough-medium", "tripod")]  # fmt: skip
    table = scenario_table(recs)
    res = {"runs": [r.as_dict() for r in recs], "controllers": ["synth", "tripod"],
           "scenarios": table, "aggregate": aggregate(table)}  # fmt: skip
    text = "\n".join(causes_section(res))
    assert "| synth | 1 |" in text and "| tripod | 0 |" in text
    assert "crossed 50.0%, 95% Wilson interval 9.5% to 90.5% (short by 40.0 points)" in text
    assert "fell 50.0%, 95% Wilson interval 9.5% to 90.5% (over by 48.0 points)" in text
    assert "the best is tripod's" in text
    assert "tilt at the fall median 10.0 deg" in text and "a leg lifted in 1" in text


def _results(runs: list[WalkRecord], courses: int = 2) -> dict:
    table = scenario_table(runs)
    return {"suite": suite.SUITE, "engine": "mujoco", "courses": courses,
            "eval_seeds": [suite.eval_seed(k) for k in range(courses)],
            "controllers": list(dict.fromkeys(r.controller for r in runs)),
            "scenarios": table, "runs": [r.as_dict() for r in runs],
            "command": "gaitsynth benchmark ..."}  # fmt: skip


def test_two_runs_are_set_walk_by_walk_with_a_paired_interval():
    from gaitsynth.benchmark.paired import compare

    before = _results(_walks("a", "csfs") + _walks("b", "ccff"), courses=4)
    after = _results(_walks("a", "ccfs") + _walks("b", "ccff"), courses=4)
    got = compare(before, after)["controllers"]
    assert got["a"]["moves"] == {"stuck -> crossed": 1} and got["a"]["moved"] == 1
    assert got["a"]["difference"] == pytest.approx(0.25)  # (2 - 1) / 4 - (1 - 1) / 4
    lo, hi = got["a"]["ci"]
    assert lo <= 0.25 <= hi and hi > 0
    # b walked every course alike: no move, and no difference in any draw
    assert got["b"]["moved"] == 0 and got["b"]["ci"] == [0.0, 0.0]
    with pytest.raises(ConfigError, match="differ in courses"):
        compare(before, _results(_walks("a", "cc"), courses=2))


def test_benchmark_paired_writes_its_page_and_refuses_other_files(tmp_path, capsys):
    before = _results(_walks("a", "cs") + _walks("a", "cc", "flat"))
    after = _results(_walks("a", "cf") + _walks("a", "cc", "flat"))
    for name, res in (("before", before), ("after", after)):
        (tmp_path / f"{name}.json").write_text(json.dumps(res))
    args = ["benchmark-paired", str(tmp_path / "before.json"), str(tmp_path / "after.json")]
    assert main([*args, "--out", str(tmp_path / "out")]) == 0
    page = (tmp_path / "out" / "benchmark-paired" / "report.md").read_text().splitlines()
    assert page[2].startswith("Regenerate: `gaitsynth benchmark-paired ")
    assert any(line.startswith("| a | 4 | 1 | 0.750 | 0.500 | -0.250 |") for line in page)
    (tmp_path / "junk.json").write_text("[1, 2]")
    assert main(["benchmark-paired", str(tmp_path / "junk.json"), args[2]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a benchmark results.json" in err[-1]
