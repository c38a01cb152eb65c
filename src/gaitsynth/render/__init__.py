"""Replays of traces: video (GIF, MP4) with matplotlib and an offline HTML page with plotly."""

from gaitsynth.render.scene import STANCE_COLOR, SWING_COLOR, Scene
from gaitsynth.render.video import render_video
from gaitsynth.render.web import render_html

__all__ = ["STANCE_COLOR", "SWING_COLOR", "Scene", "render_html", "render_video"]
