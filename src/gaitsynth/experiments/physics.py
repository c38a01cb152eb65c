"""Study: the kinematic model's promises against MuJoCo physics (issue 13).

Flat ground: the fixed tripod, tetrapod and wave, and ``seeds`` synthesizers trained for
speed: by the thesis learner with the library's mechanisms (the online GARIC with our
additions on, the library's defaults; 3 sessions x 2000 steps, then walking with
learning off, exploration on) and by the search learner
(``gaitsynth.experiments.learners``: the labels searched under the priority lift,
walking with learning and exploration off),
with the study's lift margin of 0 and with one of 2 cm; rough ground: ``terrains``
seeded courses, lowered posture, R1 lost at step 500, the fixed tripod and the
synthesizers (member k on course k mod seeds). Each walk runs twice with
the same controller settings and seed: on the kinematic simulator alone (the promise)
and tracked on physics; the report sets distance, falls, tilt, foot slip and contact
agreement side by side. On flat ground each synthesizer walks on physics from its first
``FLAT_STARTS`` starts (random leg positions), and its distance is set against the
kinematic model's from the same start and against the median of the kinematic model's
from its first ``SPREAD_STARTS`` starts (a learnt gait's promise depends on its start:
docs/decisions/kinematic-median.md); for scale, the kinematic model against itself the same two
ways."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.experiments.learners import Setting, prepare, searched
from gaitsynth.experiments.parallel import run_tasks
from gaitsynth.gaits import FixedGaitController
from gaitsynth.learners import synthesizer
from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.physics.walk import PhysicsRun, mujoco_module, walk
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.synth.checkpoint import load_checkpoint, save_checkpoint
from gaitsynth.synth.synthesizer import GaitSynthesizer
from gaitsynth.synth.training import train
from gaitsynth.viz.plots import gait_diagram, save_figure

STEPS = 2000
LOST_AT = 500
RATIO_BAND = (0.85, 1.15)
#: the diagnosis: legs of 10 g a link, close to the thesis's model (leg mass lumped in
#: the body at its centroid)
LIGHT_LEGS = PhysicsConfig(coxa_mass=0.01, femur_mass=0.01, tibia_mass=0.01)
#: the search learner's synthesizers walked: row name -> the priority lift's margin (m)
SEARCHED = {"synthesizer, search": 0.0, "synthesizer, search, lift margin 2 cm": 0.02}
SYNTHS = ("synthesizer", *SEARCHED)
FLAT_STARTS = 5  #: each synthesizer's flat walks on physics: from its first 5 starts
SPREAD_STARTS = 10  #: its kinematic promise: the median over its first 10 starts
WORKERS = 2  #: processes the synthesizers' and the rough courses' walks run on
ROUGH = ("tripod", "tripod, light legs", *SYNTHS)  #: the rows of a rough course
STOOD = 300  #: a walk whose plan stands this many steps in a row (15 s) stood


def _row(name: str, r: PhysicsRun, **more: Any) -> dict[str, Any]:
    return {"controller": name, **more, **r.summary(), "distance_ratio": r.ratio}


def _in_band(ratio: np.ndarray) -> int:
    return int(np.sum((ratio >= RATIO_BAND[0]) & (ratio <= RATIO_BAND[1])))


def _spread(a: np.ndarray) -> tuple[float, float, float]:
    """Median, min and max of the finite values (nan where there are none)."""
    a = a[np.isfinite(a)]
    if not a.size:
        return float("nan"), float("nan"), float("nan")
    return float(np.median(a)), float(a.min()), float(a.max())


def _synth(ckpt: Path, name: str, k: int, start: int = 0) -> GaitSynthesizer:
    """Member k of a group's checkpoint, walking from its ``start``-th start: the
    thesis learner as `gaitsynth run --controller synth --no-learn` walks it, the GMM's
    exploration on (without it most trained robots stand in deadlocks:
    docs/results/learning.md); the search learner's without exploration."""
    synth = load_checkpoint(ckpt, learn=False, explore=name == "synthesizer", member=k)
    synth.skip_starts(start)
    return synth


def _flat_walk(ckpt: Path, name: str, k: int, start: int, record: bool,
               ) -> tuple[dict[str, Any], Any]:  # fmt: skip
    """One flat walk of member k from its ``start``-th start, on physics beside the
    kinematic model alone: its row, and its trace if ``record``."""
    r = walk(Simulator(), _synth(ckpt, name, k, start), STEPS,
             reference=_synth(ckpt, name, k, start), seed=k, record=record)  # fmt: skip
    return _row(name, r, member=k, start=start), r.trace


def _rough_walk(course: int, name: str, ckpt: Path | None, seeds: int) -> dict[str, Any]:
    """Rough course ``course``, lowered posture, R1 lost at step ``LOST_AT``: the fixed
    tripod (with ``LIGHT_LEGS`` too) or member course mod seeds of a group, on physics
    beside the kinematic model alone; its row."""
    sim = Simulator(terrain=generate_rough_terrain(course),
                    config=SimulatorConfig(posture="lowered"),
                    events=(LegEvent(leg="R1", step=LOST_AT),))  # fmt: skip
    if ckpt is None:  # a tripod row
        light = LIGHT_LEGS if name == "tripod, light legs" else None
        r = walk(sim, FixedGaitController("tripod"), STEPS, light,
                 reference=FixedGaitController("tripod"))  # fmt: skip
        return _row(name, r, course=course)
    k = course % seeds
    r = walk(sim, _synth(ckpt, name, k), STEPS, reference=_synth(ckpt, name, k), seed=course)
    return _row(name, r, course=course, member=k)


def kinematic_starts(ckpt: Path, name: str, starts: int) -> np.ndarray:
    """(seeds, starts) m: each member's distance on the kinematic model alone from each of
    its first ``starts`` starts, in one batch (``GaitSynthesizer.copies``: the same bits
    as each walked alone)."""
    group = load_checkpoint(ckpt, learn=False, explore=name == "synthesizer")
    batch = group.copies(starts)
    x = run(Simulator(), batch, STEPS, batch=len(batch.seeds), record=False).final.body_x
    return np.asarray(x, dtype=float).reshape(len(group.seeds), starts)


def _group(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ratio = np.array([r["distance_ratio"] for r in rows], dtype=float)
    to_median = np.array([r.get("ratio_to_median", np.nan) for r in rows], dtype=float)
    med, lo, hi = _spread(to_median)
    return {
        "runs": len(rows),
        "kinematic_distance": float(np.mean([r["kinematic_distance"] for r in rows])),
        "physics_distance": float(np.mean([r["physics_distance"] for r in rows])),
        "plan_distance": float(np.mean([r["plan_distance"] for r in rows])),
        "ratio_median": float(np.nanmedian(ratio)),
        "ratio_min": float(np.nanmin(ratio)),
        "ratio_max": float(np.nanmax(ratio)),
        "in_band": _in_band(ratio),
        "to_median_median": med,
        "to_median_min": lo,
        "to_median_max": hi,
        "in_band_median": _in_band(to_median),
        "no_fall": int(sum(not r["fell"] for r in rows)),
        "max_tilt_deg": float(max(r["max_tilt_deg"] for r in rows)),
        "mean_foot_slip_mm": 1000 * float(np.mean([r["mean_foot_slip"] for r in rows])),
        "contact_agreement": float(np.mean([r["contact_agreement"] for r in rows])),
        "stood": sum(r["longest_stand"] >= STOOD for r in rows),
        "kinematic_stood": sum((r["kinematic_longest_stand"] or 0) >= STOOD for r in rows),
        "unsupported": sum(r["unsupported_stance_steps"] >= STOOD for r in rows),
    }


def physics_study(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    mujoco_module()
    plus = synthesizer(seeds)  # the thesis learner with the library's mechanisms
    train(plus, 3, 2000)
    ckpt = save_checkpoint(plus, out / "synthesizers.npz")

    settings = {n: Setting(lift_margin=m) for n, m in SEARCHED.items()}
    prepare(seeds, list(settings.values()))
    ckpts = {"synthesizer": ckpt}
    for i, (n, st) in enumerate(settings.items()):
        ckpts[n] = save_checkpoint(searched(seeds, st), out / f"synthesizers_search_{i}.npz")

    flat: list[dict[str, Any]] = []
    for gait in ("tripod", "tetrapod", "wave"):
        r = walk(Simulator(), FixedGaitController(gait), STEPS, reference=FixedGaitController(gait))
        # a fixed gait starts from its pattern: its one kinematic distance is its promise
        flat.append(_row(gait, r, start=0, kinematic_median=r.kinematic_distance,
                         ratio_to_median=r.ratio))  # fmt: skip
        if gait == "tripod":
            save_figure(gait_diagram(r.trace), out / "tripod_physics_gait.png")
    # each synthesizer's promise: the kinematic model alone from its first starts
    spread = {n: kinematic_starts(ckpts[n], n, SPREAD_STARTS) for n in SYNTHS}
    tasks = [(ckpts[n], n, k, s, n == "synthesizer" and k == 0 and s == 0)
             for n in SYNTHS for k in range(seeds) for s in range(FLAT_STARTS)]  # fmt: skip
    done: dict[tuple, dict[str, Any]] = {}

    def finish(task: tuple, got: tuple[dict[str, Any], Any]) -> None:
        row, trace = got
        median = float(np.median(spread[task[1]][task[2]]))
        row.update(kinematic_median=median, ratio_to_median=row["physics_distance"] / median)
        done[task[1:4]] = row
        if trace is not None:
            save_figure(gait_diagram(trace), out / "synth_physics_gait.png")

    pool = {"executor": "processes" if WORKERS > 1 else "serial", "workers": WORKERS}
    run_tasks(_flat_walk, tasks, finish, **pool)
    flat += [done[t[1:4]] for t in tasks]  # in task order, whichever finished first
    rough_tasks = [(c, n, ckpts.get(n), seeds) for c in range(terrains) for n in ROUGH]
    got: dict[tuple, dict[str, Any]] = {}
    run_tasks(_rough_walk, rough_tasks, lambda t, row: got.__setitem__(t[:2], row), **pool)
    rough = [got[t[:2]] for t in rough_tasks]
    res: dict[str, Any] = {
        "steps": STEPS,
        "flat": flat,
        "rough": rough,
        "kinematic_starts": {n: v.tolist() for n, v in spread.items()},
        "summary": {
            "flat": {n: _group([r for r in flat if r["controller"] == n])
                     for n in ("tripod", "tetrapod", "wave", *SYNTHS)},
            "rough": {n: _group([r for r in rough if r["controller"] == n]) for n in ROUGH},
        },
    }  # fmt: skip
    return res, report(res, seeds, terrains)


def _floor(starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A group's kinematic distances (seeds, K) from K starts as ratios: each start's to
    its member's median, and starts 1..K-1 to start 0 (what physics would get if it were
    the kinematic model itself, from another start)."""
    starts = np.asarray(starts, dtype=float)
    return (starts / np.median(starts, axis=1, keepdims=True)).ravel(), (
        starts[:, 1:] / starts[:, :1]
    ).ravel()


def report(res: dict[str, Any], seeds: int, terrains: int) -> list[str]:
    cols = (
        "| controller | runs | kinematic distance (m, mean) | plan tracked (m, mean) | "
        "physics distance (m, mean) | "
        "physics / kinematic: median [min, max] | in [0.85, 1.15] |"
    )
    more = " physics / kinematic median of 10 starts: median [min, max] | in [0.85, 1.15] |"
    tail = (
        " no fall | max tilt (deg) | foot slip (mm/step) | contact agreement | stood: "
        "kinematic, physics | a stance foot unsupported |"
    )
    md = [
        f"Each walk is {res['steps']} steps of 0.05 s, once on the kinematic simulator alone "
        "and once tracked on MuJoCo (position servos on the joints, adding the stance legs' "
        "static torques; each step's plan goes on from MuJoCo's foot contacts and body x; "
        'settings in docs/decisions/, "Physics"). '
        f"Synthesizers: {seeds} seeds trained for speed. *synthesizer*: the thesis "
        "learner with the library's mechanisms (the online GARIC with our additions on, 3 x "
        "2000 steps), then walking with "
        "learning off and the GMM's exploration on (as "
        "`gaitsynth run --controller synth --no-learn` walks; the same noise sequence in "
        "both runs). *search*: the search learner, the labels searched under the priority "
        "lift (experiment learning's learner), walking with learning and exploration off; "
        "*lift margin 2 cm*: the same learner with the priority lift's margin at 2 cm "
        "instead of 0, searched again under it. A ratio is not "
        "meaningful where the kinematic run itself stands (distance near 0). The plan "
        "tracked is the plan's advances summed as it ran beside physics: kinematic minus "
        "plan is lost waiting for contacts (a foot that the model would have landed or kept "
        "loaded), plan minus physics is lost to slip. *Light legs*: links of 10 g, near "
        "the thesis's model, which lumps the legs' mass into the body at its centroid. "
        f"*Stood*: walks whose plan stood {STOOD} steps in a row or more (15 s, the body "
        "advanced less than 0.1 mm a step), on the kinematic model alone and on physics; "
        f"*a stance foot unsupported*: walks with a leg in a stance mode whose foot did not "
        f"touch in {STOOD} steps or more (such a leg can neither lift nor land).",
        "",
        "## Flat ground",
        "",
        f"Each synthesizer walks on physics from each of its first {FLAT_STARTS} starts "
        "(random leg positions, the same in both runs of a walk). Its physics distance is "
        "set against the kinematic model's from the same start and against the median of "
        f"the kinematic model's from its first {SPREAD_STARTS} starts: a learnt gait settles "
        "into a stroke that depends on where its legs start and on small differences in "
        "contact timing, so one kinematic run is one draw of its promise (the table after "
        "this one). A fixed gait starts from its pattern: both columns are its one run.",
        "",
        cols + more + tail,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def line(name: str, g: dict[str, Any], median: bool) -> str:
        to_median = (
            f" {g['to_median_median']:.3f} [{g['to_median_min']:.3f}, "
            f"{g['to_median_max']:.3f}] | {g['in_band_median']}/{g['runs']} |"
        )
        return (
            f"| {name} | {g['runs']} | {g['kinematic_distance']:.2f} | {g['plan_distance']:.2f} | "
            f"{g['physics_distance']:.2f} | {g['ratio_median']:.3f} [{g['ratio_min']:.3f}, "
            f"{g['ratio_max']:.3f}] | {g['in_band']}/{g['runs']} |{to_median if median else ''}"
            f" {g['no_fall']}/{g['runs']} | {g['max_tilt_deg']:.1f} | "
            f"{g['mean_foot_slip_mm']:.2f} | {g['contact_agreement']:.3f} | "
            f"{g['kinematic_stood']}, {g['stood']} | {g['unsupported']} |"
        )

    for n, g in res["summary"]["flat"].items():
        md.append(line(n, g, True))
    md += [
        "",
        "For scale, the kinematic model against itself: each synthesizer on the kinematic "
        f"simulator alone from each of its first {SPREAD_STARTS} starts, against its median "
        "(what physics gets if it walks as the kinematic model does) and from starts 2 to "
        f"{SPREAD_STARTS} against its first (what the same-start ratio gets if physics only "
        "moved the start).",
        "",
        "| synthesizers | start / median: median [min, max] | in [0.85, 1.15] | "
        "start / first start: median [min, max] | in [0.85, 1.15] |",
        "|---|---|---|---|---|",
    ]
    for n, starts in res["kinematic_starts"].items():
        to_median, to_first = _floor(np.asarray(starts))
        cells = [
            f"{m:.3f} [{lo:.3f}, {hi:.3f}] | {_in_band(a)}/{a.size}"
            for a in (to_median, to_first)
            for m, lo, hi in (_spread(a),)
        ]
        md.append(f"| {n} | {cells[0]} | {cells[1]} |")
    md += [
        "",
        f"## Rough ground: {terrains} courses, lowered posture, R1 lost at step {LOST_AT}",
        "",
        cols + tail,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, g in res["summary"]["rough"].items():
        md.append(line(n, g, False))
    md += ["", "Per run (flat, synthesizers):", "",
           "| controller | member | start | kinematic (m) | physics (m) | ratio | kinematic "
           "median (m) | ratio to it | fell (step) | max tilt |",
           "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in res["flat"]:
        if r["controller"] in SYNTHS:
            fell = f"yes ({r['first_fall_step']})" if r["fell"] else "no"
            md.append(
                f"| {r['controller']} | {r['member']} | {r['start']} | "
                f"{r['kinematic_distance']:.2f} | {r['physics_distance']:.2f} | "
                f"{r['distance_ratio']:.3f} | {r['kinematic_median']:.2f} | "
                f"{r['ratio_to_median']:.3f} | {fell} | {r['max_tilt_deg']:.1f} |"
            )
    md += [
        "",
        "Per run (rough):",
        "",
        "| course | controller | kinematic (m) | physics (m) | ratio | fell (step) | max tilt | "
        "longest stand (steps): kinematic, physics |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in res["rough"]:
        fell = f"yes ({r['first_fall_step']})" if r["fell"] else "no"
        md.append(
            f"| {r['course']} | {r['controller']} | {r['kinematic_distance']:.2f} | "
            f"{r['physics_distance']:.2f} | {r['distance_ratio']:.3f} | {fell} | "
            f"{r['max_tilt_deg']:.1f} | {r['kinematic_longest_stand']}, {r['longest_stand']} |"
        )
    md += ["", "![tripod on physics](tripod_physics_gait.png)",
           "![synthesizer on physics](synth_physics_gait.png)"]  # fmt: skip
    return md
