"""``gaitsynth physics --path`` and ``--command``: the plan walks from MuJoCo's measured
pose in the plane and the physical body follows the path (docs/decisions/heading-hold.md);
bad input refused in one line, exit 2, nothing written."""

import json

import pytest

from gaitsynth.cli import main

pytest.importorskip("mujoco")


def test_the_physical_body_follows_a_circle(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["physics", "--path", "circle:1.0", "--steps", "400", "--no-plots", "--json",
            "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    got = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert not got["fell"], got
    # the figures are MuJoCo's measured pose: the straight walk's hold, steering the
    # body back to y = 0, keeps |y| near 1 cm over these steps (0.012 m, seen)
    assert got["max_abs_y_m"] > 0.3, got
    assert got["path_error_mean_m"] <= 0.02, got
    assert got["path_error_max_m"] <= 0.05, got
    assert got["path_done"] > 0.1, got
    assert (out / "trace.npz").exists()


@pytest.mark.parametrize(
    ("extra", "names"),
    [
        (["--command", "1,0,0"], "beyond reach"),
        (["--command", "0.1,0"], "--command"),
        (["--path", "spiral:1"], "spiral"),
        (["--path", "line:1", "--command", "0.1,0,0"], "exclude"),
        (["--path", "line:1", "--disable-leg", "R1"], "every leg"),
    ],
)
def test_bad_planar_physics_input_is_refused_with_nothing_written(tmp_path, capsys, extra,
                                                                  names):  # fmt: skip
    out = tmp_path / "o"
    assert main(["physics", "--steps", "5", "--no-plots", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert names in err[0], err[0]
    assert not out.exists()
