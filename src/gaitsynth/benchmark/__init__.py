"""The rescue benchmark: every controller over the same held-out courses of a fixed,
versioned suite (``suite.SUITE``), on the kinematic simulator or on MuJoCo
(``gaitsynth benchmark``; docs/decisions/rescue-suite.md)."""

from gaitsynth.benchmark.metrics import WalkRecord, aggregate, cell, scenario_table
from gaitsynth.benchmark.suite import SCENARIOS, SUITE

__all__ = ["SCENARIOS", "SUITE", "WalkRecord", "aggregate", "cell", "scenario_table"]
