"""Physics walks dumped step by step, to show that a change keeps every result's bits.

Usage: python benchmarks/physics_dump.py OUT.npz
       python benchmarks/physics_dump.py --compare BEFORE.npz AFTER.npz

Walks a fixed set of cases on MuJoCo (flat and rough ground; fixed gaits with and
without ground search; the feedforward off; levelling, the follow band and contact
noise on; a leg lost; the plane hold off; a planar path; robots of 4 and 8 legs) and
keeps, after every control step, MuJoCo's qpos, qvel, ctrl, warm start and the
robot's centre of mass, and the plan's tips and modes; then each walk's trace and its
summary (its wall time aside). Dump the tree before a change and after it (the same
machine, the same environment: set PYTHONPATH to each tree's src) and ``--compare``:
every array must be the same bytes. It exits 1 where one is not.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from gaitsynth.gaits import FixedGaitController
from gaitsynth.gaits.patterns import fixed_gaits
from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.physics.sensing import ContactNoise
from gaitsynth.physics.walk import walk
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.events import LegEvent
from gaitsynth.robot.paths import PathFollower, parse_path
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import generate_rough_terrain


def dump_walk(out: dict[str, np.ndarray], name: str, sim: Simulator, ctrl: Any, steps: int,
              physics: PhysicsConfig | None = None, **kw: Any) -> None:  # fmt: skip
    """One walk's arrays into ``out``, under ``name/``."""
    rows = []

    def see(world: Any, plan: Any) -> None:
        d = world.data
        rows.append(np.concatenate([d.qpos, d.qvel, d.ctrl, d.qacc_warmstart,
                                    d.subtree_com[world.torso], plan.tip.ravel(),
                                    plan.mode.ravel().astype(float)]))  # fmt: skip

    r = walk(sim, ctrl, steps, physics, observe=see, **kw)
    out[f"{name}/steps"] = np.array(rows)
    t = r.trace
    for f in ("tip", "contact", "body_x", "speed", "sm", "mode"):
        if getattr(t, f, None) is not None:
            out[f"{name}/trace_{f}"] = np.asarray(getattr(t, f))
    for k, v in t.extras.items():
        out[f"{name}/extra_{k}"] = np.asarray(v)
    summary = r.summary()
    summary.pop("wall_s")
    out[f"{name}/summary"] = np.array(repr(sorted(summary.items())))
    print(f"{name}: {r.steps} steps, fell {r.fell}, {summary['physics_distance']:.6f} m")


def dump(path: str) -> None:
    out: dict[str, np.ndarray] = {}
    lowered = SimulatorConfig(posture="lowered")
    tripod = FixedGaitController
    dump_walk(out, "flat_tripod", Simulator(), tripod("tripod"), 600)
    dump_walk(out, "flat_ff_off", Simulator(), tripod("tripod"), 300,
              PhysicsConfig(feedforward=False))  # fmt: skip
    dump_walk(out, "flat_wave_level", Simulator(), tripod("wave"), 400,
              PhysicsConfig(level_gain=0.5, follow_band=0.02))  # fmt: skip
    dump_walk(out, "rough5_search", Simulator(terrain=generate_rough_terrain(5), config=lowered),
              tripod("tripod", search_holes=True), 600)  # fmt: skip
    dump_walk(out, "rough3_noise", Simulator(terrain=generate_rough_terrain(3), config=lowered),
              tripod("tetrapod", search_holes=True), 500, PhysicsConfig(level_gain=0.3),
              contact_noise=ContactNoise(error=0.05, seed=1), seed=2)  # fmt: skip
    lost = Simulator(terrain=generate_rough_terrain(7), config=lowered,
                     events=(LegEvent(leg="R1", step=150),))  # fmt: skip
    dump_walk(out, "rough7_lost", lost, tripod("tripod", search_holes=True), 500,
              PhysicsConfig(release_steps=5))  # fmt: skip
    dump_walk(out, "flat_no_hold", Simulator(), tripod("tripod"), 300,
              PhysicsConfig(plane_hold=False, servo_ramp=False))  # fmt: skip
    dump_walk(out, "planar_circle", Simulator(),
              PathFollower(tripod("tripod"), parse_path("circle:1.0")), 300, planar=True)
    for n in (4, 8):
        robot = RobotConfig.with_legs(n)
        for name, pattern in fixed_gaits(robot).items():
            dump_walk(out, f"legs{n}_{name}", Simulator(robot=robot), tripod(pattern), 300)
    np.savez_compressed(path, **out)


def compare(a_path: str, b_path: str) -> int:
    a, b = np.load(a_path), np.load(b_path)
    names = sorted(set(a.files) | set(b.files))
    differ = [k for k in names if k not in a.files or k not in b.files
              or a[k].shape != b[k].shape or a[k].tobytes() != b[k].tobytes()]  # fmt: skip
    for k in differ:
        print(f"differs: {k}")
    print(f"{len(names)} arrays, {len(differ)} differ")
    return 1 if differ else 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", help="the dump to write (.npz)")
    ap.add_argument("--compare", nargs=2, metavar=("BEFORE", "AFTER"))
    args = ap.parse_args()
    if args.compare:
        sys.exit(compare(*args.compare))
    if not args.out:
        ap.error("give OUT.npz or --compare BEFORE AFTER")
    dump(args.out)


if __name__ == "__main__":
    main()
