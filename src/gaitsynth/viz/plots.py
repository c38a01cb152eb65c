"""Figures of a recorded run (a :class:`~gaitsynth.trace.Trace`), as in the thesis.

=====================  ==============================================================
function               reproduces
=====================  ==============================================================
``gait_diagram``       Fig. 2.2: gait diagram, swing phases as black bars per leg
``speed_plot``         body speed v_B over time (the speed curves of chapter 5)
``cm_plot``            critical margin Cm over time (section 5.2)
``tip_x_plot``         Fig. 5.5: tip x in the leg frames over time, one panel per leg
``tip_xz_plot``        Fig. 5.6: tip paths in world x-z over the ground profile
``path_plot``          (ours) a planar walk top-down: the path walked, the commanded one
=====================  ==============================================================

Every function takes an optional window of steps ``start`` (inclusive) and ``stop``
(exclusive, default: the end of the run) and returns a :class:`matplotlib.figure.Figure`
built without pyplot, so no global state or GUI backend is touched.  Step k of a trace
covers the time interval ``(t[k] - dt, t[k]]``: per-step quantities (modes, speed, Cm)
are drawn over that interval, end-of-step quantities (tip positions) at ``t[k]``.

``save_figure`` writes a figure as PNG or SVG (by suffix) atomically and
``save_run_plots`` writes all five figures of a run into a folder (and the path's of a
planar walk).
"""

from __future__ import annotations

import io
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from gaitsynth.analysis import runs_of
from gaitsynth.fileio import atomic_write_bytes
from gaitsynth.robot.terrain import Terrain
from gaitsynth.trace import Trace

#: File name stems written by :func:`save_run_plots`, in order.
RUN_PLOTS: tuple[str, ...] = ("gait", "speed", "cm", "tip_x", "tip_xz")
#: Figure formats :func:`save_figure` knows, by file suffix.
FORMATS: tuple[str, ...] = ("png", "svg")
#: How far below the lowest tip the x-z view ends, m (deeper holes show as notches).
XZ_DEPTH_BELOW_TIPS = 0.1

_SWING_COLOR = "black"
_OFF_FACE = "0.8"
_OFF_EDGE = "0.45"
_DPI = 120


# ----- helpers ------------------------------------------------------------------------------
def _window(trace: Trace, start: int, stop: int | None) -> slice:
    """The steps [start, stop) as a slice; ValueError if the window is empty."""
    n = trace.steps
    stop = n if stop is None else min(int(stop), n)
    start = int(start)
    if start < 0 or stop < 0:
        raise ValueError(f"start and stop must be >= 0, got start={start}, stop={stop}")
    if start >= stop:
        raise ValueError(f"empty time window: steps [{start}, {stop}) of a trace with {n} steps")
    return slice(start, stop)


def _time_limits(trace: Trace, w: slice) -> tuple[float, float]:
    """Start and end time (s) of the steps in window w."""
    return float(trace.t[w.start] - trace.dt), float(trace.t[w.stop - 1])


def _side_order(trace: Trace) -> tuple[list[int], list[int]]:
    """Leg indices of the left and the right legs, each in trace order."""
    sides = trace.robot.sides()
    left = [i for i in range(len(trace.legs)) if sides[i] > 0]
    right = [i for i in range(len(trace.legs)) if sides[i] <= 0]
    return left, right


def out_of_gait(trace: Trace) -> np.ndarray:
    """(T, n) bool: leg out of the gait during the step (mode 0 or disabled)."""
    return (trace.modes == 0) | trace.disabled


def in_swing(trace: Trace) -> np.ndarray:
    """(T, n) bool: leg in swing during the step (mode 2 or 1) and in the gait."""
    return np.isin(trace.modes, (1, 2)) & ~out_of_gait(trace)


def tip_world_xz(trace: Trace) -> tuple[np.ndarray, np.ndarray]:
    """World x and z (m) of every tip at the end of each step, each (T, n)."""
    robot = trace.robot
    x = trace.body_x[:, None] + robot.foot_xy_offset()[None, :, 0] + trace.tip[..., 0]
    z = robot.leg_origin_z(trace.simulator.posture) + trace.tip[..., 2]
    return x, z


def ground_profile(trace: Trace, left: bool, x0: float, x1: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ground outline over world x in [x0, x1] on one side's track of a trace, m
    (a course in the plane: along the world y of that side's feet at the start)."""
    sides = trace.robot.sides()
    feet = sides > 0 if left else sides <= 0
    y = float(trace.robot.foot_xy_offset()[feet, 1].mean()) if feet.any() else 0.0
    return terrain_profile(trace.terrain, left, x0, x1, y=y)


def terrain_profile(
    terrain: Terrain, left: bool, x0: float, x1: float, y: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Exact ground outline over world x in [x0, x1] on one side's track, m; on a course
    that is not ``on_tracks`` (in the plane, or a grid), along the line at world ``y``
    (m; needed there, unused on tracks).

    Returns vertices (x, z) of the piecewise-constant profile, with vertical walls at
    segment edges (each edge appears twice, once per neighbouring height).
    """
    if not terrain.on_tracks:
        if y is None:
            raise ValueError(f"course {terrain.name!r} covers the plane: its profile is along "
                             "a line, give its world y")  # fmt: skip
        g = terrain.ground
        xs = np.unique(np.concatenate([[x0, x1], g.xs[(g.xs > x0) & (g.xs < x1)]]))
        mids = (xs[:-1] + xs[1:]) / 2
        hs = g.height(mids, np.full(mids.shape, y))
        return np.repeat(xs, 2)[1:-1], np.repeat(hs, 2)
    side = "left" if left else "right"
    edges = [
        e
        for s in terrain.segments
        if s.side in (side, "both")
        for e in (s.x, s.x + s.length)
        if x0 < e < x1
    ]
    xs = np.unique(np.array([x0, x1, *edges], dtype=float))
    mids = (xs[:-1] + xs[1:]) / 2
    hs = terrain.height(mids, np.full(mids.shape, left))
    return np.repeat(xs, 2)[1:-1], np.repeat(hs, 2)


def terrain_plot(terrain: Terrain, depth: float = 0.15) -> Figure:
    """The course's ground under the left and the right feet (m), rough section shaded;
    a course that is not ``on_tracks`` (segments in the plane, or a height grid) as a
    height map seen from above instead (``terrain_map``).

    Holes deeper than ``depth`` below 0 (pits) are drawn cut off at -depth and marked.
    """
    if not terrain.on_tracks:
        return terrain_map(terrain, depth)
    fig = Figure(figsize=(12.0, 4.2), dpi=_DPI)
    axes = fig.subplots(2, 1, sharex=True, sharey=True)
    for ax, side in zip(axes, ("left", "right"), strict=True):
        gx, gz = terrain_profile(terrain, side == "left", 0.0, terrain.length)
        ax.fill_between(gx, np.maximum(gz, -depth), -depth - 0.05, color="0.82", linewidth=0)
        ax.plot(gx, np.maximum(gz, -depth), color="0.35", linewidth=0.9)
        for s in terrain.segments:
            if s.kind == "pit" and s.side in (side, "both"):
                ax.annotate(
                    "pit",
                    (s.x + s.length / 2, -depth),
                    ha="center",
                    va="bottom",
                    fontsize=7,
                    color="firebrick",
                )
        if terrain.rough_start is not None and terrain.rough_end is not None:
            ax.axvspan(terrain.rough_start, terrain.rough_end, color="orange", alpha=0.08)
        ax.set_title(f"{side} track", fontsize=9)
        ax.set_ylabel("z (m)")
        ax.grid(color="0.9", linewidth=0.5)
    axes[0].set_xlim(0.0, terrain.length)
    axes[0].set_ylim(-depth - 0.05, 0.12)
    axes[-1].set_xlabel("world x (m)")
    fig.suptitle(f"Terrain {terrain.name} ({len(terrain.segments)} segments)")
    return _finish(fig)


#: the height map's samples along x and y at most (one per pixel, about)
MAP_SAMPLES = (2400, 480)


def map_extent(terrain: Terrain) -> tuple[float, float, float, float]:
    """x0, x1, y0, y1 (m) a height map of the course shows: x from 0 to its length, y
    over every segment's rectangle (at least |y| <= 0.5 m, 0.1 m beyond); a height grid's
    cells, all of them."""
    if terrain.grid is not None:
        ny, nx = terrain.grid.heights.shape
        gx, gy = terrain.grid.origin
        c = terrain.grid.cell
        return min(0.0, gx), max(terrain.length, gx + nx * c), gy, gy + ny * c
    ys = terrain.ground.ys
    half = max(0.5, float(np.abs(ys).max()) if ys.size else 0.0) + 0.1
    return 0.0, terrain.length, -half, half


def map_samples(terrain: Terrain) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The height map's sample points: x (nx,) and y (ny,) cell centres (m) over
    ``map_extent`` and the ground height there (ny, nx), m: no finer than the course's
    own cells, at most ``MAP_SAMPLES``."""
    x0, x1, y0, y1 = map_extent(terrain)
    fine = terrain.grid.cell if terrain.grid is not None else 0.0
    nx, ny = MAP_SAMPLES
    if fine > 0:
        nx = min(nx, max(1, round((x1 - x0) / fine)))
        ny = min(ny, max(1, round((y1 - y0) / fine)))
    cx = x0 + (x1 - x0) * (np.arange(nx) + 0.5) / nx
    cy = y0 + (y1 - y0) * (np.arange(ny) + 0.5) / ny
    return cx, cy, terrain.ground.height(cx[None, :], cy[:, None])


def terrain_map(terrain: Terrain, depth: float = 0.15) -> Figure:
    """The course's ground seen from above: height (m) in colour over world x and y
    (image gid ``"terrain:map"``, sampled by ``map_samples``), holes deeper than ``depth``
    (pits) in black, the rough section shaded between dashed lines."""
    import matplotlib as mpl
    from matplotlib.colors import Normalize

    cx, cy, h = map_samples(terrain)
    x0, x1, y0, y1 = map_extent(terrain)
    # constrained from the start: set after the colorbar, the layout fails
    fig = Figure(figsize=(12.0, 4.2), dpi=_DPI, layout="constrained")
    ax = fig.subplots()
    cmap = mpl.colormaps["BrBG_r"].with_extremes(under="black")
    img = ax.imshow(h, origin="lower", extent=(x0, x1, y0, y1), aspect="auto", cmap=cmap,
                    norm=Normalize(-depth, depth), interpolation="nearest")  # fmt: skip
    img.set_gid("terrain:map")
    fig.colorbar(img, ax=ax, extend="both", label="ground height (m)", pad=0.01)
    handles = [Patch(color="black", label=f"pit (deeper than {depth:g} m)")]
    if terrain.rough_start is not None and terrain.rough_end is not None:
        ax.axvspan(terrain.rough_start, terrain.rough_end, color="orange", alpha=0.08)
        for x in (terrain.rough_start, terrain.rough_end):
            ax.axvline(x, color="darkorange", linestyle="--", linewidth=0.9)
        handles.append(Patch(color="orange", alpha=0.3, label="rough section"))
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("world x (m)")
    ax.set_ylabel("world y (m)")
    if terrain.grid is not None:
        ny, nx = terrain.grid.heights.shape
        what = f"{nx} x {ny} cells of {terrain.grid.cell:g} m"
    else:
        what = f"{len(terrain.segments)} segments in the plane"
    fig.suptitle(f"Terrain {terrain.name} ({what})")
    return fig


def _finish(fig: Figure) -> Figure:
    fig.set_layout_engine("constrained")
    return fig


# ----- figures ------------------------------------------------------------------------------
def gait_diagram(trace: Trace, start: int = 0, stop: int | None = None) -> Figure:
    """Gait diagram (thesis Fig. 2.2): one row per leg, L1..L3 then R1..R3 top to bottom.

    Black bars: leg in swing (modes 2 and 1); grey hatched bars: leg out of the gait
    (mode 0 or disabled).  x axis: time, s.  Each row's bars are one PolyCollection
    with gid ``"swing:<leg>"`` or ``"off:<leg>"``.
    """
    w = _window(trace, start, stop)
    left, right = _side_order(trace)
    order = left + right
    swing, off = in_swing(trace)[w], out_of_gait(trace)[w]
    t0 = trace.t[w.start] - trace.dt
    dt = trace.dt
    fig = Figure(figsize=(9.0, 0.45 * len(order) + 1.4), dpi=_DPI)
    ax = fig.add_subplot()
    height = 0.6
    for row, i in enumerate(order):
        y = len(order) - 1 - row
        name = trace.legs[i]
        bars = [(t0 + a * dt, n * dt) for a, n in runs_of(swing[:, i])]
        coll = ax.broken_barh(bars, (y - height / 2, height), facecolors=_SWING_COLOR)
        coll.set_gid(f"swing:{name}")
        gaps = [(t0 + a * dt, n * dt) for a, n in runs_of(off[:, i])]
        coll = ax.broken_barh(
            gaps,
            (y - height / 2, height),
            facecolors=_OFF_FACE,
            edgecolors=_OFF_EDGE,
            hatch="///",
            linewidth=0.5,
        )
        coll.set_gid(f"off:{name}")
    ax.set_yticks(range(len(order)), [trace.legs[i] for i in reversed(order)])
    ax.set_ylim(-0.6, len(order) - 0.4)
    ax.set_xlim(*_time_limits(trace, w))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("leg")
    ax.set_title("Gait diagram")
    ax.grid(axis="x", color="0.85", linewidth=0.5)
    ax.set_axisbelow(True)
    handles = [Patch(facecolor=_SWING_COLOR, label="swing")]
    if off.any():
        handles.append(
            Patch(facecolor=_OFF_FACE, edgecolor=_OFF_EDGE, hatch="///", label="out of gait")
        )
    ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(1.0, 0.0), frameon=False)
    return _finish(fig)


def _series_plot(
    trace: Trace, values: np.ndarray, w: slice, gid: str, ylabel: str, title: str
) -> tuple[Figure, Axes]:
    """A per-step quantity drawn as a step curve over each step's interval."""
    fig = Figure(figsize=(9.0, 3.6), dpi=_DPI)
    ax = fig.add_subplot()
    (line,) = ax.step(trace.t[w], values[w], where="pre", color="C0", linewidth=1.2)
    line.set_gid(gid)
    ax.set_xlim(*_time_limits(trace, w))
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(color="0.88", linewidth=0.5)
    return fig, ax


def speed_plot(trace: Trace, start: int = 0, stop: int | None = None) -> Figure:
    """Body speed v_B (m/s) against time (s), with the window's mean speed dashed."""
    w = _window(trace, start, stop)
    fig, ax = _series_plot(trace, trace.speed, w, "speed", "body speed $v_B$ (m/s)", "Body speed")
    mean = float(np.mean(trace.speed[w]))
    ax.axhline(
        mean,
        color="C1",
        linestyle="--",
        linewidth=1.0,
        gid="speed_mean",
        label=f"mean {mean:.3f} m/s",
    )
    top = max(float(np.max(trace.speed[w])), trace.robot.swing_speed, 1e-3)
    ax.set_ylim(0.0, 1.25 * top)
    ax.legend(loc="upper right")
    return _finish(fig)


def cm_plot(trace: Trace, start: int = 0, stop: int | None = None) -> Figure:
    """Critical margin Cm (m) against time (s), with Cm_max = Sd dashed."""
    w = _window(trace, start, stop)
    fig, ax = _series_plot(trace, trace.cm, w, "cm", "critical margin $C_m$ (m)", "Critical margin")
    cm_max = trace.robot.cm_max
    ax.axhline(
        cm_max,
        color="0.4",
        linestyle="--",
        linewidth=1.0,
        gid="cm_max",
        label=f"$C_{{m,max}} = S_d$ = {cm_max:.2f} m",
    )
    ax.set_ylim(0.0, 1.25 * max(cm_max, float(np.max(trace.cm[w]))))
    ax.legend(loc="upper right")
    return _finish(fig)


def tip_x_plot(trace: Trace, start: int = 0, stop: int | None = None) -> Figure:
    """Tip x in each leg frame (m) against time (s) (thesis Fig. 5.5).

    Top row the right legs (R1 R2 R3), bottom row the left legs (L1 L2 L3), shared
    axes, y limits [PEP, AEP] = [-Sd/2, +Sd/2] plus 8 %; AEP and PEP dashed.  Each
    panel is titled with its leg's name; its tip curve has gid ``"tip_x:<leg>"``.
    """
    w = _window(trace, start, stop)
    left, right = _side_order(trace)
    ncols = max(len(left), len(right), 1)
    robot = trace.robot
    fig = Figure(figsize=(3.4 * ncols, 5.2), dpi=_DPI)
    axes = fig.subplots(2, ncols, sharex=True, sharey=True, squeeze=False)
    margin = 0.08 * robot.stroke / 2
    for r, legs in enumerate((right, left)):
        for c in range(ncols):
            ax = axes[r, c]
            if c >= len(legs):
                ax.set_visible(False)
                continue
            i = legs[c]
            name = trace.legs[i]
            for level, label in ((robot.aep, "AEP"), (robot.pep, "PEP")):
                ax.axhline(level, color="0.6", linestyle="--", linewidth=0.8, gid=label)
            (line,) = ax.plot(trace.t[w], trace.tip[w, i, 0], color="C0", linewidth=1.1)
            line.set_gid(f"tip_x:{name}")
            ax.set_title(name)
            ax.grid(color="0.9", linewidth=0.5)
            if r == 1:
                ax.set_xlabel("time (s)")
            if c == 0:
                ax.set_ylabel("tip x (m)")
    axes[0, 0].set_ylim(robot.pep - margin, robot.aep + margin)
    axes[0, 0].set_xlim(*_time_limits(trace, w))
    fig.suptitle("Tip x in the leg frames")
    return _finish(fig)


def tip_xz_plot(trace: Trace, start: int = 0, stop: int | None = None) -> Figure:
    """Tip paths in world x-z (m) over the ground (thesis Fig. 5.6).

    Two panels, left legs on top and right legs below, each over the ground profile
    of its side's track (filled; gid ``"ground:left"`` / ``"ground:right"``, outline
    gid ``"ground_edge:<side>"``).  The view ends XZ_DEPTH_BELOW_TIPS below the lowest
    tip, so pits show as deep notches.  Tip paths have gid ``"tip_xz:<leg>"``.
    """
    w = _window(trace, start, stop)
    left, right = _side_order(trace)
    wx, wz = tip_world_xz(trace)
    wx, wz = wx[w], wz[w]
    x0, x1 = float(wx.min()), float(wx.max())
    pad = max(0.02 * (x1 - x0), 0.05)
    x0, x1 = x0 - pad, x1 + pad
    bottom = float(wz.min()) - XZ_DEPTH_BELOW_TIPS
    top = float(wz.max()) + 0.05
    panels = [(name, legs) for name, legs in (("left", left), ("right", right)) if legs]
    fig = Figure(figsize=(10.0, 2.6 * len(panels) + 0.8), dpi=_DPI)
    axes = fig.subplots(len(panels), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    for ax, (side, legs) in zip(axes, panels, strict=True):
        gx, gz = ground_profile(trace, side == "left", x0, x1)
        floor = min(bottom, float(gz.min())) - 1.0
        fill = ax.fill_between(gx, gz, floor, color="0.82", linewidth=0, label="ground")
        fill.set_gid(f"ground:{side}")
        (edge,) = ax.plot(gx, gz, color="0.35", linewidth=0.9)
        edge.set_gid(f"ground_edge:{side}")
        for i in legs:
            name = trace.legs[i]
            (line,) = ax.plot(wx[:, i], wz[:, i], linewidth=1.1, label=name)
            line.set_gid(f"tip_xz:{name}")
        ax.set_title(f"{side} legs")
        ax.set_ylabel("world z (m)")
        ax.grid(color="0.9", linewidth=0.5)
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    axes[0].set_xlim(x0, x1)
    axes[0].set_ylim(bottom, top)
    axes[-1].set_xlabel("world x (m)")
    fig.suptitle("Tip paths over the ground")
    return _finish(fig)


def planar(trace: Trace) -> bool:
    """Whether a trace walked in the plane (it has a pose or a commanded path)."""
    return trace.body_y is not None or trace.path is not None


def path_plot(trace: Trace, start: int = 0, stop: int | None = None) -> Figure:
    """A planar walk top-down, world x-y (m), from the start pose: the commanded path
    (dashed, gid ``"path:commanded"``) and the body's path walked (gid
    ``"path:walked"``), the body's outline and heading every few seconds (gid
    ``"body:<k>"``), and the support feet's footholds (gid ``"footholds"``)."""
    w = _window(trace, start, stop)
    x = np.asarray(trace.body_x) - trace.body_x_initial
    y = np.zeros_like(x) if trace.body_y is None else np.asarray(trace.body_y)
    yaw = np.zeros_like(x) if trace.body_yaw is None else np.asarray(trace.body_yaw)
    x, y, yaw = x[w], y[w], yaw[w]
    fig = Figure(figsize=(6.4, 6.0), dpi=_DPI)
    ax = fig.subplots()
    if trace.path is not None:
        (cmd,) = ax.plot(trace.path[:, 0], trace.path[:, 1], "--", color="0.45",
                         linewidth=1.2, label="commanded")  # fmt: skip
        cmd.set_gid("path:commanded")
    r = trace.robot
    off = r.foot_xy_offset()
    c, s = np.cos(yaw), np.sin(yaw)
    fx = x[:, None] + c[:, None] * (off[:, 0] + trace.tip[w, :, 0]) - s[:, None] * (
        off[:, 1] + trace.tip[w, :, 1])  # fmt: skip
    fy = y[:, None] + s[:, None] * (off[:, 0] + trace.tip[w, :, 0]) + c[:, None] * (
        off[:, 1] + trace.tip[w, :, 1])  # fmt: skip
    down = trace.contact[w] & np.isin(trace.modes[w], (-2, -1))
    feet = ax.scatter(fx[down], fy[down], s=2, color="tab:orange", alpha=0.25,
                      label="footholds")  # fmt: skip
    feet.set_gid("footholds")
    (walked,) = ax.plot(x, y, color="tab:blue", linewidth=1.6, label="walked")
    walked.set_gid("path:walked")
    every = max(1, x.size // 12)  # about a dozen outlines over the walk
    hl, hw = r.body_length / 2, r.body_width / 2
    corners = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw]])
    for k in range(0, x.size, every):
        bx = x[k] + c[k] * corners[:, 0] - s[k] * corners[:, 1]
        by = y[k] + s[k] * corners[:, 0] + c[k] * corners[:, 1]
        (box,) = ax.plot(bx, by, color="0.25", linewidth=0.7)
        box.set_gid(f"body:{k}")
        ax.annotate("", xy=(x[k] + 0.3 * c[k], y[k] + 0.3 * s[k]), xytext=(x[k], y[k]),
                    arrowprops=dict(arrowstyle="->", color="0.25", linewidth=0.7))  # fmt: skip
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("world x from the start (m)")
    ax.set_ylabel("world y from the start (m)")
    ax.grid(color="0.9", linewidth=0.5)
    ax.legend(loc="best", frameon=False)
    ax.set_title("Path, top-down")
    return _finish(fig)


# ----- files --------------------------------------------------------------------------------
def _format_of(path: Path) -> str:
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(
            f"figure file {path}: suffix must be .png or .svg, got {path.suffix or 'none'!r}"
        )
    return fmt


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Write fig as PNG or SVG, chosen by the suffix, atomically (temp file + rename).

    ValueError (one line) for any other suffix, before anything is written.
    """
    p = Path(path)
    return atomic_write_bytes(p, figure_bytes(fig, _format_of(p)))


def figure_bytes(fig: Figure, fmt: str = "png") -> bytes:
    """The figure drawn as a PNG or SVG file's bytes (to write later, atomically)."""
    if fmt not in FORMATS:
        raise ValueError(f"figure format must be png or svg, got {fmt!r}")
    buf = io.BytesIO()
    metadata = {"Date": None} if fmt == "svg" else None  # reproducible SVG bytes
    fig.savefig(buf, format=fmt, metadata=metadata)
    return buf.getvalue()


def save_run_plots(
    trace: Trace,
    out_dir: str | Path,
    formats: Iterable[str] = FORMATS,
    start: int = 0,
    stop: int | None = None,
) -> list[Path]:
    """Write gait, speed, cm, tip_x and tip_xz figures into out_dir, one file per format,
    and for a planar walk the path's (``path_plot``, after them).

    Returns the written paths, figure by figure in RUN_PLOTS order, formats in the
    order given.  ValueError for an unknown format, before anything is written.
    """
    fmts = [f.lower().lstrip(".") for f in formats]
    for f in fmts:
        if f not in FORMATS:
            raise ValueError(f"unknown figure format {f!r} (expected one of png, svg)")
    out = Path(out_dir)
    makers = [gait_diagram, speed_plot, cm_plot, tip_x_plot, tip_xz_plot]
    stems = list(RUN_PLOTS)
    if planar(trace):
        makers.append(path_plot)
        stems.append("path")
    paths: list[Path] = []
    for stem, make in zip(stems, makers, strict=True):
        fig = make(trace, start, stop)
        for f in dict.fromkeys(fmts):
            paths.append(save_figure(fig, out / f"{stem}.{f}"))
    return paths
