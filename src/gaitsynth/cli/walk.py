"""``gaitsynth run`` and ``gaitsynth terrain``: walk a robot, make a course."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from gaitsynth.cli.common import (
    FIXED,
    AsJsonOpt,
    LegsOpt,
    PlotsOpt,
    RobotOpt,
    TerrainSeedOpt,
    app,
    dump,
    out_option,
    progress,
    robot_of,
    seed_option,
    terrain_of,
    within,
)
from gaitsynth.errors import MAX_ROBOTS, MAX_STEPS, ConfigError
from gaitsynth.fileio import atomic_write_text
from gaitsynth.robot.config import LEG_NAMES, SimulatorConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.terrain import generate_rough_terrain


def setup_walk(
    controller: str,
    terrain: str,
    terrain_seed: int,
    disable_leg: list[str] | None,
    manipulator: str | None,
    posture: str | None,
    robot: Path | None,
    model: Path | None,
    member: int,
    learn: bool,
    search_holes: bool,
    stroke: float | None,
    legs: int | None = None,
    return_leg: str | None = None,
    leg_switch: str | None = None,
) -> tuple[Any, Simulator]:
    """The controller and the simulator that `run` and `physics` walk, from their options
    (``legs``: a robot of that many legs instead of ``robot``; ``return_leg``: the
    manipulator given back, LEG@STEP; ``leg_switch``: the synthesizer's
    ``SynthesizerConfig.leg_switch`` instead of its model's)."""
    from gaitsynth.gaits import FixedGaitController

    if controller not in (*FIXED, *FIXED_N, "synth"):
        raise ConfigError(
            f"unknown controller {controller!r} (expected one of "
            f"{', '.join((*FIXED, *FIXED_N))}, synth)"
        )
    ctrl: Any
    if controller == "synth":
        from gaitsynth.synth.checkpoint import load_checkpoint

        if model is None:
            raise ConfigError("--controller synth needs --model CKPT (see gaitsynth train)")
        if robot is not None or legs is not None:
            name = "--robot" if robot is not None else "--legs"
            raise ConfigError(f"{name} does not apply to --controller synth: the model has one")
        if stroke is not None:
            raise ConfigError("--stroke applies to fixed gaits; the synthesizer finds its own")
        ctrl = load_checkpoint(model, learn=learn, member=member)
        robot_cfg = ctrl.robot
        if leg_switch is not None:
            from typing import get_args

            from gaitsynth.synth.synthesizer import LegSwitch

            if leg_switch not in get_args(LegSwitch):
                raise ConfigError(f"unknown --leg-switch {leg_switch!r} (expected "
                                  f"{', '.join(get_args(LegSwitch))})")  # fmt: skip
            ctrl.config = ctrl.config.model_copy(update={"leg_switch": leg_switch})
    else:
        if model is not None:
            raise ConfigError("--model applies to --controller synth, not to a fixed gait")
        if leg_switch is not None:
            raise ConfigError("--leg-switch applies to --controller synth, not to a fixed gait")
        robot_cfg = robot_of(robot, legs)
        gait: Any = controller
        if robot_cfg.leg_names != LEG_NAMES:  # another leg count: its own wave gaits
            from gaitsynth.gaits.patterns import fixed_gaits

            gaits = fixed_gaits(robot_cfg)
            if controller not in gaits:
                raise ConfigError(
                    f"no fixed gait {controller!r} for this {robot_cfg.n_legs}-legged robot "
                    f"(statically stable: {', '.join(gaits)})"
                )
            gait = gaits[controller]
        elif controller in FIXED_N:
            raise ConfigError(f"{controller} is for other leg counts: the hexapod walks "
                              f"{', '.join(FIXED)}")  # fmt: skip
        ctrl = FixedGaitController(gait, search_holes=search_holes, stroke=stroke)
        ctrl.pattern.initial_tip_x(robot_cfg, stroke)  # a bad --stroke fails before any work
    events = [LegEvent.parse(s, "disable") for s in (disable_leg or [])]
    if manipulator:
        events.append(LegEvent.parse(manipulator, "manipulator"))
    if return_leg:
        if "@" not in return_leg:
            raise ConfigError(f"--return-leg needs LEG@STEP, got {return_leg!r}")
        events.append(LegEvent.parse(return_leg, "return"))
    for ev in events:
        robot_cfg.leg_index(ev.leg)
    if posture is not None and posture not in ("normal", "lowered"):
        raise ConfigError(f"unknown posture {posture!r} (expected normal or lowered)")
    ground = terrain_of(terrain, terrain_seed)
    pose = posture or ("normal" if terrain == "flat" else "lowered")
    sim = Simulator(
        robot=robot_cfg,
        config=SimulatorConfig(posture=pose),  # type: ignore[arg-type]
        terrain=ground,
        events=tuple(events),
    )
    return ctrl, sim


#: the fixed gaits of robots that are not the hexapod (``gaits.patterns.fixed_gaits``)
FIXED_N = ("two-group", "three-group")

#: options shared by `run` and `physics`
ControllerOpt = Annotated[
    str,
    typer.Option(
        metavar="NAME",
        help="gait controller: tripod, tetrapod, wave, or synth (with --model); a robot "
        "of another leg count walks wave, two-group or three-group",
    ),
]
TerrainOpt = Annotated[
    str,
    typer.Option(
        metavar="flat|rough|rough-plane|FILE.toml|FILE.npz",
        help="flat; rough (the thesis's course of two tracks, seeded by --terrain-seed); "
        "rough-plane (a seeded rough course over the plane); or a course file: FILE.toml "
        "(segments) or FILE.npz (a height grid), as gaitsynth terrain writes them",
    ),
]
StepsOpt = Annotated[
    int, typer.Option(metavar="N", callback=within(0, MAX_STEPS), help="number of time steps")
]
SeedOpt = Annotated[int, seed_option("seed of the run (controller randomness)")]
DisableLegOpt = Annotated[
    list[str] | None,
    typer.Option(
        metavar="LEG[@STEP]",
        help="leg lost from the start, or from a step: LEG or LEG@STEP; repeatable",
    ),
]
ManipulatorOpt = Annotated[
    str | None,
    typer.Option(
        metavar="LEG[@STEP]", help="leg held in a swing pose as a manipulator: LEG[@STEP]"
    ),
]
ReturnLegOpt = Annotated[
    str | None,
    typer.Option(
        metavar="LEG@STEP", help="the manipulator given back to the gait at a step: LEG@STEP"
    ),
]
LegSwitchOpt = Annotated[
    str | None,
    typer.Option(
        metavar="lost|out|off",
        help="synth: which legs out of the gait switch it to the rule base of the legs "
        "left, their working spaces re-spread (default: the model's; off unless set)",
    ),
]
PostureOpt = Annotated[
    str | None,
    typer.Option(
        metavar="normal|lowered", help="normal or lowered (default: lowered off flat ground)"
    ),
]
OutOpt = Annotated[Path, out_option("trace.npz, summary.json and the plots")]
ModelOpt = Annotated[
    Path | None,
    typer.Option(metavar="CKPT", help="trained synthesizer checkpoint (--controller synth)"),
]
MemberOpt = Annotated[
    int,
    typer.Option(
        metavar="K",
        callback=within(0, MAX_ROBOTS),
        help="which robot of a multi-seed checkpoint (0..N-1)",
    ),
]
LearnOpt = Annotated[
    bool,
    typer.Option(help="the synthesizer keeps learning online while it walks (--controller synth)"),
]
SearchHolesOpt = Annotated[
    bool,
    typer.Option(
        help="a fixed gait's foot that finds no ground searches behind the hole "
        "(the synthesizer's is set in its model)"
    ),
]
StrokeOpt = Annotated[
    float | None,
    typer.Option(
        metavar="M",
        help="a fixed gait's stroke in m, ending at the AEP (default: the robot's Sd)",
    ),
]


PathOpt = Annotated[
    str | None,
    typer.Option(
        metavar="circle:R|line:L|turn:DEG|waypoints:FILE",
        help="follow a path from the start pose (on any course): a circle of "
        "radius R m (counter-clockwise), a line of L m, a turn in place by DEG degrees, or "
        "the polyline through a file's 'x y' lines (m)",
    ),
]
CommandOpt = Annotated[
    str | None,
    typer.Option(
        metavar="VX,VY,WZ",
        help="walk under a constant body velocity command: forward and sideways m/s, yaw "
        "rate rad/s, body frame (the fastest leg's working space at most the swing speed)",
    ),
]


def parse_command(text: str) -> tuple[float, float, float]:
    """``--command VX,VY,WZ`` as three floats; ConfigError if it is not."""
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 3:
        raise ConfigError(f"bad --command {text!r}: expected VX,VY,WZ (m/s, m/s, rad/s)")
    return vals  # type: ignore[return-value]


def planar_setup(
    ctrl: Any, sim: Simulator, path: str | None, command: str | None
) -> tuple[Any, Any]:
    """The controller that walks a ``--path`` or a ``--command`` (else ``ctrl``) and the
    path (or None), on any course (feet meet the ground at their world x and y); ConfigError
    on bad input, before anything is written."""
    from gaitsynth.robot.paths import PathFollower, parse_path
    from gaitsynth.robot.travel import check_command

    if path is None and command is None:
        return ctrl, None
    if path is not None and command is not None:
        raise ConfigError("--path and --command exclude each other: a path makes the commands")
    if sim.events:
        raise ConfigError("--path and --command walk with every leg (no --disable-leg, "
                          "--manipulator)")  # fmt: skip
    if command is not None:
        cmd = check_command(sim.robot, parse_command(command), 1)
        from gaitsynth.robot.travel import command_plan

        command_plan(sim.robot, cmd, 1)  # a robot that cannot step sideways fails here
        ctrl.command = cmd[0].copy()
        return ctrl, None
    p = parse_path(path)  # type: ignore[arg-type]
    return PathFollower(ctrl, p), p


@app.command("run")
def run_cmd(
    controller: ControllerOpt = "tripod",
    terrain: TerrainOpt = "flat",
    terrain_seed: TerrainSeedOpt = 0,
    steps: StepsOpt = 2000,
    seed: SeedOpt = 0,
    disable_leg: DisableLegOpt = None,
    manipulator: ManipulatorOpt = None,
    return_leg: ReturnLegOpt = None,
    leg_switch: LegSwitchOpt = None,
    posture: PostureOpt = None,
    robot: RobotOpt = None,
    legs: LegsOpt = None,
    out: OutOpt = Path("out"),
    plots: PlotsOpt = True,
    as_json: AsJsonOpt = False,
    model: ModelOpt = None,
    member: MemberOpt = 0,
    learn: LearnOpt = True,
    search_holes: SearchHolesOpt = False,
    stroke: StrokeOpt = None,
    path: PathOpt = None,
    command: CommandOpt = None,
) -> None:
    """Walk a robot with a fixed gait or a trained synthesizer; write trace.npz,
    summary.json and plots into OUT."""
    from dataclasses import replace

    from gaitsynth.analysis import summarise
    from gaitsynth.runner import run

    ctrl, sim = setup_walk(controller, terrain, terrain_seed, disable_leg, manipulator, posture,
                           robot, model, member, learn, search_holes, stroke, legs, return_leg,
                           leg_switch)  # fmt: skip
    ctrl, planar_path = planar_setup(ctrl, sim, path, command)
    extra: dict[str, Any] = {"terrain_spec": terrain, "terrain_seed": terrain_seed}
    if path is not None or command is not None:
        extra.update({"path": path} if path is not None else {"command": command})
    result = run(sim, ctrl, steps, seed=seed, progress=progress(), extra_config=extra)
    trace = result.traces[0]
    if planar_path is not None:
        trace = replace(trace, path=planar_path.points.copy())
    out.mkdir(parents=True, exist_ok=True)
    trace.save(out / "trace.npz")
    summary = summarise(trace)
    summary.update({"controller": controller, "terrain": terrain, "terrain_seed": terrain_seed})
    if planar_path is not None:
        from gaitsynth.robot.paths import path_errors, trace_pose

        summary.update({"path": path, **path_errors(planar_path, *trace_pose(trace))})
    elif command is not None:
        summary["command"] = command
    atomic_write_text(out / "summary.json", dump(summary) + "\n")
    if plots and steps > 0:
        from gaitsynth.viz.plots import save_run_plots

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


#: the largest height grid cell, m (``Grid.cell``'s bound)
MAX_CELL = 10.0
LayoutOpt = Annotated[
    str,
    typer.Option(
        metavar="tracks|plane",
        help="where the rough course's segments lie: on the left and the right track (the "
        "thesis's, section 4.4) or anywhere in the plane (the course of --terrain "
        "rough-plane)",
    ),
]
CellOpt = Annotated[
    float | None,
    typer.Option(
        metavar="C",
        help="also write OUT/terrain.npz: the course as a height grid of C m cells over x "
        "from 0 to its length, each cell the height at its centre",
    ),
]
HalfWidthOpt = Annotated[
    float,
    typer.Option(metavar="W", help="with --cell: the grid covers world y from -W to W m"),
]
FromOpt = Annotated[
    Path | None,
    typer.Option(
        "--from",
        metavar="FILE",
        help="read the course from a course file (FILE.toml or FILE.npz) instead of "
        "making one: to grid it with --cell, or to draw it",
    ),
]


@app.command("terrain")
def terrain_cmd(
    ctx: typer.Context,
    terrain_seed: TerrainSeedOpt = 0,
    layout: LayoutOpt = "tracks",
    cell: CellOpt = None,
    half_width: HalfWidthOpt = 1.0,
    source: FromOpt = None,
    out: Annotated[
        Path, out_option("terrain.toml, terrain.npz (with --cell) and terrain.png")
    ] = Path("terrain-out"),
    plots: PlotsOpt = True,
) -> None:
    """Make a seeded rough course (or read one, --from) and write it: its segments as a
    hand-editable TOML file (OUT/terrain.toml), with --cell also as a height grid
    (OUT/terrain.npz), each for --terrain FILE, and its picture (OUT/terrain.png)."""
    from gaitsynth.fileio import atomic_write_bytes
    from gaitsynth.robot.terrain import MAX_WIDTH, Terrain, rough_plane

    def given(name: str) -> bool:  # on the command line, not left at its default
        how = ctx.get_parameter_source(name)
        return getattr(how, "name", "DEFAULT") not in ("DEFAULT", "DEFAULT_MAP")

    if layout not in ("tracks", "plane"):
        raise ConfigError(f"unknown --layout {layout!r} (expected tracks or plane)")
    if cell is not None and not 0 < cell <= MAX_CELL:  # a NaN fails too
        raise ConfigError(f"--cell must be in (0, {MAX_CELL:g}] m, got {cell:g}")
    if not 0 < half_width <= MAX_WIDTH:
        raise ConfigError(f"--half-width must be in (0, {MAX_WIDTH:g}] m, got {half_width:g}")
    if cell is None and given("half_width"):
        raise ConfigError("--half-width is the height grid's extent: it goes with --cell")
    if source is not None:
        for name in ("terrain_seed", "layout"):
            if given(name):
                raise ConfigError(f"--{name.replace('_', '-')} makes a course and --from "
                                  "reads one: give one of them")  # fmt: skip
        course = Terrain.load(source)
    else:
        course = generate_rough_terrain(terrain_seed) if layout == "tracks" else rough_plane(
            terrain_seed)  # fmt: skip
    grid = course.to_grid(cell, half_width) if cell is not None else None
    files: dict[str, Terrain] = {}
    if course.grid is None:
        files["terrain.toml"] = course
    if grid is not None or course.grid is not None:
        files["terrain.npz"] = grid if grid is not None else course
    picture = None
    if plots:  # drawn before anything is written
        from gaitsynth.viz.plots import figure_bytes, terrain_plot

        picture = figure_bytes(terrain_plot(course))
    out.mkdir(parents=True, exist_ok=True)
    said = []
    for name, what in files.items():
        what.save(out / name)
        if what.grid is None:
            said.append(f"{name}: {len(what.segments)} segments")
        else:
            ny, nx = what.grid.heights.shape
            said.append(f"{name}: {nx} x {ny} cells of {what.grid.cell:g} m")
    msg = f"wrote {out}/" + "; ".join(said) + f"; course {course.length:.1f} m"
    if picture is not None:
        atomic_write_bytes(out / "terrain.png", picture)
        msg += ", and terrain.png"
    print(msg)
