"""Replays of traces: video (GIF, MP4) with matplotlib and an offline HTML page with plotly."""

from __future__ import annotations

from gaitsynth.viz.render.scene import STANCE_COLOR, SWING_COLOR, Scene
from gaitsynth.viz.render.video import render_video
from gaitsynth.viz.render.web import render_html

__all__ = ["STANCE_COLOR", "SWING_COLOR", "Scene", "render_html", "render_video"]
