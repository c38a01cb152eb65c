"""Render time of a 2000-step trace at stride 10 (200 frames) for each format, and of
the GIF drawn by MuJoCo (where it is installed and can render here).

Usage: python benchmarks/bench_render.py [--steps 2000] [--stride 10]

Issue 5 asks for under a minute per format on the 2-core machine.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from gaitsynth.errors import ConfigError
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.viz.render.replays import render_mujoco
from gaitsynth.viz.render.video import render_video
from gaitsynth.viz.render.web import render_html


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--stride", type=int, default=10)
    args = ap.parse_args()
    sim = Simulator(terrain=generate_rough_terrain(3), config=SimulatorConfig(posture="lowered"))
    trace = run(sim, FixedGaitController("tripod"), args.steps).traces[0]
    with tempfile.TemporaryDirectory() as d:
        for name in ("gif", "mp4", "html", "mujoco gif"):
            out = Path(d) / f"{name.replace(' ', '_')}.{name.split()[-1]}"
            t0 = time.perf_counter()
            if name == "html":
                render_html(trace, out, stride=args.stride)
            elif name == "mujoco gif":
                try:
                    render_mujoco(trace, out, stride=args.stride)
                except ConfigError as exc:
                    print(f"{name:>10}: skipped ({exc})")
                    continue
            else:
                render_video(trace, out, stride=args.stride)
            dt = time.perf_counter() - t0
            mb = out.stat().st_size / 1e6
            n = len(range(0, args.steps, args.stride))
            print(f"{name:>10}: {dt:6.1f} s  ({n} frames, {mb:.1f} MB)")


if __name__ == "__main__":
    main()
