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
  broken by the mean time to cross (shorter first), never by tuning;
* the **interval** of a score is a paired bootstrap over the evaluation courses
  (``score_intervals``); of a share, Wilson's (``wilson``). Ten courses a scenario move
  a cell's score by 0.1 a walk, so differences of a walk or two are within them.
"""

from __future__ import annotations

import math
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


#: the bootstrap of ``score_intervals``: resamples and seed (the same runs give the same
#: intervals, to the bit)
BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED = 2000, 0
LEVEL = 0.95  #: the intervals' coverage


def wilson(k: int, n: int, level: float = LEVEL) -> tuple[float, float]:
    """The Wilson score interval of a share k/n (k successes in n runs) at ``level``:
    unlike k/n +- its normal error it stays within [0, 1] and is not empty at 0/n or
    n/n (10 runs, 0 crossed: 0 to 0.28)."""
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n and n >= 1, got k={k}, n={n}")
    from scipy.stats import norm

    z = float(norm.ppf(0.5 + level / 2))
    p, z2 = k / n, z * z
    mid = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, mid - half), min(1.0, mid + half)


def bootstrap_scores(
    records: list[WalkRecord], resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED
) -> dict[str, np.ndarray]:
    """Each controller's aggregate score (the mean over its scenarios of crossed less
    fell share) in ``resamples`` draws of the evaluation courses, each scenario's
    courses drawn with replacement, the same draw for every controller: (resamples,)
    per controller. ValueError where a controller did not walk every course of a
    scenario it ran."""
    per: dict[str, dict[str, dict[int, float]]] = {}
    for r in records:  # a run's part in its cell's score: crossed +1, fell -1, else 0
        per.setdefault(r.controller, {}).setdefault(r.scenario, {})[r.course] = (
            float(r.crossed) - float(r.fell))  # fmt: skip
    scenarios = list(dict.fromkeys(r.scenario for r in records))
    courses = {s: sorted({r.course for r in records if r.scenario == s}) for s in scenarios}
    rng = np.random.default_rng(seed)
    draws = {s: rng.integers(0, len(courses[s]), size=(resamples, len(courses[s])))
             for s in scenarios}  # fmt: skip
    boot: dict[str, np.ndarray] = {}
    for c, by in per.items():
        total = np.zeros(resamples)
        for s, runs in by.items():
            if sorted(runs) != courses[s]:
                raise ValueError(f"{c} did not walk every course of {s}")
            total += np.array([runs[k] for k in courses[s]])[draws[s]].mean(axis=1)
        boot[c] = total / len(by)
    return boot


def percentile_interval(samples: np.ndarray, level: float = LEVEL) -> list[float]:
    """The central percentile interval [lo, hi] of ``samples`` at ``level``."""
    q = 100 * (1 - level) / 2
    return [float(np.percentile(samples, q)), float(np.percentile(samples, 100 - q))]


def score_intervals(
    records: list[WalkRecord],
    agg: dict[str, dict[str, Any]],
    resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
    level: float = LEVEL,
) -> dict[str, Any]:
    """How far the draw of courses moves each controller's aggregate score (``aggregate``'s
    ``agg``; its rank 1 is "the first"): a bootstrap over the evaluation courses, each
    scenario's courses drawn with replacement, the same draw for every controller (they
    walked the same courses, so a comparison is paired). Per controller (``controllers``):
    ``score_ci``, the percentile interval of its score at ``level``; ``vs_first``, its
    score less the first's and that difference's interval ([0, 0] for the first). A
    difference whose interval holds 0 is one these courses cannot tell from none.
    ValueError where a controller did not walk every course of a scenario it ran."""
    boot = bootstrap_scores(records, resamples, seed)
    first = min(agg, key=lambda c: agg[c]["rank"])
    out: dict[str, Any] = {}
    for c, b in boot.items():
        out[c] = {
            "score_ci": percentile_interval(b, level),
            "vs_first": {
                "controller": first,
                "difference": agg[c]["score"] - agg[first]["score"],
                "ci": percentile_interval(b - boot[first], level),
            },
        }
    return {"level": level, "resamples": resamples, "seed": seed, "controllers": out}
