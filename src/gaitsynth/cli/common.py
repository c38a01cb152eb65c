"""What the command groups share: the Typer app, the terrain option, progress and JSON."""

from __future__ import annotations

import json
import sys
from typing import Annotated, Any

import typer

from gaitsynth.errors import ConfigError
from gaitsynth.robot.terrain import Terrain, flat_terrain, generate_rough_terrain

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

RewardOpt = Annotated[
    str, typer.Option(metavar="NAME", help="speed, margin, speed-margin or stability")
]
#: where `sweep` and `compare` run their tasks (see gaitsynth.experiments.parallel)
SchedulerOpt = Annotated[
    str | None, typer.Option(metavar="ADDRESS", help="run on this Dask cluster")
]
LocalClusterOpt = Annotated[
    int | None,
    typer.Option(metavar="N", max=1024, help="start a Dask LocalCluster of N workers"),
]


def terrain_of(spec: str, seed: int) -> Terrain:
    if seed < 0:
        raise ConfigError(f"--terrain-seed must be >= 0, got {seed}")
    if spec == "flat":
        return flat_terrain()
    if spec == "rough":
        return generate_rough_terrain(seed)
    return Terrain.load(spec)


def progress() -> bool:
    """Progress bars only on a terminal."""
    return sys.stderr.isatty()


def dump(obj: Any) -> str:
    return json.dumps(obj, indent=2, default=float)


def strokes(text: str) -> tuple[int, ...]:
    """'4,3,2' -> (4, 3, 2), each 1..4 and distinct."""
    try:
        out = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"--tripod-strokes must be integers like 4,3,2,1, got {text!r}") from None
    from gaitsynth.synth.rules import check_tripod_strokes

    return check_tripod_strokes(out, "--tripod-strokes")
