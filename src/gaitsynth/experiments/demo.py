"""``gaitsynth demo``: the walking robot end to end, with figures and a short report.

It shows the kinematic hexapod and the classical fixed gaits (thesis ch. 4 and the
fixed-tripod baseline of section 5.3) on flat ground, on seeded rough courses and with
a leg lost mid-walk; then gait synthesizers trained on flat ground, walked over rough
courses and with a lost leg: by the search learner (the default,
``gaitsynth.experiments.learners``) with the thesis learner under the thesis's
mechanisms alone beside it, or by one preset alone. Every figure is over all robots it ran.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from gaitsynth.analysis import predicted_speed, stability_violations, summarise, velocity_law_check
from gaitsynth.experiments.learners import (
    BESIDE,
    DEFAULT,
    PRESETS,
    TITLES,
    Setting,
    check_preset,
    online,
    sim_config,
    trained,
)
from gaitsynth.fileio import atomic_write_text
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.viz.plots import save_run_plots
from gaitsynth.viz.render.replays import replays

GROUP_SIZE = {"tripod": 3, "tetrapod": 2, "wave": 1}


def run_demo(
    out: Path,
    terrains: int = 10,
    steps: int = 2000,
    progress: bool = False,
    synth_seeds: int = 10,
    workers: int = 2,
    preset: str = DEFAULT,
) -> dict:
    """Run the demo into ``out``; returns the figures it reports. Its parts (the fixed
    gaits; the synthesizers of each preset, ``gaitsynth.experiments.learners``: the
    search learner with ``thesis-thesis`` beside it, or one preset alone) are
    independent and run on two processes when ``workers`` > 1: the figures are the same
    either way (a search's robots get the same bits in any batch of two or more)."""
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    learners = [preset, BESIDE[0]] if check_preset(preset) == DEFAULT else [preset]
    synth: dict[str, Any] = {}
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        # two chains of about equal length on two processes: the fixed gaits and then the
        # other learners' parts in a worker, the first learner's part (the search
        # learner's: its search, serially as one batch, then its walks) here. The other
        # learners' parts start once the first learner has trained: its walks compiled
        # the synthesizer's loop (``synth.session``) into numba's cache, which they then
        # load rather than compile it a second time at once
        with ProcessPoolExecutor(max_workers=1) as pool:
            fixed = pool.submit(_fixed_gaits, out, terrains, steps, False)
            first = trained(learners[0], synth_seeds, Setting(), 3, steps, progress=progress)
            jobs = [(n, pool.submit(_synthesizer, out, synth_seeds, steps, False, n))
                    for n in learners[1:]]  # fmt: skip
            synth[learners[0]] = _walked(out, synth_seeds, steps, learners[0], *first)
            results = fixed.result()
            synth.update((n, job.result()) for n, job in jobs)
    else:
        results = _fixed_gaits(out, terrains, steps, progress)
        for n in learners:
            synth[n] = _synthesizer(out, synth_seeds, steps, progress, n)
    results["synth"] = synth
    results["learner"], results["mechanisms"] = PRESETS[preset].learner, PRESETS[preset].mechanisms
    drawn = results.get("replays", []) + [d for sy in synth.values() for d in sy["replays"]]
    results["replays"] = sorted(set(drawn))  # who drew the replay GIFs
    for d in results["replays"]:
        if d != "mujoco":
            print(f"note: replay GIFs drawn by {d}", file=sys.stderr)
    results["wall_time_s"] = time.perf_counter() - t0
    atomic_write_text(out / "report.md", _report(results, steps, terrains))
    return results


def _fixed_gaits(out: Path, terrains: int, steps: int, progress: bool) -> dict[str, Any]:
    """The fixed gaits on flat ground, on rough courses, and with R1 lost."""
    results: dict[str, Any] = {"flat": {}, "rough": {}, "lost_leg": {}}
    bar = tqdm(total=3 + 2 * terrains + 3, disable=not progress, desc="demo", unit="run")
    flat = Simulator()
    for gait in ("tripod", "tetrapod", "wave"):
        tr = run(flat, FixedGaitController(gait), steps).traces[0]
        s = summarise(tr)
        s["predicted_speed"] = predicted_speed(tr, GROUP_SIZE[gait])
        s["velocity_law"] = velocity_law_check(tr)
        results["flat"][gait] = s
        if gait == "tripod":
            save_run_plots(tr, out / "flat_tripod", formats=("png",))
        bar.update()
    rough_steps = 3 * steps  # long enough for the tetrapod to cross an 18 m course
    # every course in one batch, robot k on course k: the same bits as a run per course
    courses = tuple(generate_rough_terrain(seed) for seed in range(terrains))
    sim = Simulator(courses=courses, config=SimulatorConfig(posture="lowered"))
    shown = False
    runs = {g: run(sim, FixedGaitController(g), rough_steps, batch=terrains).traces
            for g in ("tripod", "tetrapod")}  # fmt: skip
    for seed, ground in enumerate(courses):
        for gait in ("tripod", "tetrapod"):
            tr = runs[gait][seed]
            s = summarise(tr)
            results["rough"].setdefault(gait, []).append(
                {
                    "terrain_seed": seed,
                    "reached_goal": s["reached_goal"],
                    "stuck_from": s["stuck_from"],
                    "time_to_goal": s["time_to_goal"],
                    "distance": min(s["distance"], ground.length),
                    "stalled_steps": s["stalled_steps"],
                    "stability_violations": s["stability_violations"],
                }
            )
            if gait == "tripod" and not s["reached_goal"] and not shown:
                save_run_plots(tr, out / f"rough_tripod_seed{seed}", formats=("png",))
                results["replays"] = [replays(tr, out / f"rough_tripod_seed{seed}")]
                shown = True
            bar.update()
    for gait in ("tripod", "tetrapod", "wave"):
        sim = Simulator(events=(LegEvent(leg="R1", step=steps // 4),))
        tr = run(sim, FixedGaitController(gait), steps).traces[0]
        s = summarise(tr)
        results["lost_leg"][gait] = {
            "distance": s["distance"],
            "stalled_steps": s["stalled_steps"],
            "stability_violations": s["stability_violations"],
            "gait": s["gait"]["name"],
        }
        if gait == "wave":
            save_run_plots(tr, out / "lost_R1_wave", formats=("png",))
            results.setdefault("replays", []).append(replays(tr, out / "lost_R1_wave"))
        bar.update()
    bar.close()
    return results


def _synthesizer(out: Path, seeds: int, steps: int, progress: bool, learner: str) -> dict[str, Any]:
    """Train synthesizers on flat ground (preset ``learner``), walk them over rough
    courses and lose R1 (``_walked``)."""
    synth, sessions = trained(learner, seeds, Setting(), 3, steps, progress=progress)
    return _walked(out, seeds, steps, learner, synth, sessions)


def _walked(
    out: Path, seeds: int, steps: int, learner: str, synth: Any, sessions: list
) -> dict[str, Any]:
    """The figures of ``learner``'s synthesizers ``synth`` trained on flat ground in
    ``sessions``: those sessions, then walks over rough courses and with R1 lost; the
    replays go to ``out/<folder>_<learner>``."""
    import copy

    gaits = [runs[-1].gait for runs in sessions]
    res: dict[str, Any] = {
        "seeds": seeds,
        "flat_gaits": {g: gaits.count(g) for g in sorted(set(gaits))},
        "flat_mean_speed": float(np.mean([runs[-1].mean_speed for runs in sessions])),
    }
    rough = []
    lowered = sim_config(learner, posture="lowered")
    # the three courses in one batch: course k's walkers are copies of the trained robots
    courses = tuple(generate_rough_terrain(k) for k in range(3) for _ in range(seeds))
    sim = Simulator(courses=courses, config=lowered)
    walked = run(sim, synth.tiled(3), 3 * steps, batch=3 * seeds).traces
    for k in range(3):
        trs = walked[k * seeds : (k + 1) * seeds]
        ss = [summarise(t) for t in trs]
        rough.append(
            {
                "terrain_seed": k,
                "crossed": sum(x["reached_goal"] for x in ss),
                "stuck": sum(x["stuck_from"] is not None for x in ss),
            }
        )
        if k == 0:
            res["replays"] = [replays(trs[0], out / f"rough_synth_seed0_{learner}")]
    res["rough"] = rough
    lost = LegEvent(leg="R1", step=steps // 4)
    sim = Simulator(events=(lost,), config=sim_config(learner))
    walkers = copy.deepcopy(synth)
    trs = run(sim, walkers, steps // 4 + 1000, batch=seeds).traces
    after = [float(np.mean(t.speed[steps // 4 :])) for t in trs]
    res["lost_R1"] = {
        "step": steps // 4,
        "moving_after": sum(v > 0 for v in after),
        "mean_speed_after": float(np.mean(after)),
        "violations": sum(stability_violations(t) for t in trs),
    }
    res.setdefault("replays", []).append(replays(trs[0], out / f"lost_R1_synth_{learner}"))
    return res


def _report(r: dict[str, Any], steps: int, terrains: int) -> str:
    lines = [
        "# gaitsynth demo: the walking robot, the fixed gaits and the gait synthesizer",
        "",
        f"Flat ground, {steps} steps, one robot per gait (deterministic).",
        "",
        "| gait | named | duty factors | mean speed (m/s) | predicted (m/s) | "
        "eq. 3.39 max residual | stability violations |",
        "|---|---|---|---|---|---|---|",
    ]
    for g, s in r["flat"].items():
        duty = ", ".join(f"{v:.3f}" for v in s["gait"]["duty_factor"].values())
        lines.append(
            f"| {g} | {s['gait']['name']} | {duty} | {s['mean_speed']:.4f} | "
            f"{s['predicted_speed']:.4f} | {s['velocity_law']['max_residual']:.1e} | "
            f"{s['stability_violations']} |"
        )
    lines += [
        "",
        f"Rough courses (seeds 0..{terrains - 1}, lowered posture, up to {3 * steps} steps): "
        "how many the fixed gaits cross, and how many leave them stuck for good.",
        "",
        "| gait | crossed | stuck for good | mean time to cross (s) "
        "| mean distance, capped at the goal (m) |",
        "|---|---|---|---|---|",
    ]
    for g, runs in r["rough"].items():
        n = len(runs)
        done = [x for x in runs if x["reached_goal"]]
        stuck = sum(x["stuck_from"] is not None for x in runs)
        dist = sum(x["distance"] for x in runs) / n
        ttc = f"{sum(x['time_to_goal'] for x in done) / len(done):.1f}" if done else "-"
        lines.append(f"| {g} | {len(done)}/{n} | {stuck}/{n} | {ttc} | {dist:.2f} |")
    lines += [
        "",
        f"Leg R1 lost at step {steps // 4} on flat ground:",
        "",
        "| gait | distance (m) | stalled steps | gait after | stability violations |",
        "|---|---|---|---|---|",
    ]
    for g, s in r["lost_leg"].items():
        lines.append(
            f"| {g} | {s['distance']:.2f} | {s['stalled_steps']} | {s['gait']} | "
            f"{s['stability_violations']} |"
        )
    for name, sy in r["synth"].items():
        lines += _synth_lines(name, sy, steps)
    lines += [
        "",
        "These are honest, unpicked figures. Over many seeds the synthesizer reaches the "
        "tripod from random starts, but not every thesis claim holds: the margin reward "
        "gives no tetrapod, and on rough ground its feet search for ground when they find "
        "none, which the fixed tripod above does not; the fixed tripod with the same "
        "search crosses too (see docs/results/learning.md and `gaitsynth experiment all`). "
        "Replays: `rough_synth_seed0_<learner>/`, `lost_R1_synth_<learner>/`.",
    ]
    lines += [
        "",
        "Figures: `flat_tripod/`, `rough_tripod_seed*/` (a course the fixed tripod does not "
        "cross: a foot lowered into a hole deeper than it reaches), `lost_R1_wave/` (the wave "
        "gait walks on after R1 is lost). The rough run and the lost leg each have a "
        "`replay.html` (open it in a browser: play, pause, speed, time slider) and a "
        "`replay.gif`.",
        "",
        "Replay GIFs drawn by " + "; ".join(r["replays"]) + ".",
        "",
        f"Wall time: {r['wall_time_s']:.1f} s.",
        "",
    ]
    return "\n".join(lines)


def _synth_lines(learner: str, sy: dict[str, Any], steps: int) -> list[str]:
    """The report's section on one learner's synthesizers."""
    n = sy["seeds"]
    how = (
        "learning on, from the flat-trained weights"
        if online(learner)
        else "the searched labels, learning and exploration off"
    )
    return [
        "",
        f"## The gait synthesizer, {TITLES[learner]} ({n} seeds, trained on flat ground: "
        f"speed reward, 3 x {steps} steps from random starts)",
        "",
        f"- gaits over the last 500 steps of the last session: {sy['flat_gaits']}; mean "
        f"speed there {sy['flat_mean_speed']:.3f} m/s",
        f"- rough courses 0..2, {how}, {3 * steps} steps: "
        + "; ".join(
            f"course {x['terrain_seed']}: crossed {x['crossed']}/{n}, stuck for good "
            f"{x['stuck']}/{n}"
            for x in sy["rough"]
        ),
        f"- R1 lost at step {sy['lost_R1']['step']}: still moving over the next 1000 steps "
        f"{sy['lost_R1']['moving_after']}/{n}, mean speed "
        f"{sy['lost_R1']['mean_speed_after']:.3f} m/s, stability violations "
        f"{sy['lost_R1']['violations']}",
    ]
