"""Wave-gait patterns (tripod, tetrapod, one-leg wave: thesis 2.2.3, 3.2.1) and the
fixed-gait controllers that walk them."""

from gaitsynth.gaits.fixed import FixedGaitController
from gaitsynth.gaits.patterns import PATTERNS, TETRAPOD, TRIPOD, WAVE, GaitPattern

__all__ = ["PATTERNS", "TETRAPOD", "TRIPOD", "WAVE", "FixedGaitController", "GaitPattern"]
