"""An offline, self-contained HTML replay of a trace (plotly; no hand-written WebGL).

Left: the robot in 3-D over the ground (stance legs blue, swing legs pink, support
polygon, CoG).  Right: the gait diagram and the body speed, each with a cursor at the
current time.  Play, pause, speed (0.5x, 1x, 2x) and a time slider.  Opening the page
with ``#frame=N`` in the address jumps the slider to frame N (used by the tests).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitsynth.fileio import atomic_write_text
from gaitsynth.trace import Trace
from gaitsynth.viz.render.scene import (
    BODY_COLOR,
    COG_COLOR,
    GOAL_COLOR,
    GROUND_COLOR,
    OFF_COLOR,
    STANCE_COLOR,
    SUPPORT_COLOR,
    SWING_COLOR,
    Scene,
    Solid,
    frame_indices,
)

_JUMP_JS = """
(function () {
  var gd = document.getElementById('{plot_id}');
  function jump() {
    var m = /frame=(\\d+)/.exec(window.location.hash);
    if (!m) { return; }
    var k = Math.min(parseInt(m[1], 10), gd._transitionData._frames.length - 1);
    var name = gd._transitionData._frames[k].name;
    Plotly.animate(gd, [name], {mode: 'immediate', frame: {duration: 0, redraw: true},
                                transition: {duration: 0}});
    Plotly.relayout(gd, {'sliders[0].active': k});
  }
  window.addEventListener('hashchange', jump);
  jump();
})();
"""


_LIGHTING = dict(ambient=0.75, diffuse=0.35, specular=0.05, roughness=0.9, fresnel=0.0)


def _mesh(solids: list[Solid], color: str, name: str, legend: bool = True) -> dict:
    """One mesh3d trace of solids (flat-shaded, lit), or an empty one."""
    xs: list[np.ndarray] = []
    tri: list[np.ndarray] = []
    n = 0
    for s in solids:
        xs.append(s.vertices)
        tri.append(s.triangles() + n)
        n += len(s.vertices)
    v = np.concatenate(xs) if xs else np.zeros((0, 3))
    t = np.concatenate(tri) if tri else np.zeros((0, 3), dtype=int)
    return dict(
        type="mesh3d",
        x=v[:, 0].round(4).tolist(),
        y=v[:, 1].round(4).tolist(),
        z=v[:, 2].round(4).tolist(),
        i=t[:, 0].tolist(),
        j=t[:, 1].tolist(),
        k=t[:, 2].tolist(),
        color=color,
        flatshading=True,
        lighting=_LIGHTING,
        name=name,
        showlegend=legend,
        hoverinfo="skip",
    )


def _frame_traces(scene: Scene, k: int) -> list[dict]:
    """The moving traces of step k: legs by class, body, support polygon (filled and
    outlined), CoG drop line and projection, then the two cursors."""
    f = scene.frame(k)
    out = []
    for cls, color in (("stance", STANCE_COLOR), ("swing", SWING_COLOR), ("off", OFF_COLOR)):
        legs = [f.leg_solids[i] for i, c in enumerate(f.leg_class) if c == cls]
        out.append(_mesh(legs, color, f"{cls} legs"))
    out.append(_mesh([f.body_solid], BODY_COLOR, "body"))
    sup = f.support[:-1] + np.array([0.0, 0.0, 0.003])  # just above the ground it lies on
    n = len(sup)
    fan = [(0, a, a + 1) for a in range(1, n - 1)]
    out.append(
        dict(
            type="mesh3d",
            x=sup[:, 0].tolist() or [None],
            y=sup[:, 1].tolist() or [None],
            z=sup[:, 2].tolist() or [None],
            i=[a for a, _, _ in fan],
            j=[b for _, b, _ in fan],
            k=[c for _, _, c in fan],
            color=SUPPORT_COLOR,
            opacity=0.45,
            name="support polygon",
            showlegend=False,
            hoverinfo="skip",
        )
    )
    sx, sy, sz = (list(sup[[*range(n), 0], i]) for i in range(3)) if n else ([None],) * 3
    out.append(
        dict(
            type="scatter3d",
            mode="lines",
            x=sx,
            y=sy,
            z=sz,
            line=dict(color=SUPPORT_COLOR, width=5),
            name="support polygon",
        )
    )
    bottom = float(f.body_solid.vertices[:, 2].min())
    out.append(
        dict(
            type="scatter3d",
            mode="lines+markers",
            x=[f.cog[0], f.cog[0]],
            y=[f.cog[1], f.cog[1]],
            z=[f.cog[2] + 0.003, bottom],
            line=dict(color=COG_COLOR, width=3, dash="dot"),
            marker=dict(color=COG_COLOR, size=[8, 0], line=dict(color="black", width=1)),
            name="CoG (ground projection)",
        )
    )
    t = f.t
    out.append(
        dict(
            type="scatter",
            x=[t, t],
            y=[-0.5, len(f.leg_class) - 0.5],
            mode="lines",
            line=dict(color="red", width=2),
            showlegend=False,
            xaxis="x",
            yaxis="y",
        )
    )
    vmax = float(max(scene.trace.speed.max(), 1e-3)) * 1.1
    out.append(
        dict(
            type="scatter",
            x=[t, t],
            y=[0, vmax],
            mode="lines",
            line=dict(color="red", width=2),
            showlegend=False,
            xaxis="x2",
            yaxis="y2",
        )
    )
    return out


def _path_lines(scene: Scene) -> list[dict]:
    """A planar walk's paths on the ground, seen top-down from above: the body's path
    walked (solid) and the commanded path (dashed); none for a straight walk."""
    tr = scene.trace
    if tr.body_y is None and tr.path is None:
        return []
    x0 = tr.body_x_initial  # the path is relative to the start pose
    out = [dict(type="scatter3d", x=tr.body_x.round(4).tolist(),
                y=scene.body_y.round(4).tolist(), z=[0.003] * tr.steps, mode="lines",
                line=dict(color="#1f77b4", width=4), name="path walked")]  # fmt: skip
    if tr.path is not None:
        out.append(dict(type="scatter3d", x=(tr.path[:, 0] + x0).round(4).tolist(),
                        y=tr.path[:, 1].round(4).tolist(), z=[0.003] * len(tr.path),
                        mode="lines", line=dict(color="#555", width=3, dash="dash"),
                        name="path commanded"))  # fmt: skip
    return out


def _ground_mesh(scene: Scene) -> list[dict]:
    """The ground over the scene's whole extent (one mesh3d, a colour per face) and the
    goal line across it."""
    x0, x1, _, y1 = scene.ground_extent()
    quads, shade = scene.ground(x0, x1)
    v = quads.reshape(-1, 3)
    n = np.arange(len(quads)) * 4
    rgb = np.clip(np.outer(shade, [int(GROUND_COLOR[i : i + 2], 16) for i in (1, 3, 5)]), 0, 255)
    # the triangles are every quad's first half, then every quad's second half
    face = [f"rgb({r:.0f},{g:.0f},{b:.0f})" for r, g, b in np.tile(rgb, (2, 1))]
    out = [
        dict(
            type="mesh3d",
            x=v[:, 0].round(4).tolist(),
            y=v[:, 1].round(4).tolist(),
            z=v[:, 2].round(4).tolist(),
            i=np.concatenate([n, n]).tolist(),
            j=np.concatenate([n + 1, n + 2]).tolist(),
            k=np.concatenate([n + 2, n + 3]).tolist(),
            facecolor=face,
            flatshading=True,
            lighting=dict(ambient=1.0, diffuse=0.0, specular=0.0, fresnel=0.0),
            name="ground",
            hoverinfo="skip",
        )
    ]
    length = scene.trace.terrain.length
    if x0 <= length <= x1:
        z = scene.ground_height(length, 0.0) + 0.003
        out.append(
            dict(
                type="scatter3d",
                mode="lines",
                x=[length, length],
                y=[-y1, y1],
                z=[z, z],
                line=dict(color=GOAL_COLOR, width=5),
                name="goal line",
            )
        )
    return out


def render_html(
    trace: Trace,
    path: str | Path,
    *,
    start: int = 0,
    stop: int | None = None,
    stride: int = 10,
    camera: str = "follow",
    size: tuple[int, int] = (1200, 650),
    fps: int = 20,
) -> Path:
    """Write the interactive replay page (one self-contained HTML file), atomically."""
    import plotly.graph_objects as go
    import plotly.io as pio
    from plotly.subplots import make_subplots

    if camera not in ("follow", "fixed"):
        raise ValueError(f"camera must be follow or fixed, got {camera!r}")
    path = Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise ValueError(f"page file {path}: suffix must be .html")
    scene = Scene(trace)
    frames_k = frame_indices(trace.steps, start, stop, stride)
    x0, x1 = scene.x_range(int(frames_k[0]), int(frames_k[-1]) + 1)
    fig = make_subplots(
        rows=2,
        cols=2,
        column_widths=[0.6, 0.4],
        row_heights=[0.55, 0.45],
        specs=[[{"type": "scene", "rowspan": 2}, {"type": "xy"}], [None, {"type": "xy"}]],
        subplot_titles=("", "gait diagram (swing)", "body speed (m/s)"),
    )
    static = _ground_mesh(scene) + _path_lines(scene)
    for tr in static:
        fig.add_trace(tr, row=1, col=1)
    first = _frame_traces(scene, int(frames_k[0]))
    n_dyn = len(first) - 2  # the 3-D traces that move; the last two are the cursors
    for tr in first[:n_dyn]:
        fig.add_trace(tr, row=1, col=1)
    # gait diagram: one row per leg, a bar where it swings
    legs = list(trace.legs)
    order = [legs.index(n) for n in ("R3", "R2", "R1", "L3", "L2", "L1") if n in legs]
    swing = np.isin(trace.modes, (1, 2))
    tt = trace.t
    for row, i in enumerate(order):
        s = swing[:, i]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], s.astype(int), [0]])))
        xs: list = []
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            xs += [tt[a], tt[b - 1], None]
        fig.add_trace(
            go.Scatter(
                x=xs,
                y=[row if v is not None else None for v in xs],
                mode="lines",
                line=dict(color="black", width=10),
                showlegend=False,
                hoverinfo="skip",
            ),
            row=1,
            col=2,
        )
    fig.add_trace(
        go.Scatter(
            x=tt, y=trace.speed, mode="lines", line=dict(color="#333", width=1), showlegend=False
        ),
        row=2,
        col=2,
    )
    fig.add_trace(first[n_dyn], row=1, col=2)
    fig.add_trace(first[n_dyn + 1], row=2, col=2)
    dyn = list(range(len(static), len(static) + n_dyn))
    cursors = [len(fig.data) - 2, len(fig.data) - 1]
    r = scene.robot
    half = r.body_length / 2 + r.stroke / 2 + 0.3
    y_half = max(abs(y) for y in scene.track_y()) + 0.2
    planar = trace.body_y is not None
    if planar:  # the view covers the body's whole walk across, or follows it
        y_half = max(y_half, half)
    frames = []
    for k in frames_k:
        ft = _frame_traces(scene, int(k))
        layout = {}
        if camera == "follow":
            bx = float(trace.body_x[k])
            layout = {"scene": {"xaxis": {"range": [bx - half, bx + half]}}}
            if planar:
                by = float(scene.body_y[k])
                layout["scene"]["yaxis"] = {"range": [by - y_half, by + y_half]}
        # plain dicts: plotly's Frame objects validate every number, most of a page's time
        frames.append({"name": str(int(k)), "data": ft, "traces": dyn + cursors,
                       "layout": layout})  # fmt: skip
    bx0 = float(trace.body_x[frames_k[0]])
    xr = [bx0 - half, bx0 + half] if camera == "follow" else [x0, x1]
    yr = [-y_half, y_half]
    if planar:
        by0 = float(scene.body_y[frames_k[0]])
        ys = scene.body_y
        yr = ([by0 - y_half, by0 + y_half] if camera == "follow"
              else [float(ys.min()) - y_half, float(ys.max()) + y_half])  # fmt: skip
    fig.update_scenes(
        xaxis=dict(range=xr, title="x (m)"),
        yaxis=dict(range=yr, title="y (m)"),
        zaxis=dict(range=[-0.3, scene.body_height + 0.2], title="z (m)"),
        aspectmode="manual",
        aspectratio=dict(x=(xr[1] - xr[0]) / (yr[1] - yr[0]), y=1, z=0.45),
        # a planar walk is seen top-down (its paths on the ground), a straight one aslant
        camera=dict(eye=dict(x=0.0, y=-0.05, z=1.8) if planar else dict(x=-0.9, y=-1.6, z=0.8)),
    )
    fig.update_yaxes(
        tickvals=list(range(len(order))), ticktext=[legs[i] for i in order], row=1, col=2
    )
    fig.update_xaxes(title_text="time (s)", row=2, col=2)
    ms = int(round(1000 / fps))

    def play(mult: float) -> dict:
        return dict(
            frame=dict(duration=int(ms / mult), redraw=True),
            fromcurrent=True,
            transition=dict(duration=0),
            mode="immediate",
        )

    fig.update_layout(
        width=size[0],
        height=size[1],
        title=f"gaitsynth replay: {trace.config.get('controller', '')} on {trace.terrain.name}",
        updatemenus=[
            dict(
                type="buttons",
                direction="left",
                x=0.0,
                y=-0.02,
                showactive=False,
                buttons=[
                    dict(label="play", method="animate", args=[None, play(1.0)]),
                    dict(
                        label="pause",
                        method="animate",
                        args=[[None], dict(mode="immediate", frame=dict(duration=0, redraw=False))],
                    ),
                    dict(label="0.5x", method="animate", args=[None, play(0.5)]),
                    dict(label="2x", method="animate", args=[None, play(2.0)]),
                ],
            )
        ],
        sliders=[
            dict(
                active=0,
                x=0.25,
                len=0.7,
                y=-0.02,
                currentvalue=dict(prefix="t = ", suffix=" s"),
                steps=[
                    dict(
                        method="animate",
                        label=f"{trace.t[k]:.1f}",
                        args=[
                            [str(int(k))],
                            dict(
                                mode="immediate",
                                frame=dict(duration=0, redraw=True),
                                transition=dict(duration=0),
                            ),
                        ],
                    )
                    for k in frames_k
                ],
            )
        ],
        legend=dict(x=0.0, y=1.0),
        margin=dict(l=10, r=10, t=50, b=60),
    )
    page = fig.to_dict()
    page["frames"] = frames
    html = pio.to_html(
        page,
        validate=False,
        include_plotlyjs=True,
        full_html=True,
        div_id="gaitsynth-replay",
        post_script=_JUMP_JS.replace("{plot_id}", "gaitsynth-replay"),
        auto_play=False,
    )
    return atomic_write_text(path, html)
