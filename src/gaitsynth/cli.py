"""The ``gaitsynth`` command line.

Every bad input (unknown leg, negative steps, malformed terrain file, invalid robot
configuration, unknown option) ends with one line ``error: ...`` on stderr and
exit code 2, never a traceback.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from gaitsynth.config import RobotConfig, SimulatorConfig, load_robot_config
from gaitsynth.errors import ConfigError, GaitsynthError
from gaitsynth.fileio import atomic_write_text
from gaitsynth.simulator import LegEvent, Simulator
from gaitsynth.terrain import Terrain, flat_terrain, generate_rough_terrain

#: click's ClickException, wherever this typer version keeps click
_CLICK_ERROR: type[Exception] = next(
    c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException"
)

app = typer.Typer(
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    no_args_is_help=True,
    help="gaitsynth: learning gait control of multi-legged robots (Karalarli 2003).",
)

FIXED = ("tripod", "tetrapod", "wave")


def _terrain(spec: str, seed: int) -> Terrain:
    if seed < 0:
        raise ConfigError(f"--terrain-seed must be >= 0, got {seed}")
    if spec == "flat":
        return flat_terrain()
    if spec == "rough":
        return generate_rough_terrain(seed)
    return Terrain.load(spec)


def _progress() -> bool:
    return sys.stderr.isatty()


def _dump(obj: Any) -> str:
    return json.dumps(obj, indent=2, default=float)


@app.command("run")
def run_cmd(
    controller: Annotated[
        str, typer.Option(metavar="NAME", help="gait controller: tripod, tetrapod or wave")
    ] = "tripod",
    terrain: Annotated[
        str,
        typer.Option(
            metavar="flat|rough|PATH",
            help="flat, rough (seeded by --terrain-seed) or a terrain file PATH",
        ),
    ] = "flat",
    terrain_seed: Annotated[int, typer.Option(metavar="N", help="seed of the rough terrain")] = 0,
    steps: Annotated[int, typer.Option(metavar="N", help="number of time steps")] = 2000,
    seed: Annotated[
        int, typer.Option(metavar="N", help="seed of the run (controller randomness)")
    ] = 0,
    disable_leg: Annotated[
        list[str] | None,
        typer.Option(
            metavar="LEG[@STEP]",
            help="leg lost from the start, or from a step: LEG or LEG@STEP; repeatable",
        ),
    ] = None,
    manipulator: Annotated[
        str | None,
        typer.Option(
            metavar="LEG[@STEP]", help="leg held in a swing pose as a manipulator: LEG[@STEP]"
        ),
    ] = None,
    posture: Annotated[
        str | None,
        typer.Option(
            metavar="normal|lowered", help="normal or lowered (default: lowered off flat ground)"
        ),
    ] = None,
    robot: Annotated[
        Path | None,
        typer.Option(metavar="FILE", help="robot configuration JSON (default: built-in hexapod)"),
    ] = None,
    out: Annotated[
        Path, typer.Option(metavar="DIR", help="output folder for the trace and plots")
    ] = Path("out"),
    plots: Annotated[bool, typer.Option(help="write the plots (PNG and SVG)")] = True,
    as_json: Annotated[
        bool, typer.Option("--json", help="print the summary as one JSON line, last on stdout")
    ] = False,
    model: Annotated[
        Path | None,
        typer.Option(metavar="CKPT", help="trained synthesizer checkpoint (--controller synth)"),
    ] = None,
    member: Annotated[
        int, typer.Option(metavar="K", help="which robot of a multi-seed checkpoint")
    ] = 0,
    learn: Annotated[
        bool, typer.Option(help="keep learning while walking (--controller synth)")
    ] = True,
    search_holes: Annotated[
        bool,
        typer.Option(
            help="a fixed gait's foot that finds no ground searches behind the hole "
            "(the synthesizer's is set in its model)"
        ),
    ] = False,
    stroke: Annotated[
        float | None,
        typer.Option(
            metavar="M",
            help="a fixed gait's stroke in m, ending at the AEP (default: the robot's Sd)",
        ),
    ] = None,
) -> None:
    """Walk a robot with a fixed gait or a trained synthesizer; write trace.npz,
    summary.json and plots into OUT."""
    from gaitsynth.analysis import summarise
    from gaitsynth.controllers import FixedGaitController
    from gaitsynth.runner import run

    if steps < 0:
        raise ConfigError(f"--steps must be >= 0, got {steps}")
    if controller not in (*FIXED, "synth"):
        raise ConfigError(
            f"unknown controller {controller!r} (expected one of {', '.join(FIXED)}, synth)"
        )
    ctrl: Any
    if controller == "synth":
        from gaitsynth.training import load_checkpoint

        if model is None:
            raise ConfigError("--controller synth needs --model CKPT (see gaitsynth train)")
        if robot is not None:
            raise ConfigError("--robot does not apply to --controller synth: the model has one")
        if stroke is not None:
            raise ConfigError("--stroke applies to fixed gaits; the synthesizer finds its own")
        ctrl = load_checkpoint(model, learn=learn, member=member)
        robot_cfg = ctrl.robot
    else:
        robot_cfg = load_robot_config(robot) if robot else RobotConfig()
        ctrl = FixedGaitController(controller, search_holes=search_holes, stroke=stroke)
        ctrl.pattern.initial_tip_x(robot_cfg, stroke)  # a bad --stroke fails before any work
    events = [LegEvent.parse(s, "disable") for s in (disable_leg or [])]
    if manipulator:
        events.append(LegEvent.parse(manipulator, "manipulator"))
    for ev in events:
        robot_cfg.leg_index(ev.leg)
    if posture is not None and posture not in ("normal", "lowered"):
        raise ConfigError(f"unknown posture {posture!r} (expected normal or lowered)")
    ground = _terrain(terrain, terrain_seed)
    pose = posture or ("normal" if terrain == "flat" else "lowered")
    sim = Simulator(
        robot=robot_cfg,
        config=SimulatorConfig(posture=pose),  # type: ignore[arg-type]
        terrain=ground,
        events=tuple(events),
    )
    extra = {"terrain_spec": terrain, "terrain_seed": terrain_seed}
    result = run(sim, ctrl, steps, seed=seed, progress=_progress(), extra_config=extra)
    trace = result.traces[0]
    out.mkdir(parents=True, exist_ok=True)
    trace.save(out / "trace.npz")
    summary = summarise(trace)
    summary.update({"controller": controller, "terrain": terrain, "terrain_seed": terrain_seed})
    atomic_write_text(out / "summary.json", _dump(summary) + "\n")
    if plots and steps > 0:
        from gaitsynth.plots import save_run_plots

        save_run_plots(trace, out)
    if as_json:
        print(json.dumps(summary, default=float))
    else:
        g = summary["gait"]
        print(
            f"{controller} on {terrain}: {summary['steps']} steps, "
            f"distance {summary['distance']:.3f} m, mean speed {summary['mean_speed']:.4f} m/s, "
            f"gait {g['name']}, stalled {summary['stalled_steps']} steps, "
            f"stability violations {summary['stability_violations']}"
        )
        print(f"wrote {out}/trace.npz, summary.json" + (" and plots" if plots else ""))


@app.command("terrain")
def terrain_cmd(
    seed: Annotated[
        int, typer.Option(metavar="N", help="generator seed (same seed, same course)")
    ] = 0,
    out: Annotated[Path, typer.Option(metavar="FILE", help="terrain file to write (TOML)")] = Path(
        "terrain.toml"
    ),
    plot: Annotated[
        Path | None, typer.Option(metavar="PNG", help="also draw the course into this PNG")
    ] = None,
) -> None:
    """Generate a seeded rough course and write it as a hand-editable TOML file."""
    if seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {seed}")
    ground = generate_rough_terrain(seed)
    ground.save(out)
    msg = f"wrote {out}: {len(ground.segments)} segments, course {ground.length:.1f} m"
    if plot is not None:
        from gaitsynth.plots import save_figure, terrain_plot

        save_figure(terrain_plot(ground), plot)
        msg += f", plot {plot}"
    print(msg)


@app.command("demo")
def demo_cmd(
    out: Annotated[Path, typer.Option(metavar="DIR", help="output folder")] = Path("demo-out"),
    terrains: Annotated[int, typer.Option(metavar="N", help="number of rough courses")] = 10,
    steps: Annotated[int, typer.Option(metavar="N", help="steps per flat-ground run")] = 2000,
) -> None:
    """The main job: walk the robot on flat and rough ground and with a lost leg; write a
    report with figures into OUT."""
    from gaitsynth.demo import run_demo

    if terrains < 1:
        raise ConfigError(f"--terrains must be >= 1, got {terrains}")
    if steps < 100:
        raise ConfigError(f"--steps must be >= 100, got {steps}")
    r = run_demo(out, terrains=terrains, steps=steps, progress=_progress())
    print(f"demo finished in {r['wall_time_s']:.1f} s; report: {out / 'report.md'}")


@app.command("rules")
def rules_cmd(
    robot: Annotated[
        Path | None, typer.Option(metavar="FILE", help="robot configuration JSON")
    ] = None,
    tripod_strokes: Annotated[
        str, typer.Option(metavar="K,K,...", help="tripod strokes, quarters of Sd (1..4)")
    ] = "4,3,2,1",
) -> None:
    """Print the gait synthesizer's rule base: labels per leg and the pattern of each rule."""
    from gaitsynth.rules import build_rule_base, rule_table

    robot_cfg = load_robot_config(robot) if robot else RobotConfig()
    strokes = _strokes(tripod_strokes)
    print(rule_table(build_rule_base(robot_cfg, tripod_strokes=strokes), robot_cfg))


def _strokes(text: str) -> tuple[int, ...]:
    """'4,3,2' -> (4, 3, 2), each 1..4 and distinct."""
    try:
        out = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"--tripod-strokes must be integers like 4,3,2,1, got {text!r}") from None
    from gaitsynth.rules import check_tripod_strokes

    return check_tripod_strokes(out, "--tripod-strokes")


@app.command("train")
def train_cmd(
    reward: Annotated[
        str, typer.Option(metavar="NAME", help="speed, margin, speed-margin or stability")
    ] = "speed",
    sessions: Annotated[int, typer.Option(metavar="N", help="training sessions")] = 3,
    steps: Annotated[int, typer.Option(metavar="N", help="steps per session")] = 2000,
    seed: Annotated[int, typer.Option(metavar="N", help="seed of the first robot")] = 0,
    seeds: Annotated[
        int, typer.Option(metavar="K", help="independent robots, trained as one batch")
    ] = 1,
    alpha: Annotated[float, typer.Option(metavar="A", help="exploration scale alpha")] = 0.15,
    swing_threshold: Annotated[float, typer.Option(metavar="T", help="T(2,1)")] = 0.1,
    stance_threshold: Annotated[float, typer.Option(metavar="T", help="T(-2,-1)")] = -0.1,
    cm_bound: Annotated[
        float, typer.Option(metavar="M", help="Cm bound of the speed-margin reward, m")
    ] = 0.05,
    learning: Annotated[
        bool, typer.Option(help="learn (--no-learning: every learning rate is zero)")
    ] = True,
    window: Annotated[
        int, typer.Option(metavar="N", help="steps at the end of a session whose gait is named")
    ] = 500,
    start: Annotated[
        str,
        typer.Option(metavar="random|tripod|tetrapod", help="initial tip positions per session"),
    ] = "random",
    tripod_strokes: Annotated[
        str, typer.Option(metavar="K,K,...", help="tripod strokes in the rule base, Sd/4")
    ] = "4,3,2,1",
    out: Annotated[Path, typer.Option(metavar="DIR", help="output folder")] = Path("train-out"),
    traces: Annotated[bool, typer.Option(help="write a trace per robot and session")] = True,
    as_json: Annotated[
        bool, typer.Option("--json", help="print the results as one JSON line, last on stdout")
    ] = False,
) -> None:
    """Train gait synthesizers from random starts (thesis 5.1); write model.npz, traces and
    results.json into OUT."""
    from gaitsynth.controllers.synthesizer import GaitSynthesizer, SynthesizerConfig
    from gaitsynth.garic.agent import GaricConfig
    from gaitsynth.training import save_checkpoint, train

    for name, v in (
        ("--sessions", sessions),
        ("--steps", steps),
        ("--seeds", seeds),
        ("--window", window),
    ):
        if v < 1:
            raise ConfigError(f"{name} must be >= 1, got {v}")
    if seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {seed}")
    if alpha < 0:
        raise ConfigError(f"--alpha must be >= 0, got {alpha}")
    if stance_threshold >= swing_threshold:
        raise ConfigError("--stance-threshold must be below --swing-threshold")
    from gaitsynth.rewards import make_reward

    if cm_bound <= 0:
        raise ConfigError(f"--cm-bound must be > 0, got {cm_bound}")
    make_reward(reward, cm_bound)  # an unknown name fails before any work
    base = GaricConfig(alpha=alpha)
    if not learning:
        base = base.model_copy(update={"beta": 0.0, "beta_h": 0.0, "eta": 0.0})
    cfg = SynthesizerConfig(
        garic=base,
        swing_threshold=swing_threshold,
        stance_threshold=stance_threshold,
        reward=reward,
        cm_bound=cm_bound,
        tripod_strokes=_strokes(tripod_strokes),
    )
    from gaitsynth.patterns import PATTERNS

    if start != "random" and start not in PATTERNS:
        raise ConfigError(f"unknown --start {start!r} (expected random, tripod, tetrapod, wave)")
    synth = GaitSynthesizer(
        RobotConfig(), cfg, list(range(seed, seed + seeds)), start=PATTERNS.get(start)
    )
    results = train(synth, sessions, steps, window=window, progress=_progress())
    out.mkdir(parents=True, exist_ok=True)
    save_checkpoint(synth, out / "model.npz")
    per_seed = []
    for runs in results:
        if traces:
            for r in runs:
                r.trace.save(out / f"seed{r.seed}" / f"session{r.session}.npz")
        per_seed.append(
            {
                "seed": runs[0].seed,
                "sessions": [
                    {"gait": r.gait, "mean_speed": r.mean_speed, "mean_cm": r.mean_cm} for r in runs
                ],
            }
        )
    report = {
        "reward": reward,
        "alpha": alpha,
        "swing_threshold": swing_threshold,
        "stance_threshold": stance_threshold,
        "learning": learning,
        "sessions": sessions,
        "steps": steps,
        "window": window,
        "start": start,
        "seeds": per_seed,
    }
    atomic_write_text(out / "results.json", _dump(report) + "\n")
    if as_json:
        print(json.dumps(report, default=float))
    else:
        last = [s["sessions"][-1]["gait"] for s in per_seed]
        counts = {g: last.count(g) for g in sorted(set(last))}
        print(f"trained {seeds} robot(s), {sessions} x {steps} steps; last-session gaits {counts}")
        print(f"wrote {out}/model.npz, results.json" + (" and traces" if traces else ""))


@app.command("render")
def render_cmd(
    trace: Annotated[Path, typer.Argument(metavar="TRACE", help="a trace.npz to replay")],
    output: Annotated[
        Path, typer.Option("-o", "--output", metavar="FILE", help="FILE.gif, FILE.mp4 or FILE.html")
    ],
    start: Annotated[int, typer.Option(metavar="N", help="first step to draw")] = 0,
    stop: Annotated[int | None, typer.Option(metavar="N", help="step to stop before")] = None,
    stride: Annotated[int, typer.Option(metavar="N", help="draw every N-th step")] = 10,
    camera: Annotated[
        str, typer.Option(metavar="follow|fixed", help="follow the body or show the whole run")
    ] = "follow",
    size: Annotated[str, typer.Option(metavar="WxH", help="picture size in pixels")] = "",
    fps: Annotated[int, typer.Option(metavar="N", help="frames per second when playing")] = 20,
) -> None:
    """Replay a trace in 3-D: a GIF or MP4 video, or an interactive offline HTML page."""
    from gaitsynth.trace import Trace

    suffix = output.suffix.lower()
    if suffix not in (".gif", ".mp4", ".html"):
        raise ConfigError(f"output {output}: suffix must be .gif, .mp4 or .html")
    if camera not in ("follow", "fixed"):
        raise ConfigError(f"unknown camera {camera!r} (expected follow or fixed)")
    default = (1200, 650) if suffix == ".html" else (800, 600)
    dims = default
    if size:
        try:
            w, h = (int(v) for v in size.lower().split("x"))
        except ValueError:
            raise ConfigError(f"bad --size {size!r}: expected WxH, e.g. 800x600") from None
        dims = (w, h)
    tr = Trace.load(trace)
    opts = {
        "start": start,
        "stop": stop,
        "stride": stride,
        "camera": camera,
        "size": dims,
        "fps": fps,
    }
    try:
        if suffix == ".html":
            from gaitsynth.render.web import render_html

            render_html(tr, output, **opts)
        else:
            from gaitsynth.render.video import render_video

            render_video(tr, output, progress=_progress(), **opts)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    print(f"wrote {output}")


@app.command("sweep")
def sweep_cmd(
    grid: Annotated[
        str, typer.Option(metavar="FILE", help="grid file (TOML), or fig5_1 for the built-in one")
    ],
    seeds: Annotated[int, typer.Option(metavar="N", help="seeds 0..N-1 per point")] = 20,
    out: Annotated[Path, typer.Option(metavar="DIR", help="output folder (rerun resumes)")] = Path(
        "sweep-out"
    ),
    scheduler: Annotated[
        str | None, typer.Option(metavar="ADDRESS", help="run on this Dask cluster")
    ] = None,
    local_cluster: Annotated[
        int | None, typer.Option(metavar="N", help="start a Dask LocalCluster of N workers")
    ] = None,
    workers: Annotated[int, typer.Option(metavar="N", help="local processes (default)")] = 2,
) -> None:
    """Train the synthesizer at every grid point for every seed, one row per run, into
    OUT/results.csv; a rerun skips the rows already done."""
    from importlib.resources import files

    from gaitsynth.sweep import load_grid, sweep

    if seeds < 1:
        raise ConfigError(f"--seeds must be >= 1, got {seeds}")
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    if scheduler and local_cluster:
        raise ConfigError("give --scheduler or --local-cluster, not both")
    if local_cluster is not None and local_cluster < 1:
        raise ConfigError(f"--local-cluster must be >= 1, got {local_cluster}")
    path = Path(grid)
    if grid == "fig5_1":
        path = Path(str(files("gaitsynth") / "data" / "fig5_1.toml"))
    points = load_grid(path)
    executor, n = "processes", workers
    if local_cluster:
        executor, n = "local-cluster", local_cluster
    elif scheduler:
        executor = "dask"
    bar = None
    if _progress():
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
        str, typer.Argument(metavar="NAME", help="fig5_1, fig5_2, fig5_3, fig5_6, fig5_12 or all")
    ],
    out: Annotated[Path, typer.Option(metavar="DIR", help="output folder")] = Path(
        "experiments-out"
    ),
    seeds: Annotated[int, typer.Option(metavar="N", help="synthesizer seeds")] = 10,
    terrains: Annotated[int, typer.Option(metavar="N", help="rough courses (fig5_6)")] = 5,
) -> None:
    """Rerun a thesis figure group over many seeds: figures, results.json and report.md."""
    from gaitsynth.experiments import EXPERIMENTS, TITLES, run_experiment

    names = list(EXPERIMENTS) if name == "all" else [name]
    if name != "all" and name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment {name!r} (expected {', '.join(EXPERIMENTS)}, all)")
    if seeds < 1 or terrains < 1:
        raise ConfigError("--seeds and --terrains must be >= 1")
    index = ["# gaitsynth experiments", ""]
    for n in names:
        r = run_experiment(n, out, seeds=seeds, terrains=terrains)
        print(f"{n}: {r['wall_time_s']:.0f} s -> {out / n / 'report.md'}")
        index += [f"- [{TITLES[n]}]({n}/report.md)"]
    if name == "all":
        atomic_write_text(out / "report.md", "\n".join(index) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the app, turning every input error into one line and exit 2."""
    cmd = typer.main.get_command(app)
    try:
        rv = cmd.main(args=argv, prog_name="gaitsynth", standalone_mode=False)
    except typer.Abort:
        print("error: aborted", file=sys.stderr)
        return 130
    except _CLICK_ERROR as exc:
        if type(exc).__name__.startswith("NoArgsIsHelp"):
            print(exc.format_message())  # type: ignore[attr-defined]
            return 0
        msg = exc.format_message().strip().splitlines()  # type: ignore[attr-defined]
        print(f"error: {msg[0] if msg else type(exc).__name__}", file=sys.stderr)
        return 2
    except GaitsynthError as exc:
        print(f"error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    return int(rv) if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
