"""``gaitsynth terrain`` (layouts, height grids, --from) and heightfield files given to
``run``, ``physics`` and ``terrain --from``: a bad one ends in one line naming the
problem, exit 2 and nothing written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitsynth.cli import main
from gaitsynth.fileio import save_npz
from gaitsynth.robot.terrain import GRID_FORMAT, Terrain, generate_rough_terrain, rough_plane


def _refused(capsys, args: list[str], names: str) -> str:
    """``args`` exit 2 with one stderr line that starts with error: and names ``names``."""
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert names in err[0], err[0]
    return err[0]


# ----- gaitsynth terrain --------------------------------------------------------------------


def test_plane_layout_with_a_grid_writes_the_course_its_grid_and_a_map(tmp_path, capsys):
    out = tmp_path / "plane"
    assert main(["terrain", "--layout", "plane", "--terrain-seed", "3", "--cell", "0.05",
                 "--out", str(out)]) == 0  # fmt: skip
    assert sorted(p.name for p in out.iterdir()) == ["terrain.npz", "terrain.png", "terrain.toml"]
    course, grid = Terrain.load(out / "terrain.toml"), Terrain.load(out / "terrain.npz")
    assert course == rough_plane(3)  # the course of --terrain rough-plane --terrain-seed 3
    assert grid == rough_plane(3).to_grid(0.05, 1.0)
    assert grid.grid.heights.shape == (40, 360) and grid.grid.origin == (0.0, -1.0)
    said = capsys.readouterr().out
    assert "terrain.toml: 32 segments" in said and "terrain.npz: 360 x 40 cells of 0.05 m" in said


def test_tracks_layout_is_the_thesis_course_and_half_width_sets_the_grid(tmp_path):
    out = tmp_path / "tracks"
    assert main(["terrain", "--terrain-seed", "4", "--cell", "0.1", "--half-width", "0.3",
                 "--out", str(out), "--no-plots"]) == 0  # fmt: skip
    assert sorted(p.name for p in out.iterdir()) == ["terrain.npz", "terrain.toml"]
    assert Terrain.load(out / "terrain.toml") == generate_rough_terrain(4)
    g = Terrain.load(out / "terrain.npz").grid
    assert g.heights.shape == (6, 180) and g.origin == (0.0, -0.3)


def test_from_a_file_grids_it_or_draws_it(tmp_path):
    src = rough_plane(8).save(tmp_path / "course.toml")
    out = tmp_path / "a"
    assert main(["terrain", "--from", str(src), "--cell", "0.2", "--out", str(out)]) == 0
    assert Terrain.load(out / "terrain.npz") == rough_plane(8).to_grid(0.2)
    assert Terrain.load(out / "terrain.toml") == rough_plane(8)
    again = tmp_path / "b"  # a grid file: written as it is, and drawn
    assert main(["terrain", "--from", str(out / "terrain.npz"), "--out", str(again)]) == 0
    assert sorted(p.name for p in again.iterdir()) == ["terrain.npz", "terrain.png"]
    assert Terrain.load(again / "terrain.npz") == Terrain.load(out / "terrain.npz")


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--cell", "0"], "--cell must be in (0, 10] m, got 0"),
        (["--cell", "-0.1"], "--cell must be in (0, 10] m, got -0.1"),
        (["--cell", "nan"], "--cell must be in (0, 10] m, got nan"),
        (["--cell", "inf"], "--cell must be in (0, 10] m, got inf"),
        (["--cell", "11"], "--cell must be in (0, 10] m, got 11"),
        (["--cell", "0.0001"], "cells, over the 20,000,000 allowed: take a larger cell"),
        (["--cell", "1e-300"], "over the 20,000,000 allowed"),
        (["--cell", "0.1", "--half-width", "0"], "--half-width must be in (0, 1000] m, got 0"),
        (["--cell", "0.1", "--half-width", "nan"], "--half-width must be in (0, 1000] m"),
        (["--half-width", "0.5"], "--half-width is the height grid's extent: it goes with --cell"),
        (["--layout", "ring"], "unknown --layout 'ring' (expected tracks or plane)"),
        (["--from", "no-such.npz"], "heightfield file no-such.npz: no such file"),
        (["--from", "no-such.toml"], "terrain file no-such.toml: no such file"),
        (["--from", "c.toml", "--terrain-seed", "2"], "--terrain-seed makes a course and --from"),
        (["--from", "c.toml", "--layout", "plane"], "--layout makes a course and --from"),
    ],
)
def test_bad_terrain_options_are_refused_and_nothing_is_written(tmp_path, capsys, args, names):
    out = tmp_path / "o"
    _refused(capsys, ["terrain", *args, "--out", str(out)], names)
    assert not out.exists()


# ----- bad heightfield files, for run and physics ---------------------------------------------


def _good() -> dict[str, np.ndarray]:
    return generate_rough_terrain(2).to_grid(0.1, 0.5).grid_arrays()


def _with(**change) -> dict[str, np.ndarray]:
    data = _good()
    for k, v in change.items():
        if v is None:
            del data[k]
        else:
            data[k] = v
    return data


def _nan() -> np.ndarray:
    h = _good()["heights"].copy()
    h[3, 7] = np.nan
    return h


def _inf() -> np.ndarray:
    h = _good()["heights"].copy()
    h[0, 0] = -np.inf
    return h


BAD = {
    "nan": (_with(heights=_nan()), "heights hold 1 values that are not finite (first at row 3, "
            "column 7: nan); a hole is a depth (>= -1.0 m), not NaN"),  # fmt: skip
    "inf": (_with(heights=_inf()), "not finite (first at row 0, column 0: -inf)"),
    "format": (_with(format=np.array("gaitsynth-heightfield/0")),
               f"format must be {GRID_FORMAT!r}, got 'gaitsynth-heightfield/0'"),  # fmt: skip
    "no format": (_with(format=None), "format must be"),
    "1-D": (_with(heights=np.zeros(10)), "heights must be a 2-D array"),
    "3-D": (_with(heights=np.zeros((2, 3, 4))), "heights must be a 2-D array"),
    "empty": (_with(heights=np.zeros((0, 4))), "heights must be a 2-D array"),
    "text": (_with(heights=np.array([["a", "b"]])), "heights must be real numbers"),
    "too deep": (_with(heights=np.full((3, 3), -2.0)), "heights must lie in [-1.0, 1.0] m"),
    "too high": (_with(heights=np.full((3, 3), 5.0)), "got 5 .. 5"),
    "no heights": (_with(heights=None), "no 'heights' array"),
    "no cell": (_with(cell=None), "no 'cell' array"),
    "no origin": (_with(origin=None), "no 'origin' array"),
    "bad cell": (_with(cell=np.array(-0.1)), "cell"),
    "nan origin": (_with(origin=np.array([np.nan, 0.0])), "origin must be finite"),
    "unknown": (_with(colour=np.zeros(3)), "unknown arrays ['colour']"),
}


def _bad_file(tmp_path: Path, case: str) -> Path:
    if case == "truncated":
        good = save_npz(tmp_path / "good.npz", _good())
        path = tmp_path / "bad.npz"
        path.write_bytes(good.read_bytes()[:200])
        return path
    return save_npz(tmp_path / "bad.npz", BAD[case][0])


@pytest.mark.parametrize("command", ["run", "physics", "terrain"])
@pytest.mark.parametrize("case", [*BAD, "truncated"])
def test_a_bad_heightfield_file_is_refused_in_one_line(tmp_path, capsys, command, case):
    if command == "physics":
        pytest.importorskip("mujoco")  # the physics extra: without it physics says so first
    path = _bad_file(tmp_path, case)
    out = tmp_path / "o"
    names = "not a readable .npz file" if case == "truncated" else BAD[case][1]
    args = (["terrain", "--from", str(path), "--cell", "0.1"] if command == "terrain"
            else [command, "--terrain", str(path), "--steps", "3"])  # fmt: skip
    line = _refused(capsys, [*args, "--out", str(out)], names)
    assert f"heightfield file {path}" in line  # the file named
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["bad.npz", *(["good.npz"] if case == "truncated" else [])])  # fmt: skip


def test_a_good_heightfield_file_loads_as_written(tmp_path):
    path = save_npz(tmp_path / "good.npz", _good())
    assert Terrain.load(path) == generate_rough_terrain(2).to_grid(0.1, 0.5)
