"""Control steps per second of walks on MuJoCo physics: one robot, with and without the
servos' feedforward (the stance legs' static joint torques, computed every control
step), MuJoCo's own share of a step, and a batch of robots walking at once on threads.

Usage: python benchmarks/bench_physics.py [--steps 1000] [--repeat 3] [--robots 8]
       [--threads N] [--json]

One robot: the best of ``--repeat`` walks of the fixed tripod on flat ground (the model
built and settled included, the kinematic reference run not), by wall-clock time and by
the process's CPU time; on a machine whose cores other work shares, the CPU figure is the
one that says what a core does. "MuJoCo alone": a feedforward walk's own physics steps
(25 a control step) replayed without the rest, the ceiling that no Python around them
can pass.

Batch: ``--robots`` walks (seeds 0, 1, ...), each its own model and ``MjData``, run by
``--threads`` Python threads (default: the machine's cores); ``mj_step`` releases the
GIL, the Python of each control step does not. Reported: control steps per second of
wall-clock time in all, and per CPU-second (the per-core figure). Say how many cores the
machine has and what else ran on them: the figure is only as good as that.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from gaitsynth.gaits import FixedGaitController
from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.physics.instability import mujoco_module
from gaitsynth.physics.walk import PhysicsRun, PhysicsWorld, walk
from gaitsynth.robot.simulator import Simulator


def one_robot(steps: int, repeat: int, feedforward: bool) -> dict[str, float]:
    """Best wall-clock and best CPU steps/s of ``repeat`` one-robot walks."""
    wall, cpu = [], []
    for _ in range(repeat):
        c0 = time.process_time()
        run = walk(Simulator(), FixedGaitController("tripod"), steps,
                   PhysicsConfig(feedforward=feedforward), record=False)  # fmt: skip
        cpu.append(time.process_time() - c0)
        wall.append(run.wall_s)
    return {"steps_per_s": steps / min(wall), "steps_per_cpu_s": steps / min(cpu)}


def mujoco_alone(steps: int, repeat: int) -> dict[str, float]:
    """Best steps/s of MuJoCo alone on a feedforward walk's own physics: the walk's
    integration state after its first physics step and the servos' command of every
    physics step recorded, then those physics steps replayed (command set, ``mj_step``):
    the same physics, bit for bit, without the Python of the control steps."""
    states, commands = [], []

    def grab(world: PhysicsWorld) -> None:
        if not states:
            state = np.empty(mj.mj_stateSize(world.model, spec))
            mj.mj_getState(world.model, world.data, state, spec)
            states.append((world.model, state))
        commands.append(world.data.ctrl.copy())

    mj = mujoco_module()
    spec = mj.mjtState.mjSTATE_INTEGRATION
    walk(Simulator(), FixedGaitController("tripod"), steps, PhysicsConfig(), record=False,
         each_physics_step=grab)  # fmt: skip
    model, state = states[0]
    data = mj.MjData(model)
    wall, cpu = [], []
    for _ in range(repeat):
        mj.mj_setState(model, data, state, spec)
        t0, c0 = time.perf_counter(), time.process_time()
        for command in commands[1:]:
            data.ctrl[:] = command
            mj.mj_step(model, data)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return {"steps_per_s": steps / min(wall), "steps_per_cpu_s": steps / min(cpu)}


def batch(robots: int, threads: int, steps: int) -> dict[str, Any]:
    """``robots`` one-robot walks (feedforward on) on ``threads`` threads at once."""
    def one(seed: int) -> PhysicsRun:  # each walk keeps its own thread's warnings
        return walk(Simulator(), FixedGaitController("tripod"), steps, PhysicsConfig(),
                    seed=seed, record=False)  # fmt: skip

    with ThreadPoolExecutor(threads) as pool:
        t0, c0 = time.perf_counter(), time.process_time()
        runs = list(pool.map(one, range(robots)))
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    total = sum(r.steps for r in runs)
    return {"robots": robots, "threads": threads, "control_steps": total,
            "steps_per_s": total / wall, "steps_per_cpu_s": total / cpu,
            "cpu_per_wall": cpu / wall}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--robots", type=int, default=8)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON line")
    args = ap.parse_args()
    walk(Simulator(), FixedGaitController("tripod"), 20, record=False)  # warm up
    out: dict[str, Any] = {"cores": os.cpu_count(), "steps": args.steps}
    for ff in (False, True):
        r = out[f"feedforward_{'on' if ff else 'off'}"] = one_robot(args.steps, args.repeat, ff)
        print(f"one robot, feedforward {'on ' if ff else 'off'}: {r['steps_per_s']:6.0f} steps/s "
              f"({1e3 / r['steps_per_s']:.2f} ms a step), {r['steps_per_cpu_s']:6.0f} per "
              "CPU-second")  # fmt: skip
    r = out["mujoco_alone"] = mujoco_alone(args.steps, args.repeat)
    print(f"MuJoCo alone (the walk's mj_steps): {r['steps_per_s']:6.0f} steps/s, "
          f"{r['steps_per_cpu_s']:6.0f} per CPU-second")  # fmt: skip
    b = out["batch"] = batch(args.robots, args.threads, args.steps)
    print(f"batch: {b['robots']} robots on {b['threads']} threads ({out['cores']} cores here): "
          f"{b['steps_per_s']:6.0f} steps/s in all, {b['steps_per_cpu_s']:6.0f} per CPU-second "
          f"({b['cpu_per_wall']:.2f} CPU-seconds a second)")  # fmt: skip
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
