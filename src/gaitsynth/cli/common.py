"""What the command groups share: the Typer app, the options whose name means one thing
in every command (docs/decisions/cli-vocabulary.md), range checks, progress and JSON."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Annotated, Any

import typer

from gaitsynth import learners as registry
from gaitsynth.errors import MAX_ROBOTS, MAX_SEED, ConfigError
from gaitsynth.robot.config import MAX_LEGS, MIN_LEGS, RobotConfig, load_robot_config
from gaitsynth.robot.terrain import Terrain, flat_terrain, generate_rough_terrain, rough_plane

#: click's ClickException, wherever this typer version keeps click
CLICK_ERROR: type[Exception] = next(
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
#: the one default of --workers in every command that takes it (1: in this process)
WORKERS = 1
#: the most local processes or LocalCluster workers an option may ask for
MAX_WORKERS = 1024


def package_version() -> str:
    """The installed distribution's version ('unknown' when run from a bare source tree)."""
    try:
        return version("gaitsynth")
    except PackageNotFoundError:
        return "unknown"


def _print_version(value: bool) -> None:
    if value:
        print(f"gaitsynth {package_version()}")
        raise typer.Exit()


@app.callback()
def _root(
    show_version: Annotated[
        bool,
        typer.Option(
            "--version", is_eager=True, callback=_print_version, help="print the version and exit"
        ),
    ] = False,
) -> None:
    """gaitsynth: learning gait control of multi-legged robots (Karalarli 2003)."""


def _limit(v: float) -> str:
    return "2**63 - 1" if v == MAX_SEED else f"{v:g}" if isinstance(v, float) else str(v)


def within(lo: float, hi: float) -> Callable[..., Any]:
    """An option callback that refuses a number outside [lo, hi] while the command line
    is parsed, before any work: ConfigError '--NAME must be >= LO, got V' (or <= HI).
    The range is checked here and not shown by the help (no machine limits there)."""

    def check(param: typer.CallbackParam, value: Any) -> Any:
        if value is None:
            return value
        name = max(param.opts, key=len)
        if not lo <= value:  # a NaN fails too
            raise ConfigError(f"{name} must be >= {_limit(lo)}, got {value}")
        if not value <= hi:
            raise ConfigError(f"{name} must be <= {_limit(hi)}, got {value}")
        return value

    check.limits = (lo, hi)  # type: ignore[attr-defined]  # read by the vocabulary test
    return check


def seed_option(help: str) -> Any:
    """An option taking one seed: a whole number 0 .. 2**63 - 1."""
    return typer.Option(metavar="N", callback=within(0, MAX_SEED), help=help)


def out_option(what: str) -> Any:
    """``--out DIR``: the folder a command writes into (created; an existing file is
    refused before any work). ``what`` names the files written there."""
    return typer.Option(metavar="DIR", file_okay=False, help=f"output folder: {what}")


RewardOpt = Annotated[
    str, typer.Option(metavar="NAME", help="speed, margin, speed-margin or stability")
]
RobotOpt = Annotated[
    Path | None,
    typer.Option(metavar="FILE", help="robot configuration JSON (default: the built-in hexapod)"),
]
LegsOpt = Annotated[
    int | None,
    typer.Option(
        metavar="N",
        callback=within(MIN_LEGS, MAX_LEGS),
        help="a robot of N legs placed by the leg count (docs/decisions/leg-placement.md) "
        "instead of the built-in hexapod",
    ),
]
TripodStrokesOpt = Annotated[
    str,
    typer.Option(metavar="K,K,...", help="tripod strokes in the rule base, quarters of Sd (1..4)"),
]
#: the course seed, wherever a command takes one
TerrainSeedOpt = Annotated[int, seed_option("seed of the rough course (same seed, same course)")]
#: how many seeds; the same text in every command that takes it
SeedsOpt = Annotated[
    int,
    typer.Option(
        metavar="N",
        callback=within(1, MAX_ROBOTS),
        help="number of seeds: seeds 0..N-1 (train: from --seed on), one robot or run each",
    ),
]
AsJsonOpt = Annotated[
    bool, typer.Option("--json", help="print the results as one JSON line, last on stdout")
]
PlotsOpt = Annotated[bool, typer.Option(help="write the plots (PNG; a walk's also as SVG)")]
#: where `sweep` and `compare` run their tasks (see gaitsynth.experiments.parallel)
WorkersOpt = Annotated[
    int,
    typer.Option(
        metavar="N",
        callback=within(1, MAX_WORKERS),
        help="local processes (1: in this process); the results do not depend on it",
    ),
]
SchedulerOpt = Annotated[
    str | None, typer.Option(metavar="ADDRESS", help="run on this Dask cluster")
]
LocalClusterOpt = Annotated[
    int | None,
    typer.Option(
        metavar="N", callback=within(1, MAX_WORKERS), help="start a Dask LocalCluster of N workers"
    ),
]


#: the default learner of train, demo and experiment (the registry's)
DEFAULT = registry.DEFAULT
#: a learner of the registry that learns a gait synthesizer (gaitsynth.learners)
LearnerOpt = Annotated[
    str,
    typer.Option(
        metavar="NAME",
        help="the learner: "
        + ", ".join(
            f"{n} ({registry.LEARNERS[n].summary}; {registry.LEARNERS[n].lift} lift)"
            for n in registry.SYNTHESIZER_LEARNERS
        ),
    ),
]
LiftOpt = Annotated[
    str | None,
    typer.Option(
        metavar="joint|priority",
        help="which candidates lift: all together if the rest hold the CoG (joint, the "
        "thesis's) or one at a time by task share (priority); default: the learner's",
    ),
]
MechanismsOpt = Annotated[
    str,
    typer.Option(
        metavar="library|thesis",
        help="the synthesizers' mechanisms: library (our additions on) or thesis (the "
        "thesis's alone: no failure growth of sigma, no output gating, no ground search, no "
        "elevator reflex, full-stroke tripods); the search learner takes library only",
    ),
]


def terrain_of(spec: str, seed: int) -> Terrain:
    if seed < 0:
        raise ConfigError(f"--terrain-seed must be >= 0, got {seed}")
    if spec == "flat":
        return flat_terrain()
    if spec == "rough":
        return generate_rough_terrain(seed)
    if spec == "rough-plane":
        return rough_plane(seed)
    return Terrain.load(spec)


def progress() -> bool:
    """Progress bars only on a terminal."""
    return sys.stderr.isatty()


def dump(obj: Any) -> str:
    return json.dumps(obj, indent=2, default=float)


def robot_of(robot: Path | None, legs: int | None) -> RobotConfig:
    """The robot of ``--robot FILE`` or ``--legs N`` (the built-in hexapod if neither);
    ConfigError if both are given."""
    if legs is not None and robot is not None:
        raise ConfigError("--legs and --robot name two robots: give one")
    if legs is not None:
        return RobotConfig.with_legs(legs)
    return load_robot_config(robot) if robot else RobotConfig()


def strokes(text: str) -> tuple[int, ...]:
    """'4,3,2' -> (4, 3, 2), each 1..4 and distinct."""
    try:
        out = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"--tripod-strokes must be integers like 4,3,2,1, got {text!r}") from None
    from gaitsynth.synth.rules import check_tripod_strokes

    return check_tripod_strokes(out, "--tripod-strokes")
