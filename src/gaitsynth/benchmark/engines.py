"""The rescue benchmark's two engines side by side: one kinematic and one MuJoCo
``results.json`` of the same suite and held-out courses, set controller by controller
and scenario by scenario (what the kinematic figures promise and physics keeps)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from gaitsynth.benchmark import suite
from gaitsynth.benchmark.metrics import aggregate
from gaitsynth.errors import ConfigError
from gaitsynth.fileio import atomic_write_text, read_text

ENGINES = ("kinematic", "mujoco")
#: the keys a benchmark ``results.json`` must carry to be set beside another
NEEDED = ("suite", "engine", "courses", "eval_seeds", "controllers", "scenarios", "command")


def load_results(path: Path, engine: str | None = None) -> dict[str, Any]:
    """Read a benchmark ``results.json`` that must be of ``engine`` (None: either);
    ConfigError names the problem when it is not one."""
    text = read_text(path, "benchmark results", ConfigError)
    try:
        res = json.loads(text)
    except json.JSONDecodeError as e:
        raise ConfigError(f"{path}: not a benchmark results.json ({e})") from None
    if not isinstance(res, dict) or any(k not in res for k in NEEDED):
        raise ConfigError(f"{path}: not a benchmark results.json (needs {', '.join(NEEDED)})")
    if engine is not None and res["engine"] != engine:
        raise ConfigError(f"{path}: engine {res['engine']!r}, expected {engine!r}")
    return res


def side_by_side(kin: dict[str, Any], mj: dict[str, Any]) -> dict[str, Any]:
    """Both engines' figures for every controller either ran, over the scenarios both
    ran (the aggregate of each engine recomputed on those, so the two are the same
    sum); ConfigError when the two are not of one suite and one set of courses."""
    for key in ("suite", "courses", "eval_seeds"):
        if kin[key] != mj[key]:
            raise ConfigError(
                f"the two results differ in {key} ({kin[key]!r} vs {mj[key]!r}): "
                "not the same held-out courses"
            )
    shared = [s for s in kin["scenarios"] if s in mj["scenarios"]]
    names = list(dict.fromkeys([*kin["controllers"], *mj["controllers"]]))
    per_engine = {}
    for eng, res in (("kinematic", kin), ("mujoco", mj)):
        table = {s: res["scenarios"][s] for s in shared}
        per_engine[eng] = aggregate(table) if shared else {}
    rows = {}
    for c in names:
        rows[c] = {eng: per_engine[eng].get(c) for eng in ENGINES}
    cells = {
        s: {c: {eng: res["scenarios"][s].get(c) for eng, res in (("kinematic", kin),
                                                                ("mujoco", mj))}
            for c in names}
        for s in shared
    }  # fmt: skip
    return {
        "suite": kin["suite"],
        "courses": kin["courses"],
        "eval_seeds": kin["eval_seeds"],
        "scenarios": shared,
        "only_one_engine": sorted(set(kin["scenarios"]) ^ set(mj["scenarios"])),
        "controllers": names,
        "aggregate": rows,
        "cells": cells,
        "commands": {"kinematic": kin["command"], "mujoco": mj["command"]},
    }


def _share(a: dict[str, Any] | None, key: str) -> str:
    return "-" if a is None else f"{a[key]:.0%}"


def _score(a: dict[str, Any] | None) -> str:
    return "-" if a is None else f"{a['score']:.3f}"


def report(sbs: dict[str, Any], command: str) -> list[str]:
    """The side-by-side page's lines; its third names the command that wrote it."""
    titles = {s.name: s.title for s in suite.SCENARIOS}
    md = [
        f"# Rescue benchmark {sbs['suite']}: kinematic and MuJoCo side by side",
        "",
        f"Regenerate: `{command}` writes this page as OUT/benchmark-engines/report.md, from "
        f"the results of `{sbs['commands']['kinematic']}` and "
        f"`{sbs['commands']['mujoco']}`.",
        "",
        f"The same {sbs['courses']} held-out courses of each scenario on both engines "
        f"(seeds {sbs['eval_seeds'][0]}..{sbs['eval_seeds'][-1]}), the same checkpoints "
        "(every learner trains on the kinematic engine). Scores are recomputed over the "
        "scenarios both engines ran, so a controller's two scores are means over the same "
        "scenarios: crossed share minus fell share, as in each engine's report. The "
        "kinematic model cannot fall: its fell share is 0 by construction.",
        "",
    ]
    if sbs["only_one_engine"]:
        md += [f"Left out (run on one engine only): {', '.join(sbs['only_one_engine'])}.", ""]
    md += [
        "## Controllers",
        "",
        "| controller | score kinematic | score MuJoCo | drop | crossed kinematic | "
        "crossed MuJoCo | fell MuJoCo | stuck kinematic | stuck MuJoCo |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def order(c: str) -> float:
        a = sbs["aggregate"][c]["mujoco"]
        return -a["score"] if a else 1.0

    for c in sorted(sbs["controllers"], key=order):
        k, m = sbs["aggregate"][c]["kinematic"], sbs["aggregate"][c]["mujoco"]
        drop = "-" if k is None or m is None else f"{k['score'] - m['score']:.3f}"
        md.append(
            f"| {c} | {_score(k)} | {_score(m)} | {drop} | {_share(k, 'crossed_share')} | "
            f"{_share(m, 'crossed_share')} | {_share(m, 'fell_share')} | "
            f"{_share(k, 'stuck_share')} | {_share(m, 'stuck_share')} |"
        )
    md += [
        "",
        "## Crossed per scenario (kinematic / MuJoCo, of the runs; MuJoCo falls in brackets)",
        "",
        "| controller | " + " | ".join(sbs["scenarios"]) + " |",
        "|---|" + "---|" * len(sbs["scenarios"]),
    ]
    for c in sbs["controllers"]:
        row = []
        for s in sbs["scenarios"]:
            k, m = sbs["cells"][s][c]["kinematic"], sbs["cells"][s][c]["mujoco"]
            kk = "-" if k is None else f"{k['crossed']}"
            mm = "-" if m is None else f"{m['crossed']} ({m['fell']})"
            row.append(f"{kk} / {mm}")
        md.append(f"| {c} | " + " | ".join(row) + " |")
    md += ["", "Scenarios: " + "; ".join(f"{s}: {titles.get(s, s)}" for s in sbs["scenarios"])
           + "."]  # fmt: skip
    return md


def write_side_by_side(kin_path: Path, mj_path: Path, out: Path, command: str) -> Path:
    """Write ``out/benchmark-engines/results.json`` and ``report.md`` (atomically) from a
    kinematic and a MuJoCo results file; return the report's path."""
    sbs = side_by_side(load_results(kin_path, "kinematic"), load_results(mj_path, "mujoco"))
    folder = out / "benchmark-engines"
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / "results.json", json.dumps(sbs, indent=2) + "\n")
    return atomic_write_text(folder / "report.md", "\n".join(report(sbs, command)) + "\n")
