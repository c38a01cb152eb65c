"""Bad input everywhere: non-finite and absurd numbers in options, configs and files end
in one line ``error: ...`` naming the problem, exit 2 and nothing written; generated
terrain files and option values either run or are refused so, never a traceback."""

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from gaitsynth.cli import main
from gaitsynth.errors import FileFormatError
from gaitsynth.fileio import read_npz, save_npz
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.terrain import SEGMENT_KINDS, Terrain
from gaitsynth.synth.synthesizer import SynthesizerConfig
from gaitsynth.trace import Trace


def _refused(capsys, args: list[str], names: str) -> None:
    """``args`` exit 2 with one stderr line that starts with error: and names ``names``."""
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert names in err[0], err[0]


@pytest.mark.parametrize(
    ("option", "value", "names"),
    [
        ("--alpha", "nan", "alpha"),
        ("--alpha", "inf", "alpha"),
        ("--swing-threshold", "nan", "swing_threshold"),
        ("--stance-threshold", "nan", "stance_threshold"),
        ("--stance-threshold", "-inf", "stance_threshold"),
        ("--cm-bound", "inf", "cm_bound"),
        ("--swing-threshold", "7", "swing_threshold"),
        ("--steps", "99999999999999999999", "--steps"),
        ("--sessions", "99999999999999999999", "--sessions"),
        ("--seeds", "100000000000", "--seeds"),
        ("--seed", "99999999999999999999999", "--seed"),
        ("--lift", "together", "--lift"),
    ],
)
def test_train_refuses_non_finite_and_absurd_options(tmp_path, capsys, option, value, names):
    out = tmp_path / "o"
    _refused(
        capsys,
        ["train", "--steps", "5", "--sessions", "1", option, value, "--out", str(out)],
        names,
    )
    assert not out.exists()


def test_recording_more_than_the_memory_holds_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "o"
    _refused(capsys, ["run", "--steps", "100000000", "--out", str(out)], "GiB")
    assert not out.exists()


@pytest.mark.parametrize(
    ("field", "value", "names"),
    [
        ("height", math.nan, "height"),
        ("height", math.inf, "height"),
        ("height", -5.0, "height"),
        ("length", 1e300, "length"),
        ("x", -1.0, "x"),
        ("x", 19.9, "ends past"),
    ],
)
def test_terrain_files_with_bad_segments_are_refused(tmp_path, capsys, field, value, names):
    seg = {"kind": "bump_low", "x": 3.0, "length": 0.2, "height": 0.02, field: value}
    path = tmp_path / "t.toml"
    path.write_text(_terrain_toml({"length": 20.0}, [seg]))
    out = tmp_path / "o"
    _refused(capsys, ["run", "--terrain", str(path), "--steps", "3", "--out", str(out)], names)
    assert not out.exists()


def test_configs_refuse_non_finite_numbers_by_field():
    for build, field in (
        (lambda: RobotConfig(stroke=math.nan), "stroke"),
        (lambda: RobotConfig(femur=1e9), "femur"),
        (lambda: SimulatorConfig(dt=math.inf), "dt"),
        (lambda: SynthesizerConfig(cm_bound=math.nan), "cm_bound"),
    ):
        with pytest.raises(ValueError, match=field):
            build()


def test_checkpoints_and_traces_with_non_finite_arrays_are_refused(tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["train", "--steps", "20", "--sessions", "1", "--out", str(out)]) == 0
    ckpt = read_npz(out / "model.npz", "checkpoint")
    ckpt["consequents"] = ckpt["consequents"].copy()
    ckpt["consequents"][0, 0, 0, 0] = np.nan
    save_npz(tmp_path / "bad.npz", ckpt)
    _refused(
        capsys,
        [
            "run",
            "--controller",
            "synth",
            "--model",
            str(tmp_path / "bad.npz"),
            "--steps",
            "3",
            "--out",
            str(tmp_path / "r"),
        ],
        "non-finite",
    )
    raw = read_npz(out / "seed0" / "session0.npz", "trace")
    raw["tip"] = raw["tip"].copy()
    raw["tip"][3, 0, 0] = np.inf
    save_npz(tmp_path / "bad_trace.npz", raw)
    with pytest.raises(FileFormatError, match="array tip has non-finite values"):
        Trace.load(tmp_path / "bad_trace.npz")
    Trace.load(out / "seed0" / "session0.npz")  # the good one loads


def test_output_paths_that_cannot_be_written_are_refused_in_one_line(tmp_path, capsys):
    taken = tmp_path / "taken"
    taken.write_text("a file, not a folder\n")
    run = ["run", "--steps", "3", "--no-plots", "--out"]
    is_a_file = f"'--out': dir '{taken}' is a file"  # refused as the options are read
    _refused(capsys, [*run, str(taken)], is_a_file)
    _refused(capsys, ["train", "--steps", "5", "--sessions", "1", "--out", str(taken)], is_a_file)
    _refused(capsys, ["terrain", "--terrain-seed", "1", "--out", str(taken)], is_a_file)
    _refused(capsys, ["render", str(taken), "--out", str(taken)], is_a_file)
    assert taken.read_text() == "a file, not a folder\n"
    assert [p.name for p in tmp_path.iterdir()] == ["taken"]  # no temporary file left


def test_a_file_that_is_no_npz_and_a_model_for_a_fixed_gait_are_refused(tmp_path, capsys):
    text = tmp_path / "model.npz"
    text.write_text('{"not": "an npz"}\n')
    walk = ["run", "--steps", "3", "--out", str(tmp_path / "o")]
    _refused(capsys, [*walk, "--controller", "synth", "--model", str(text)],
             f"checkpoint {text}: not a readable .npz file (no zip archive")  # fmt: skip
    _refused(capsys, [*walk, "--controller", "tripod", "--model", str(text)],
             "--model applies to --controller synth")  # fmt: skip
    with pytest.raises(FileFormatError, match="no zip archive"):
        Trace.load(text)
    assert not (tmp_path / "o").exists()


# ----- generated input ----------------------------------------------------------------------


def _toml_value(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return (
            "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
        )
    return str(v)


def _terrain_toml(top: dict, segments: list[dict]) -> str:
    lines = ['format = "gaitsynth-terrain/1"']
    lines += [f"{k} = {_toml_value(v)}" for k, v in top.items()]
    for s in segments:
        lines += ["", "[[segment]]"] + [f"{k} = {_toml_value(v)}" for k, v in s.items()]
    return "\n".join(lines) + "\n"


numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-2.0, 25.0),
    st.integers(-10, 10**30),
    st.sampled_from(["x", ""]),
)
segments = st.fixed_dictionaries(
    {
        "kind": st.one_of(st.sampled_from(SEGMENT_KINDS), st.text(max_size=5)),
        "x": numbers,
        "length": numbers,
        "height": st.one_of(numbers, st.floats(-1.0, 0.1)),
    },
    optional={"side": st.sampled_from(["left", "right", "both", "up"]), "extra": numbers},
)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    length=st.one_of(numbers, st.floats(1.0, 30.0)),
    segs=st.lists(segments, max_size=3),
    rough=st.booleans(),
)
@example(
    length=20.0, segs=[{"kind": "bump_low", "x": 3.0, "length": 0.2, "height": 0.02}], rough=False
)  # one that runs, whatever the draw
def test_generated_terrain_files_run_or_are_refused_in_one_line(
    tmp_path, capsys, length, segs, rough
):
    top = {"name": "gen", "length": length}
    if rough:
        top |= {"rough_start": 1.0, "rough_end": 5.0}
    path = Path(tempfile.mkdtemp(dir=tmp_path)) / "gen.toml"
    path.write_text(_terrain_toml(top, segs))
    capsys.readouterr()
    rc = main(
        [
            "run",
            "--terrain",
            str(path),
            "--steps",
            "3",
            "--out",
            str(path.parent / "o"),
            "--no-plots",
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert rc in (0, 2)
    if rc == 2:
        assert len(err) == 1 and err[0].startswith("error: "), err
    else:
        Terrain.load(path)  # what ran is a valid course


floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-3.0, 3.0))
counts = st.one_of(st.integers(-3, 6), st.integers(10**8, 10**25))


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(alpha=floats, t21=floats, t_21=floats, bound=floats, steps=counts, sessions=counts)
@example(alpha=0.15, t21=0.1, t_21=-0.1, bound=0.05, steps=3, sessions=1)  # one that runs
def test_generated_train_options_run_or_are_refused_in_one_line(
    tmp_path, capsys, alpha, t21, t_21, bound, steps, sessions
):
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "o"
    args = [
        "train",
        "--alpha",
        repr(alpha),
        "--swing-threshold",
        repr(t21),
        "--stance-threshold",
        repr(t_21),
        "--cm-bound",
        repr(bound),
        "--steps",
        str(steps),
        "--sessions",
        str(sessions),
        "--out",
        str(out),
        "--no-traces",
    ]
    capsys.readouterr()
    rc = main(args)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc in (0, 2)
    if rc == 2:
        assert len(err) == 1 and err[0].startswith("error: "), err
        assert not (out / "model.npz").exists()
    else:
        assert all(math.isfinite(v) for v in (alpha, t21, t_21, bound))
