"""Thesis Figs. 5.12-5.13: leg R1 held as a manipulator from the start, and lost."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.analysis import (
    analyse_gait,
    stability_violations,
)
from gaitsynth.experiments.common import synthesizer
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.runner import run
from gaitsynth.synth.training import train
from gaitsynth.viz.plots import (
    gait_diagram,
    save_figure,
)
from gaitsynth.viz.render import replays


def fig5_12(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    trained = synthesizer(seeds)
    train(trained, 3, 2000)
    res: dict[str, Any] = {}
    md = [
        f"Flat ground, {seeds} synthesizers trained first (speed reward), learning on.",
        "",
        "| case | controller | moving over the next 1000 steps | mean speed (m/s) | "
        "stability violations | periodic |",
        "|---|---|---|---|---|---|",
    ]
    for case, ev, lo in (
        ("R1 manipulator from the start", LegEvent(leg="R1", kind="manipulator"), 0),
        ("R1 lost at step 500", LegEvent(leg="R1", step=500), 500),
    ):
        sim = Simulator(events=(ev,))
        trs = run(sim, copy.deepcopy(trained), lo + 1000, batch=seeds).traces
        sp = [float(np.mean(t.speed[lo:])) for t in trs]
        fx = run(sim, FixedGaitController("tripod"), lo + 1000).traces[0]
        res[case] = {
            "synthesizer": {
                "moving": int(sum(v > 0 for v in sp)),
                "mean_speed": float(np.mean(sp)),
                "violations": int(sum(stability_violations(t) for t in trs)),
                "periodic": int(sum(analyse_gait(t, start=lo).periodic for t in trs)),
            },
            "fixed tripod": {
                "moving": int(np.mean(fx.speed[lo:]) > 0),
                "mean_speed": float(np.mean(fx.speed[lo:])),
                "violations": stability_violations(fx),
                "periodic": int(analyse_gait(fx, start=lo).periodic),
            },
        }
        x, f = res[case]["synthesizer"], res[case]["fixed tripod"]
        md.append(
            f"| {case} | synthesizer | {x['moving']}/{seeds} | {x['mean_speed']:.4f} | "
            f"{x['violations']} | {x['periodic']}/{seeds} |"
        )
        md.append(
            f"| {case} | fixed tripod | {f['moving']}/1 | {f['mean_speed']:.4f} | "
            f"{f['violations']} | {f['periodic']}/1 |"
        )
        tag = "manipulator" if lo == 0 else "lost"
        save_figure(gait_diagram(trs[0]), out / f"{tag}_synth_gait.png")
        save_figure(gait_diagram(fx), out / f"{tag}_tripod_gait.png")
        if lo:
            replays(trs[0], out / "replay_lost")
    ok = all(
        res[c]["synthesizer"]["moving"] >= 0.9 * seeds and res[c]["synthesizer"]["violations"] == 0
        for c in res
    )
    md += [
        "",
        "Thesis: the synthesizer keeps walking on five legs, not always periodically; "
        f"goal: moving in >= 90 % of seeds with zero violations: "
        f"{'agrees' if ok else 'does not agree'}.",
        "Figures (seed 0): `manipulator_*_gait.png`, `lost_*_gait.png`, `replay_lost/replay.html`.",
    ]
    return res, md
