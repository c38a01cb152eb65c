"""One CLI vocabulary (docs/decisions/cli-vocabulary.md): every command's help runs and
shows no machine limit; an option name means one thing in every command; every number an
option takes is range-checked while the line is parsed; ``--version``; ``train --robot``."""

import json
import re
from importlib.metadata import version

import pytest
import typer

from gaitsynth.cli import app, main
from gaitsynth.cli.common import WORKERS
from gaitsynth.robot.config import RobotConfig

COMMANDS = typer.main.get_command(app).commands  # every registered command, new ones too

#: options that are one thing wherever they appear: the same help text in every command
SHARED = ("--terrain-seed", "--seeds", "--workers", "--robot", "--reward", "--json",
          "--tripod-strokes", "--scheduler", "--local-cluster", "--terrains",
          "--plots", "--learner", "--mechanisms")  # fmt: skip

#: names the vocabulary replaced, which no command may take again
RETIRED = ("-o", "--output", "--learning", "--no-learning", "--plot", "--file", "--search",
           "--no-search")  # fmt: skip

#: what each command needs besides the option under test (its required parameters)
REQUIRED = {
    "render": ["no-such-trace.npz"],
    "sweep": ["--grid", "fig5_1"],
    "experiment": ["fig5_1"],
}


def _options() -> list[tuple[str, object]]:
    """(command, option) for every option of every command."""
    return [
        (name, p)
        for name, cmd in COMMANDS.items()
        for p in cmd.params
        if p.param_type_name == "option"
    ]


def _by_name() -> dict[str, list[tuple[str, object]]]:
    table: dict[str, list[tuple[str, object]]] = {}
    for cmd, p in _options():
        for opt in (*p.opts, *p.secondary_opts):
            table.setdefault(opt, []).append((cmd, p))
    return table


def test_the_walk_covers_every_command():
    assert {"rules", "train", "run", "terrain", "physics", "dynamics", "render", "demo",
            "sweep", "experiment", "compare"} <= set(COMMANDS)  # fmt: skip


@pytest.mark.parametrize(
    "command", [[], *[[n] for n in COMMANDS]], ids=lambda c: " ".join(c) or "-"
)
def test_every_help_runs_and_shows_no_machine_limit(capsys, command):
    assert main([*command, "--help"]) == 0
    text = capsys.readouterr().out
    assert "--help" in text
    assert not re.search(r"\d{10,}", text), text  # no 2**63 - 1, no 10**10 and up
    assert not re.search(r"x\s*[<>]=", text), text  # typer's range notation is not shown


def test_retired_names_are_gone():
    table = _by_name()
    assert not [n for n in RETIRED if n in table]
    assert [c for c, _ in table["--start"]] == ["train"]  # render's first step is --from-step
    assert "--from-step" in {o for p in COMMANDS["render"].params for o in p.opts}
    assert "--seed" not in {o for p in COMMANDS["terrain"].params for o in p.opts}


def test_shared_options_have_one_help_and_one_kind():
    table = _by_name()
    for name in SHARED:
        uses = table[name]
        helps = {p.help for _, p in uses}
        kinds = {(str(p.type_descriptor.annotation), p.metavar, p.is_flag) for _, p in uses}
        assert len(helps) == 1, (name, helps)
        assert len(kinds) == 1, (name, kinds)
    assert len(table["--seeds"]) >= 4  # train, sweep, experiment, compare
    assert "0..N-1" in table["--seeds"][0][1].help


def test_learning_is_learn_everywhere_and_a_differing_default_says_why():
    table = _by_name()
    learn = [(c, p) for c, p in _options() if "learn" in p.name and p.is_flag]
    assert {c for c, _ in learn} >= {"train", "run", "physics"}
    for c, p in learn:
        assert (p.opts, p.secondary_opts) == (["--learn"], ["--no-learn"]), (c, p.opts)
    assert len(table["--learn"]) == len(learn)
    usual = {c: p.default for c, p in learn}["train"]
    for c, p in learn:
        if p.default != usual:
            assert "by default" in p.help, (c, p.help)  # the help says why it differs


def test_out_is_a_folder_everywhere():
    outs = _by_name()["--out"]
    assert len(outs) >= 9
    for c, p in outs:
        assert p.metavar == "DIR", c
        assert p.help.startswith("output folder"), (c, p.help)
        assert p.type_descriptor.parameter_info.file_okay is False, c  # a file is refused
    for c, p in _options():
        if p.metavar == "DIR":
            assert p.opts == ["--out"], (c, p.opts)


def test_a_course_seed_is_terrain_seed_everywhere():
    course = [(c, p) for c, p in _options() if p.help and re.search(r"seed of .*course", p.help)]
    assert {c for c, _ in course} >= {"run", "physics", "terrain"}
    assert all(p.opts == ["--terrain-seed"] for _, p in course), course


def test_workers_has_one_default():
    workers = _by_name()["--workers"]
    assert {c for c, _ in workers} >= {"sweep", "compare"}
    assert {p.default for _, p in workers} == {WORKERS}


def test_robot_is_taken_where_a_robot_is_built_from_a_file():
    with_robot = {c for c, _ in _by_name()["--robot"]}
    assert {"rules", "train", "run", "physics"} <= with_robot


def _numeric(p) -> bool:
    """A count, steps or seed option: a whole number. (A float option is a setting whose
    model validates it by field name, tests/cli/test_bad_input.py.)"""
    return not p.is_flag and "int" in str(p.type_descriptor.annotation)


def test_every_number_an_option_takes_is_range_checked_while_parsing():
    unchecked = [
        (c, p.opts) for c, p in _options() if _numeric(p) and not hasattr(p.callback, "limits")
    ]
    assert not unchecked  # each has a within(lo, hi) callback, so nothing runs past it


@pytest.mark.parametrize(
    ("command", "option"),
    [(c, p.opts[0]) for c, p in _options() if _numeric(p)],
    ids=lambda v: str(v),
)
def test_an_absurd_number_is_one_error_line_and_exit_2(tmp_path, capsys, command, option):
    assert command in REQUIRED or not any(p.required for p in COMMANDS[command].params)
    args = [command, *REQUIRED.get(command, []), option, str(10**30)]
    if any(p.opts == ["--out"] for p in COMMANDS[command].params):
        args += ["--out", str(tmp_path / "o")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {option} must be <= "), err
    assert not (tmp_path / "o").exists()


def test_version_prints_the_installed_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"gaitsynth {version('gaitsynth')}\n"


def test_train_takes_a_robot_file(tmp_path, capsys):
    from gaitsynth.synth.checkpoint import load_checkpoint

    cfg = RobotConfig().model_copy(update={"stroke": 0.3, "swing_speed": 0.05})
    robot = tmp_path / "robot.json"
    robot.write_text(json.dumps(cfg.model_dump(mode="json")))
    out = tmp_path / "t"
    args = ["train", "--learner", "thesis", "--sessions", "1", "--steps", "30", "--no-traces",
            "--out", str(out)]  # fmt: skip
    assert main([*args, "--robot", str(robot)]) == 0
    trained = load_checkpoint(out / "model.npz").robot
    assert trained == RobotConfig.model_validate(cfg.model_dump(mode="json"))
    assert trained.stroke == 0.3 and trained != RobotConfig()

    bad = cfg.model_dump(mode="json")
    bad["legs"][1]["x"] = 0.3  # R2 too close to R1
    robot.write_text(json.dumps(bad))
    capsys.readouterr()
    assert main([*args[:-1], str(tmp_path / "b"), "--robot", str(robot)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: robot configuration"), err
    assert "overlap" in err[0] and not (tmp_path / "b").exists()


def test_one_learner_vocabulary_in_every_command():
    """train, demo and experiment take ``--learner`` of the registry's learners that learn
    a gait synthesizer (its default the registry's); compare's ``--learners`` names every
    learner of the registry and defaults to all of them (docs/decisions/learner-registry.md)."""
    from gaitsynth import learners as registry

    table = _by_name()
    assert {c for c, _ in table["--learner"]} == {"train", "demo", "experiment"}
    for c, p in table["--learner"]:
        named = re.findall(r"([a-z][a-z-]*) \(", p.help)
        assert named == list(registry.SYNTHESIZER_LEARNERS), (c, p.help)
        assert p.default == registry.DEFAULT == "search", c
    assert {c for c, _ in table["--mechanisms"]} == {"demo", "experiment"}
    assert {p.default for _, p in table["--mechanisms"]} == {"library"}
    [(_, lift)] = table["--lift"]
    assert lift.default is None and "the learner's" in lift.help
    [(_, many)] = table["--learners"]
    assert many.default.split(",") == list(registry.NAMES)
    assert re.findall(r"([a-z][a-z-]*) \(", many.help) == list(registry.NAMES)


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["train", "--learner", "ppo"], "--learner 'ppo' learns no gait synthesizer"),
        (["train", "--learner", "improved"], "unknown --learner 'improved'"),
        (["train", "--learner", "thesis", "--lift", "up"], "unknown --lift 'up'"),
        (["experiment", "fig5_1", "--learner", "garic"], "unknown --learner 'garic'"),
        (["experiment", "fig5_1", "--mechanisms", "plus"], "unknown --mechanisms 'plus'"),
        (["experiment", "fig5_1", "--mechanisms", "thesis"], "--mechanisms library only"),
        (["experiment", "learning", "--learner", "thesis", "--mechanisms", "thesis"],
         "experiment learning takes --mechanisms library only"),
        (["demo", "--learner", "cma"], "--learner 'cma' learns no gait synthesizer"),
        (["compare", "--learners", "search,garic-thesis"], "garic-thesis"),
    ],
)
def test_a_learner_a_command_cannot_take_is_one_error_line(tmp_path, capsys, args, says):
    out = tmp_path / "o"
    assert main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and says in err[0], err
    assert not out.exists()


def test_train_records_its_learner_and_lift(tmp_path):
    """``train --learner thesis`` is the thesis's online GARIC under the joint lift
    (train's default before the registry: the same bits, /work/fp's fingerprint); the
    learner's default lift applies unless --lift is given."""
    out = tmp_path / "t"
    base = ["train", "--sessions", "1", "--steps", "20", "--no-traces", "--out", str(out)]
    for extra, lift in (([], "joint"), (["--lift", "priority"], "priority")):
        assert main([*base, "--learner", "thesis", *extra]) == 0
        res = json.loads((out / "results.json").read_text())
        assert (res["learner"], res["lift"], res["learning"]) == ("thesis", lift, True)
        assert "search" not in res
