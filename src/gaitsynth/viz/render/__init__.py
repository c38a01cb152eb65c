"""Replays of traces: video (GIF, MP4) with matplotlib and an offline HTML page with plotly."""

from __future__ import annotations

from pathlib import Path

from gaitsynth.trace import Trace
from gaitsynth.viz.render.scene import STANCE_COLOR, SWING_COLOR, Scene
from gaitsynth.viz.render.video import render_video
from gaitsynth.viz.render.web import render_html

__all__ = ["STANCE_COLOR", "SWING_COLOR", "Scene", "render_html", "render_video", "replays"]


def replays(tr: Trace, folder: Path) -> None:
    """An interactive page (``replay.html``, every 10th step) and a GIF (``replay.gif``,
    every 20th step) of a run, into ``folder``, both drawn here (plotly, matplotlib);
    ``gaitsynth.physics.render.replays`` has MuJoCo draw the GIF where it can."""
    render_html(tr, folder / "replay.html", stride=10)
    render_video(tr, folder / "replay.gif", stride=20, size=(640, 480))
