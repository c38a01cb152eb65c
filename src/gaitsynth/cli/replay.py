"""``gaitsynth render``: 3-D replays of a trace."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from gaitsynth.cli.common import app, out_option, progress, within
from gaitsynth.errors import MAX_STEPS, ConfigError, GaitsynthError

FORMATS = ("html", "gif", "mp4")


@app.command("render")
def render_cmd(
    trace: Annotated[Path, typer.Argument(metavar="TRACE", help="a trace.npz to replay")],
    out: Annotated[Path, out_option("replay.html, replay.gif or replay.mp4")] = Path("render-out"),
    fmt: Annotated[
        str,
        typer.Option(
            "--format",
            metavar="html|gif|mp4",
            help="an interactive offline HTML page, or a GIF or MP4 video",
        ),
    ] = "html",
    from_step: Annotated[
        int, typer.Option(metavar="N", callback=within(0, MAX_STEPS), help="first step to draw")
    ] = 0,
    to_step: Annotated[
        int | None,
        typer.Option(
            metavar="N",
            callback=within(0, MAX_STEPS),
            help="step to stop before (default: the end)",
        ),
    ] = None,
    stride: Annotated[
        int, typer.Option(metavar="N", callback=within(1, MAX_STEPS), help="draw every N-th step")
    ] = 10,
    camera: Annotated[
        str, typer.Option(metavar="follow|fixed", help="follow the body or show the whole run")
    ] = "follow",
    size: Annotated[
        str, typer.Option(metavar="WxH", help="picture size in pixels, 16..8192 each")
    ] = "",
    fps: Annotated[
        int,
        typer.Option(
            metavar="N", callback=within(1, 1000), help="frames per second when playing, 1..1000"
        ),
    ] = 20,
    engine: Annotated[
        str,
        typer.Option(
            metavar="matplotlib|mujoco",
            help="who draws a GIF or MP4 (mujoco: the physics extra, offscreen through EGL)",
        ),
    ] = "matplotlib",
) -> None:
    """Replay a trace in 3-D: an interactive offline HTML page, or a GIF or MP4 video,
    written as OUT/replay.FORMAT."""
    from gaitsynth.trace import Trace

    if fmt not in FORMATS:
        raise ConfigError(f"unknown --format {fmt!r} (expected html, gif or mp4)")
    if engine not in ("matplotlib", "mujoco"):
        raise ConfigError(f"unknown --engine {engine!r} (expected matplotlib or mujoco)")
    if engine == "mujoco" and fmt == "html":
        raise ConfigError("--engine mujoco draws --format gif or mp4; the html page is plotly's")
    if camera not in ("follow", "fixed"):
        raise ConfigError(f"unknown camera {camera!r} (expected follow or fixed)")
    default = (1200, 650) if fmt == "html" else (800, 600)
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
    from gaitsynth.viz.render.scene import frame_indices

    try:  # a bad range fails before the folder is made
        frame_indices(tr.steps, from_step, to_step, stride)
    except ValueError as exc:
        raise ConfigError(f"--from-step/--to-step: {exc}") from None
    opts = {
        "start": from_step,
        "stop": to_step,
        "stride": stride,
        "camera": camera,
        "size": dims,
        "fps": fps,
    }
    output = out / f"replay.{fmt}"
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        if fmt == "html":
            from gaitsynth.viz.render.web import render_html

            render_html(tr, output, **opts)
        elif engine == "mujoco":
            from gaitsynth.viz.render.replays import render_mujoco

            render_mujoco(tr, output, progress=progress(), **opts)
        else:
            from gaitsynth.viz.render.video import render_video

            render_video(tr, output, progress=progress(), **opts)
    except BaseException as exc:
        if created and not any(out.iterdir()):
            out.rmdir()  # nothing half-made left behind: not even the folder
        if isinstance(exc, ValueError) and not isinstance(exc, GaitsynthError):
            raise ConfigError(str(exc).splitlines()[0]) from None
        raise
    print(f"wrote {output}")
