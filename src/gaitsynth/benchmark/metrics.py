"""What one walk of the benchmark gives, and the figures per scenario and controller.

Definitions (the report states them once):

* **crossed**: the body reached the goal line within the time limit, without a fall and
  without a flagged instability;
* **fell**: the body tilted past 30 deg or touched the ground (MuJoCo; the walk ends
  there). The kinematic model has no fall: there ``fell`` is 0 by construction, and
  ``falls_modelled`` is false;
* **stuck**: neither crossed nor fell nor flagged, and the body advanced less than
  ``suite.STUCK_ADVANCE`` in the walk's last ``suite.STUCK_STEPS`` steps (stuck for good);
* **flagged**: MuJoCo reported an instability; such a run is no walk: neither crossed,
  nor fell, nor stuck, and its distance and time are not counted;
* every share is over all runs (a flagged run counts against the controller);
* the **score** of a controller on a scenario is ``crossed_share - fell_share``; its
  aggregate score is the mean over the scenarios that apply to the engine; ties are
  broken by the mean time to cross (shorter first), never by tuning.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np


@dataclass
class WalkRecord:
    """One controller's walk over one evaluation course of one scenario."""

    scenario: str
    controller: str
    course: int  #: course index k (seed suite.EVAL_SEED0 + k)
    seed: int
    crossed: bool
    fell: bool
    stuck: bool
    flagged: bool  #: MuJoCo reported an instability
    steps: int  #: control steps walked
    time_to_cross_s: float | None
    distance_m: float | None  #: None where flagged
    stability_violations: int  #: steps the body moved with the CoG outside its support
    cost_of_transport: float | None = None  #: MuJoCo, crossed runs: work / (m g d)
    fall_step: int | None = None
    warnings: dict[str, int] = field(default_factory=dict)
    events: list[dict[str, Any]] = field(default_factory=list)
    #: why a walk that did not cross did not (``benchmark.causes``), None for a crossed
    #: one; and the figures the cause was read from
    cause: str | None = None
    cause_detail: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.flagged and (self.crossed or self.fell or self.stuck):
            raise ValueError("a flagged run is neither crossed, fell nor stuck")
        if self.crossed and (self.fell or self.stuck):
            raise ValueError("a crossed run neither fell nor stuck")
        if self.flagged and self.distance_m is not None:
            raise ValueError("a flagged run has no distance")

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def cell(runs: list[WalkRecord]) -> dict[str, Any]:
    """The figures of one controller on one scenario (its runs over the courses)."""
    n = len(runs)
    if n == 0:
        raise ValueError("a cell needs at least one run")
    crossed = [r for r in runs if r.crossed]
    cot = [r.cost_of_transport for r in crossed if r.cost_of_transport is not None]
    walked = [r.distance_m for r in runs if r.distance_m is not None]
    out: dict[str, Any] = {
        "runs": n,
        "crossed": len(crossed),
        "fell": sum(r.fell for r in runs),
        "stuck": sum(r.stuck for r in runs),
        "flagged": sum(r.flagged for r in runs),
        "time_to_cross_s": _mean([r.time_to_cross_s for r in crossed]),  # type: ignore[misc]
        "cost_of_transport": _mean(cot),  # type: ignore[arg-type]
        "distance_m": _mean(walked),  # type: ignore[arg-type]
        "stability_violations": sum(r.stability_violations for r in runs),
    }
    out["crossed_share"] = out["crossed"] / n
    out["fell_share"] = out["fell"] / n
    out["score"] = out["crossed_share"] - out["fell_share"]
    return out


def scenario_table(records: list[WalkRecord]) -> dict[str, dict[str, dict[str, Any]]]:
    """{scenario: {controller: cell}} in the records' first-seen order."""
    groups: dict[str, dict[str, list[WalkRecord]]] = {}
    for r in records:
        groups.setdefault(r.scenario, {}).setdefault(r.controller, []).append(r)
    return {s: {c: cell(rs) for c, rs in by.items()} for s, by in groups.items()}


def aggregate(table: dict[str, dict[str, dict[str, Any]]]) -> dict[str, dict[str, Any]]:
    """Per controller over the scenarios it ran: crossed and fell shares over all its
    runs, the score (mean of the scenarios' scores), the mean time to cross over its
    crossed runs (the tie-break), flagged runs; and its rank (1 best: score, then time)."""
    per: dict[str, list[dict[str, Any]]] = {}
    for by in table.values():
        for c, v in by.items():
            per.setdefault(c, []).append(v)
    out: dict[str, dict[str, Any]] = {}
    for c, cells in per.items():
        runs = sum(v["runs"] for v in cells)
        times = [v["time_to_cross_s"] * v["crossed"] for v in cells if v["crossed"]]
        crossed = sum(v["crossed"] for v in cells)
        out[c] = {
            "runs": runs,
            "scenarios": len(cells),
            "crossed_share": crossed / runs,
            "fell_share": sum(v["fell"] for v in cells) / runs,
            "stuck_share": sum(v["stuck"] for v in cells) / runs,
            "flagged": sum(v["flagged"] for v in cells),
            "score": float(np.mean([v["score"] for v in cells])),
            "time_to_cross_s": sum(times) / crossed if crossed else None,
        }
    order = sorted(out, key=lambda c: (-out[c]["score"], out[c]["time_to_cross_s"] or np.inf))
    for rank, c in enumerate(order, 1):
        out[c]["rank"] = rank
    return out
