"""Thesis Figs. 5.6-5.11: rough ground, the fixed gaits against the synthesizer.

Each preset's synthesizers (``gaitsynth.experiments.learners``; speed reward from random
starts, trained on flat ground first) walk every seeded rough course in the lowered
posture, the online presets learning on as they walk, the search learner with its
searched labels and learning off. The fixed tripod (the thesis's classical controller),
the fixed tetrapod and the fixed tripod with the ground search walk the same courses.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.analysis import (
    analyse_gait,
    hung_in_hole,
    summarise,
)
from gaitsynth.experiments.common import mean_of
from gaitsynth.experiments.learners import (
    BESIDE,
    DEFAULT,
    LABELS,
    TITLES,
    Setting,
    online,
    side_by_side,
    sim_config,
    trained,
)
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.viz.plots import (
    cm_plot,
    gait_diagram,
    save_figure,
    tip_x_plot,
    tip_xz_plot,
)
from gaitsynth.viz.render.replays import replays

STEPS = 6000  #: steps walked on each course
SESSIONS = 3  #: flat-ground sessions before the courses
SESSION_STEPS = 2000  #: steps per flat-ground session
#: the synthesizers' setting (the speed reward from random starts; ``learners.Setting``)
SETTINGS = (Setting(),)
FIXED = (
    ("fixed tripod", "tripod", False),
    ("fixed tetrapod", "tetrapod", False),
    ("fixed tripod + search", "tripod", True),
)
COLUMNS = (
    "| controller | runs | crossed | stuck for good | foot in a hole | mean time to cross (s) "
    "| mean speed (m/s) | mean stalled steps | stability violations |",
    "|---|---|---|---|---|---|---|---|---|",
)


def _smooth_gait(tr) -> str | None:
    rough_end = tr.terrain.rough_end
    if rough_end is None:
        return None
    idx = np.flatnonzero(tr.body_x > rough_end + 1.0)
    if len(idx) < 300:
        return None
    return analyse_gait(tr, start=int(idx[0])).name


def _summaries(trs: list) -> list[dict[str, Any]]:
    """Each run's ``summarise``, whether a foot hung in a hole, and its gait on the
    smooth part (``_smooth_gait``)."""
    return [
        {**summarise(t), "hung_in_hole": hung_in_hole(t), "smooth_gait": _smooth_gait(t)}
        for t in trs
    ]


def _row(ss: list[dict[str, Any]]) -> dict[str, Any]:
    """One controller's figures over its runs ``ss`` (``_summaries``)."""
    done = [s for s in ss if s["reached_goal"]]
    return {
        "runs": len(ss),
        "crossed": len(done),
        "stuck_for_good": int(sum(s["stuck_from"] is not None for s in ss)),
        "short_of_goal": int(sum(not s["reached_goal"] and s["stuck_from"] is None for s in ss)),
        "foot_in_hole": int(sum(s["hung_in_hole"] for s in ss)),
        "mean_time_to_cross": mean_of(s["time_to_goal"] for s in done),
        "mean_speed": float(np.mean([s["mean_speed"] for s in ss])),
        "mean_stalled": float(np.mean([s["stalled_steps"] for s in ss])),
        "violations": int(sum(s["stability_violations"] for s in ss)),
    }


def _line(name: str, x: dict[str, Any]) -> str:
    """A row of the controllers' table."""
    ttc = f"{x['mean_time_to_cross']:.1f}" if x["mean_time_to_cross"] is not None else "-"
    return (
        f"| {name} | {x['runs']} | {x['crossed']} | {x['stuck_for_good']} | "
        f"{x['foot_in_hole']} | {ttc} | {x['mean_speed']:.4f} | {x['mean_stalled']:.0f} | "
        f"{x['violations']} |"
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
    return _summaries(trs)


def _walk(out: Path, learner: str, prefix: str, *, seeds: int, terrains: int
          ) -> tuple[dict[str, Any], list[str]]:  # fmt: skip
    """One learner's synthesizers, trained on flat ground, on every course: robot
    k B + b is seed b's copy on course k, all in one batch (the same bits as a run per
    course, ``Simulator.courses``)."""
    synth, flat = trained(learner, seeds, SETTINGS[0], SESSIONS, SESSION_STEPS)
    courses = tuple(generate_rough_terrain(k) for k in range(terrains) for _ in range(seeds))
    sim = Simulator(courses=courses, config=sim_config(learner, posture="lowered"))
    own = {"synthesizer": synth.config.model_dump(mode="json")}  # the traces record it
    trs = run(sim, synth.tiled(terrains), STEPS, batch=seeds * terrains, extra_config=own).traces
    ss = _summaries(trs)
    figs = [
        save_figure(plot(trs[0]), out / f"synth_{tag}.png").name
        for plot, tag in (
            (tip_xz_plot, "tip_xz"),
            (gait_diagram, "gait"),
            (cm_plot, "cm"),
            (tip_x_plot, "tip_x"),
        )  # fmt: skip
    ]
    figs = [prefix + f for f in figs]
    if not prefix:
        replays(trs[0], out / "replay_synth", engine="matplotlib")
        figs.append("replay_synth/replay.html")
    res = _row(ss)
    smooth = [s["smooth_gait"] for s in ss if s["smooth_gait"] is not None]
    res["tripod_on_smooth_part"] = [sum(g == "tripod" for g in smooth), len(smooth)]
    res["search_holes"] = bool(synth.config.search_holes)
    last = [runs[-1] for runs in flat]
    res["flat_speed"] = float(np.mean([r.mean_speed for r in last]))
    res["flat_tripods"] = int(sum(r.gait == "tripod" for r in last))
    ok = res["crossed"] >= 0.9 * res["runs"]
    res["claims"] = [{
        "claim": "Figs. 5.6-5.11: where the fixed tripod stalls, the synthesizer crosses "
        "the rough courses (goal: >= 90 % of runs)",
        "figure": f"crossed {res['crossed']}/{res['runs']}, stuck {res['stuck_for_good']}, "
        f"violations {res['violations']}",
        "agrees": ok,
    }]  # fmt: skip
    how = (
        f"{SESSIONS} sessions x {SESSION_STEPS} steps from random starts, learning on, "
        "and learning on while it walks the courses"
        if online(learner)
        else f"labels searched, then {SESSIONS} sessions x {SESSION_STEPS} steps from random "
        "starts, learning off, and learning off on the courses"
    )
    search = (
        "searches the ground under a foot that finds none"
        if res["search_holes"]
        else "has no ground search: a foot lowered into a hole deeper than reach waits, as "
        "the fixed tripod's does"
    )
    md = [
        f"{seeds} synthesizers trained on flat ground first (speed reward, {how}); "
        f"{res['runs']} runs. This learner {search}. On flat ground, in the last session: "
        f"a mean speed of {res['flat_speed']:.4f} m/s, a tripod in {res['flat_tripods']}/"
        f"{seeds}.",
        "",
        f"Crossed {res['crossed']}/{res['runs']}, stuck for good {res['stuck_for_good']}, "
        f"still short of the goal after {STEPS} steps {res['short_of_goal']}; a foot hung in "
        f"a hole deeper than reach in {res['foot_in_hole']}; stability violations "
        f"{res['violations']}. Back in a tripod on the smooth part (of the runs that "
        f"reached it): {res['tripod_on_smooth_part'][0]}/{len(smooth)}.",
        f"Thesis: the synthesizer crosses (goal: >= 90 % of runs): "
        f"{'agrees' if ok else 'does not agree'}.",
        "",
        "Figures (course 0, seed 0): " + ", ".join(f"`{f}`" for f in figs) + ".",
    ]
    return res, md


def fig5_6(out: Path, seeds: int, terrains: int, learner: str = DEFAULT
           ) -> tuple[dict, list[str]]:  # fmt: skip
    """The fixed gaits' runs go to a process of their own while the learners walk
    (``side_by_side``; the figures are the same either way)."""
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=1) as pool:
        jobs = [pool.submit(_fixed, out, terrains, name, g, search, STEPS)
                for name, g, search in FIXED]  # fmt: skip
        walk = partial(_walk, seeds=seeds, terrains=terrains)
        res, md = side_by_side(out, learner, walk, seeds, list(SETTINGS))
        rows = {name: job.result() for (name, _, _), job in zip(FIXED, jobs, strict=True)}
    names = [learner] if online(learner) else [DEFAULT, *BESIDE]
    synth = {n: res if online(learner) else res[n] for n in names}
    fixed = {name: _row(ss) for name, ss in rows.items()}
    pits = [k for k in range(terrains) if generate_rough_terrain(k).has_pits]
    tri = rows["fixed tripod"]
    stuck_when_hung = sum(s["hung_in_hole"] and s["stuck_from"] is not None for s in tri)
    fixed["fixed tripod"]["stuck_when_foot_in_hole"] = int(stuck_when_hung)
    head = [
        f"{terrains} seeded rough courses (rough section then smooth ground), lowered "
        f"posture, {STEPS} steps; each learner's {seeds} synthesizers trained on flat ground "
        f"first walk every course ({seeds * terrains} runs), the fixed gaits one run per "
        "course. Stuck for good: the run ends with at least 100 steps in which nothing "
        "moved; foot in a hole: a foot lowered into a hole deeper than reach hung there for "
        "20 steps or more.",
        "",
        *COLUMNS,
        *(_line(f"synthesizer, {LABELS[n]}", synth[n]) for n in names),
        *(_line(name, x) for name, x in fixed.items()),
        "",
    ]
    fs, ft = fixed["fixed tripod + search"], fixed["fixed tripod"]
    compare = []
    for n in names:
        x = synth[n]
        if x["search_holes"]:
            verdict = (
                "the search, not the learning, is what gets the feet out of the holes here."
                if fs["crossed"] / fs["runs"] >= x["crossed"] / x["runs"]
                else "the synthesizer adds to what the search alone does."
            )
            compare.append(
                f"The {TITLES[n]}, with the ground search, crosses {x['crossed']}/{x['runs']} "
                f"runs against the fixed tripod + search's {fs['crossed']}/{fs['runs']}: " + verdict
            )
        else:
            compare.append(
                f"The {TITLES[n]}, without the search, crosses {x['crossed']}/{x['runs']} "
                f"runs (stuck for good in {x['stuck_for_good']}) against the fixed "
                f"tripod's {ft['crossed']}/{ft['runs']} (stuck in {ft['stuck_for_good']})."
            )
    tail = [
        "",
        "## The fixed gaits and the ground search",
        "",
        "A foot that finds no ground searches, if its controller has the search: it is "
        "lifted, moved back Sd/4 and lowered again (docs/decisions/ground-search.md). "
        "'fixed tripod + search' is the fixed tripod with the same search, to show what the "
        "search alone buys; 'fixed tripod' is the thesis's classical controller, which waits "
        "for good. The fixed gaits walk with the library's simulator settings (the elevator "
        "reflex on, as every preset but those with the thesis's mechanisms alone).",
        "",
        f"Courses with a pit: {len(pits)}/{terrains}; a fixed-tripod foot lowered into a "
        f"hole deeper than reach on {ft['foot_in_hole']}/{terrains}, and the fixed tripod is "
        f"stuck for good on {stuck_when_hung} of those ({ft['stuck_for_good']}/{terrains} "
        "courses in all).",
        *compare,
        "Figures (course 0): `tripod_tip_xz.png`, `tripod_gait.png`.",
    ]
    out_res = {**res, "fixed": fixed, "courses_with_pit": len(pits)}
    return out_res, [*head, *md, *tail]
