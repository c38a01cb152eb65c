"""The presets of the chapter-5 groups (``gaitsynth.experiments.learners``): the thesis
learner under the thesis's mechanisms alone (``thesis-thesis``) has every addition off,
under the library's (``thesis``) our additions on, and fig5_12 counts a robot as moving
only at 20 % of its intact speed."""

import numpy as np
import pytest

from gaitsynth.experiments import learners
from gaitsynth.experiments.learners import Setting, check_preset, sim_config, synthesizers
from gaitsynth.garic.agent import GaricConfig
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.synth.synthesizer import SynthesizerConfig

#: every setting that switches a mechanism, with the thesis's value: a field of these
#: configs that is in neither this nor ``PARAMETERS`` fails the test below, so a new
#: addition must be classified (and switched off under the thesis's mechanisms)
THESIS_MECHANISMS = {
    "garic": {
        "failure_runs": "bootstrap",  # eq. 2.4 at every step (hold: ours)
        "failure_growth": 0.0,  # no failure growth of sigma
        "gate_floor": 1.0,  # plain eq. 2.11, no output gating
        "actor_trace": 0.0,  # eq. 3.43's one-step estimate
        "critic_trace": 0.0,  # eqs. 2.5-2.7
        "critic_step": "plain",
        "shared": False,
        "exploration": "r_hat",  # sigma = alpha e^-r_hat
    },
    "synthesizer": {
        "search_holes": False,  # no ground search
        "tripod_strokes": (4,),  # full-stroke tripods only
        "lift": "joint",
        "lift_margin": 0.0,
        "leg_switch": "off",  # the six-legged rules after a loss (5.4; 6.2 proposes more)
        "switch_guard": True,  # part of the switch above (ours, off): acts only with it
        "stance_shift": True,  # part of the priority lift (ours): acts only with it
    },
    "simulator": {"elevator_reflex": False, "stability_threshold": 0.0},
}
#: numeric settings and the figure's own (reward, thresholds), which switch nothing on
#: (``failure_patience`` is read only by ``failure_runs="hold"``)
PARAMETERS = {
    "garic": {
        "alpha",
        "gamma",
        "beta",
        "beta_h",
        "eta",
        "hidden",
        "softmin_k",
        "init_scale",
        "failure_patience",
    },  # fmt: skip
    "synthesizer": {"garic", "swing_threshold", "stance_threshold", "reward", "cm_bound"},
    "simulator": {"dt", "posture"},
}
MODELS = {"garic": GaricConfig, "synthesizer": SynthesizerConfig, "simulator": SimulatorConfig}
#: the settings whose value under the library's mechanisms is an addition of ours (the
#: others are the thesis's)
ADDITIONS = {
    "garic": ("failure_growth", "gate_floor"),
    "synthesizer": ("search_holes", "tripod_strokes"),
    "simulator": ("elevator_reflex",),
}


def _configs(learner: str, s: Setting) -> dict[str, object]:
    synth = synthesizers(learner, 3, s)
    return {"garic": synth.config.garic, "synthesizer": synth.config,
            "simulator": sim_config(learner)}  # fmt: skip


def test_every_setting_is_a_mechanism_or_a_parameter():
    for part, model in MODELS.items():
        fields = set(model.model_fields)
        assert fields == set(THESIS_MECHANISMS[part]) | PARAMETERS[part], part


@pytest.mark.parametrize(
    "s", [Setting(), Setting(reward="margin", alpha=0.5, t21=0.5, t_21=-0.5, lift_margin=0.05)]
)
def test_the_thesis_mechanisms_switch_every_addition_off(s):
    synth = synthesizers("thesis-thesis", 3, s)
    configs = _configs("thesis-thesis", s)
    for part, values in THESIS_MECHANISMS.items():
        for name, value in values.items():
            assert getattr(configs[part], name) == value, (part, name)
    # the figure's own settings are kept
    cfg = synth.config
    assert (cfg.reward, cfg.garic.alpha, cfg.swing_threshold, cfg.stance_threshold) == (
        s.reward, s.alpha, s.t21, s.t_21)  # fmt: skip
    # the search learner's stroke and reserve are not used: full stroke, no reserve
    assert np.all(synth.travel_reserve == 0) and np.all(synth.stroke == RobotConfig().stroke)
    # full-stroke tripods only: 10 tripod rules + 54 of six tetrapods
    assert synth.rule_base.rules.n_rules == 64
    assert all(stroke == 4 for _, stroke in synth.rule_base.variants)
    assert learners.online("thesis-thesis") and synth.learn


def test_the_library_mechanisms_have_every_addition_on():
    configs = _configs("thesis", Setting())
    for part, names in ADDITIONS.items():
        for name in names:
            assert getattr(configs[part], name) != THESIS_MECHANISMS[part][name], (part, name)
    assert configs["garic"].failure_growth > 0 and configs["garic"].gate_floor < 1
    assert configs["synthesizer"].search_holes and configs["simulator"].elevator_reflex
    assert len(configs["synthesizer"].tripod_strokes) > 1
    # the rest is the thesis's: the online GARIC under the joint lift
    for part, values in THESIS_MECHANISMS.items():
        for name, value in values.items():
            if name not in ADDITIONS[part]:
                assert getattr(configs[part], name) == value, (part, name)
    assert learners.online("thesis")


def test_the_search_learner_keeps_its_additions_and_searches():
    configs = _configs("search", Setting(lift_margin=0.05))
    assert configs["synthesizer"].lift == "priority" and configs["synthesizer"].lift_margin == 0.05
    assert configs["garic"].failure_growth > 0 and configs["simulator"].elevator_reflex
    assert not learners.online("search")


def test_the_traces_learner_is_the_registry_s_under_either_mechanisms():
    from gaitsynth import learners as registry

    for name, mechanisms in (("traces", "library"), ("traces-thesis", "thesis")):
        configs = _configs(name, Setting())
        for field, value in registry.LEARNERS["traces"].garic.items():
            assert getattr(configs["garic"], field) == value, (name, field)
        assert configs["synthesizer"].search_holes == (mechanisms == "library")
        assert learners.online(name) and learners.PRESETS[name].mechanisms == mechanisms


def test_the_presets_are_the_registry_s_learners_under_each_mechanisms():
    """One preset per learner that learns a synthesizer and mechanisms (the search
    learner under the library's only), named by ``key``; the old names are gone."""
    from gaitsynth import learners as registry
    from gaitsynth.errors import ConfigError

    assert tuple(learners.PRESETS) == ("search", "thesis", "thesis-thesis", "traces",
                                       "traces-thesis")  # fmt: skip
    assert learners.DEFAULT == "search" and learners.BESIDE == ("thesis-thesis", "thesis")
    assert set(learners.TITLES) == set(learners.PRESETS)
    for name, p in learners.PRESETS.items():
        assert check_preset(name) == name == learners.key(p.learner, p.mechanisms)
        assert p.lift == registry.LEARNERS[p.learner].lift
        assert p.title.startswith(f"{p.learner} learner with ")
    for old in ("improved", "thesis-plus", "garic"):
        with pytest.raises(ConfigError, match=f"unknown preset '{old}'"):
            check_preset(old)
    with pytest.raises(ConfigError, match="--mechanisms library only"):
        learners.key("search", "thesis")
    with pytest.raises(ConfigError, match="unknown --learner 'garic'"):
        learners.key("garic")


def test_the_cli_rejects_an_unknown_learner(tmp_path, capsys):
    from gaitsynth.cli import main

    out = tmp_path / "o"
    assert main(["experiment", "fig5_1", "--learner", "plus", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "unknown --learner 'plus'" in err
    assert "(expected search, thesis, traces)" in err
    assert not out.exists()


def test_moving_needs_a_fifth_of_the_intact_speed():
    from gaitsynth.experiments.fig5_12 import MOVING_SHARE, moving

    assert MOVING_SHARE == 0.2
    speed = np.array([0.0007, 0.0199, 0.0201, 0.05, 0.0, 0.001])
    intact = np.array([0.1, 0.1, 0.1, 0.04, 0.0, 0.0])
    assert moving(speed, intact).tolist() == [False, False, True, True, False, True]


def test_a_crawling_controller_is_not_moving():
    """A fixed tripod that loses R1 crawls on (mean speed above zero, which the old
    criterion counted as moving) at a few per cent of its intact speed: not moving; the
    fixed tetrapod, which keeps most of its speed, is."""
    from gaitsynth.experiments.fig5_12 import summary
    from gaitsynth.gaits import FixedGaitController
    from gaitsynth.robot.simulator import LegEvent, Simulator
    from gaitsynth.runner import run

    def walk(gait: str) -> dict:
        lost = Simulator(events=(LegEvent(leg="R1", step=100),))
        tr = run(lost, FixedGaitController(gait), 400).traces
        intact = run(Simulator(), FixedGaitController(gait), 400).traces
        return summary(tr, intact, 100)

    crawl = walk("tripod")
    assert 0 < crawl["mean_speed"] < 0.2 * crawl["intact_speed"]
    assert crawl["moving"] == 0 and crawl["share_of_intact"] < 0.2
    walker = walk("tetrapod")
    assert walker["moving"] == 1 and walker["share_of_intact"] >= 0.2


@pytest.mark.parametrize("learner", ["thesis-thesis", "thesis"])
def test_the_sessions_walk_under_the_presets_settings(learner):
    """``trained`` and ``trained_all`` (every group's sessions) walk each preset under its
    own simulator and synthesizer settings, as the traces record them."""
    s = Setting(reward="margin")
    _, one = learners.trained(learner, 2, s, sessions=1, steps=30)
    [many] = learners.trained_all(learner, 2, [s], sessions=1, steps=30)
    want = _configs(learner, s)
    for runs in (*one, *many):
        cfg = runs[0].trace.config
        assert cfg["simulator"] == want["simulator"].model_dump(mode="json")
        assert cfg["synthesizer"] == want["synthesizer"].model_dump(mode="json")


def test_fig5_6_with_the_thesis_mechanisms_walks_every_addition_off(tmp_path, monkeypatch):
    """``experiment fig5_6 --learner thesis --mechanisms thesis`` (a few steps): the
    synthesizers that walk
    the rough courses, and their flat sessions, have every addition off, as their traces
    record; the courses are walked lowered and learning on; the page is the preset's."""
    from gaitsynth.cli import main
    from gaitsynth.experiments import fig5_6

    for name, value in (("STEPS", 40), ("SESSIONS", 1), ("SESSION_STEPS", 30)):
        monkeypatch.setattr(fig5_6, name, value)
    walked = []
    real_run = fig5_6.run

    def spy(sim, controller, steps, **kw):
        got = real_run(sim, controller, steps, **kw)
        walked.append((controller, got.traces))
        return got

    monkeypatch.setattr(fig5_6, "run", spy)
    sessions = []
    real_train = learners.train

    def spy_train(synth, *a, **kw):
        got = real_train(synth, *a, **kw)
        sessions.append(got)
        return got

    monkeypatch.setattr(learners, "train", spy_train)
    args = ["experiment", "fig5_6", "--learner", "thesis", "--mechanisms", "thesis", "--seeds",
            "2", "--terrains", "2"]  # fmt: skip
    assert main([*args, "--out", str(tmp_path)]) == 0
    synths = [(c, trs) for c, trs in walked if hasattr(c, "garic")]
    assert len(synths) == 1 and len(sessions) == 1
    controller, trs = synths[0]
    assert len(trs) == 4 and controller.learn
    want = _configs("thesis-thesis", fig5_6.SETTINGS[0])
    for tr in [*trs, *(r.trace for runs in sessions[0] for r in runs)]:
        cfg = tr.config
        garic = cfg["synthesizer"]["garic"]
        for part, values in THESIS_MECHANISMS.items():
            # read back as the model reads it (a setting at its default may go unwritten:
            # SynthesizerConfig.leg_switch)
            got = MODELS[part].model_validate(garic if part == "garic" else cfg[part])
            for name, value in values.items():
                assert getattr(got, name) == value, name
        assert cfg["synthesizer"] == want["synthesizer"].model_dump(mode="json")
    assert {tr.config["simulator"]["posture"] for tr in trs} == {"lowered"}
    report = (tmp_path / "fig5_6" / "report.md").read_text()
    assert report.splitlines()[2].startswith(
        "Regenerate: `gaitsynth experiment fig5_6 --seeds 2 --terrains 2 --learner thesis "
        "--mechanisms thesis "
    )
    label = "thesis learner with the thesis's mechanisms alone"
    assert f"| synthesizer, {label} | 4 |" in report and "library's mechanisms" not in report
    assert "has no ground search" in report


def test_every_thesis_group_takes_the_learner():
    """``experiment all --learner thesis --mechanisms thesis`` runs that preset in every
    thesis group: each takes ``--learner`` and ``--mechanisms`` (none falls back to the
    library's defaults)."""
    from gaitsynth.experiments import EXPERIMENTS, THESIS

    assert THESIS == ["fig5_1", "fig5_2", "fig5_3", "fig5_6", "fig5_12"]
    assert all(EXPERIMENTS[n].learners for n in THESIS)
