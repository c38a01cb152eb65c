"""Thesis Figs. 5.12-5.13: leg R1 held as a manipulator from the start, and lost mid-walk.

Each learner's synthesizers (``gaitsynth.experiments.learners``; speed reward, trained on
flat ground first) and the fixed gaits walk ``AFTER`` steps past the event. A robot is
moving when its mean speed over those steps is at least ``MOVING_SHARE`` of its intact
speed: the same controller's (a copy of the same trained robot's) mean speed with all six
legs over the same steps. A crawl at a few mm/s is not walking on: a mean speed above
zero would count it.
"""

from __future__ import annotations

import copy
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.analysis import analyse_gait, stability_violations
from gaitsynth.experiments.learners import (
    DEFAULT,
    Setting,
    online,
    side_by_side,
    sim_config,
    trained,
)
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.runner import run
from gaitsynth.trace import Trace
from gaitsynth.viz.plots import gait_diagram, save_figure
from gaitsynth.viz.render.replays import replays

#: a robot is moving if its mean speed after the event is at least this share of its
#: intact speed (and above zero)
MOVING_SHARE = 0.2
AFTER = 1000  #: steps walked after the event
LOST_AT = 500  #: the step at which R1 is lost (Fig. 5.13)
#: (name, the event, the first step after it, the figures' tag)
CASES = (
    ("R1 manipulator from the start", LegEvent(leg="R1", kind="manipulator"), 0, "manipulator"),
    (f"R1 lost at step {LOST_AT}", LegEvent(leg="R1", step=LOST_AT), LOST_AT, "lost"),
)
FIXED = ("tripod", "tetrapod", "wave")  #: the fixed gaits walked beside the synthesizers
#: the synthesizers' setting (the speed reward from random starts; ``learners.Setting``)
SETTINGS = (Setting(),)


def moving(speed: np.ndarray, intact: np.ndarray, share: float = MOVING_SHARE) -> np.ndarray:
    """Which robots are moving: mean speed (m/s) above zero and at least ``share`` of
    the same robot's intact mean speed (m/s), each (B,)."""
    speed, intact = np.asarray(speed, float), np.asarray(intact, float)
    return (speed > 0) & (speed >= share * intact)


def summary(trs: list[Trace], intact: list[Trace], start: int) -> dict[str, Any]:
    """The figures of one controller's robots from step ``start`` on: traces ``trs``
    with the event, ``intact`` the same robots' with six legs over the same steps."""
    sp = np.array([np.mean(t.speed[start:]) for t in trs])
    it = np.array([np.mean(t.speed[start:]) for t in intact])
    whole = float(np.mean(it))
    return {
        "robots": len(trs),
        "moving": int(moving(sp, it).sum()),
        "mean_speed": float(np.mean(sp)),
        "intact_speed": whole,
        "share_of_intact": float(np.mean(sp)) / whole if whole > 0 else None,
        "violations": int(sum(stability_violations(t) for t in trs)),
        "periodic": int(sum(analyse_gait(t, start=start).periodic for t in trs)),
    }


def fig5_12(
    out: Path, seeds: int, terrains: int, learner: str = DEFAULT, sessions: int = 3,
    steps: int = 2000,
) -> tuple[dict, list[str]]:  # fmt: skip
    run_one = partial(_fig5_12, seeds=seeds, sessions=sessions, steps=steps)
    res, md = side_by_side(out, learner, run_one, seeds, list(SETTINGS))
    fixed, lines = _fixed(out)
    return {**res, "moving_share": MOVING_SHARE, "fixed": fixed}, [*md, "", *lines]


def _fig5_12(
    out: Path, learner: str, prefix: str, *, seeds: int, sessions: int, steps: int
) -> tuple[dict, list[str]]:
    synth, _ = trained(learner, seeds, SETTINGS[0], sessions, steps)
    cfg = sim_config(learner)
    res: dict[str, Any] = {}
    figs = []
    for case, ev, lo, tag in CASES:
        trs = run(Simulator(events=(ev,), config=cfg), copy.deepcopy(synth), lo + AFTER,
                  batch=seeds).traces  # fmt: skip
        intact = run(Simulator(config=cfg), copy.deepcopy(synth), lo + AFTER, batch=seeds).traces
        res[case] = summary(trs, intact, lo)
        figs.append(prefix + save_figure(gait_diagram(trs[0]), out / f"{tag}_synth_gait.png").name)
        if lo and not prefix:
            replays(trs[0], out / "replay_lost", engine="matplotlib")
            figs.append("replay_lost/replay.html")
    how = (
        f"{sessions} sessions x {steps} steps from random starts, learning on, also while it walks"
        if online(learner)
        else f"labels searched, then {sessions} sessions x {steps} steps from random starts, "
        "learning off"
    )
    md = [
        f"Flat ground, {seeds} synthesizers trained first (speed reward, {how}), then "
        f"walked {AFTER} steps past the event. Moving: a mean speed over those steps of at "
        f"least {MOVING_SHARE * 100:.0f} % of the same robot's intact speed (six legs, the same "
        "steps).",
        "",
        *_table([((case,), x) for case, x in res.items()], ("case",), "robots moving"),
    ]
    ok = {c: x["moving"] >= 0.9 * seeds and x["violations"] == 0 for c, x in res.items()}
    res["claims"] = [
        {
            "claim": f"Fig. 5.{12 + k}: {case}: keeps walking on five legs (goal: >= 90 % of "
            f"robots moving, zero stability violations)",
            "figure": f"moving {res[case]['moving']}/{seeds}, violations {res[case]['violations']}",
            "agrees": ok[case],
        }
        for k, (case, *_) in enumerate(CASES)
    ]
    md += [
        "",
        "Thesis: the synthesizer keeps walking on five legs, not always periodically; goal: "
        "moving in >= 90 % of robots with zero violations: "
        + "; ".join(f"{c}: {'agrees' if v else 'does not agree'}" for c, v in ok.items())
        + ".",
        "",
        "Figures (seed 0): " + ", ".join(f"`{f}`" for f in figs),
    ]
    return res, md


def _table(rows: list[tuple[tuple[str, ...], dict[str, Any]]], first: tuple[str, ...],
           who: str) -> list[str]:  # fmt: skip
    """A report table of ``summary``s, each row led by its cells under ``first``."""
    lines = [
        "| " + " | ".join(first) + f" | {who} | mean speed (m/s) | intact speed (m/s) | "
        "share of intact | stability violations | periodic |",
        "|" + "---|" * (len(first) + 6),
    ]
    for cells, x in rows:
        share = f"{x['share_of_intact']:.2f}" if x["share_of_intact"] is not None else "-"
        lines.append(
            "| " + " | ".join(cells) + f" | {x['moving']}/{x['robots']} | "
            f"{x['mean_speed']:.4f} | {x['intact_speed']:.4f} | {share} | {x['violations']} | "
            f"{x['periodic']}/{x['robots']} |"
        )
    return lines


def _fixed(out: Path) -> tuple[dict[str, dict[str, Any]], list[str]]:
    """The fixed gaits (one robot each, deterministic) in each case, and their section."""
    res: dict[str, dict[str, Any]] = {gait: {} for gait in FIXED}
    rows = []
    figs = []
    for case, ev, lo, tag in CASES:
        for gait in FIXED:
            sim = Simulator(events=(ev,), config=SimulatorConfig())
            tr = run(sim, FixedGaitController(gait), lo + AFTER).traces[0]
            intact = run(Simulator(), FixedGaitController(gait), lo + AFTER).traces[0]
            res[gait][case] = summary([tr], [intact], lo)
            rows.append(((case, gait), res[gait][case]))
            figs.append(save_figure(gait_diagram(tr), out / f"{tag}_{gait}_gait.png").name)
    lines = [
        "## The fixed gaits",
        "",
        f"One robot per gait (deterministic), {AFTER} steps past the event; moving as above.",
        "",
        *_table(rows, ("case", "gait"), "moving"),
        "",
        "Figures: " + ", ".join(f"`{f}`" for f in figs),
    ]
    return res, lines
