"""Sweeps: grid files, rows, resuming, a real Dask LocalCluster, and a killed run."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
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


def test_killed_sweep_resumes_with_every_row_once(tmp_path):
    grid = _grid(tmp_path, GRID.replace("steps = 120", "steps = 400"))
    out = tmp_path / "s"
    args = ["sweep", "--grid", str(grid), "--seeds", "4", "--out", str(out)]
    args += ["--local-cluster", "2"]
    cmd = [sys.executable, "-m", "gaitsynth", *args]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    rows_dir = out / "rows"
    deadline = time.time() + 120
    while time.time() < deadline:
        if rows_dir.exists() and len(list(rows_dir.glob("*.json"))) >= 3:
            break
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)  # the driver and its workers, mid-sweep
    proc.wait(timeout=30)
    before = {f.name: f.read_text() for f in rows_dir.glob("*.json")}
    assert 3 <= len(before) < 20
    assert not list(rows_dir.glob("*.tmp"))  # no half-written row is visible as a row
    assert main(args) == 0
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
