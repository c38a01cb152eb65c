"""``gaitsynth demo``, ``sweep`` and ``experiment``: the main job, sweeps and the thesis's
experiments over many seeds."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from gaitsynth import learners as registry
from gaitsynth.cli.common import (
    DEFAULT,
    WORKERS,
    LearnerOpt,
    LocalClusterOpt,
    MechanismsOpt,
    RewardOpt,
    SchedulerOpt,
    SeedsOpt,
    WorkersOpt,
    app,
    out_option,
    progress,
    within,
)
from gaitsynth.errors import MAX_ROBOTS, MAX_STEPS, ConfigError
from gaitsynth.fileio import atomic_write_text

#: how many rough courses (seeds 0..N-1), in `demo` and `experiment`
TerrainsOpt = Annotated[
    int,
    typer.Option(
        metavar="N",
        callback=within(1, MAX_ROBOTS),
        help="number of rough courses: course seeds 0..N-1",
    ),
]


@app.command("demo")
def demo_cmd(
    out: Annotated[Path, out_option("report.md, its figures and replays")] = Path("demo-out"),
    terrains: TerrainsOpt = 10,
    steps: Annotated[
        int,
        typer.Option(
            metavar="N", callback=within(100, MAX_STEPS), help="steps per flat-ground run, >= 100"
        ),
    ] = 2000,
    learner: LearnerOpt = DEFAULT,
    mechanisms: MechanismsOpt = registry.DEFAULT_MECHANISMS,
) -> None:
    """The main job: walk the robot on flat and rough ground and with a lost leg; write a
    report with figures into OUT. The default learner's synthesizers walk with the thesis
    learner's, under the thesis's mechanisms alone, beside them."""
    from gaitsynth.experiments.demo import run_demo
    from gaitsynth.experiments.learners import key

    preset = key(learner, mechanisms)
    r = run_demo(out, terrains=terrains, steps=steps, progress=progress(), preset=preset)
    print(f"demo finished in {r['wall_time_s']:.1f} s; report: {out / 'report.md'}")


@app.command("sweep")
def sweep_cmd(
    grid: Annotated[
        str, typer.Option(metavar="FILE", help="grid file (TOML), or fig5_1 for the built-in one")
    ],
    seeds: SeedsOpt = 20,
    out: Annotated[Path, out_option("results.csv and rows/ (a rerun resumes)")] = Path("sweep-out"),
    scheduler: SchedulerOpt = None,
    local_cluster: LocalClusterOpt = None,
    workers: WorkersOpt = WORKERS,
) -> None:
    """Train the synthesizer at every grid point for every seed (one run per point and
    seed), one row per run, into OUT/results.csv; a rerun skips the rows already done."""
    from importlib.resources import files

    from gaitsynth.experiments.parallel import executor_of
    from gaitsynth.experiments.sweep import load_grid, sweep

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
            "physics, legs",
        ),
    ],
    out: Annotated[Path, out_option("NAME/report.md, results.json and figures")] = Path(
        "experiments-out"
    ),
    seeds: SeedsOpt = 10,
    terrains: TerrainsOpt = 5,
    learner: LearnerOpt = DEFAULT,
    mechanisms: MechanismsOpt = registry.DEFAULT_MECHANISMS,
) -> None:
    """Rerun a thesis figure group, or a study of one, over many seeds: figures,
    results.json and report.md in OUT/NAME. The synthesizers of fig5_1-fig5_3, fig5_6
    and fig5_12 learn by --learner under --mechanisms (the default learner with the
    thesis learner beside it under both); the learning study takes --learner."""
    from gaitsynth.experiments import (
        EXPERIMENTS,
        THESIS,
        check_options,
        prepare_searches,
        run_groups,
    )

    names = THESIS if name == "all" else [name]
    if name != "all" and name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment {name!r} (expected {', '.join(EXPERIMENTS)}, all)")
    check_options(name, learner, mechanisms)
    index = ["# gaitsynth experiments", ""]
    if name == "all":  # every group's searches in one go: larger batches, the same figures
        t0 = time.perf_counter()
        prepare_searches(names, seeds, learner, mechanisms)
        if learner == DEFAULT:
            print(f"searches of the {DEFAULT} learner: {time.perf_counter() - t0:.0f} s")

    def done(n: str, r: dict) -> None:
        print(f"{n}: {r['wall_time_s']:.0f} s -> {out / n / 'report.md'}", flush=True)

    run_groups(names, out, seeds, terrains, learner, done, mechanisms)
    index += [f"- [{EXPERIMENTS[n].title}]({n}/report.md)" for n in names]
    if name == "all":
        atomic_write_text(out / "report.md", "\n".join(index) + "\n")


@app.command("compare")
def compare_cmd(
    learners: Annotated[
        str,
        typer.Option(
            metavar="A,B,...",
            help="learners of the registry: "
            + ", ".join(
                f"{n} ({x.summary}{f'; the {x.extra} extra' if x.extra else ''})"
                for n, x in registry.LEARNERS.items()
            ),
        ),
    ] = ",".join(registry.NAMES),
    reward: RewardOpt = "speed",
    budget: Annotated[
        int,
        typer.Option(
            metavar="N", callback=within(1, MAX_STEPS), help="robot-steps of training per run"
        ),
    ] = 500_000,
    seeds: SeedsOpt = 3,
    out: Annotated[
        Path, out_option("results.json, report.md, curves.png and runs/ (a rerun resumes)")
    ] = Path("compare-out"),
    workers: WorkersOpt = WORKERS,
    scheduler: SchedulerOpt = None,
    local_cluster: LocalClusterOpt = None,
) -> None:
    """Learners side by side on one reward: learning curves (PNG), results.json and
    report.md in OUT; each finished run is kept in OUT/runs, so a rerun resumes."""
    from gaitsynth.task.rewards import make_reward

    names = [n.strip() for n in learners.split(",") if n.strip()]
    unknown = [n for n in names if n not in registry.NAMES]
    if not names or unknown:
        raise ConfigError(
            f"unknown --learners {unknown or learners!r} (expected {', '.join(registry.NAMES)})"
        )
    make_reward(reward)
    from gaitsynth.experiments.parallel import executor_of

    executor, n_workers = executor_of(workers, local_cluster, scheduler)
    for n in names:  # a missing extra: one line naming it, before any work
        registry.require(n)
    from gaitsynth.agents.compare import compare

    res = compare(names, reward, budget, seeds, out, progress=progress(), executor=executor,
                  workers=n_workers, scheduler=scheduler)  # fmt: skip
    for name, x in res["learners"].items():
        s90 = x["steps_to_90"]
        print(f"{name:13s} final {x['final_reward']:+.4f}  to 90 %: {s90}  gait {x['gait']}")
    print(f"wrote {out}/results.json, report.md, curves.png")
