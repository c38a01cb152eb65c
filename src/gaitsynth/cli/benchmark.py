"""``gaitsynth benchmark``: every controller over the rescue suite's held-out courses."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from gaitsynth.cli.common import WORKERS, AsJsonOpt, WorkersOpt, app, out_option, progress, within
from gaitsynth.errors import MAX_ROBOTS, ConfigError

SUITES = ("rescue",)


@app.command("benchmark")
def benchmark_cmd(
    suite_name: Annotated[
        str, typer.Option("--suite", metavar="NAME", help="the suite: rescue (rescue-v0)")
    ] = "rescue",
    engine: Annotated[
        str, typer.Option(metavar="NAME", help="kinematic (the simulator) or mujoco (physics)")
    ] = "kinematic",
    names: Annotated[
        str,
        typer.Option(
            "--controllers",
            metavar="A,B,...",
            help="controllers: tripod, tripod-search, tetrapod-search, wave-search, "
            "synth-thesis, synth-thesis-plus, synth (the default learner), synth-mujoco "
            "(the default learner searched on MuJoCo), cma, ppo",
        ),
    ] = "tripod,tripod-search,tetrapod-search,wave-search,synth-thesis,synth",
    courses: Annotated[
        int,
        typer.Option(
            metavar="K",
            callback=within(1, MAX_ROBOTS),
            help="held-out evaluation courses per scenario: courses 0..K-1 (seeds 10000+k)",
        ),
    ] = 10,
    out: Annotated[
        Path, out_option("benchmark/results.json, report.md and leaderboard.png")
    ] = Path("benchmark-out"),
    scenarios: Annotated[
        str | None,
        typer.Option(
            metavar="A,B,...",
            help="only these scenarios (default: every one the engine runs): flat, "
            "rough-sparse, rough-medium, rough-dense, leg-lost, two-legs-lost, "
            "manipulator, slippery (mujoco), noisy-contacts",
        ),
    ] = None,
    physics: Annotated[
        str | None,
        typer.Option(
            metavar="KEY=VALUE,...",
            help="mujoco: PhysicsConfig fields other than their defaults for every walk, "
            "e.g. lift_margin=0.02,catch=false (the learners train as ever)",
        ),
    ] = None,
    workers: WorkersOpt = WORKERS,
    as_json: AsJsonOpt = False,
) -> None:
    """Walk each controller over the suite's scenarios (the same held-out courses for
    every controller) and write OUT/benchmark/results.json, report.md and a leaderboard
    figure."""
    from gaitsynth.benchmark import controllers, suite
    from gaitsynth.benchmark.report import run_benchmark

    if suite_name not in SUITES:
        raise ConfigError(f"unknown --suite {suite_name!r} (expected {', '.join(SUITES)})")
    if engine not in suite.ENGINES:
        raise ConfigError(f"unknown --engine {engine!r} (expected {', '.join(suite.ENGINES)})")
    chosen = controllers.check([n.strip() for n in names.split(",") if n.strip()])
    picked = None if scenarios is None else [n.strip() for n in scenarios.split(",")
                                             if n.strip()]  # fmt: skip
    fields = physics_fields(physics)
    suite.check_scenarios(picked, engine)
    if fields:
        suite.check_physics(fields, engine)
    command = (
        f"gaitsynth benchmark --suite {suite_name} --engine {engine} --controllers "
        f"{','.join(chosen)} --courses {courses}"
        + ("" if picked is None else f" --scenarios {','.join(picked)}")
        + ("" if not fields else f" --physics {physics}")
        + " --out OUT"
    )
    res = run_benchmark(out, engine, chosen, courses, workers, progress(), command,
                        scenarios=picked, physics=fields)  # fmt: skip
    if as_json:
        keep = ("suite", "engine", "courses", "scenarios", "aggregate", "not_run",
                "not_applicable", "not_in_v0")  # fmt: skip
        print(json.dumps({k: res[k] for k in keep}, default=float))
    else:
        print(f"benchmark {res['suite']} on {engine} finished in {res['wall_time_s']:.0f} s; "
              f"report: {out / 'benchmark' / 'report.md'}")  # fmt: skip


def physics_fields(text: str | None) -> dict[str, object]:
    """``--physics`` KEY=VALUE,... as fields: each value read as JSON where it is (0.02,
    true, 10), else as a string; ConfigError on an item without ``=``."""
    out: dict[str, object] = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--physics takes KEY=VALUE items, got {item.strip()!r}")
        try:
            out[key.strip()] = json.loads(value.strip())
        except json.JSONDecodeError:
            out[key.strip()] = value.strip()
    return out


@app.command("benchmark-engines")
def benchmark_engines_cmd(
    kinematic: Annotated[
        Path, typer.Argument(metavar="KINEMATIC", help="a kinematic benchmark's results.json")
    ],
    mujoco: Annotated[
        Path, typer.Argument(metavar="MUJOCO", help="a MuJoCo benchmark's results.json")
    ],
    out: Annotated[
        Path, out_option("benchmark-engines/results.json and report.md")
    ] = Path("benchmark-out"),
) -> None:
    """Set a kinematic and a MuJoCo benchmark of the same suite and held-out courses side
    by side, controller by controller and scenario by scenario; write
    OUT/benchmark-engines/results.json and report.md."""
    from gaitsynth.benchmark.engines import write_side_by_side

    command = f"gaitsynth benchmark-engines {kinematic} {mujoco} --out OUT"
    path = write_side_by_side(kinematic, mujoco, out, command)
    print(f"report: {path}")


@app.command("benchmark-paired")
def benchmark_paired_cmd(
    before: Annotated[
        Path, typer.Argument(metavar="BEFORE", help="a benchmark's results.json, before")
    ],
    after: Annotated[
        Path, typer.Argument(metavar="AFTER", help="the same benchmark's results.json, after")
    ],
    out: Annotated[
        Path, out_option("benchmark-paired/results.json and report.md")
    ] = Path("benchmark-out"),
) -> None:
    """Set two runs of one benchmark (one engine, the same held-out courses) walk by
    walk: per controller, how the walks' outcomes moved and the score's difference with
    a paired interval; write OUT/benchmark-paired/results.json and report.md."""
    from gaitsynth.benchmark.paired import write_paired

    command = f"gaitsynth benchmark-paired {before} {after} --out OUT"
    path = write_paired(before, after, out, command)
    print(f"report: {path}")
