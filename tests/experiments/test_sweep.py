"""Sweeps: grid files, rows, resuming, a real Dask LocalCluster, and a killed run."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
from importlib.resources import files
from pathlib import Path

import pytest

from gaitsynth.cli import main
from gaitsynth.errors import ConfigError, FileFormatError
from gaitsynth.experiments.sweep import load_grid, row_id, sweep

GRID = """
sessions = 1
steps = 120

[[point]]
name = "E"
alpha = 0.15

[product]
alpha = [0.05, 0.3]
reward = ["speed", "margin"]
"""


def _grid(tmp_path, text=GRID):
    p = tmp_path / "grid.toml"
    p.write_text(text)
    return p


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_grid_points_and_products(tmp_path):
    pts = load_grid(_grid(tmp_path))
    assert len(pts) == 1 + 4
    assert pts[0]["name"] == "E" and pts[0]["steps"] == 120 and pts[0]["swing_threshold"] == 0.1
    assert {(p["alpha"], p["reward"]) for p in pts[1:]} == {
        (0.05, "speed"),
        (0.05, "margin"),
        (0.3, "speed"),
        (0.3, "margin"),
    }
    for text, match in (
        ("[[point]]\nbeta = 3\n", "unknown parameter 'beta'"),
        ("[[point]]\nalpha = 'x'\n", "alpha must be float"),
        ("[[point]]\nreward = 'fast'\n", "unknown reward"),
        ("steps = 5\n", "no \\[\\[point\\]\\]"),
        ("[[[", "not valid TOML"),
    ):
        with pytest.raises((ConfigError, FileFormatError), match=match):
            load_grid(_grid(tmp_path, text))


@pytest.mark.slow
def test_sweep_rows_resume_and_dask_agree(tmp_path):
    pts = load_grid(_grid(tmp_path))[:3]
    a = sweep(pts, range(2), tmp_path / "a", executor="processes", workers=2)
    assert len(a) == 6 and len({r["row_id"] for r in a}) == 6
    rows_dir = tmp_path / "a" / "rows"
    stamps = {f.name: f.stat().st_mtime_ns for f in rows_dir.iterdir()}
    again = sweep(pts, range(2), tmp_path / "a", executor="processes", workers=2)
    assert {f.name: f.stat().st_mtime_ns for f in rows_dir.iterdir()} == stamps  # skipped
    assert sorted(r["row_id"] for r in again) == sorted(r["row_id"] for r in a)
    b = sweep(pts, range(2), tmp_path / "b", executor="local-cluster", workers=2)
    key = {r["row_id"]: r for r in a}
    for r in b:  # a real Dask LocalCluster gives the same rows
        assert r == key[r["row_id"]]
    table = _csv(tmp_path / "b" / "results.csv")
    assert len(table) == 6 and {"gait", "mean_speed", "seed", "alpha"} <= set(table[0])


# The killed run: the driver kills itself and its Dask workers (its process group) from
# the sweep's progress callback, right after the KILL_AFTER-th row is written, so the
# kill comes mid-sweep on a machine of any speed.
KILL_AFTER = 3
KILLED_SWEEP = """
import os, signal, sys
from pathlib import Path
from gaitsynth.experiments.sweep import load_grid, sweep

def kill_after(done, total):
    if done >= {k}:
        os.killpg(0, signal.SIGKILL)

sweep(load_grid(sys.argv[1]), range(4), Path(sys.argv[2]), executor="local-cluster",
      workers=2, progress=kill_after)
"""


@pytest.mark.slow
def test_killed_sweep_resumes_with_every_row_once(tmp_path):
    grid = _grid(tmp_path)
    out = tmp_path / "s"
    code = KILLED_SWEEP.format(k=KILL_AFTER)
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(grid), str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    _, err = proc.communicate(timeout=600)  # a guard against a hang, not the thing tested
    assert proc.returncode == -signal.SIGKILL, err.decode()[-2000:]
    rows_dir = out / "rows"
    before = {f.name: f.read_text() for f in rows_dir.glob("*.json")}
    assert len(before) == KILL_AFTER  # the rows finished before the kill, 17 still to do
    assert not list(rows_dir.glob("*.tmp"))  # no half-written row is visible as a row
    args = ["sweep", "--grid", str(grid), "--seeds", "4", "--out", str(out)]
    assert main([*args, "--local-cluster", "2"]) == 0
    after = {f.name: f.read_text() for f in rows_dir.glob("*.json")}
    assert len(after) == 20
    assert all(after[k] == v for k, v in before.items())  # finished rows kept as they were
    table = _csv(out / "results.csv")
    ids = [r["row_id"] for r in table]
    assert len(ids) == 20 == len(set(ids))
    pts = load_grid(grid)
    assert set(ids) == {row_id(p, s) for p in pts for s in range(4)}


def test_sweep_bad_options(tmp_path, capsys):
    assert main(["sweep", "--grid", str(tmp_path / "none.toml"), "--out", str(tmp_path)]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["sweep", "--grid", "fig5_1", "--seeds", "0", "--out", str(tmp_path)]) == 2
    assert (
        main(
            [
                "sweep",
                "--grid",
                "fig5_1",
                "--scheduler",
                "tcp://x:1",
                "--local-cluster",
                "2",
                "--out",
                str(tmp_path),
            ]
        )
        == 2
    )
    fig5_1 = load_grid(Path(str(files("gaitsynth") / "data" / "fig5_1.toml")))
    assert [p["name"] for p in fig5_1] == ["A", "B", "C", "D", "E"]
    assert [(p["alpha"], p["swing_threshold"], p["stance_threshold"]) for p in fig5_1] == [
        (0.5, 0.5, -0.5),
        (0.01, 0.3, -0.3),
        (0.15, 0.5, -0.1),
        (0.15, 0.1, -0.5),
        (0.15, 0.1, -0.1),
    ]
