"""Synthesizer vs fixed tripod on seeded rough courses (a first look at issue 4's test).

Usage: python scripts/rough_study.py [--terrains 10] [--seeds 20] [--steps 4000]

Trains ``seeds`` synthesizers on flat ground (speed reward, 3 x 2000 steps), then walks
every one of them, learning on, over each course (lowered posture), beside the fixed
tripod.  Prints completion, stuck-for-good counts and mean time to cross.
"""

from __future__ import annotations

import argparse
import copy

import numpy as np

from gaitsynth.analysis import summarise
from gaitsynth.config import RobotConfig, SimulatorConfig
from gaitsynth.controllers import FixedGaitController
from gaitsynth.controllers.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.runner import run
from gaitsynth.simulator import Simulator
from gaitsynth.terrain import generate_rough_terrain
from gaitsynth.training import train


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--terrains", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument(
        "--failure-growth", type=float, default=None, help="override GaricConfig.failure_growth"
    )
    args = ap.parse_args()
    cfg = SynthesizerConfig()
    if args.failure_growth is not None:
        cfg = SynthesizerConfig(
            garic=cfg.garic.model_copy(update={"failure_growth": args.failure_growth})
        )
    trained = GaitSynthesizer(RobotConfig(), cfg, list(range(args.seeds)))
    train(trained, 3, 2000)
    lowered = SimulatorConfig(posture="lowered")
    syn_done, syn_stuck, syn_t, fix_done, fix_stuck, fix_t = [], [], [], [], [], []
    for k in range(args.terrains):
        ground = generate_rough_terrain(k)
        sim = Simulator(terrain=ground, config=lowered)
        synth = copy.deepcopy(trained)  # every course starts from the flat-trained weights
        for tr in run(sim, synth, args.steps, batch=args.seeds).traces:
            s = summarise(tr)
            syn_done.append(s["reached_goal"])
            syn_stuck.append(s["stuck_from"] is not None)
            if s["reached_goal"]:
                syn_t.append(s["time_to_goal"])
        f = summarise(run(sim, FixedGaitController("tripod"), args.steps).traces[0])
        fix_done.append(f["reached_goal"])
        fix_stuck.append(f["stuck_from"] is not None)
        if f["reached_goal"]:
            fix_t.append(f["time_to_goal"])
    n = len(syn_done)
    print(
        f"synthesizer: crossed {sum(syn_done)}/{n} runs ({args.seeds} seeds x {args.terrains} "
        f"courses), stuck for good {sum(syn_stuck)}/{n}, mean time to cross "
        f"{np.mean(syn_t) if syn_t else float('nan'):.1f} s"
    )
    print(
        f"fixed tripod: crossed {sum(fix_done)}/{args.terrains}, stuck for good "
        f"{sum(fix_stuck)}/{args.terrains}, mean time to cross "
        f"{np.mean(fix_t) if fix_t else float('nan'):.1f} s"
    )


if __name__ == "__main__":
    main()
