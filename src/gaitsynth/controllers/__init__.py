"""Gait controllers: one small interface that fixed gaits and the synthesizer share."""

from gaitsynth.controllers.base import Action, Controller
from gaitsynth.controllers.fixed import FixedGaitController

__all__ = ["Action", "Controller", "FixedGaitController"]
