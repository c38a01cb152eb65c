"""Robot-steps per second of the whole control cycle, for the issue "Speed".

Usage: python benchmarks/bench_cycle.py [--steps 300] [--batches 1,64,256,1024] [--json]
       [--step-by-step]

Four loops, each best of three after a 20-step warm-up, no trace recording, one
process: the fixed tripod on the simulator; the gait synthesizer learning (GSM + GEM +
GMM + simulator, as `gaitsynth train` runs it); the synthesizer evaluating (learning
and exploration off, the critic on, as a recorded session); a search's rollout
(`search_training.rollout_reward`: evaluating without the critic, what the improved
learner's searches run). Goals (issue 14): learning >= 1e4 steps/s at B = 1 and >= 1e5
robot-steps/s at B >= 256; the fixed tripod >= 3e4 steps/s at B = 1. Compare two trees
back to back, warm (numba compiles on a first run and caches). ``--step-by-step``: the
synthesizer's rows without its compiled loop (``synth.session``), ``Garic.step`` and
the simulator's step called from Python.
"""

from __future__ import annotations

import argparse
import json
import time

from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.runner import run
from gaitsynth.synth import session
from gaitsynth.synth.search_training import rollout_reward
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig


def _controller(kind: str, batch: int):
    if kind == "tripod":
        return FixedGaitController("tripod")
    learn = kind == "synth-learning"
    return GaitSynthesizer(RobotConfig(), SynthesizerConfig(), list(range(batch)),
                           learn=learn, explore=learn)  # fmt: skip


def rate(kind: str, batch: int, steps: int, repeats: int = 3) -> float:
    sim = Simulator()
    ctrl = _controller("synth-evaluating" if kind == "synth-rollout" else kind, batch)
    if kind == "synth-rollout":

        def session(n: int) -> None:
            rollout_reward(ctrl, sim, n, n // 4)
    else:

        def session(n: int) -> None:
            run(sim, ctrl, n, batch=batch, record=False)

    session(20)  # warm-up
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        session(steps)
        best = min(best, time.perf_counter() - t0)
    return batch * steps / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--batches", default="1,64,256,1024")
    ap.add_argument("--json", action="store_true", help="print one JSON object at the end")
    ap.add_argument("--step-by-step", action="store_true", help="the synthesizer without its loop")
    args = ap.parse_args()
    if args.step_by_step:
        GaitSynthesizer.compiled_steps = None
        session.evaluating_steps = lambda ctrl, sim, state, *_: (state, 0)  # rollouts
    batches = [int(b) for b in args.batches.split(",")]
    out: dict[str, dict[int, float]] = {}
    for kind in ("tripod", "synth-learning", "synth-evaluating", "synth-rollout"):
        out[kind] = {}
        for b in batches:
            out[kind][b] = rate(kind, b, args.steps)
            print(f"{kind:17s} B={b:5d}: {out[kind][b]:10.0f} robot-steps/s", flush=True)
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
