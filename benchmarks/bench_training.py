"""Wall time of a full synthesizer training: 3 sessions x 2000 steps, 20 seeds as one batch.

Usage: python benchmarks/bench_training.py [--seeds 20] [--sessions 3] [--steps 2000]

Issue 3 asks for under two minutes on the 2-core CI machine.  Traces are recorded (as
``gaitsynth train --learner thesis`` does) but not written to disk.
"""

from __future__ import annotations

import argparse
import time

from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import train


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--sessions", type=int, default=3)
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()
    synth = GaitSynthesizer(RobotConfig(), SynthesizerConfig(), list(range(args.seeds)))
    t0 = time.perf_counter()
    train(synth, args.sessions, args.steps)
    dt = time.perf_counter() - t0
    robot_steps = args.seeds * args.sessions * args.steps
    print(
        f"{args.seeds} seeds x {args.sessions} sessions x {args.steps} steps: {dt:.1f} s "
        f"({robot_steps / dt:.0f} robot-steps/s)"
    )


if __name__ == "__main__":
    main()
