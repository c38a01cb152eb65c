"""Robot-steps per second of the vector environment against Gymnasium's SyncVectorEnv.

Usage: python benchmarks/bench_envs.py [--steps N] [--batches 1,16,256]

For each B: HexapodVectorEnv(num_envs=B) (B robots in one NumPy step) and
SyncVectorEnv of B HexapodGaitEnv (one robot per step call), random task shares,
best of three after a 20-step warm-up.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from gaitsynth.envs import HexapodGaitEnv, HexapodVectorEnv


def rate(env, steps: int, repeats: int = 3) -> float:
    rng = np.random.default_rng(0)
    acts = rng.uniform(-2, 2, (steps, env.num_envs, 6)).astype(np.float32)
    env.reset(seed=0)
    for a in acts[:20]:
        env.step(a)
    best = float("inf")
    for _ in range(repeats):
        env.reset(seed=0)
        t0 = time.perf_counter()
        for a in acts:
            env.step(a)
        best = min(best, time.perf_counter() - t0)
    return env.num_envs * steps / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--batches", default="1,16,256")
    args = ap.parse_args()
    for b in (int(v) for v in args.batches.split(",")):
        vec = rate(HexapodVectorEnv(num_envs=b, max_steps=10**6), args.steps)
        sync = gym.vector.SyncVectorEnv([lambda: HexapodGaitEnv(max_steps=10**6)] * b)
        syn = rate(sync, args.steps)
        print(f"B={b:4d}: vector {vec:10.0f} robot-steps/s, SyncVectorEnv {syn:10.0f}", end="")
        print(f", x{vec / syn:.1f}")


if __name__ == "__main__":
    main()
