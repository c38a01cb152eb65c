"""Control steps per second of a walk on MuJoCo physics, with and without the servos'
feedforward (the stance legs' static joint torques, computed every control step).

Usage: python benchmarks/bench_physics.py [--steps 1000] [--repeat 3]

Each figure is the best of ``--repeat`` walks of the fixed tripod on flat ground (the
model built and settled included, the kinematic reference run not).
"""

from __future__ import annotations

import argparse

from gaitsynth.gaits import FixedGaitController
from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.physics.walk import walk
from gaitsynth.robot.simulator import Simulator


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    walk(Simulator(), FixedGaitController("tripod"), 20, record=False)  # warm up
    for ff in (False, True):
        best = min(
            walk(Simulator(), FixedGaitController("tripod"), args.steps,
                 PhysicsConfig(feedforward=ff), record=False).wall_s
            for _ in range(args.repeat)
        )  # fmt: skip
        print(f"feedforward {'on ' if ff else 'off'}: {args.steps / best:8.0f} steps/s "
              f"({1e3 * best / args.steps:.2f} ms a step)")  # fmt: skip


if __name__ == "__main__":
    main()
