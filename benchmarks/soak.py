"""Soak: many robot-steps on random courses, every step audited by independent checks.

Usage: python benchmarks/soak.py [--robot-steps N] [--batch B] [--seed S]
                                 [--learn-steps N --learn-batch B] [--json]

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
    ap.add_argument("--robot-steps", type=int, default=100_000)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--episode-steps", type=int, default=400)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--learn-steps", type=int, default=0, help="steps of the long learning run")
    ap.add_argument("--learn-batch", type=int, default=16)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--log", help="append each learning session's figures to this file")
    args = ap.parse_args()
    for name in ("robot_steps", "batch", "episode_steps"):
        if getattr(args, name) < 1:
            ap.error(f"--{name.replace('_', '-')} must be >= 1")
    bars = sys.stderr.isatty()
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
