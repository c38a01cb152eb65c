"""Soak: many robot-steps on random courses, every step audited by independent checks.

Usage: python benchmarks/soak.py [--engine kinematic|mujoco] [--robot-steps N] [--batch B]
                                 [--seed S] [--learn-steps N --learn-batch B] [--json]

Episodes of ``--episode-steps`` steps, each on a random course (flat, or rough with a
random density, kinds and sides), in a random posture, with a random controller (a
fixed tripod, tetrapod or wave gait; an untrained synthesizer, learning on; a trained
one, learning off) and, at random steps, a leg lost and a leg held as a manipulator.
Every step of every robot is audited by checks that do not use ``support_geometry``:
the brute-force ``cog_in_support`` at the start and end of each step the body moved
(``analysis.stability_violations``), the working-space bounds of every tip in the gait,
and finite state numbers.  ``--learn-steps N`` adds a long learning run: a batch of
``--learn-batch`` synthesizers learning for N steps each, with the parameter norms and
the largest |r_hat| per session.  Prints one JSON object (``--json``) or a summary.

``--engine mujoco``: walks on MuJoCo physics, one robot each, over the rescue suite's
scenarios (``gaitsynth.benchmark.suite``: flat, rough at three densities, legs lost, a
manipulator, the slippery stretch, noisy contacts) on random training courses, a random
controller each (the fixed tripod, the ground-searching tripod, tetrapod and wave; an
untrained synthesizer and a briefly trained one, learning off), each walk as the
benchmark walks it (``benchmark.runs.mujoco_run``: ending at the goal, a fall or an
instability, at most ``--episode-steps``, default the suite's time limit). Audited
independently of the walk's own figures: non-finite positions, velocities or plan
state after any control step; MuJoCo's warning counters (``mjData.warning``, every
walk's own) and an instability flagged and never a distance; every fall (tilt past 30
deg or the walk's fall flag) recorded and ending the walk at that step; and no file
written into the working folder (MUJOCO_LOG.TXT). Robot-steps are control steps walked.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
from tqdm.auto import tqdm

from gaitsynth.analysis import stability_violations
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.terrain import (
    SEGMENT_KINDS,
    KindSpec,
    TerrainConfig,
    flat_terrain,
    generate_rough_terrain,
)
from gaitsynth.runner import run
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import train
from gaitsynth.trace import Trace

CONTROLLERS = ("tripod", "tetrapod", "wave", "untrained", "trained")
TOL = 1e-9


def audit(tr: Trace) -> dict[str, int]:
    """Steps of one robot's trace that break each check."""
    r = tr.robot
    x, z = tr.tip[..., 0], tr.tip[..., 2]
    out_x = (x < r.pep - TOL) | (x > r.aep + TOL)
    out_z = (z < r.z_bottom - TOL) | (z > r.z_top + TOL)
    work = np.any((out_x | out_z) & ~tr.disabled, axis=1)
    state = [tr.body_x, tr.speed, tr.cm, tr.tip, tr.tip_velocity]
    feet = (np.isin(tr.modes, (-2, -1)) & tr.contact).sum(axis=1)
    bad = ~(np.isfinite(tr.sm) | ((tr.sm == -np.inf) & (feet < 3)))  # -inf: no polygon
    for a in state:
        bad |= ~np.isfinite(a).reshape(tr.steps, -1).all(axis=1)
    bad |= np.isinf(tr.task_share).any(axis=1)  # NaN: no task share (fixed gaits)
    return {
        "moved_while_unstable": stability_violations(tr),
        "workspace_violations": int(work.sum()),
        "non_finite": int(bad.sum()),
    }


def random_course(rng: np.random.Generator, seed: int):
    if rng.random() < 0.2:
        return flat_terrain()
    kinds = rng.choice(SEGMENT_KINDS, size=rng.integers(1, len(SEGMENT_KINDS) + 1), replace=False)
    base = TerrainConfig().kinds
    cfg = TerrainConfig(
        density=float(rng.uniform(0.3, 3.0)),
        side_weights=tuple(float(v) for v in rng.dirichlet(np.ones(3))),
        kinds={str(k): KindSpec(**{**base[str(k)].model_dump(), "weight": 1.0}) for k in kinds},
    )
    return generate_rough_terrain(seed, cfg)


def random_events(rng: np.random.Generator, robot: RobotConfig, steps: int) -> tuple:
    legs = list(rng.permutation(robot.leg_names))
    events = []
    if rng.random() < 0.5:
        events.append(LegEvent(leg=str(legs.pop()), step=int(rng.integers(0, steps))))
    if rng.random() < 0.3:
        events.append(
            LegEvent(leg=str(legs.pop()), kind="manipulator", step=int(rng.integers(0, steps)))
        )
    return tuple(events)


def trained_parameters(batch: int, seed: int) -> dict[str, np.ndarray]:
    """A batch of synthesizers trained briefly (2 sessions x 1000 steps)."""
    synth = GaitSynthesizer(RobotConfig(), SynthesizerConfig(), list(range(seed, seed + batch)))
    train(synth, 2, 1000)
    return synth.garic.state_dict()


def soak(robot_steps: int, batch: int, episode_steps: int, seed: int, progress: bool) -> dict:
    rng = np.random.default_rng(seed)
    robot = RobotConfig()
    trained = trained_parameters(batch, seed)
    totals = {"moved_while_unstable": 0, "workspace_violations": 0, "non_finite": 0}
    per_controller = dict.fromkeys(CONTROLLERS, 0)
    done, episodes, t0 = 0, 0, time.perf_counter()
    bar = tqdm(total=robot_steps, unit="robot-step", disable=not progress, unit_scale=True)
    while done < robot_steps:
        kind = str(rng.choice(CONTROLLERS))
        course = random_course(rng, int(rng.integers(0, 2**31)))
        posture = str(rng.choice(["normal", "lowered"]))
        sim = Simulator(
            robot=robot,
            config=SimulatorConfig(posture=posture),
            terrain=course,
            events=random_events(rng, robot, episode_steps),
        )
        seeds = [int(s) for s in rng.integers(0, 2**31, batch)]
        if kind in ("tripod", "tetrapod", "wave"):
            ctrl = FixedGaitController(kind, search_holes=course.has_pits)
        else:
            ctrl = GaitSynthesizer(robot, SynthesizerConfig(), seeds, learn=kind == "untrained")
            if kind == "trained":
                ctrl.garic.load_state_dict(trained)
        res = run(sim, ctrl, episode_steps, batch=batch, seed=seeds[0])
        for tr in res.traces:
            for k, v in audit(tr).items():
                totals[k] += v
        done += batch * episode_steps
        episodes += 1
        per_controller[kind] += batch * episode_steps
        bar.update(batch * episode_steps)
    bar.close()
    return {
        "robot_steps": done,
        **totals,
        "seconds": round(time.perf_counter() - t0, 1),
        "episodes": episodes,
        "robot_steps_by_controller": per_controller,
    }


MUJOCO_CONTROLLERS = ("tripod", "tripod-search", "tetrapod-search", "wave-search",
                      "untrained", "trained")  # fmt: skip


def soak_mujoco(robot_steps: int, episode_steps: int, seed: int, progress: bool) -> dict:
    """Physics walks until ``robot_steps`` control steps are walked (module docstring)."""
    import math
    import os

    from gaitsynth.benchmark import suite
    from gaitsynth.benchmark.runs import mujoco_run
    from gaitsynth.physics.instability import UNSTABLE
    from gaitsynth.physics.walk import FALL_TILT_DEG

    rng = np.random.default_rng(seed)
    robot = RobotConfig()
    trained = trained_parameters(1, seed)
    scenarios = [sc for sc in suite.SCENARIOS if suite.applies(sc, "mujoco")]
    folder = os.getcwd()
    before = set(os.listdir(folder))
    totals = {"non_finite": 0, "unstable": 0, "unstable_with_distance": 0,
              "instability_warnings": 0, "falls": 0, "falls_not_recorded": 0,
              "falls_not_ended": 0, "crossed": 0}  # fmt: skip
    warnings: dict[str, int] = {}
    by_scenario = {sc.name: 0 for sc in scenarios}
    by_controller = dict.fromkeys(MUJOCO_CONTROLLERS, 0)
    done, episodes, t0, c0 = 0, 0, time.perf_counter(), time.process_time()
    bar = tqdm(total=robot_steps, unit="robot-step", disable=not progress, unit_scale=True)
    while done < robot_steps:
        sc = scenarios[int(rng.integers(len(scenarios)))]
        kind = MUJOCO_CONTROLLERS[int(rng.integers(len(MUJOCO_CONTROLLERS)))]
        course_seed = int(rng.integers(suite.TRAIN_SEEDS.start, suite.TRAIN_SEEDS.stop))
        sim = Simulator(robot=robot, config=SimulatorConfig(posture=suite.POSTURE),
                        terrain=suite.course(sc, course_seed),
                        events=suite.events(sc, course_seed, robot))  # fmt: skip
        walk_seed = int(rng.integers(0, 2**31))
        if kind in ("tripod", "tripod-search", "tetrapod-search", "wave-search"):
            ctrl = FixedGaitController(kind.split("-")[0], search_holes=kind.endswith("search"))
        else:
            ctrl = GaitSynthesizer(robot, SynthesizerConfig(), [walk_seed], learn=False,
                                   explore=False)  # fmt: skip
            if kind == "trained":
                ctrl.garic.load_state_dict(trained)
        seen = {"bad": 0, "tilted": None, "k": 0}

        def observe(world, plan, seen=seen) -> None:  # type: ignore[no-untyped-def]
            d = world.data
            ok = (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
                  and np.isfinite(plan.tip).all() and np.isfinite(plan.body_x).all())  # fmt: skip
            seen["bad"] += not ok
            tilt = math.degrees(math.acos(min(1.0, max(-1.0, float(d.xmat[world.torso][8])))))
            if seen["tilted"] is None and tilt > FALL_TILT_DEG:
                seen["tilted"] = seen["k"]
            seen["k"] += 1

        r, probe = mujoco_run(ctrl, sim, sc, walk_seed, episode_steps, observe)
        totals["non_finite"] += seen["bad"]
        for name, n in r.warnings.items():
            warnings[name] = warnings.get(name, 0) + n
        totals["instability_warnings"] += sum(r.warnings.get(w, 0) for w in UNSTABLE)
        if r.unstable:
            totals["unstable"] += 1
            totals["unstable_with_distance"] += not math.isnan(r.physics_distance)
        fell = r.fell or seen["tilted"] is not None
        if fell and not r.unstable:
            totals["falls"] += 1
            first = r.first_fall_step
            if not r.fell or first is None or (seen["tilted"] is not None
                                                and seen["tilted"] < first):  # fmt: skip
                totals["falls_not_recorded"] += 1
            if first is None or r.steps != first + 1:
                totals["falls_not_ended"] += 1
        totals["crossed"] += probe.crossed_step is not None and not r.fell and not r.unstable
        done += r.steps
        episodes += 1
        by_scenario[sc.name] += r.steps
        by_controller[kind] += r.steps
        bar.update(r.steps)
    bar.close()
    after = set(os.listdir(folder))
    return {
        "engine": "mujoco",
        "suite": suite.SUITE,
        "robot_steps": done,
        **totals,
        "warnings": warnings,
        "files_written": sorted(after - before),
        "mujoco_log_in_folder": os.path.exists(os.path.join(folder, "MUJOCO_LOG.TXT")),
        "seconds": round(time.perf_counter() - t0, 1),
        "cpu_seconds": round(time.process_time() - c0, 1),
        "episodes": episodes,
        "robot_steps_by_scenario": by_scenario,
        "robot_steps_by_controller": by_controller,
    }


def long_learning(steps: int, batch: int, seed: int, progress: bool, log=None) -> dict:
    """``batch`` synthesizers learning for ``steps`` steps each, in sessions of 2000 steps;
    ``log(dict)``, optional, gets each session's figures as they come."""
    session = min(2000, steps)
    synth = GaitSynthesizer(RobotConfig(), SynthesizerConfig(), list(range(seed, seed + batch)))
    norms, r_hat_max, non_finite = [], [], 0
    t0 = time.perf_counter()
    for _ in tqdm(range(-(-steps // session)), unit="session", disable=not progress):
        res = train(synth, 1, session)
        r_hat = np.stack([runs[0].trace.extras["r_hat"] for runs in res])
        p = synth.garic.state_dict()
        non_finite += int(sum((~np.isfinite(v)).sum() for v in p.values()))
        non_finite += int((~np.isfinite(r_hat)).sum())
        r_hat_max.append(float(np.abs(r_hat).max()))
        norms.append(
            {k: float(np.linalg.norm(v.reshape(batch, -1), axis=1).max()) for k, v in p.items()}
        )
        if log is not None:
            log({"session": len(norms), "max_abs_r_hat": r_hat_max[-1], "non_finite": non_finite,
                 **norms[-1]})  # fmt: skip
    return {
        "steps_per_robot": session * len(norms),
        "batch": batch,
        "non_finite": non_finite,
        "max_abs_r_hat": max(r_hat_max),
        "max_abs_r_hat_per_session": r_hat_max,
        "parameter_norms_per_session": norms,
        "seconds": round(time.perf_counter() - t0, 1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", choices=("kinematic", "mujoco"), default="kinematic")
    ap.add_argument("--robot-steps", type=int, default=100_000)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--episode-steps", type=int, default=None,
                    help="steps an episode (default 400; mujoco: the suite's time limit)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--learn-steps", type=int, default=0, help="steps of the long learning run")
    ap.add_argument("--learn-batch", type=int, default=16)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--log", help="append each learning session's figures to this file")
    args = ap.parse_args()
    if args.episode_steps is None:
        args.episode_steps = 400 if args.engine == "kinematic" else 4000
    for name in ("robot_steps", "batch", "episode_steps"):
        if getattr(args, name) < 1:
            ap.error(f"--{name.replace('_', '-')} must be >= 1")
    bars = sys.stderr.isatty()
    if args.engine == "mujoco":
        if args.learn_steps > 0:
            ap.error("--learn-steps runs on the kinematic engine only")
        out = soak_mujoco(args.robot_steps, args.episode_steps, args.seed, bars)
        if args.json:
            print(json.dumps(out))
        else:
            print(f"{out['robot_steps']} robot-steps on MuJoCo in {out['seconds']} s: "
                  f"non-finite {out['non_finite']}, unstable {out['unstable']}, falls "
                  f"{out['falls']} (not recorded {out['falls_not_recorded']}, not ended "
                  f"{out['falls_not_ended']}), files written {out['files_written']}")  # fmt: skip
        return
    out = soak(args.robot_steps, args.batch, args.episode_steps, args.seed, bars)
    if args.learn_steps > 0:
        log = None
        if args.log:

            def log(d: dict) -> None:
                with open(args.log, "a") as fh:
                    fh.write(json.dumps(d) + "\n")

        out["long_learning"] = long_learning(
            args.learn_steps, args.learn_batch, args.seed, bars, log
        )
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"{out['robot_steps']} robot-steps in {out['seconds']} s: moved while unstable "
            f"{out['moved_while_unstable']}, workspace violations {out['workspace_violations']}, "
            f"non-finite {out['non_finite']}"
        )


if __name__ == "__main__":
    main()
