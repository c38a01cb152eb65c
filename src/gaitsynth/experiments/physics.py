"""Study: the kinematic model's promises against MuJoCo physics (issue 13).

Flat ground: the fixed tripod, tetrapod and wave, and ``seeds`` synthesizers trained for
speed: by the thesis preset (3 sessions x 2000 steps, then walking with learning off,
exploration on) and by the improved learner (``gaitsynth.experiments.learners``: the
labels searched under the priority lift, walking with learning and exploration off),
with the study's lift margin of 0 and with one of 2 cm; rough ground: ``terrains``
seeded courses, lowered posture, R1 lost at step 500, the fixed tripod and the
synthesizers (member k on course k mod seeds). Each walk runs twice with
the same controller settings and seed: on the kinematic simulator alone (the promise)
and tracked on physics; the report sets distance, falls, tilt, foot slip and contact
agreement side by side, and for scale each thesis-preset synthesizer on the kinematic
simulator alone from its next start against its own."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.experiments.common import synthesizer
from gaitsynth.experiments.learners import Setting, prepare, searched
from gaitsynth.gaits import FixedGaitController
from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.physics.walk import PhysicsRun, mujoco_module, walk
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.synth.checkpoint import load_checkpoint, save_checkpoint
from gaitsynth.synth.training import train
from gaitsynth.viz.plots import gait_diagram, save_figure

STEPS = 2000
LOST_AT = 500
RATIO_BAND = (0.85, 1.15)
#: the diagnosis: legs of 10 g a link, close to the thesis's model (leg mass lumped in
#: the body at its centroid)
LIGHT_LEGS = PhysicsConfig(coxa_mass=0.01, femur_mass=0.01, tibia_mass=0.01)
#: the improved learner's synthesizers walked: row name -> the priority lift's margin (m)
IMPROVED = {"synthesizer, improved": 0.0, "synthesizer, improved, lift margin 2 cm": 0.02}
SYNTHS = ("synthesizer", *IMPROVED)


def _row(name: str, r: PhysicsRun, **more: Any) -> dict[str, Any]:
    return {"controller": name, **more, **r.summary(), "distance_ratio": r.ratio}


def _group(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ratio = np.array([r["distance_ratio"] for r in rows], dtype=float)
    return {
        "runs": len(rows),
        "kinematic_distance": float(np.mean([r["kinematic_distance"] for r in rows])),
        "physics_distance": float(np.mean([r["physics_distance"] for r in rows])),
        "plan_distance": float(np.mean([r["plan_distance"] for r in rows])),
        "ratio_median": float(np.nanmedian(ratio)),
        "ratio_min": float(np.nanmin(ratio)),
        "ratio_max": float(np.nanmax(ratio)),
        "in_band": int(np.sum((ratio >= RATIO_BAND[0]) & (ratio <= RATIO_BAND[1]))),
        "no_fall": int(sum(not r["fell"] for r in rows)),
        "max_tilt_deg": float(max(r["max_tilt_deg"] for r in rows)),
        "mean_foot_slip_mm": 1000 * float(np.mean([r["mean_foot_slip"] for r in rows])),
        "contact_agreement": float(np.mean([r["contact_agreement"] for r in rows])),
    }


def physics_study(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    mujoco_module()
    thesis = synthesizer(seeds)
    train(thesis, 3, 2000)
    ckpt = save_checkpoint(thesis, out / "synthesizers.npz")

    settings = {n: Setting(lift_margin=m) for n, m in IMPROVED.items()}
    prepare(seeds, list(settings.values()))
    ckpts = {"synthesizer": ckpt}
    for i, (n, st) in enumerate(settings.items()):
        ckpts[n] = save_checkpoint(searched(seeds, st), out / f"synthesizers_improved_{i}.npz")

    def synth(k: int, name: str = "synthesizer"):
        # the thesis preset as `gaitsynth run --controller synth --no-learn` walks it: the
        # GMM's exploration on (without it most trained robots stand in deadlocks:
        # docs/results/learning.md); the improved learner's without exploration
        return load_checkpoint(ckpts[name], learn=False, explore=name == "synthesizer",
                               member=k % seeds)  # fmt: skip

    flat: list[dict[str, Any]] = []
    for gait in ("tripod", "tetrapod", "wave"):
        r = walk(Simulator(), FixedGaitController(gait), STEPS, reference=FixedGaitController(gait))
        flat.append(_row(gait, r))
        if gait == "tripod":
            save_figure(gait_diagram(r.trace), out / "tripod_physics_gait.png")
    for name in SYNTHS:
        for k in range(seeds):
            r = walk(Simulator(), synth(k, name), STEPS, reference=synth(k, name), seed=k)
            flat.append(_row(name, r, member=k))
            if k == 0 and name == "synthesizer":
                save_figure(gait_diagram(r.trace), out / "synth_physics_gait.png")
    # for scale: the same synthesizer on the kinematic model alone from its next start
    # (the next random leg positions) against its own start
    # (its own start's kinematic distance: the flat walk's reference run above)
    own = {r["member"]: r["kinematic_distance"] for r in flat if r["controller"] == "synthesizer"}
    floor = []
    for k in range(seeds):
        other = synth(k)
        other.skip_starts(1)
        floor.append(float(run(Simulator(), other, STEPS, seed=k, record=False).final.body_x[0]
                           / own[k]))  # fmt: skip
    rough: list[dict[str, Any]] = []
    lowered = SimulatorConfig(posture="lowered")
    lost = (LegEvent(leg="R1", step=LOST_AT),)
    for c in range(terrains):
        sim = Simulator(terrain=generate_rough_terrain(c), config=lowered, events=lost)
        r = walk(sim, FixedGaitController("tripod"), STEPS,
                 reference=FixedGaitController("tripod"))  # fmt: skip
        rough.append(_row("tripod", r, course=c))
        r = walk(sim, FixedGaitController("tripod"), STEPS, LIGHT_LEGS,
                 reference=FixedGaitController("tripod"))  # fmt: skip
        rough.append(_row("tripod, light legs", r, course=c))
        for name in SYNTHS:
            r = walk(sim, synth(c, name), STEPS, reference=synth(c, name), seed=c)
            rough.append(_row(name, r, course=c, member=c % seeds))
    res: dict[str, Any] = {
        "steps": STEPS,
        "flat": flat,
        "rough": rough,
        "kinematic_next_start": floor,
        "summary": {
            "flat": {n: _group([r for r in flat if r["controller"] == n])
                     for n in ("tripod", "tetrapod", "wave", *SYNTHS)},
            "rough": {n: _group([r for r in rough if r["controller"] == n])
                      for n in ("tripod", "tripod, light legs", *SYNTHS)},
        },
    }  # fmt: skip
    return res, report(res, seeds, terrains)


def report(res: dict[str, Any], seeds: int, terrains: int) -> list[str]:
    head = (
        "| controller | runs | kinematic distance (m, mean) | plan tracked (m, mean) | "
        "physics distance (m, mean) | "
        "physics / kinematic: median [min, max] | in [0.85, 1.15] | no fall | max tilt (deg) "
        "| foot slip (mm/step) | contact agreement |"
    )
    md = [
        f"Each walk is {res['steps']} steps of 0.05 s, once on the kinematic simulator alone "
        "and once tracked on MuJoCo (position servos on the joints, adding the stance legs' "
        "static torques; each step's plan goes on from MuJoCo's foot contacts and body x; "
        'settings in docs/decisions.md, "Physics"). '
        f"Synthesizers: {seeds} seeds trained for speed. *synthesizer*: the thesis preset "
        "(3 x 2000 steps), then walking with learning off and the GMM's exploration on (as "
        "`gaitsynth run --controller synth --no-learn` walks; the same noise sequence in "
        "both runs). *improved*: the labels searched under the priority lift (experiment "
        "learning's learner), walking with learning and exploration off; *lift margin 2 "
        "cm*: the same learner with the priority lift's margin at 2 cm instead of 0, "
        "searched again under it. A ratio is not "
        "meaningful where the kinematic run itself stands (distance near 0). The plan "
        "tracked is the plan's advances summed as it ran beside physics: kinematic minus "
        "plan is lost waiting for contacts (a foot that the model would have landed or kept "
        "loaded), plan minus physics is lost to slip. *Light legs*: links of 10 g, near "
        "the thesis's model, which lumps the legs' mass into the body at its centroid.",
        "",
        "## Flat ground",
        "",
        head,
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def line(name: str, g: dict[str, Any]) -> str:
        return (
            f"| {name} | {g['runs']} | {g['kinematic_distance']:.2f} | {g['plan_distance']:.2f} | "
            f"{g['physics_distance']:.2f} | {g['ratio_median']:.3f} [{g['ratio_min']:.3f}, "
            f"{g['ratio_max']:.3f}] | {g['in_band']}/{g['runs']} | {g['no_fall']}/{g['runs']} | "
            f"{g['max_tilt_deg']:.1f} | {g['mean_foot_slip_mm']:.2f} | "
            f"{g['contact_agreement']:.3f} |"
        )

    for n, g in res["summary"]["flat"].items():
        md.append(line(n, g))
    fl = np.array(res["kinematic_next_start"], dtype=float)
    inside = int(np.sum((fl >= RATIO_BAND[0]) & (fl <= RATIO_BAND[1])))
    md += [
        "",
        "For scale: each *synthesizer* (the thesis preset, exploring) on the kinematic "
        "simulator alone from its next start (the next random leg positions) walks "
        f"{np.median(fl):.3f} [{fl.min():.3f}, {fl.max():.3f}] (median [min, max]) of the "
        f"distance it walks from its own, {inside}/{fl.size} within [0.85, 1.15]: the "
        "kinematic promise of a learnt gait depends on where its legs start this much.",
    ]
    md += [
        "",
        f"## Rough ground: {terrains} courses, lowered posture, R1 lost at step {LOST_AT}",
        "",
        head,
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, g in res["summary"]["rough"].items():
        md.append(line(n, g))
    md += ["", "Per run (flat, synthesizers):", "",
           "| controller | member | kinematic (m) | physics (m) | ratio | fell (step) | max tilt |",
           "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in res["flat"]:
        if r["controller"] in SYNTHS:
            fell = f"yes ({r['first_fall_step']})" if r["fell"] else "no"
            md.append(f"| {r['controller']} | {r['member']} | {r['kinematic_distance']:.2f} | "
                      f"{r['physics_distance']:.2f} | {r['distance_ratio']:.3f} | {fell} | "
                      f"{r['max_tilt_deg']:.1f} |")  # fmt: skip
    md += [
        "",
        "Per run (rough):",
        "",
        "| course | controller | kinematic (m) | physics (m) | ratio | fell (step) | max tilt |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in res["rough"]:
        fell = f"yes ({r['first_fall_step']})" if r["fell"] else "no"
        md.append(
            f"| {r['course']} | {r['controller']} | {r['kinematic_distance']:.2f} | "
            f"{r['physics_distance']:.2f} | {r['distance_ratio']:.3f} | {fell} | "
            f"{r['max_tilt_deg']:.1f} |"
        )
    md += ["", "![tripod on physics](tripod_physics_gait.png)",
           "![synthesizer on physics](synth_physics_gait.png)"]  # fmt: skip
    return md
