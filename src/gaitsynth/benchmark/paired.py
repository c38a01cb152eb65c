"""Two runs of the rescue benchmark on one engine and the same held-out courses, set
walk by walk: before and after a change (of the code, or of ``--physics``). Per
controller that both ran: how each walk's outcome moved, and the score's difference
with a paired interval (``metrics.bootstrap_scores``: the same draw of courses for
both runs), so that a change is told from the chaos of the walks themselves."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from gaitsynth.benchmark.engines import load_results
from gaitsynth.benchmark.metrics import (
    LEVEL,
    WalkRecord,
    aggregate,
    bootstrap_scores,
    percentile_interval,
    scenario_table,
)
from gaitsynth.errors import ConfigError
from gaitsynth.fileio import atomic_write_text

OUTCOMES = ("crossed", "fell", "stuck", "flagged", "walking")  #: "walking": at the time limit


def outcome(run: dict[str, Any]) -> str:
    """A walk's outcome: crossed, fell, stuck, flagged, or walking (at the time limit)."""
    for k in OUTCOMES[:-1]:
        if run[k]:
            return k
    return "walking"


def compare(before: dict[str, Any], after: dict[str, Any]) -> dict[str, Any]:
    """Per controller both runs walked, over the scenarios both ran: the walks' outcome
    moves (``moves``: "crossed -> fell": count, the same outcome left out), the runs'
    scores over those scenarios and the difference after - before with its paired
    percentile interval. ConfigError where the two are not of one suite, engine and set
    of courses."""
    for key in ("suite", "engine", "courses", "eval_seeds"):
        if before[key] != after[key]:
            raise ConfigError(f"the two results differ in {key} ({before[key]!r} vs "
                              f"{after[key]!r}): not the same walks")  # fmt: skip
    shared = [s for s in before["scenarios"] if s in after["scenarios"]]
    names = [c for c in before["controllers"] if c in after["controllers"]]
    runs = {}
    for tag, res in (("before", before), ("after", after)):
        runs[tag] = {(r["controller"], r["scenario"], r["course"]): r for r in res["runs"]
                     if r["controller"] in names and r["scenario"] in shared}  # fmt: skip
    if not names or not shared:
        raise ConfigError("the two results share no controller and scenario")
    records = [WalkRecord(**{**r, "controller": f"{tag}:{r['controller']}"})
               for tag in ("before", "after") for r in runs[tag].values()]  # fmt: skip
    boot = bootstrap_scores(records)
    agg = aggregate(scenario_table(records))  # the scores over the shared scenarios
    out: dict[str, Any] = {}
    for c in names:
        moves: dict[str, int] = {}
        for key, b in runs["before"].items():
            a = runs["after"].get(key)
            if key[0] != c or a is None or outcome(a) == outcome(b):
                continue
            move = f"{outcome(b)} -> {outcome(a)}"
            moves[move] = moves.get(move, 0) + 1
        score = {tag: agg[f"{tag}:{c}"]["score"] for tag in ("before", "after")}
        out[c] = {
            "walks": sum(1 for k in runs["before"] if k[0] == c),
            "moved": sum(moves.values()),
            "moves": dict(sorted(moves.items())),
            "score_before": score["before"],
            "score_after": score["after"],
            "difference": score["after"] - score["before"],
            "ci": percentile_interval(boot[f"after:{c}"] - boot[f"before:{c}"]),
        }
    return {"suite": before["suite"], "engine": before["engine"], "courses": before["courses"],
            "scenarios": shared, "controllers": out, "level": LEVEL,
            "commands": {"before": before["command"], "after": after["command"]}}  # fmt: skip


def report(cmp: dict[str, Any], command: str) -> list[str]:
    """The page's lines; its third names the command that wrote it."""
    md = [
        f"# Rescue benchmark {cmp['suite']} on {cmp['engine']}: two runs, walk by walk",
        "",
        f"Regenerate: `{command}` writes this page as OUT/benchmark-paired/report.md.",
        "",
        f"Before: `{cmp['commands']['before']}`; after: `{cmp['commands']['after']}`. "
        f"The same {cmp['courses']} held-out courses of each of the scenarios both ran "
        f"({', '.join(cmp['scenarios'])}). *Difference*: the score after less before "
        f"(crossed share less fell share, the mean over those scenarios), with its "
        f"{cmp['level']:.0%} interval from a bootstrap over the courses, the same draw "
        "for both runs; where it holds 0, these courses do not tell the runs apart. "
        "*Moved*: walks whose outcome differs (*walking*: still walking at the time limit).",
        "",
        "| controller | walks | moved | score before | score after | difference | "
        "interval | moves |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c, v in cmp["controllers"].items():
        moves = "; ".join(f"{k}: {n}" for k, n in v["moves"].items()) or "-"
        md.append(
            f"| {c} | {v['walks']} | {v['moved']} | {v['score_before']:.3f} | "
            f"{v['score_after']:.3f} | {v['difference']:+.3f} | {v['ci'][0]:+.3f} to "
            f"{v['ci'][1]:+.3f} | {moves} |"
        )
    return md


def write_paired(before: Path, after: Path, out: Path, command: str) -> Path:
    """Write ``out/benchmark-paired/results.json`` and ``report.md`` (atomically) from two
    benchmark results files; return the report's path."""
    cmp = compare(load_results(before), load_results(after))
    folder = out / "benchmark-paired"
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / "results.json", json.dumps(cmp, indent=2) + "\n")
    return atomic_write_text(folder / "report.md", "\n".join(report(cmp, command)) + "\n")
