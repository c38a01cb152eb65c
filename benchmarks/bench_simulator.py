"""Robot-steps per second of the kinematic simulator with a fixed tripod gait.

Usage: python benchmarks/bench_simulator.py [--steps N] [--batches 1,64,1024]

Prints one line per batch size and the per-robot speed-up of each batch over B = 1:
the run's loop (``runner.run``: the gait's compiled loop), and step by step (the
controller's ``act`` and ``Simulator.step`` called from Python, as a controller without
a compiled loop walks). Measures the simulator and controller only (no trace
recording), best of three after a 50-step warm-up.
"""

from __future__ import annotations

import argparse
import time

from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.simulator import Simulator
from gaitsynth.runner import run


def robot_steps_per_second(batch: int, steps: int, repeats: int = 3) -> float:
    sim = Simulator()
    run(sim, FixedGaitController("tripod"), 50, batch=batch, record=False)  # warm-up
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(sim, FixedGaitController("tripod"), steps, batch=batch, record=False)
        best = min(best, time.perf_counter() - t0)
    return batch * steps / best


def step_by_step_per_second(batch: int, steps: int, repeats: int = 3) -> float:
    sim = Simulator()
    best = float("inf")
    for k in range(repeats + 1):  # the first a warm-up
        ctrl = FixedGaitController("tripod")
        state = sim.reset(ctrl.initial_tip_x(sim, batch, None))  # (a fixed gait draws none)
        ctrl.reset(sim, state)
        n = 50 if k == 0 else steps
        t0 = time.perf_counter()
        for _ in range(n):
            a = ctrl.act(state)
            state = sim.step(state, a.modes, a.search, a.travel_reserve, a.stroke)
        if k:
            best = min(best, time.perf_counter() - t0)
    return batch * steps / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--batches", default="1,64,1024")
    args = ap.parse_args()
    batches = [int(b) for b in args.batches.split(",")]
    for how, rate in (("run", robot_steps_per_second), ("step", step_by_step_per_second)):
        rates = {b: rate(b, args.steps) for b in batches}
        base = rates.get(1)
        for b, r in rates.items():
            gain = f"  x{r / base:6.1f} per robot vs B=1" if base else ""
            print(f"{how:4s} B={b:5d}: {r:12.0f} robot-steps/s{gain}")


if __name__ == "__main__":
    main()
