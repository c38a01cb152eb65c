import json
import subprocess
import sys

import numpy as np
import pytest

from gaitsynth.cli import main
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.terrain import Terrain
from gaitsynth.trace import Trace

KEYS = {
    "steps",
    "distance",
    "mean_speed",
    "stalled_steps",
    "min_cm",
    "mean_cm",
    "stability_violations",
    "gait",
}


def _run_json(capsys, *args: str) -> dict:
    assert main(["run", *args, "--json"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    return json.loads(last)


def test_run_writes_trace_plots_and_json(tmp_path, capsys):
    out = tmp_path / "o"
    s = _run_json(capsys, "--controller", "tetrapod", "--steps", "600", "--out", str(out))
    assert KEYS <= set(s)
    assert s["steps"] == 600 and s["gait"]["name"] == "tetrapod"
    assert set(s["gait"]["duty_factor"]) == {"R1", "R2", "R3", "L1", "L2", "L3"}
    names = {p.name for p in out.iterdir()}
    assert {"trace.npz", "summary.json", "gait.png", "gait.svg", "tip_xz.png"} <= names
    tr = Trace.load(out / "trace.npz")
    assert tr.steps == 600 and tr.config["controller"] == "tetrapod"
    assert json.loads((out / "summary.json").read_text())["distance"] == s["distance"]


def test_run_with_lost_leg_and_manipulator(tmp_path, capsys):
    s = _run_json(
        capsys,
        "--controller",
        "wave",
        "--steps",
        "300",
        "--disable-leg",
        "L3@100",
        "--manipulator",
        "R1",
        "--out",
        str(tmp_path),
        "--no-plots",
    )
    assert s["gait"]["duty_factor"]["R1"] is None and s["gait"]["duty_factor"]["L3"] is None
    tr = Trace.load(tmp_path / "trace.npz")
    assert np.all(tr.modes[100:, tr.legs.index("L3")] == 0)
    assert [e["kind"] for e in tr.config["events"]] == ["disable", "manipulator"]


def test_run_on_rough_ground_and_a_terrain_file(tmp_path, capsys):
    course = tmp_path / "course"
    assert main(["terrain", "--terrain-seed", "4", "--out", str(course)]) == 0
    f = course / "terrain.toml"
    assert Terrain.load(f).seed == 4 and (course / "terrain.png").stat().st_size > 1000
    bare = tmp_path / "bare"
    assert main(["terrain", "--terrain-seed", "5", "--out", str(bare), "--no-plots"]) == 0
    assert [p.name for p in bare.iterdir()] == ["terrain.toml"]
    a = _run_json(
        capsys, "--terrain", str(f), "--steps", "300", "--out", str(tmp_path / "a"), "--no-plots"
    )
    b = _run_json(
        capsys,
        "--terrain",
        "rough",
        "--terrain-seed",
        "4",
        "--steps",
        "300",
        "--out",
        str(tmp_path / "b"),
        "--no-plots",
    )
    assert a["distance"] == b["distance"]  # the file is the seeded course


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["run", "--disable-leg", "R7"], "unknown leg name 'R7'"),
        (["run", "--manipulator", "X1@3"], "unknown leg name 'X1'"),
        (["run", "--disable-leg", "R1@-4"], "step must be >= 0"),
        (["run", "--steps", "-5"], "--steps must be >= 0"),
        (["run", "--controller", "gallop"], "unknown controller 'gallop'"),
        (["run", "--steps", "many"], "Invalid value for '--steps'"),
        (["run", "--bogus"], "No such option"),
        (["run", "--stroke", "0.5"], "stroke must be in (0, Sd = 0.4] m, got 0.5"),
        (
            ["run", "--controller", "synth", "--model", "m.npz", "--stroke", "0.1"],
            "--stroke applies to fixed gaits",
        ),
        (["terrain", "--terrain-seed", "-1"], "--terrain-seed must be >= 0"),
        (["terrain", "--seed", "1"], "No such option: --seed"),
        (["rules", "--tripod-strokes", "4,9"], "--tripod-strokes must be distinct values in 1..4"),
        (["rules", "--tripod-strokes", "four"], "--tripod-strokes must be integers"),
        (["rules", "--legs", "3"], "--legs must be >= 4, got 3"),
        (["rules", "--legs", "9"], "--legs must be <= 8, got 9"),
        (["rules", "--legs", "4"], "no statically stable gait pattern for this 4-legged robot"),
        (["rules", "--legs", "7"], "no wave-gait pattern on the label grid for 7 legs"),
        (["rules", "--legs", "5", "--robot", "r.json"], "--legs and --robot name two robots"),
        (["run", "--legs", "9"], "--legs must be <= 8, got 9"),
        (["run", "--legs", "6", "--controller", "two-group"], "two-group is for other leg"),
        (["run", "--legs", "4", "--controller", "two-group"], "statically stable: wave)"),
        (["run", "--legs", "5", "--robot", "r.json"], "--legs and --robot name two robots"),
        (
            ["run", "--legs", "5", "--controller", "synth", "--model", "m.npz"],
            "--legs does not apply to --controller synth",
        ),
        (["train", "--legs", "3"], "--legs must be >= 4, got 3"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, capsys, args, match):
    assert main([*args, "--out", str(tmp_path / "x")] if args[0] == "run" else args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and match in err[0]
    assert not (tmp_path / "x").exists()  # nothing half-written


def test_malformed_terrain_and_overlapping_robot_files(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('format = "gaitsynth-terrain/1"\n[[segment]]\nkind = "pit"\n')
    assert main(["run", "--terrain", str(bad), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "terrain file" in err[0]
    d = RobotConfig().model_dump(mode="json")
    d["legs"][1]["x"] = 0.3  # R2 too close to R1
    robot = tmp_path / "robot.json"
    robot.write_text(json.dumps(d))
    assert main(["run", "--robot", str(robot), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "working spaces of legs" in err[0] and "overlap" in err[0]
    assert not (tmp_path / "x").exists()


def test_installed_entry_point_gives_no_traceback(tmp_path):
    exe = [sys.executable, "-m", "gaitsynth", "run", "--disable-leg", "Q9", "--out", str(tmp_path)]
    p = subprocess.run(exe, capture_output=True, text=True, check=False)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [
        "error: unknown leg name 'Q9' (expected one of R1, R2, R3, L1, L2, L3)"
    ]
    assert "Traceback" not in p.stderr
    h = subprocess.run(
        [sys.executable, "-m", "gaitsynth", "run", "--help"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert h.returncode == 0 and "--disable-leg" in h.stdout


@pytest.mark.parametrize(("n", "legs", "last"), [
    (5, "R3 R2 R1 L2 L1", "136 rules from 14 statically stable patterns"),
    (8, "R4 R3 R2 R1 L4 L3 L2 L1", "440 rules from 20 statically stable patterns"),
])  # fmt: skip
def test_rules_prints_the_rule_base_of_n_legs(capsys, n, legs, last):
    assert main(["rules", "--legs", str(n)]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0] == f"legs: {legs}" and out[-1].startswith(last)


def test_run_walks_a_robot_file_of_eight_legs_in_its_two_group_gait(tmp_path, capsys):
    robot = tmp_path / "eight.json"
    robot.write_text(json.dumps(RobotConfig.with_legs(8).model_dump(mode="json")))
    out = tmp_path / "o"
    args = ["run", "--robot", str(robot), "--controller", "two-group", "--steps", "600"]
    assert main([*args, "--out", str(out), "--no-plots"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["gait"]["name"] == "two-group" and s["stability_violations"] == 0
    robot.write_text(json.dumps(RobotConfig.with_legs(5).model_dump(mode="json")))
    capsys.readouterr()
    assert main([*args, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: no fixed gait 'two-group' for this 5-legged robot (statically "
                   "stable: three-group, wave)"]  # fmt: skip
    assert not (tmp_path / "x").exists()


def test_train_and_run_take_a_robot_by_its_leg_count(tmp_path):
    """``--legs N`` builds the robot that ``RobotConfig.with_legs`` places: a
    five-legged synthesizer trains, and its checkpoint walks the same five legs."""
    out = tmp_path / "t"
    args = ["train", "--legs", "5", "--seeds", "2", "--sessions", "1", "--steps", "300"]
    assert main([*args, "--out", str(out), "--no-traces"]) == 0
    walk = tmp_path / "w"
    run_args = ["run", "--controller", "synth", "--model", str(out / "model.npz"), "--steps", "300"]
    assert main([*run_args, "--out", str(walk), "--no-plots"]) == 0
    tr = Trace.load(walk / "trace.npz")
    assert tr.legs == RobotConfig.with_legs(5).leg_names and tr.robot == RobotConfig.with_legs(5)
    assert main(["run", "--legs", "8", "--controller", "wave", "--steps", "300",
                 "--out", str(tmp_path / "r"), "--no-plots"]) == 0  # fmt: skip
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["stability_violations"] == 0 and s["distance"] > 0


def test_run_gives_a_manipulator_back_and_switches_rule_bases(tmp_path, capsys):
    """``--return-leg`` gives the manipulator back; ``--leg-switch`` sets the model's
    ``SynthesizerConfig.leg_switch``; both refuse what does not apply in one line."""
    out = tmp_path / "t"
    args = ["train", "--seeds", "1", "--sessions", "1", "--steps", "300"]
    assert main([*args, "--out", str(out), "--no-traces"]) == 0
    run_args = [
        "run",
        "--controller",
        "synth",
        "--model",
        str(out / "model.npz"),
        "--steps",
        "400",
        "--no-plots",
        "--manipulator",
        "L1@50",
        "--return-leg",
        "L1@200",
    ]
    assert main([*run_args, "--leg-switch", "out", "--out", str(tmp_path / "w")]) == 0
    tr = Trace.load(tmp_path / "w" / "trace.npz")
    i = tr.legs.index("L1")
    assert tr.disabled[50:200, i].all() and not tr.disabled[200:, i].any()
    assert tr.config["respreads"][0]["step"] >= 50  # L2 and L3 moved forward after L1 left
    capsys.readouterr()
    bad = [
        (["--leg-switch", "maybe"], "error: unknown --leg-switch 'maybe'"),
        (["--return-leg", "R3@60"], "error: return of R3 at step 60: the leg is not held"),
    ]
    for extra, msg in bad:  # fmt: skip
        assert main([*run_args[:-4], *extra, "--out", str(tmp_path / "x")]) == 2
        assert capsys.readouterr().err.strip().startswith(msg)
    assert not (tmp_path / "x").exists()
