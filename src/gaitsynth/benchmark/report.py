"""A benchmark run end to end: train the learners, walk every task, write
``OUT/benchmark/results.json``, ``report.md`` and ``leaderboard.png`` (atomically)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from gaitsynth.benchmark import causes, controllers, suite
from gaitsynth.benchmark.metrics import (
    WalkRecord,
    aggregate,
    scenario_table,
    score_intervals,
    wilson,
)
from gaitsynth.benchmark.runs import walk_task
from gaitsynth.experiments.parallel import run_tasks
from gaitsynth.fileio import atomic_write_text

FIGURE = "leaderboard.png"
#: issue 40's acceptance for the default synthesizer (``synth``) on the rough scenarios'
#: runs (every scenario on rough ground, the leg losses included): crossed at least,
#: fell at most; and the best aggregate score
TARGET_CROSSED, TARGET_FELL = 0.90, 0.02
DEFAULT = "synth"


def run_benchmark(
    out: Path,
    engine: str,
    names: list[str],
    courses: int,
    workers: int = 1,
    progress: bool = False,
    command: str = "",
    scenarios: list[str] | None = None,
    physics: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Run suite ``suite.SUITE`` on ``engine`` for controllers ``names`` over evaluation
    courses 0..courses-1 of every scenario that applies (or of ``scenarios`` alone);
    write the results into ``out/benchmark`` and return them. ``physics``: fields of the
    MuJoCo walks' ``PhysicsConfig`` other than its defaults (``physics.config``; the
    learners train as ever). The figures do not depend on ``workers`` (walks in
    processes; a physics-trained learner's rollouts on as many threads)."""
    if engine not in suite.ENGINES:
        raise ValueError(f"unknown engine {engine!r} (expected {', '.join(suite.ENGINES)})")
    if engine == "mujoco":
        from gaitsynth.physics.walk import mujoco_module

        mujoco_module()
    controllers.check(names)
    chosen = suite.check_scenarios(scenarios, engine)
    physics = dict(physics or {})
    if physics:
        suite.check_physics(physics, engine)
    t0 = time.perf_counter()
    folder = out / "benchmark"
    folder.mkdir(parents=True, exist_ok=True)
    trained = {
        n: controllers.train_learner(n, folder / "checkpoints", progress, threads=workers)
        for n in names
        if n in controllers.SYNTHS or n in controllers.AGENTS
    }
    tasks = [
        (engine, n, trained[n].checkpoint if n in trained else None, s.name, k,
         tuple(physics.items()))  # (a task is a key: the fields as pairs)
        for s in chosen
        for n in names
        for k in range(courses)
    ]
    got: dict[tuple, WalkRecord] = {}
    bar = tqdm(total=len(tasks), desc=f"benchmark {engine}", unit="walk", disable=not progress)

    def finish(task: tuple, rec: WalkRecord) -> None:
        got[task] = rec
        bar.update()

    executor = "processes" if workers > 1 else "serial"
    run_tasks(walk_task, tasks, finish, executor=executor, workers=workers)
    bar.close()
    records = [got[t] for t in tasks]  # in task order, whichever finished first
    table = scenario_table(records)
    agg = aggregate(table)
    res: dict[str, Any] = {
        "suite": suite.SUITE,
        "engine": engine,
        "courses": courses,
        "eval_seeds": [suite.eval_seed(k) for k in range(courses)],
        "train_seeds": [suite.TRAIN_SEEDS.start, suite.TRAIN_SEEDS.stop - 1],
        "time_limit_steps": suite.TIME_LIMIT_STEPS,
        "dt_s": suite.DT,
        "course_length_m": suite.LENGTH,
        "falls_modelled": engine == "mujoco",
        "controllers": names,
        "physics": physics,
        "training": {n: {"budget": t.budget, "robot_steps_per_robot": t.robot_steps}
                     for n, t in trained.items()},  # fmt: skip
        "not_run": dict(controllers.NOT_RUN),
        "not_applicable": [s.name for s in suite.SCENARIOS if not suite.applies(s, engine)],
        "not_in_v0": dict(suite.NOT_IN_V0),
        "scenarios": table,
        "aggregate": agg,
        "intervals": score_intervals(records, agg),
        "runs": [r.as_dict() for r in records],
        "command": command,
        "wall_time_s": time.perf_counter() - t0,
    }
    atomic_write_text(folder / "results.json", json.dumps(res, indent=2) + "\n")
    save_leaderboard(res, folder / FIGURE)
    atomic_write_text(folder / "report.md", "\n".join(report(res)) + "\n")
    return res


def _f(v: float | None, fmt: str = ".1f") -> str:
    return "-" if v is None else format(v, fmt)


def report(res: dict[str, Any]) -> list[str]:
    """The report's lines; its third names the command that wrote it."""
    eng, names = res["engine"], res["controllers"]
    agg = res["aggregate"]
    md = [
        f"# Rescue benchmark {res['suite']} on the {eng} engine",
        "",
        f"Regenerate: `{res['command']}` writes this page as OUT/benchmark/report.md.",
        "",
        f"Suite {res['suite']}: every controller walks the same {res['courses']} held-out "
        f"evaluation courses of each scenario (seeds {res['eval_seeds'][0]}.."
        f"{res['eval_seeds'][-1]}; learners train on seeds {res['train_seeds'][0]}.."
        f"{res['train_seeds'][1]} only), {suite.LENGTH:g} m to the goal line (1 m flat, "
        f"6 m rough, 1 m smooth), lowered posture, at most {res['time_limit_steps']} steps "
        f"of {res['dt_s']} s ({res['time_limit_steps'] * res['dt_s']:g} s). Today's courses "
        "are two tracks along x, one under the left feet and one under the right, not the "
        "plane: covering the plane waits for the heightfield issue (39). "
        "docs/decisions/rescue-suite.md describes the suite."
        + ("" if not res.get("physics") else " Physics: `PhysicsConfig` defaults but "
           + ", ".join(f"{k} = {v}" for k, v in res["physics"].items()) + "."),
        "",
        "*Crossed*: reached the goal line within the time limit, without a fall or a "
        "flagged instability. *Fell*: tilt past 30 deg or the body on the ground (the walk "
        "ends there)"
        + ("" if res["falls_modelled"] else "; the kinematic model cannot fall, so it is 0 "
           "here by construction, not by merit")
        + ". *Stuck*: neither, and less than "
        f"{suite.STUCK_ADVANCE * 100:g} cm advanced in the walk's last {suite.STUCK_STEPS} "
        "steps. *Flagged*: MuJoCo reported an instability; the run is no walk (neither "
        "crossed, fell nor stuck; no distance). Shares are over all runs. *Stability "
        "violations*: steps in which the body moved with the CoG outside the polygon of "
        "its loaded feet (MuJoCo: measured feet and contacts), up to the goal. *Cost of "
        "transport* (MuJoCo, crossed runs): the servos' mechanical work, the sum of "
        "|torque x joint rate| dt, over (m g distance). **Score** of a controller on a "
        "scenario: crossed share minus fell share; its aggregate score: the mean over the "
        "scenarios run on this engine; ties go to the shorter mean time to cross.",
        "",
        "## Leaderboard",
        "",
    ]
    iv = res.get("intervals")
    if iv is None:  # results written before the intervals were
        iv = score_intervals([WalkRecord(**r) for r in res["runs"]], agg)
    first = min(agg, key=lambda c: agg[c]["rank"])
    md += [
        f"*Interval*: {iv['level']:.0%} percentile interval of the score from a bootstrap "
        f"over the evaluation courses ({iv['resamples']:,} resamples, seed {iv['seed']}): "
        "each scenario's courses drawn with replacement, the same draw for every "
        f"controller. *Vs {first}*: the score less the first's, paired course by course, "
        "with its interval; where that holds 0, these courses do not tell the two apart. "
        f"With {res['courses']} courses a scenario one walk moves a cell's score by "
        f"{1 / res['courses']:.2f}.",
        "",
        f"| rank | controller | score | interval | vs {first} | crossed | fell | stuck | "
        "flagged | mean time to cross (s) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in sorted(names, key=lambda c: agg[c]["rank"]):
        a, v = agg[c], iv["controllers"][c]
        lo, hi = v["score_ci"]
        d = v["vs_first"]
        vs = "-" if c == first else f"{d['difference']:+.3f} [{d['ci'][0]:+.3f}, {d['ci'][1]:+.3f}]"
        md.append(
            f"| {a['rank']} | {c} | {a['score']:.3f} | {lo:.3f} to {hi:.3f} | {vs} | "
            f"{a['crossed_share']:.1%} | {a['fell_share']:.1%} | {a['stuck_share']:.1%} | "
            f"{a['flagged']} | {_f(a['time_to_cross_s'])} |"
        )
    md += ["", f"![leaderboard]({FIGURE})", "", "## Per scenario", ""]
    for s in suite.SCENARIOS:
        if s.name not in res["scenarios"]:
            continue
        md += [
            f"### {s.name}: {s.title}",
            "",
            "| controller | crossed | fell | stuck | flagged | time to cross (s) | "
            "distance (m) | stability violations | cost of transport |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for c in names:
            v = res["scenarios"][s.name][c]
            n = v["runs"]
            md.append(
                f"| {c} | {v['crossed']}/{n} | {v['fell']}/{n} | {v['stuck']}/{n} | "
                f"{v['flagged']}/{n} | {_f(v['time_to_cross_s'])} | {_f(v['distance_m'], '.2f')}"
                f" | {v['stability_violations']} | {_f(v['cost_of_transport'], '.3f')} |"
            )
        md.append("")
    md += causes_section(res)
    md += ["## Not applicable, not run, not in v0", ""]
    for n in res["not_applicable"]:
        md.append(f"- {n}: not applicable on the {eng} engine (the kinematic model has no "
                  "friction); it is not counted, never a pass.")  # fmt: skip
    for n, why in res["not_run"].items():
        md.append(f"- controller {n}: not yet run ({why}).")
    for n, why in res["not_in_v0"].items():
        md.append(f"- {n}: not in v0 ({why}).")
    on_physics = [n for n in res["training"] if n in controllers.ON_PHYSICS]
    first = ("Every learner trains on the kinematic engine (the only engine that trains "
             "today), on training seeds only:")  # fmt: skip
    if on_physics:
        first = (f"Every learner trains on the kinematic engine but {', '.join(on_physics)}, "
                 "which trains on MuJoCo; all on training seeds only:")  # fmt: skip
    md += ["", "## Training", "", first, ""]
    for n, t in res["training"].items():
        md.append(f"- {n}: {t['budget']}.")
    if not res["training"]:
        md.append("- (no learner in this run)")
    md += ["", "Fixed gaits need no training. The synthesizers walk with learning off; the "
           "thesis presets with the GMM's exploration on (as `gaitsynth run --controller "
           "synth --no-learn` walks), the search learner's and cma's off; ppo walks the "
           "Gaussian's mean. Member k mod "
           f"{controllers.MEMBERS} walks evaluation course k (ppo: from that member's "
           "start)."]  # fmt: skip
    return md


def _rough(res: dict[str, Any]) -> set[str]:
    return {s.name for s in suite.SCENARIOS if s.density is not None and s.name in res["scenarios"]}


def _median(values: list[float]) -> str:
    return f"{float(np.median(values)):.1f}" if values else "-"


def causes_section(res: dict[str, Any]) -> list[str]:
    """The report's "why" (``benchmark.causes``): every walk that did not cross by its
    cause, per controller; and where the default synthesizer misses issue 40's target,
    by how much and the causes of its rough runs' misses, with their figures. Read from
    each run's recorded ``cause`` and ``cause_detail``; runs without them (results
    written before they were recorded) are counted as "not recorded"."""
    runs, names = res["runs"], res["controllers"]
    md = ["## Why runs did not cross", "",
          "Each walk that did not cross has one cause, read from what the walk recorded "
          "each control step (`gaitsynth.benchmark.causes` states the rules). All "
          "scenarios, runs per controller:", ""]  # fmt: skip
    seen = [c for c in causes.CAUSES if any(r.get("cause") == c for r in runs)]
    unknown = any(not r["crossed"] and r.get("cause") is None for r in runs)
    cols = seen + (["not recorded"] if unknown else [])
    md += ["| controller | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for c in names:
        mine = [r for r in runs if r["controller"] == c and not r["crossed"]]
        cnt = [sum(r.get("cause") == k for r in mine) for k in seen]
        if unknown:
            cnt.append(sum(r.get("cause") is None for r in mine))
        md.append(f"| {c} | " + " | ".join(str(n) for n in cnt) + " |")
    md.append("")
    if DEFAULT not in names:
        return md
    rough = _rough(res)
    mine = [r for r in runs if r["controller"] == DEFAULT and r["scenario"] in rough]
    if not mine:
        return md
    n = len(mine)
    crossed = sum(r["crossed"] for r in mine) / n
    fell = sum(r["fell"] for r in mine) / n
    agg = res["aggregate"]
    best = min(agg, key=lambda c: agg[c]["rank"])
    short = ("met" if crossed >= TARGET_CROSSED
             else f"short by {100 * (TARGET_CROSSED - crossed):.1f} points")  # fmt: skip
    over = "met" if fell <= TARGET_FELL else f"over by {100 * (fell - TARGET_FELL):.1f} points"
    c_lo, c_hi = wilson(sum(r["crossed"] for r in mine), n)
    f_lo, f_hi = wilson(sum(r["fell"] for r in mine), n)
    md += [f"### Where the default synthesizer ({DEFAULT}) misses the target", "",
           f"Issue 40's target on the rough scenarios' runs ({', '.join(sorted(rough))}; "
           f"{n} runs): crossed at least {TARGET_CROSSED:.0%}, fell at most "
           f"{TARGET_FELL:.0%}, and the best aggregate score.", "",
           f"- crossed {crossed:.1%}, 95% Wilson interval {c_lo:.1%} to {c_hi:.1%} ({short});",
           f"- fell {fell:.1%}, 95% Wilson interval {f_lo:.1%} to {f_hi:.1%} ({over});",
           f"- aggregate score {agg[DEFAULT]['score']:.3f}, rank {agg[DEFAULT]['rank']} of "
           f"{len(agg)}" + ("." if best == DEFAULT else
                            f"; the best is {best}'s {agg[best]['score']:.3f}."), ""]  # fmt: skip
    missed = [r for r in mine if not r["crossed"]]
    falls = [r for r in missed if r["fell"] and r.get("cause_detail")]
    md.append(f"Its {len(missed)} rough runs that did not cross, by cause:")
    md.append("")
    for k in causes.CAUSES:
        these = [r for r in missed if r.get("cause") == k]
        if these:
            lost = sum(bool(r["cause_detail"].get("leg_lost_before")) for r in these)
            extra = f" ({lost} after a leg loss)" if k in causes.STUCK_CAUSES and lost else ""
            md.append(f"- {k}: {len(these)}{extra}")
    if falls:
        d = [r["cause_detail"] for r in falls]
        tilt = [x["tilt_deg"] for x in d]
        outside = sum(x["cog_outside_steps"] * 2 >= x["window_steps"] for x in d)
        near = sum(x["steps_since_leg_event"] is not None
                   and x["steps_since_leg_event"] <= 50 for x in d)  # fmt: skip
        feet = [x["loaded_feet"] for x in d]
        lifted = sum(x.get("lifts", 0) > 0 for x in d)
        released = sum(x.get("stance_to_descend", 0) > 0 for x in d)
        clear = [100 * x["min_clearance_m"] for x in d]
        w = causes.FALL_WINDOW
        md += ["", f"Its {len(falls)} falls: tilt at the fall median {_median(tilt)} deg "
               f"({min(tilt):.1f} to {max(tilt):.1f}); loaded feet then median "
               f"{_median(feet)} (at most {max(feet)}); in the {w} steps before it, a leg "
               f"lifted in {lifted}, a stance leg was released in {released}, the CoG lay "
               f"outside the loaded feet in at least half of them in {outside}; the body's "
               f"least clearance then median {_median(clear)} cm; within 50 steps of a leg "
               f"loss: {near}."]  # fmt: skip
    md.append("")
    return md


def save_leaderboard(res: dict[str, Any], path: Path) -> Path:
    """A heat map of the score (crossed share minus fell share), controllers x scenarios,
    each cell annotated crossed/runs (and falls); scenarios not applicable are grey."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gaitsynth.viz.plots import save_figure

    names = sorted(res["controllers"], key=lambda c: res["aggregate"][c]["rank"])
    cols = [s.name for s in suite.SCENARIOS]
    grid = np.full((len(names), len(cols)), np.nan)
    fig, ax = plt.subplots(figsize=(1.1 * len(cols) + 3, 0.55 * len(names) + 1.8))
    for j, sc in enumerate(cols):
        for i, c in enumerate(names):
            v = res["scenarios"].get(sc, {}).get(c)
            if v is None:
                ax.text(j, i, "n/a", ha="center", va="center", fontsize=8, color="0.4")
                continue
            grid[i, j] = v["score"]
            text = f"{v['crossed']}/{v['runs']}" + (f"\nfell {v['fell']}" if v["fell"] else "")
            ax.text(j, i, text, ha="center", va="center", fontsize=7)
    cmap = plt.get_cmap("RdYlGn").with_extremes(bad="0.85")
    im = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=-1, vmax=1, aspect="auto")
    ax.set_xticks(range(len(cols)), cols, rotation=35, ha="right", fontsize=8)
    labels = [f"{c} ({res['aggregate'][c]['score']:.2f})" for c in names]
    ax.set_yticks(range(len(names)), labels, fontsize=8)
    ax.set_title(f"{res['suite']} on {res['engine']}: crossed minus fell share", fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.03, label="score")
    fig.tight_layout()
    out = save_figure(fig, path)
    plt.close(fig)
    return out
