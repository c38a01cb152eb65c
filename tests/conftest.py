"""Shared fixtures: fixed-gait traces on flat ground, computed once per session."""

from __future__ import annotations

import pytest

from gaitsynth.controllers import FixedGaitController
from gaitsynth.runner import run
from gaitsynth.simulator import Simulator
from gaitsynth.trace import Trace


@pytest.fixture(scope="session")
def flat_traces() -> dict[str, Trace]:
    sim = Simulator()
    gaits = ("tripod", "tetrapod", "wave")
    return {g: run(sim, FixedGaitController(g), 2000).traces[0] for g in gaits}
