"""`gaitsynth experiment`: files written, numbers in the report match results.json."""

import json

import pytest

from gaitsynth.cli import main


@pytest.mark.slow
def test_fig5_12_writes_report_results_and_figures(tmp_path, capsys, monkeypatch):
    """fig5_12 at a tiny scale: each learner's and fixed gait's row as results.json
    holds it, moving counted at 20 % of the intact speed, the figures written."""
    from gaitsynth.experiments import fig5_12
    from gaitsynth.experiments.fig5_12 import moving

    _tiny_search(monkeypatch)
    monkeypatch.setattr(fig5_12, "AFTER", 300)
    assert main(["experiment", "fig5_12", "--seeds", "2", "--out", str(tmp_path)]) == 0
    folder = tmp_path / "fig5_12"
    res = json.loads((folder / "results.json").read_text())
    report = (folder / "report.md").read_text()
    assert "at least 20 % of the same robot's intact speed" in report
    assert res["moving_share"] == 0.2
    rows = [(res[n][c], f"| {c} |") for n in ("search", "thesis-thesis", "thesis")
            for c in ("R1 manipulator from the start", "R1 lost at step 500")]  # fmt: skip
    rows += [(x, f"| {c} | {g} |") for g, by in res["fixed"].items() for c, x in by.items()]
    assert len(rows) == 6 + 6
    for x, lead in rows:
        assert 0 <= x["moving"] <= x["robots"] and x["violations"] >= 0
        assert (
            f"{lead} {x['moving']}/{x['robots']} | {x['mean_speed']:.4f} | "
            f"{x['intact_speed']:.4f} |" in report
        )
        if x["share_of_intact"] is not None and x["robots"] == 1:  # one robot: its own share
            assert bool(x["moving"]) == bool(moving([x["mean_speed"]], [x["intact_speed"]])[0])
    for sub in ("", "thesis-thesis/", "thesis/"):
        assert (folder / f"{sub}lost_synth_gait.png").stat().st_size > 1000
    assert (folder / "lost_tripod_gait.png").stat().st_size > 1000
    assert (folder / "replay_lost" / "replay.html").exists()
    assert ("agrees" in report) or ("does not agree" in report)


@pytest.mark.slow
def test_fig5_6_sets_each_learner_beside_the_fixed_gaits_as_measured(tmp_path, monkeypatch):
    """fig5_6 at a tiny scale (2 seeds, 2 courses, short walks): a row for each preset
    and fixed gait as results.json holds it, the thesis learner under the thesis's
    mechanisms without the ground search and the others with it, each preset's figures
    in its folder."""
    from gaitsynth.experiments import fig5_6

    _tiny_search(monkeypatch)
    for name, value in (("STEPS", 800), ("SESSIONS", 1), ("SESSION_STEPS", 300)):
        monkeypatch.setattr(fig5_6, name, value)
    args = ["experiment", "fig5_6", "--seeds", "2", "--terrains", "2", "--out", str(tmp_path)]
    assert main(args) == 0
    folder = tmp_path / "fig5_6"
    res = json.loads((folder / "results.json").read_text())
    report = (folder / "report.md").read_text()
    assert res["learner"] == "search" and res["mechanisms"] == "library"
    names = {"search": "search learner with the library's mechanisms",
             "thesis-thesis": "thesis learner with the thesis's mechanisms alone",
             "thesis": "thesis learner with the library's mechanisms"}  # fmt: skip
    rows = [(res[n], f"synthesizer, {label}", 4) for n, label in names.items()]
    rows += [(x, name, 2) for name, x in res["fixed"].items()]
    assert len(rows) == 6
    for x, name, runs in rows:
        assert x["runs"] == runs and 0 <= x["stuck_for_good"] <= runs
        ttc = f"{x['mean_time_to_cross']:.1f}" if x["mean_time_to_cross"] is not None else "-"
        assert (
            f"| {name} | {runs} | {x['crossed']} | {x['stuck_for_good']} | "
            f"{x['foot_in_hole']} | {ttc} | {x['mean_speed']:.4f} |" in report
        )
    assert [res[n]["search_holes"] for n in names] == [True, False, True]
    assert "joint lift), without the search, crosses" in report
    assert ("gives every claim the same verdict under both mechanisms" in report) or (
        "verdicts under the two mechanisms differ on: Figs. 5.6-5.11" in report
    )
    for sub in ("", "thesis-thesis/", "thesis/"):
        assert (folder / f"{sub}synth_gait.png").stat().st_size > 1000
    assert (folder / "tripod_gait.png").stat().st_size > 1000
    assert (folder / "replay_synth" / "replay.html").exists()


@pytest.mark.slow
def test_fig5_2_reports_the_fixed_gaits_by_stroke_as_measured(tmp_path, capsys, monkeypatch):
    """fig5_2 with the search learner (a search of one generation) and the thesis
    learner beside it: the fixed gaits' table once, each preset's figures as measured."""
    from gaitsynth.experiments import fig5_2

    _tiny_search(monkeypatch)
    monkeypatch.setattr(fig5_2, "SESSIONS", 1)
    monkeypatch.setattr(fig5_2, "STEPS", 600)
    assert main(["experiment", "fig5_2", "--seeds", "2", "--out", str(tmp_path)]) == 0
    folder = tmp_path / "fig5_2"
    res = json.loads((folder / "results.json").read_text())
    report = (folder / "report.md").read_text()
    assert res["learner"] == "search" and (folder / "thesis" / "margin_gait.png").exists()
    fixed = res["fixed_by_stroke"]
    assert set(fixed) == {"tripod", "tetrapod", "wave"}
    for gait, row in fixed.items():
        cells = " | ".join(
            f"{row[k]['mean_cm']:.4f} / {row[k]['mean_speed']:.4f}"
            for k in ("4/4", "3/4", "2/4", "1/4")
        )
        assert f"| {gait} | {cells} |" in report
        sm_cells = " | ".join(
            f"{row[k]['mean_sm_margin']:.4f}" for k in ("4/4", "3/4", "2/4", "1/4")
        )
        assert f"| {gait} | {sm_cells} |" in report
        # shorter strokes: slower, and a larger margin (the rearmost stance foot stays
        # further from its PEP)
        speeds = [row[k]["mean_speed"] for k in ("4/4", "3/4", "2/4", "1/4")]
        cms = [row[k]["mean_cm"] for k in ("4/4", "3/4", "2/4", "1/4")]
        assert speeds == sorted(speeds, reverse=True) and cms == sorted(cms)
    for learner in ("search", "thesis-thesis", "thesis"):
        x = res[learner]
        assert (
            f"margin-trained gait has the higher Cm, whatever the gait: {x['margin_cm_higher']}/2"
            in report
        )
        assert 0 <= x["mean_tip_x_rose"] <= 4
        for name in ("speed", "margin", "stability"):
            r = x[name]
            assert (
                f"| {r['mean_cm']:.4f} | {r['mean_speed']:.4f} | {r['mean_sm_margin']:.4f} |"
                in report
            )
            assert 0 <= r["mean_sm_margin"] <= r["mean_cm"] + 1e-12  # Sm within the front margin
    # the claims side by side: the search learner's figure first, then the thesis learner's
    names = ("search", "thesis-thesis", "thesis")
    for row in zip(*(res[n]["claims"] for n in names), strict=True):
        cells = [f"{c['figure']}: {'agrees' if c['agrees'] else 'does not agree'}"
                 for c in row]  # fmt: skip
        assert f"| {row[0]['claim']} | {' | '.join(cells)} |" in report
    assert (folder / "thesis-thesis" / "margin_gait.png").exists()


def test_unknown_experiment(tmp_path, capsys):
    assert main(["experiment", "fig9_9", "--out", str(tmp_path)]) == 2
    assert "unknown experiment 'fig9_9'" in capsys.readouterr().err


def test_the_studies_report_what_results_json_holds(tmp_path, monkeypatch):
    """The three studies (once scripts/synthesizer_study.py) at a tiny scale: 2 seeds, 2
    sessions of 300 steps, a few settings; every number of the report's tables is in
    results.json."""
    from gaitsynth.experiments import consequent_scan, learning_off, margin_settings, run_experiment
    from gaitsynth.experiments import fig5_1 as f51

    for module in (learning_off, margin_settings, consequent_scan):
        monkeypatch.setattr(module, "STEPS", 300)
    monkeypatch.setattr(learning_off, "SESSIONS", 2)
    monkeypatch.setattr(learning_off, "FIG5_1", {k: f51.FIG5_1[k] for k in ("B", "E")})
    monkeypatch.setattr(margin_settings, "LONG", 2)
    monkeypatch.setattr(margin_settings, "VARIANTS", margin_settings.VARIANTS[:2])
    monkeypatch.setattr(consequent_scan, "moves", lambda: [(None, None, None), (0, 0, -1.0)])

    res = run_experiment("learning_off", tmp_path, seeds=2)
    report = (tmp_path / "learning_off" / "report.md").read_text()
    assert report.splitlines()[2].startswith(
        "Regenerate: `gaitsynth experiment learning_off --seeds 2 --out OUT`"
    )
    for label in ("on", "off"):
        for key in ("B", "E"):
            x = res[label][key]
            d = x["last_session"]
            assert sum(d.values()) == 2 and len(x["tripod_per_session"]) == 2
            assert f"| {d['tripod']} / {d['other periodic']} / {d['irregular']} / " in report
    assert "Wall time" not in report  # the page is the same on every rerun

    res = run_experiment("margin_settings", tmp_path, seeds=2)
    report = (tmp_path / "margin_settings" / "report.md").read_text()
    for label, x in res["variants"].items():
        assert (
            f"| {label} | {x['margin_cm_higher']}/2 | {x['mean_cm_margin']:.4f} / "
            f"{x['mean_cm_speed']:.4f} |" in report
        )
    assert str(res["long_training_margin_cm_higher"]) in report

    res = run_experiment("consequent_scan", tmp_path, seeds=2)
    report = (tmp_path / "consequent_scan" / "report.md").read_text()
    assert [(r["label"], r["parameter"]) for r in res["scan"]] == [("-", "start"), ("St", "c")]
    for r in res["scan"]:
        assert f"| {r['mean_cm']:.4f} | {r['mean_speed']:.4f} |" in report


def test_every_results_page_names_the_command_that_writes_it():
    """Each page in docs/results is a report as written: its title is the experiment's,
    and its third line is the command (with options this CLI takes) that regenerates it.
    An index page (``index.md``) is written by hand and skipped."""
    import re
    from pathlib import Path

    from gaitsynth.experiments import EXPERIMENTS, command

    pages = sorted((Path(__file__).resolve().parents[2] / "docs" / "results").glob("*.md"))
    pages = [p for p in pages if p.name != "index.md"]
    assert pages
    for page in pages:
        lines = page.read_text().splitlines()
        m = re.fullmatch(
            r"Regenerate: `(gaitsynth experiment (\w+) --seeds (\d+)(?: --terrains (\d+))? "
            r"--out OUT)` writes this page as OUT/(\w+)/report\.md\.",
            lines[2],
        )
        assert m, f"{page.name}: third line names no command"
        cmd, name, seeds, terrains, folder = m.groups()
        assert name == folder and name in EXPERIMENTS, page.name
        assert lines[0] == f"# {EXPERIMENTS[name].title}", page.name
        assert cmd == command(name, int(seeds), int(terrains or 5)), page.name
        assert "Wall time" not in page.read_text(), page.name


def _tiny_search(monkeypatch) -> None:
    """The search learner's settings (the registry's) at a tiny scale."""
    from gaitsynth import learners as registry
    from gaitsynth.garic.search import SearchConfig

    monkeypatch.setattr(registry, "SEARCH", SearchConfig(generations=1, pairs=1, validation=1))
    monkeypatch.setattr(registry, "ROLLOUT", (60, 20))
    monkeypatch.setattr(registry, "RESERVE", ((0.0, 0.1), 1))
    monkeypatch.setattr(registry, "STROKES", ((1.0, 0.5), 1))


def test_the_learning_study_pairs_seeds_and_reports_what_it_measured(tmp_path, monkeypatch):
    """`experiment learning` at a tiny scale (2 seeds, 1 session of 300 steps, a search
    of one generation): learning on and off for every reward, scored with exploration
    off; counts and table agree; learning off leaves the rule base untrained."""
    import numpy as np

    from gaitsynth import scoring
    from gaitsynth.experiments import learning, run_experiment
    from gaitsynth.synth.rules import CONSEQUENT_INIT
    from gaitsynth.task.rewards import REWARD_NAMES

    monkeypatch.setattr(learning, "SESSIONS", 1)
    for module in (learning, scoring):  # the study's sessions, and its held-out walks
        monkeypatch.setattr(module, "STEPS", 300)
        monkeypatch.setattr(module, "WARMUP", 100)
    monkeypatch.setattr(learning, "EVAL_STARTS", 2)
    _tiny_search(monkeypatch)
    res = run_experiment("learning", tmp_path, seeds=2)
    assert res["learner"] == "search" and res["settings"]["lift"] == "priority"
    report = (tmp_path / "learning" / "report.md").read_text()
    assert set(res["rewards"]) == set(REWARD_NAMES)
    for name, x in res["rewards"].items():
        on, off = x["on"]["reward"], x["off"]["reward"]
        assert len(on) == len(off) == 2
        assert x["learned_better"] == sum(a > b for a, b in zip(on, off, strict=True))
        assert f"| {name} | {np.mean(on):.4f} / {np.mean(off):.4f} | " in report
        if name != "speed":
            assert 0 <= x["margin_above_speed"] <= 2
        assert 0 <= x["learned_better_first_start"] <= 2
        assert ("bound_kept_above_speed" in x) == (name == "speed-margin")
        assert len(x["on"]["stroke"]) == 2 and sum(x["on"]["gaits"].values()) == 2 * 2
    off = learning.trained("speed", 2, learning=False)
    np.testing.assert_array_equal(off.garic.asn.params[:, 0], [CONSEQUENT_INIT] * 2)
    assert off.config.lift == "priority"
    # the online learners' learning off: the same robot with every rate zero
    from gaitsynth.learners import synthesizer

    off = synthesizer(2, learning=False, garic=learning.learner_overrides()).config.garic
    assert off.eta == off.beta == off.beta_h == 0.0 and off.actor_trace == 0.95


def test_the_study_evaluates_each_seed_from_its_next_starts(monkeypatch):
    """scoring.evaluate with several starts: walk e of a robot is its walk from its e-th
    next start (what evaluating after skipping e starts gives), its learnt stroke and
    reserve kept; the robots' own start streams are not touched."""
    import numpy as np

    from gaitsynth import scoring
    from gaitsynth.learners import synthesizer

    monkeypatch.setattr(scoring, "STEPS", 120)
    synth = synthesizer(2, reward="stability", lift="priority", learning=False)
    synth.stroke = np.array([0.2, 0.4])
    synth.travel_reserve = np.array([0.0, 0.04])
    walks = scoring.evaluate(synth, 3)
    assert len(walks) == 6
    for e in range(3):
        one = synthesizer(2, reward="stability", lift="priority", learning=False)
        one.stroke, one.travel_reserve = synth.stroke.copy(), synth.travel_reserve.copy()
        one.skip_starts(e)
        alone = scoring.evaluate(one)
        for b in range(2):
            got, want = walks[3 * b + e].trace, alone[b].trace
            np.testing.assert_allclose(got.tip, want.tip, rtol=0, atol=1e-12)
            np.testing.assert_array_equal(got.modes, want.modes)
    again = scoring.evaluate(synth)  # the streams were not advanced by the 3 walks
    np.testing.assert_array_equal(again[1].trace.modes, walks[3].trace.modes)
    with __import__("pytest").raises(ValueError, match="starts"):
        scoring.evaluate(synth, 0)


def test_the_bound_search_scores_candidates_as_the_learning_study_does(tmp_path, monkeypatch):
    """`experiment bound` at a tiny scale: CMA-ES (2 generations of 2) never reports a
    bound below the untrained rule base it starts from, and one candidate scored alone
    gives the same figure as in a batch (the same seeds and starts for every candidate)."""
    pytest = __import__("pytest")
    pytest.importorskip("cma")
    import numpy as np

    from gaitsynth.experiments import bound, learning, run_experiment
    from gaitsynth.synth.rules import CONSEQUENT_INIT

    monkeypatch.setattr(learning, "STEPS", 300)
    monkeypatch.setattr(learning, "WARMUP", 100)
    monkeypatch.setattr(bound, "GENERATIONS", 2)
    monkeypatch.setattr(bound, "POPSIZE", 2)
    _tiny_search(monkeypatch)
    x0 = np.concatenate([CONSEQUENT_INIT.reshape(-1), [0.0, 0.0]])
    other = x0 + 0.3  # a travel reserve of 1.5 cm, a gait stroke of 0.925 Sd
    alone = bound.score([other], "speed", 2)
    together = bound.score([x0, other], "speed", 2)
    assert together[1] == alone[0]
    no_reserve = bound.score([np.append(other[:9], [-1.0, 0.3])], "speed", 2)
    assert no_reserve[0] != alone[0] and bound.reserve_of(other) == pytest.approx(0.015)
    full_stroke = bound.score([np.append(other[:10], -1.0)], "speed", 2)
    assert full_stroke[0] != alone[0] and bound.stroke_of(other, 0.4) == pytest.approx(0.37)
    assert bound.stroke_of(np.full(11, 9.0), 0.4) == pytest.approx(0.1)  # STROKE_MIN Sd
    res = run_experiment("bound", tmp_path, seeds=2)
    for x in res["rewards"].values():
        assert x["bound"] >= x["start"] and x["evaluations"] == 4 and x["best_reserve"] >= 0
        assert 0.1 <= x["best_stroke"] <= 0.4
        assert 0 <= x["held_out_better"] <= 2
        assert list(x["held_out"]) == ["untrained", "thesis", "search", "bound"]
    assert res["lift"] == "priority"
    assert "| speed |" in (tmp_path / "bound" / "report.md").read_text()


@pytest.mark.slow
def test_the_demo_gives_the_same_figures_on_one_or_two_processes(tmp_path, monkeypatch):
    from gaitsynth.experiments.demo import run_demo

    _tiny_search(monkeypatch)
    a = run_demo(tmp_path / "a", terrains=1, steps=200, synth_seeds=2, workers=1)
    b = run_demo(tmp_path / "b", terrains=1, steps=200, synth_seeds=2, workers=2)
    a.pop("wall_time_s")
    b.pop("wall_time_s")
    assert json.dumps(a, sort_keys=True, default=float) == json.dumps(b, sort_keys=True,
                                                                      default=float)  # fmt: skip
    report = (tmp_path / "b" / "report.md").read_text()
    for name in ("search learner with the library's mechanisms (search, priority lift)",
                 "thesis learner with the thesis's mechanisms alone (online GARIC"):  # fmt: skip
        assert f"## The gait synthesizer, {name}" in report
    for learner in ("search", "thesis-thesis"):
        assert (tmp_path / "b" / f"lost_R1_synth_{learner}").is_dir()
        s = b["synth"][learner]
        lost = s["lost_R1"]
        assert f"{lost['moving_after']}/2, mean speed {lost['mean_speed_after']:.3f} m/s" in report
    assert (tmp_path / "b" / "flat_tripod").is_dir()
    # --learner thesis --mechanisms thesis: that preset alone, with the figures it has
    # beside the other
    c = run_demo(tmp_path / "c", terrains=1, steps=200, synth_seeds=2, workers=1,
                 preset="thesis-thesis")  # fmt: skip
    assert list(c["synth"]) == ["thesis-thesis"]
    assert c["synth"]["thesis-thesis"] == b["synth"]["thesis-thesis"]


def test_the_search_learner_searches_each_setting_once_in_halves(monkeypatch):
    """``learners.prepare`` splits a search's seeds in halves over two processes and keeps
    the labels and travel reserves: they equal one batch's, and ``trained`` walks them
    with learning off; a second request runs no search."""
    import numpy as np

    from gaitsynth.experiments import learners, learning

    _tiny_search(monkeypatch)
    monkeypatch.setattr(learners, "_LEARNT", {})
    setting = learners.Setting(reward="margin")
    learners.prepare(3, [setting, setting])
    assert len(learners._LEARNT) == 1
    whole = learners.synthesizers("search", 3, setting)
    learning.search(whole)
    labels, reserve, stroke = next(iter(learners._LEARNT.values()))
    np.testing.assert_allclose(labels, whole.garic.asn.params, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(reserve, whole.travel_reserve)
    np.testing.assert_array_equal(stroke, whole.stroke)
    monkeypatch.setattr(learners, "improve", None)  # a second search would fail
    synth, runs = learners.trained("search", 3, setting, sessions=1, steps=50)
    assert synth.config.lift == "priority" and not synth.learn and not synth.explore
    np.testing.assert_array_equal(synth.garic.asn.params, whole.garic.asn.params)
    np.testing.assert_array_equal(synth.travel_reserve, whole.travel_reserve)
    np.testing.assert_array_equal(synth.stroke, whole.stroke)
    assert len(runs) == 3 and len(runs[0]) == 1
    thesis, _ = learners.trained("thesis", 2, setting, sessions=1, steps=50)
    assert thesis.config.lift == "joint" and thesis.learn
    with __import__("pytest").raises(ValueError, match="unknown preset 'x'"):
        learners.trained("x", 2, setting)


def test_the_search_learner_searches_settings_of_other_rewards_in_one_batch(monkeypatch):
    """Settings that differ only in their reward, thresholds and exploration scale
    search in one batch per half (two tasks of three settings, where one of another lift
    margin makes two of its own), each robot on its own setting: its labels, reserve and
    stroke are, bit for bit, what its setting's search alone gives."""
    import numpy as np

    from gaitsynth.experiments import learners, learning

    _tiny_search(monkeypatch)
    monkeypatch.setattr(learners, "_LEARNT", {})
    a = learners.Setting(alpha=0.5, t21=0.5, t_21=-0.5)
    b = learners.Setting(t21=0.1, t_21=-0.5)
    c = learners.Setting(reward="margin")
    d = learners.Setting(lift_margin=0.02)
    sizes = []
    serial = learners.run_tasks

    def spy(fn, tasks, finish, **_):
        sizes.extend(len(t[0]) for t in tasks)
        serial(fn, tasks, finish)

    monkeypatch.setattr(learners, "run_tasks", spy)
    learners.prepare(3, [a, b, c, d])
    assert sorted(sizes) == [1, 1, 3, 3]
    got = {}
    for s in (a, b, c, d):
        alone = learners.synthesizers("search", 3, s)
        learning.search(alone)
        got[s] = learners._LEARNT[learners._key(alone)]
        mine = (alone.garic.asn.params, alone.travel_reserve, alone.stroke)
        for x, y in zip(got[s], mine, strict=True):
            assert np.array_equal(x.view(np.int64), y.view(np.int64))
    # the same seeds on other thresholds, or another reward, learn otherwise: each robot
    # kept its own setting
    for other in (b, c):
        assert not all(np.array_equal(x, y) for x, y in zip(got[a], got[other], strict=True))


def test_experiment_all_searches_every_groups_settings_in_one_call(monkeypatch):
    """``prepare_searches``: the searches fig5_1-fig5_3 need (eight settings, the speed
    reward's shared) in one call of two tasks, one per half; the groups then find them
    done; the thesis learner needs none."""
    from gaitsynth.experiments import THESIS, fig5_3, learners, prepare_searches

    _tiny_search(monkeypatch)
    monkeypatch.setattr(learners, "_LEARNT", {})
    calls = []
    serial = learners.run_tasks

    def spy(fn, tasks, finish, **_):
        calls.append([len(t[0]) for t in tasks])
        serial(fn, tasks, finish)

    monkeypatch.setattr(learners, "run_tasks", spy)
    prepare_searches(THESIS, 2, "thesis")
    assert calls == [] and learners._LEARNT == {}
    prepare_searches(THESIS, 2)
    assert calls == [[8, 8]] and len(learners._LEARNT) == 8
    learners.prepare(2, list(fig5_3.SETTINGS))  # fig5_3's own call: nothing left to do
    assert calls[1:] == [[]]


def test_settings_train_in_one_batch_as_each_alone():
    """``learners.trained_all``: the thesis learner's settings of other exploration
    scales, thresholds and rewards train as one batch, one of another start apart; every
    robot's sessions equal its setting's own ``trained``, bit for bit, and its traces
    record its own setting."""
    import numpy as np

    from gaitsynth.experiments import learners
    from gaitsynth.gaits.patterns import TRIPOD

    settings = [
        learners.Setting(alpha=0.5, t21=0.5, t_21=-0.5),
        learners.Setting(reward="margin"),
        learners.Setting(start=TRIPOD),
    ]
    together = learners.trained_all("thesis", 2, settings, sessions=2, steps=80, explore=True)
    for s, mine in zip(settings, together, strict=True):
        alone = learners.trained("thesis", 2, s, sessions=2, steps=80, explore=True)[1]
        for runs_a, runs_b in zip(alone, mine, strict=True):
            for a, b in zip(runs_a, runs_b, strict=True):
                assert a.trace.config == b.trace.config
                assert a.trace.config["synthesizer"]["reward"] == s.reward
                for x, y in ((a.trace.tip, b.trace.tip), (a.trace.extras["reward"],
                                                          b.trace.extras["reward"])):  # fmt: skip
                    assert np.array_equal(x.view(np.int64), y.view(np.int64))
                assert (a.gait, a.mean_speed, a.mean_cm) == (b.gait, b.mean_speed, b.mean_cm)


def test_unknown_learner_is_a_one_line_error(tmp_path, capsys):
    for cmd in (["demo"], ["experiment", "fig5_1"]):
        assert main([*cmd, "--learner", "sac", "--out", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert "unknown --learner 'sac' (expected search, thesis, traces)" in err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_groups_beside_each_other_write_what_they_write_one_after_another(tmp_path, monkeypatch):
    """``run_groups`` (``experiment all``) on two processes gives the same reports and
    numbers as every group here, in turn; the second process has this one's searches."""
    import gaitsynth.experiments as ex

    got: dict[str, list[str]] = {}
    for workers in (2, 1):
        monkeypatch.setattr(ex, "WORKERS", workers)
        seen = got.setdefault(str(workers), [])
        ex.run_groups(["fig5_12", "fig5_2", "fig5_3"], tmp_path / str(workers), seeds=1,
                      learner="thesis", done=lambda n, r, seen=seen: seen.append(n))  # fmt: skip
    assert sorted(got["2"]) == sorted(got["1"]) == ["fig5_12", "fig5_2", "fig5_3"]
    for name in got["1"]:
        a, b = (json.loads((tmp_path / w / name / "results.json").read_text()) for w in "21")
        assert a.pop("wall_time_s") > 0 and b.pop("wall_time_s") > 0
        assert a == b
        assert (tmp_path / "2" / name / "report.md").read_text() == (
            tmp_path / "1" / name / "report.md"
        ).read_text()


def test_a_second_process_adopts_this_ones_searches():
    """Search results ``adopt``ed from another process (``learnt``, as ``run_groups``
    hands them over) are what ``searched`` walks with: no search of its own."""
    import numpy as np

    from gaitsynth.experiments import fig5_2, learners

    s = fig5_2.SETTINGS[0]
    key = learners._key(learners.synthesizers("search", 2, s))
    rng = np.random.default_rng(5)
    labels = np.abs(rng.normal(0.5, 0.2, (2, 6, 3, 3)))
    value = (labels, np.array([0.02, 0.04]), np.array([0.1, 0.08]))
    assert key not in learners.learnt()
    try:
        learners.adopt({key: value})
        synth = learners.searched(2, s)
        assert (synth.garic.asn.params == labels).all()
        assert synth.travel_reserve.tolist() == [0.02, 0.04]
        assert synth.stroke.tolist() == [0.1, 0.08]
    finally:
        learners._LEARNT.pop(key, None)


def test_the_legs_study_writes_the_issues_figures_as_measured(tmp_path, monkeypatch):
    """``experiment legs`` at a tiny scale: results.json holds the five-legged figures
    the issue names, paired seeds, the robots 4, 5 and 8, and the report states them."""
    import json

    from gaitsynth.experiments import legs as study
    from gaitsynth.experiments import run_experiment

    for name, value in (("STEPS", 200), ("SESSIONS", 1), ("LOST_AT", 100), ("AFTER", 300)):
        monkeypatch.setattr(study, name, value)
    run_experiment("legs", tmp_path, seeds=2)
    res = json.loads((tmp_path / "legs" / "results.json").read_text())
    five = res["five_after_loss"]
    keys = {"seeds", "better_than_six_with_loss", "speed", "speed_six_with_loss",
            "speed_best_fixed", "speed_intact"}  # fmt: skip
    assert keys <= set(five) and five["seeds"] == 2 and set(res["robots"]) == {"4", "5", "8"}
    per = five["per_seed"]
    assert five["better_than_six_with_loss"] == sum(
        a > b for a, b in zip(per["speed"], per["speed_six_with_loss"], strict=True)
    )
    assert five["speed_best_fixed"] == max(five["fixed"].values())
    assert five["violations"] == 0 and five["shift"] == {"R2": 0.161, "R3": 0.161}
    report = (tmp_path / "legs" / "report.md").read_text()
    assert f"| five-legged rule base (switch) | {five['speed']:.4f} | 0 |" in report
    assert f"in {five['better_than_six_with_loss']}/2 paired seeds" in report
    for n in ("5", "8"):
        assert f"| {n} | {res['robots'][n]['rules']} | {res['robots'][n]['speed']:.4f} |" in report
    for fig in res["figures"]:
        assert (tmp_path / "legs" / fig).is_file() and f"]({fig})" in report
    dflt = res["default_learner"]  # the default learner, searched for the task
    d5 = dflt["five_after_loss"]
    assert dflt["learner"] == "search" and keys <= set(d5) and d5["violations"] == 0
    assert d5["better_than_six_with_loss"] == sum(
        a > b for a, b in zip(d5["per_seed"]["speed"], d5["per_seed"]["speed_six_with_loss"],
                              strict=True)  # fmt: skip
    )
    assert f"| five-legged rule base (switch, searched with it) | {d5['speed']:.4f} |" in report
