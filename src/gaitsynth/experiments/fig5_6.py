"""Thesis Figs. 5.6-5.11: rough ground, the fixed gaits against the synthesizer."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.analysis import (
    analyse_gait,
    hung_in_hole,
    summarise,
)
from gaitsynth.experiments.common import mean_of, synthesizer
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.synth.training import train
from gaitsynth.viz.plots import (
    cm_plot,
    gait_diagram,
    save_figure,
    tip_x_plot,
    tip_xz_plot,
)
from gaitsynth.viz.render import replays


def _smooth_gait(tr) -> str | None:
    rough_end = tr.terrain.rough_end
    if rough_end is None:
        return None
    idx = np.flatnonzero(tr.body_x > rough_end + 1.0)
    if len(idx) < 300:
        return None
    return analyse_gait(tr, start=int(idx[0])).name


FIXED = (
    ("fixed tripod", "tripod", False),
    ("fixed tetrapod", "tetrapod", False),
    ("fixed tripod + search", "tripod", True),
)


def _fixed(out: Path, terrains: int, name: str, gait: str, search: bool, steps: int) -> list:
    """One fixed gait on rough courses 0..terrains-1 (lowered posture), one robot per
    course in one batch: their summaries; course 0's fixed tripod also draws its figures."""
    courses = tuple(generate_rough_terrain(k) for k in range(terrains))
    sim = Simulator(courses=courses, config=SimulatorConfig(posture="lowered"))
    trs = run(sim, FixedGaitController(gait, search_holes=search), steps, batch=terrains).traces
    if name == "fixed tripod":
        save_figure(tip_xz_plot(trs[0]), out / "tripod_tip_xz.png")
        save_figure(gait_diagram(trs[0]), out / "tripod_gait.png")
    return [{**summarise(t), "hung_in_hole": hung_in_hole(t)} for t in trs]


def fig5_6(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    """The fixed gaits' runs go to a second process while the synthesizers walk here
    (the figures are the same either way). Each walks every course in one batch (robot b
    on course b: the same bits as a run per course, ``Simulator.courses``)."""
    from concurrent.futures import ProcessPoolExecutor

    steps = 6000
    with ProcessPoolExecutor(max_workers=1) as pool:
        fixed = [pool.submit(_fixed, out, terrains, name, g, search, steps)
                 for name, g, search in FIXED]  # fmt: skip
        trained = synthesizer(seeds)
        train(trained, 3, 2000)
        lowered = SimulatorConfig(posture="lowered")
        rows: dict[str, list[dict]] = {"synthesizer": [], **{name: [] for name, _, _ in FIXED}}
        # course k's walkers are copies of the trained synthesizers (robots k B .. k B + B - 1)
        courses = tuple(generate_rough_terrain(k) for k in range(terrains) for _ in range(seeds))
        sim = Simulator(courses=courses, config=lowered)
        trs = run(sim, trained.tiled(terrains), steps, batch=seeds * terrains).traces
        for t in trs:
            s = summarise(t)
            s["smooth_gait"] = _smooth_gait(t)
            rows["synthesizer"].append(s)
        save_figure(tip_xz_plot(trs[0]), out / "synth_tip_xz.png")
        save_figure(gait_diagram(trs[0]), out / "synth_gait.png")
        save_figure(cm_plot(trs[0]), out / "synth_cm.png")
        save_figure(tip_x_plot(trs[0]), out / "synth_tip_x.png")
        replays(trs[0], out / "replay_synth")
        for (name, _, _), job in zip(FIXED, fixed, strict=True):
            rows[name] = job.result()
    res: dict[str, Any] = {}
    md = [
        f"{terrains} seeded rough courses (rough section then smooth ground), lowered "
        f"posture, {steps} steps; the synthesizer ({seeds} seeds) trained on flat ground "
        "first, learning on while it walks.",
        "",
        "| controller | runs | crossed | mean time to cross (s) | mean speed (m/s) | "
        "mean stalled steps | stability violations |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, ss in rows.items():
        done = [s for s in ss if s["reached_goal"]]
        res[name] = {
            "runs": len(ss),
            "crossed": len(done),
            "mean_time_to_cross": mean_of(s["time_to_goal"] for s in done),
            "mean_speed": float(np.mean([s["mean_speed"] for s in ss])),
            "mean_stalled": float(np.mean([s["stalled_steps"] for s in ss])),
            "violations": int(sum(s["stability_violations"] for s in ss)),
        }
        x = res[name]
        ttc = f"{x['mean_time_to_cross']:.1f}" if x["mean_time_to_cross"] is not None else "-"
        md.append(
            f"| {name} | {x['runs']} | {x['crossed']} | {ttc} | {x['mean_speed']:.4f} | "
            f"{x['mean_stalled']:.0f} | {x['violations']} |"
        )
    smooth = [s["smooth_gait"] for s in rows["synthesizer"] if s["smooth_gait"] is not None]
    res["synthesizer"]["tripod_on_smooth_part"] = [sum(g == "tripod" for g in smooth), len(smooth)]
    pits = [k for k in range(terrains) if generate_rough_terrain(k).has_pits]
    tri_stuck = [s["stuck_from"] is not None for s in rows["fixed tripod"]]
    tri_hung = [s["hung_in_hole"] for s in rows["fixed tripod"]]
    stuck_when_hung = sum(a and b for a, b in zip(tri_hung, tri_stuck, strict=True))
    res["fixed tripod"]["courses_with_pit"] = len(pits)
    res["fixed tripod"]["foot_in_hole"] = int(sum(tri_hung))
    res["fixed tripod"]["stuck_when_foot_in_hole"] = int(stuck_when_hung)
    res["fixed tripod"]["stuck_for_good"] = int(sum(tri_stuck))
    ok = res["synthesizer"]["crossed"] >= 0.9 * res["synthesizer"]["runs"]
    sy, fs = res["synthesizer"], res["fixed tripod + search"]
    md += [
        "",
        "A foot of the synthesizer that finds no ground searches: it is lifted, moved back "
        "Sd/4 and lowered again (docs/decisions/ground-search.md). "
        "'fixed tripod + search' is the fixed "
        "tripod with the same search, to show what the search alone buys; 'fixed tripod' "
        "is the thesis's classical controller, which waits for good.",
        "",
        f"Synthesizer runs back in a tripod on the smooth part (of those that reached "
        f"it): {sum(g == 'tripod' for g in smooth)}/{len(smooth)}. Courses with a pit: "
        f"{len(pits)}/{terrains}; a fixed-tripod foot lowered into a hole deeper than "
        f"reach on {sum(tri_hung)}/{terrains}, and the fixed tripod is stuck for good on "
        f"{stuck_when_hung} of those ({sum(tri_stuck)}/{terrains} courses in all).",
        f"Thesis: the fixed tripod stalls, the synthesizer crosses (goal: >= 90 % of runs): "
        f"{'agrees' if ok else 'does not agree'}.",
        f"With the same search the fixed tripod crosses {fs['crossed']}/{fs['runs']} courses "
        f"against the synthesizer's {sy['crossed']}/{sy['runs']} runs: "
        + (
            "the search, not the learning, is what gets the feet out of the holes here."
            if fs["crossed"] / fs["runs"] >= sy["crossed"] / sy["runs"]
            else "the synthesizer adds to what the search alone does."
        ),
        "Figures (course 0; synthesizer seed 0): `tripod_tip_xz.png`, `tripod_gait.png`, "
        "`synth_tip_xz.png`, `synth_gait.png`, `synth_cm.png`, `synth_tip_x.png`, "
        "`replay_synth/replay.html`.",
    ]
    return res, md
