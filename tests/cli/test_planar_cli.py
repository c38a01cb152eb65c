"""``gaitsynth run --path`` and ``--command``: the path's figures in ``--json``, and bad
input refused in one line, exit 2, nothing written."""

import json

import pytest

from gaitsynth.cli import main


def _refused(capsys, args: list[str], names: str) -> None:  # noqa: ANN001
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert names in err[0], err[0]


@pytest.mark.parametrize(
    ("extra", "names"),
    [
        (["--command", "1,0,0"], "beyond reach"),
        (["--command", "0,0,nan"], "finite"),
        (["--command", "0.1,0"], "--command"),
        (["--path", "circle:abc"], "--path"),
        (["--path", "spiral:1"], "spiral"),
        (["--path", "line:1", "--command", "0.1,0,0"], "exclude"),
        (["--path", "line:1", "--disable-leg", "R1"], "every leg"),
    ],
)
def test_bad_planar_input_is_refused_with_nothing_written(tmp_path, capsys, extra, names):
    out = tmp_path / "o"
    _refused(capsys, ["run", "--steps", "5", "--no-plots", "--out", str(out), *extra], names)
    assert not out.exists()


def test_a_file_that_is_not_waypoints_is_refused(tmp_path, capsys):
    bad = tmp_path / "w.txt"
    bad.write_text("0.5 0.5\nnot a point\n")
    out = tmp_path / "o"
    _refused(capsys, ["run", "--path", f"waypoints:{bad}", "--out", str(out)], "line 2")
    assert not out.exists()


def test_path_figures_in_json(tmp_path, capsys):
    way = tmp_path / "w.txt"
    way.write_text("0.6 0\n0.6 0.4\n")
    out = tmp_path / "o"
    args = ["run", "--path", f"waypoints:{way}", "--steps", "900", "--json", "--out", str(out)]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for k in ("path_error_mean_m", "path_error_max_m", "heading_error_mean_deg", "path_done"):
        assert k in summary, k
    assert summary["path_done"] > 0.9, summary
    assert summary["path_error_max_m"] < 0.1, summary
    assert (out / "path.png").exists()


def test_a_path_walks_a_course_that_covers_the_plane(tmp_path, capsys):
    """``--path`` off flat ground: a circle on ``rough-plane`` runs (the feet meet the
    heightfield at their world x and y), its path figures in ``--json``."""
    out = tmp_path / "o"
    args = ["run", "--path", "circle:1.0", "--terrain", "rough-plane", "--terrain-seed", "2",
            "--steps", "300", "--no-plots", "--json", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["terrain"] == "rough-plane", summary
    assert 0 < summary["path_done"] < 1 and summary["path_error_mean_m"] < 0.05, summary
    assert (out / "trace.npz").exists()
