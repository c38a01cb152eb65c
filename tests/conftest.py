"""Shared fixtures: fixed-gait traces on flat ground, computed once per session."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.simulator import Simulator
from gaitsynth.runner import run
from gaitsynth.trace import Trace

# Same examples on every run (CI included); explore more with HYPOTHESIS_PROFILE=explore.
settings.register_profile("default", derandomize=True, deadline=None)
settings.register_profile("explore", derandomize=False, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(scope="session")
def flat_traces() -> dict[str, Trace]:
    sim = Simulator()
    gaits = ("tripod", "tetrapod", "wave")
    return {g: run(sim, FixedGaitController(g), 2000).traces[0] for g in gaits}
