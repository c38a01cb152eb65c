"""Tests of gaitsynth.viz.plots: the figures show the trace's data, files are written right."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.trace import Trace
from gaitsynth.viz.plots import (
    cm_plot,
    gait_diagram,
    save_figure,
    save_run_plots,
    speed_plot,
    tip_x_plot,
    tip_xz_plot,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
LOST_LEG, LOST_STEP = "L2", 250


@pytest.fixture(scope="module")
def flat() -> Trace:
    return run(Simulator(), FixedGaitController("tripod"), 400).traces[0]


@pytest.fixture(scope="module")
def lost_leg() -> Trace:
    sim = Simulator(events=(LegEvent(leg=LOST_LEG, step=LOST_STEP),))
    return run(sim, FixedGaitController("tripod"), 400).traces[0]


@pytest.fixture(scope="module")
def rough() -> Trace:
    # 700 steps: the tripod walks into the pits at x ~ 5.1 (right) and 5.4 (left) m.
    sim = Simulator(terrain=generate_rough_terrain(3), config=SimulatorConfig(posture="lowered"))
    return run(sim, FixedGaitController("tripod"), 700).traces[0]


def _by_gid(fig: Figure, gid: str) -> list:
    return [a for a in fig.findobj() if a.get_gid() == gid]


def _one(fig: Figure, gid: str):
    found = _by_gid(fig, gid)
    assert len(found) == 1, f"expected one artist with gid {gid!r}, found {len(found)}"
    return found[0]


def _bars(coll: PolyCollection) -> list[tuple[float, float, float, float]]:
    """(x0, x1, y0, y1) of each bar of a broken_barh collection."""
    out = []
    for path in coll.get_paths():
        v = path.vertices
        out.append((v[:, 0].min(), v[:, 0].max(), v[:, 1].min(), v[:, 1].max()))
    return out


def _covered(bars: list[tuple[float, float, float, float]], times: np.ndarray) -> np.ndarray:
    inside = np.zeros(times.shape, dtype=bool)
    for x0, x1, _, _ in bars:
        inside |= (times > x0) & (times < x1)
    return inside


# ----- gait diagram -----------------------------------------------------------------------
def test_gait_diagram_rows_top_to_bottom_l1_to_r3(flat: Trace) -> None:
    fig = gait_diagram(flat)
    (ax,) = fig.axes
    labels = {t.get_text(): y for t, y in zip(ax.get_yticklabels(), ax.get_yticks(), strict=True)}
    top_to_bottom = sorted(labels, key=lambda name: -labels[name])
    assert top_to_bottom == ["L1", "L2", "L3", "R1", "R2", "R3"]
    for name, y in labels.items():
        bars = _bars(_one(fig, f"swing:{name}"))
        assert bars, f"{name} never swings in a tripod run"
        for _, _, y0, y1 in bars:  # each leg's bars sit on its own labelled row
            assert y0 < y < y1
            assert y1 - y0 < 1.0


def test_gait_diagram_bars_are_the_swing_steps(flat: Trace) -> None:
    fig = gait_diagram(flat)
    mid = flat.t - flat.dt / 2  # the middle of each step's interval
    for i, name in enumerate(flat.legs):
        swing = np.isin(flat.modes[:, i], (1, 2))
        bars = _bars(_one(fig, f"swing:{name}"))
        total = sum(x1 - x0 for x0, x1, _, _ in bars)
        assert total == pytest.approx(swing.sum() * flat.dt)
        np.testing.assert_array_equal(_covered(bars, mid), swing)
        assert _bars(_one(fig, f"off:{name}")) == []  # no leg leaves the gait here


def test_gait_diagram_marks_lost_leg_out_of_gait(lost_leg: Trace) -> None:
    i = lost_leg.legs.index(LOST_LEG)
    assert lost_leg.disabled[LOST_STEP:, i].all() and not lost_leg.disabled[:LOST_STEP, i].any()
    fig = gait_diagram(lost_leg)
    mid = lost_leg.t - lost_leg.dt / 2
    off = _bars(_one(fig, f"off:{LOST_LEG}"))
    np.testing.assert_array_equal(_covered(off, mid), lost_leg.disabled[:, i])
    swing = _bars(_one(fig, f"swing:{LOST_LEG}"))
    assert max(x1 for x0, x1, _, _ in swing) <= LOST_STEP * lost_leg.dt + 1e-9
    assert _one(fig, f"off:{LOST_LEG}").get_hatch()
    (ax,) = fig.axes
    assert "out of gait" in [t.get_text() for t in ax.get_legend().get_texts()]


def test_gait_diagram_window(flat: Trace) -> None:
    fig = gait_diagram(flat, start=100, stop=200)
    (ax,) = fig.axes
    assert ax.get_xlim() == pytest.approx((100 * flat.dt, 200 * flat.dt))
    for i, name in enumerate(flat.legs):
        bars = _bars(_one(fig, f"swing:{name}"))
        total = sum(x1 - x0 for x0, x1, _, _ in bars)
        assert total == pytest.approx(np.isin(flat.modes[100:200, i], (1, 2)).sum() * flat.dt)
        assert all(
            100 * flat.dt - 1e-9 <= x0 and x1 <= 200 * flat.dt + 1e-9 for x0, x1, _, _ in bars
        )


@pytest.mark.parametrize("start, stop", [(50, 50), (300, 100), (-1, None), (400, None)])
def test_empty_or_negative_window_raises(flat: Trace, start: int, stop: int | None) -> None:
    for make in (gait_diagram, speed_plot, cm_plot, tip_x_plot, tip_xz_plot):
        with pytest.raises(ValueError, match="window|>= 0"):
            make(flat, start, stop)


# ----- speed and Cm -------------------------------------------------------------------------
@pytest.mark.parametrize("make, key", [(speed_plot, "speed"), (cm_plot, "cm")])
def test_series_plots_show_the_trace(flat: Trace, make, key: str) -> None:
    fig = make(flat, 20, 300)
    line: Line2D = _one(fig, key)
    np.testing.assert_array_equal(line.get_xdata(), flat.t[20:300])
    np.testing.assert_array_equal(line.get_ydata(), getattr(flat, key)[20:300])
    assert line.get_drawstyle() == "steps-pre"  # value held over each step's interval
    (ax,) = fig.axes
    assert ("(m/s)" if key == "speed" else "(m)") in ax.get_ylabel()
    assert ax.get_xlabel() == "time (s)"
    lo, hi = ax.get_ylim()
    assert lo == 0.0 and hi > getattr(flat, key)[20:300].max()


def test_reference_lines(flat: Trace) -> None:
    mean = _one(speed_plot(flat), "speed_mean")
    assert mean.get_ydata()[0] == pytest.approx(flat.speed.mean())
    assert 0 < flat.speed.mean() < 0.2  # the tripod stops while its legs descend
    cm_max = _one(cm_plot(flat), "cm_max")
    assert cm_max.get_ydata()[0] == pytest.approx(flat.robot.stroke)


# ----- tip x ---------------------------------------------------------------------------------
def test_tip_x_plot_layout_and_data(flat: Trace) -> None:
    fig = tip_x_plot(flat)
    axes: list[Axes] = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 6
    grid = {}
    for ax in axes:
        spec = ax.get_subplotspec()
        grid[(spec.rowspan.start, spec.colspan.start)] = ax.get_title()
    assert grid == {
        (0, 0): "R1",
        (0, 1): "R2",
        (0, 2): "R3",
        (1, 0): "L1",
        (1, 1): "L2",
        (1, 2): "L3",
    }
    half = flat.robot.stroke / 2
    for ax in axes:
        name = ax.get_title()
        i = flat.legs.index(name)
        (line,) = [ln for ln in ax.lines if ln.get_gid() == f"tip_x:{name}"]
        np.testing.assert_array_equal(line.get_xdata(), flat.t)
        np.testing.assert_array_equal(line.get_ydata(), flat.tip[:, i, 0])
        lo, hi = ax.get_ylim()
        assert -half - 0.1 * half < lo < -half and half < hi < half + 0.1 * half
        assert ax.get_ylim() == axes[0].get_ylim() and ax.get_xlim() == axes[0].get_xlim()


def test_tip_x_plot_window(flat: Trace) -> None:
    fig = tip_x_plot(flat, start=30, stop=90)
    line = _one(fig, "tip_x:L3")
    np.testing.assert_array_equal(line.get_ydata(), flat.tip[30:90, flat.legs.index("L3"), 0])


# ----- tip x-z -------------------------------------------------------------------------------
def test_tip_xz_paths_are_world_positions(rough: Trace) -> None:
    fig = tip_xz_plot(rough)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["left legs", "right legs"]
    robot = rough.robot
    z0 = robot.leg_origin_z("lowered")
    zmin = np.inf
    for ax, names in zip(axes, (["L1", "L2", "L3"], ["R1", "R2", "R3"]), strict=True):
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert all(n in legend for n in names)
        for name in names:
            i = rough.legs.index(name)
            (line,) = [ln for ln in ax.lines if ln.get_gid() == f"tip_xz:{name}"]
            wx = rough.body_x + robot.foot_xy_offset()[i, 0] + rough.tip[:, i, 0]
            wz = z0 + rough.tip[:, i, 2]
            np.testing.assert_allclose(line.get_xdata(), wx)
            np.testing.assert_allclose(line.get_ydata(), wz)
            zmin = min(zmin, wz.min())
    assert axes[0].get_ylim()[0] == pytest.approx(zmin - 0.1)


def test_tip_xz_ground_profile_with_pit_notch(rough: Trace) -> None:
    fig = tip_xz_plot(rough)
    for ax, side in zip(fig.axes, ("left", "right"), strict=True):
        edge: Line2D = _one(fig, f"ground_edge:{side}")
        assert edge in ax.lines
        gx, gz = np.asarray(edge.get_xdata()), np.asarray(edge.get_ydata())
        assert np.all(np.diff(gx) >= 0)
        flat_parts = np.flatnonzero(np.diff(gx) > 0)  # horizontal pieces of the outline
        mids = (gx[flat_parts] + gx[flat_parts + 1]) / 2
        expect = rough.terrain.height(mids, np.full(mids.shape, side == "left"))
        np.testing.assert_allclose(gz[flat_parts], expect)
        np.testing.assert_allclose(gz[flat_parts + 1], expect)
        # the -1 m pit of this side lies in view, reaching below the view's bottom
        assert gz.min() == -1.0 and ax.get_ylim()[0] > -1.0
        fill = _one(fig, f"ground:{side}")
        verts = np.concatenate([p.vertices for p in fill.get_paths()])
        assert verts[:, 1].min() < ax.get_ylim()[0]  # filled down past the view's bottom
    left_edge = _one(fig, "ground_edge:left")
    right_edge = _one(fig, "ground_edge:right")
    assert not np.array_equal(left_edge.get_ydata(), right_edge.get_ydata())


# ----- files ---------------------------------------------------------------------------------
def test_save_figure_png_and_svg(flat: Trace, tmp_path: Path) -> None:
    fig = speed_plot(flat)
    png = save_figure(fig, tmp_path / "a.png")
    assert png == tmp_path / "a.png"
    assert png.read_bytes().startswith(PNG_SIGNATURE)
    svg = save_figure(fig, tmp_path / "sub" / "a.SVG")
    root = ET.fromstring(svg.read_bytes())
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.SVG", "a.png", "sub"]  # no temps


def test_save_figure_replaces_existing_file(flat: Trace, tmp_path: Path) -> None:
    target = tmp_path / "cm.png"
    target.write_bytes(b"old")
    save_figure(cm_plot(flat), target)
    assert target.read_bytes().startswith(PNG_SIGNATURE)


@pytest.mark.parametrize("name", ["a.jpg", "a.pdf", "a", "a.png.txt"])
def test_save_figure_bad_suffix(flat: Trace, tmp_path: Path, name: str) -> None:
    with pytest.raises(ValueError, match=r"\.png or \.svg") as info:
        save_figure(cm_plot(flat), tmp_path / name)
    assert "\n" not in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_save_run_plots_writes_ten_files(flat: Trace, tmp_path: Path) -> None:
    paths = save_run_plots(flat, tmp_path / "out")
    stems = ["gait", "speed", "cm", "tip_x", "tip_xz"]
    assert [p.name for p in paths] == [f"{s}.{f}" for s in stems for f in ("png", "svg")]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(p.name for p in paths)
    for p in paths:
        data = p.read_bytes()
        if p.suffix == ".png":
            assert data.startswith(PNG_SIGNATURE)
        else:
            assert ET.fromstring(data).tag.endswith("svg")


def test_save_run_plots_formats(flat: Trace, tmp_path: Path) -> None:
    paths = save_run_plots(flat, tmp_path, formats=("png",), start=0, stop=120)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["gait.png", "speed.png", "cm.png", "tip_x.png", "tip_xz.png"]
    )
    assert len(paths) == 5
    with pytest.raises(ValueError, match="format"):
        save_run_plots(flat, tmp_path / "bad", formats=("png", "jpeg"))
    assert not (tmp_path / "bad").exists()
