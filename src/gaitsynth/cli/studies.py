"""``gaitsynth demo``, ``sweep`` and ``experiment``: the main job, sweeps and the thesis's
experiments over many seeds."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from gaitsynth.cli.common import LocalClusterOpt, RewardOpt, SchedulerOpt, app, progress
from gaitsynth.errors import MAX_ROBOTS, MAX_STEPS, ConfigError
from gaitsynth.fileio import atomic_write_text

LearnerOpt = Annotated[
    str,
    typer.Option(
        metavar="NAME",
        help="the synthesizers' learner: improved (search under the priority lift; the "
        "thesis preset runs beside it) or thesis (the thesis's online GARIC alone)",
    ),
]


def _check_learner(name: str) -> None:
    from gaitsynth.experiments.learners import LEARNERS

    if name not in LEARNERS:
        raise ConfigError(f"unknown --learner {name!r} (expected {', '.join(LEARNERS)})")


@app.command("demo")
def demo_cmd(
    out: Annotated[Path, typer.Option(metavar="DIR", help="output folder")] = Path("demo-out"),
    terrains: Annotated[
        int, typer.Option(metavar="N", max=MAX_ROBOTS, help="number of rough courses")
    ] = 10,
    steps: Annotated[
        int, typer.Option(metavar="N", max=MAX_STEPS, help="steps per flat-ground run")
    ] = 2000,
    learner: LearnerOpt = "improved",
) -> None:
    """The main job: walk the robot on flat and rough ground and with a lost leg; write a
    report with figures into OUT."""
    from gaitsynth.experiments.demo import run_demo

    _check_learner(learner)
    if terrains < 1:
        raise ConfigError(f"--terrains must be >= 1, got {terrains}")
    if steps < 100:
        raise ConfigError(f"--steps must be >= 100, got {steps}")
    r = run_demo(out, terrains=terrains, steps=steps, progress=progress(), learner=learner)
    print(f"demo finished in {r['wall_time_s']:.1f} s; report: {out / 'report.md'}")


@app.command("sweep")
def sweep_cmd(
    grid: Annotated[
        str, typer.Option(metavar="FILE", help="grid file (TOML), or fig5_1 for the built-in one")
    ],
    seeds: Annotated[
        int, typer.Option(metavar="N", max=MAX_ROBOTS, help="seeds 0..N-1 per point")
    ] = 20,
    out: Annotated[Path, typer.Option(metavar="DIR", help="output folder (rerun resumes)")] = Path(
        "sweep-out"
    ),
    scheduler: SchedulerOpt = None,
    local_cluster: LocalClusterOpt = None,
    workers: Annotated[
        int, typer.Option(metavar="N", max=1024, help="local processes (default)")
    ] = 2,
) -> None:
    """Train the synthesizer at every grid point for every seed, one row per run, into
    OUT/results.csv; a rerun skips the rows already done."""
    from importlib.resources import files

    from gaitsynth.experiments.parallel import executor_of
    from gaitsynth.experiments.sweep import load_grid, sweep

    if seeds < 1:
        raise ConfigError(f"--seeds must be >= 1, got {seeds}")
    executor, n = executor_of(workers, local_cluster, scheduler)
    path = Path(grid)
    if grid == "fig5_1":
        path = Path(str(files("gaitsynth") / "data" / "fig5_1.toml"))
    points = load_grid(path)
    bar = None
    if progress():
        from tqdm.auto import tqdm

        bar = tqdm(total=len(points) * seeds, desc="sweep", unit="run")

    def tick(done: int, total: int) -> None:
        if bar is not None:
            bar.n = done
            bar.refresh()

    rows = sweep(
        points, range(seeds), out, executor=executor, workers=n, scheduler=scheduler, progress=tick
    )
    if bar is not None:
        bar.close()
    print(f"{len(rows)} rows ({len(points)} points x {seeds} seeds) in {out / 'results.csv'}")


@app.command("experiment")
def experiment_cmd(
    name: Annotated[
        str,
        typer.Argument(
            metavar="NAME",
            help="fig5_1, fig5_2, fig5_3, fig5_6, fig5_12, all (the five thesis groups), "
            "or a study: learning, bound, learning_off, margin_settings, consequent_scan, "
            "physics",
        ),
    ],
    out: Annotated[Path, typer.Option(metavar="DIR", help="output folder")] = Path(
        "experiments-out"
    ),
    seeds: Annotated[int, typer.Option(metavar="N", max=MAX_ROBOTS, help="synthesizer seeds")] = 10,
    terrains: Annotated[
        int, typer.Option(metavar="N", max=MAX_ROBOTS, help="rough courses (fig5_6)")
    ] = 5,
    learner: LearnerOpt = "improved",
) -> None:
    """Rerun a thesis figure group, or a study of one, over many seeds: figures,
    results.json and report.md in OUT/NAME. The synthesizers of fig5_1-fig5_3 learn by
    --learner."""
    from gaitsynth.experiments import EXPERIMENTS, THESIS, prepare_searches, run_groups

    _check_learner(learner)

    names = THESIS if name == "all" else [name]
    if name != "all" and name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment {name!r} (expected {', '.join(EXPERIMENTS)}, all)")
    if seeds < 1 or terrains < 1:
        raise ConfigError("--seeds and --terrains must be >= 1")
    index = ["# gaitsynth experiments", ""]
    if name == "all":  # every group's searches in one go: larger batches, the same figures
        t0 = time.perf_counter()
        prepare_searches(names, seeds, learner)
        if learner == "improved":
            print(f"searches of the improved learner: {time.perf_counter() - t0:.0f} s")

    def done(n: str, r: dict) -> None:
        print(f"{n}: {r['wall_time_s']:.0f} s -> {out / n / 'report.md'}", flush=True)

    run_groups(names, out, seeds, terrains, learner, done)
    index += [f"- [{EXPERIMENTS[n].title}]({n}/report.md)" for n in names]
    if name == "all":
        atomic_write_text(out / "report.md", "\n".join(index) + "\n")


@app.command("compare")
def compare_cmd(
    learners: Annotated[
        str, typer.Option(metavar="A,B,...", help="garic-thesis, garic, cma, ppo")
    ] = "garic-thesis,garic,cma,ppo",
    reward: RewardOpt = "speed",
    budget: Annotated[
        int, typer.Option(metavar="N", max=MAX_STEPS, help="robot-steps of training per run")
    ] = 500_000,
    seeds: Annotated[int, typer.Option(metavar="K", max=1000, help="runs per learner")] = 3,
    out: Annotated[Path, typer.Option(metavar="DIR", help="output folder (rerun resumes)")] = Path(
        "compare-out"
    ),
    workers: Annotated[
        int, typer.Option(metavar="N", max=1024, help="local processes (1: in this process)")
    ] = 1,
    scheduler: SchedulerOpt = None,
    local_cluster: LocalClusterOpt = None,
) -> None:
    """Learners side by side on one reward: learning curves (PNG), results.json and
    report.md in OUT; each finished run is kept in OUT/runs, so a rerun resumes."""
    from gaitsynth.agents import LEARNERS
    from gaitsynth.synth.rewards import make_reward

    names = [n.strip() for n in learners.split(",") if n.strip()]
    unknown = [n for n in names if n not in LEARNERS]
    if not names or unknown:
        raise ConfigError(
            f"unknown --learners {unknown or learners!r} (expected {', '.join(LEARNERS)})"
        )
    make_reward(reward)
    if budget < 1 or seeds < 1:
        raise ConfigError("--budget and --seeds must be >= 1")
    from gaitsynth.experiments.parallel import executor_of

    executor, n_workers = executor_of(workers, local_cluster, scheduler)
    if "ppo" in names:
        try:
            import stable_baselines3  # noqa: F401
            import torch  # noqa: F401
        except ImportError:
            raise ConfigError(
                "learner ppo needs the rl extra: pip install 'gaitsynth[rl]'"
            ) from None
    from gaitsynth.agents.compare import compare

    res = compare(names, reward, budget, seeds, out, progress=progress(), executor=executor,
                  workers=n_workers, scheduler=scheduler)  # fmt: skip
    for name, x in res["learners"].items():
        s90 = x["steps_to_90"]
        print(f"{name:13s} final {x['final_reward']:+.4f}  to 90 %: {s90}  gait {x['gait']}")
    print(f"wrote {out}/results.json, report.md, curves.png")
