"""``gaitsynth render``: 3-D replays of a trace."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from gaitsynth.cli.common import app, progress
from gaitsynth.errors import MAX_STEPS, ConfigError


@app.command("render")
def render_cmd(
    trace: Annotated[Path, typer.Argument(metavar="TRACE", help="a trace.npz to replay")],
    output: Annotated[
        Path, typer.Option("-o", "--output", metavar="FILE", help="FILE.gif, FILE.mp4 or FILE.html")
    ],
    start: Annotated[int, typer.Option(metavar="N", max=MAX_STEPS, help="first step to draw")] = 0,
    stop: Annotated[
        int | None, typer.Option(metavar="N", max=MAX_STEPS, help="step to stop before")
    ] = None,
    stride: Annotated[
        int, typer.Option(metavar="N", max=MAX_STEPS, help="draw every N-th step")
    ] = 10,
    camera: Annotated[
        str, typer.Option(metavar="follow|fixed", help="follow the body or show the whole run")
    ] = "follow",
    size: Annotated[str, typer.Option(metavar="WxH", help="picture size in pixels")] = "",
    fps: Annotated[
        int, typer.Option(metavar="N", max=1000, help="frames per second when playing")
    ] = 20,
    engine: Annotated[
        str,
        typer.Option(
            metavar="matplotlib|mujoco",
            help="who draws a GIF or MP4 (mujoco: the physics extra, offscreen through EGL)",
        ),
    ] = "matplotlib",
) -> None:
    """Replay a trace in 3-D: a GIF or MP4 video, or an interactive offline HTML page."""
    from gaitsynth.trace import Trace

    suffix = output.suffix.lower()
    if suffix not in (".gif", ".mp4", ".html"):
        raise ConfigError(f"output {output}: suffix must be .gif, .mp4 or .html")
    if engine not in ("matplotlib", "mujoco"):
        raise ConfigError(f"unknown --engine {engine!r} (expected matplotlib or mujoco)")
    if engine == "mujoco" and suffix == ".html":
        raise ConfigError("--engine mujoco draws .gif or .mp4; the .html page is plotly's")
    if camera not in ("follow", "fixed"):
        raise ConfigError(f"unknown camera {camera!r} (expected follow or fixed)")
    default = (1200, 650) if suffix == ".html" else (800, 600)
    dims = default
    if size:
        try:
            w, h = (int(v) for v in size.lower().split("x"))
        except ValueError:
            raise ConfigError(f"bad --size {size!r}: expected WxH, e.g. 800x600") from None
        if not (16 <= w <= 8192 and 16 <= h <= 8192):
            raise ConfigError(f"bad --size {size!r}: width and height must be 16..8192 pixels")
        dims = (w, h)
    tr = Trace.load(trace)
    opts = {
        "start": start,
        "stop": stop,
        "stride": stride,
        "camera": camera,
        "size": dims,
        "fps": fps,
    }
    try:
        if suffix == ".html":
            from gaitsynth.viz.render.web import render_html

            render_html(tr, output, **opts)
        elif engine == "mujoco":
            from gaitsynth.physics.render import render_mujoco

            render_mujoco(tr, output, progress=progress(), **opts)
        else:
            from gaitsynth.viz.render.video import render_video

            render_video(tr, output, progress=progress(), **opts)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    print(f"wrote {output}")
