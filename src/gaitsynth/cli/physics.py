"""``gaitsynth physics``: walk a controller on MuJoCo physics beside its kinematic plan."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from gaitsynth.cli.common import (
    AsJsonOpt,
    LegsOpt,
    PlotsOpt,
    RobotOpt,
    TerrainSeedOpt,
    app,
    dump,
    progress,
    within,
)
from gaitsynth.cli.walk import (
    CommandOpt,
    ControllerOpt,
    DisableLegOpt,
    ManipulatorOpt,
    MemberOpt,
    ModelOpt,
    OutOpt,
    PathOpt,
    PostureOpt,
    SearchHolesOpt,
    SeedOpt,
    StepsOpt,
    StrokeOpt,
    TerrainOpt,
    planar_setup,
    setup_walk,
)
from gaitsynth.errors import ConfigError, FileFormatError
from gaitsynth.fileio import atomic_write_text, read_text

PhysicsOpt = Annotated[
    Path | None,
    typer.Option(metavar="FILE", help="physics settings JSON (masses, friction, gains)"),
]


def load_physics_config(path: Path | None):  # noqa: ANN201 - PhysicsConfig, lazily imported
    from pydantic import ValidationError

    from gaitsynth.physics import PhysicsConfig
    from gaitsynth.robot.config import format_validation_error

    if path is None:
        return PhysicsConfig()
    text = read_text(path, "physics configuration")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"physics configuration {path}: not valid JSON ({exc})") from None
    try:
        return PhysicsConfig.model_validate(data)
    except ValidationError as exc:
        msg = format_validation_error(exc)
        raise ConfigError(f"physics configuration {path}: {msg}") from None


@app.command("physics")
def physics_cmd(
    controller: ControllerOpt = "tripod",
    terrain: TerrainOpt = "flat",
    terrain_seed: TerrainSeedOpt = 0,
    steps: StepsOpt = 2000,
    seed: SeedOpt = 0,
    disable_leg: DisableLegOpt = None,
    manipulator: ManipulatorOpt = None,
    posture: PostureOpt = None,
    robot: RobotOpt = None,
    legs: LegsOpt = None,
    out: OutOpt = Path("physics-out"),
    plots: PlotsOpt = True,
    as_json: AsJsonOpt = False,
    model: ModelOpt = None,
    member: MemberOpt = 0,
    learn: Annotated[
        bool,
        typer.Option(
            help="the synthesizer keeps learning online while it walks (--controller synth); "
            "off by default here, unlike run: the physics walk is set beside a kinematic walk "
            "of the same plan, and learning would make the two plans differ"
        ),
    ] = False,
    search_holes: SearchHolesOpt = False,
    stroke: StrokeOpt = None,
    physics: PhysicsOpt = None,
    path: PathOpt = None,
    command: CommandOpt = None,
) -> None:
    """Walk a controller on MuJoCo physics: the kinematic plan's joint angles tracked by
    position servos, the controller seeing MuJoCo's foot contacts. Prints the kinematic
    and physical distances, falls, tilt, foot slip and contact agreement; writes the
    physical trace (trace.npz, the usual format), summary.json and plots into OUT."""
    from dataclasses import replace

    from gaitsynth.analysis import summarise
    from gaitsynth.physics.walk import mujoco_module, walk

    if steps < 1:  # the shared --steps takes 0 (run writes an empty trace)
        raise ConfigError(f"--steps must be >= 1, got {steps}")
    config = load_physics_config(physics)
    mujoco_module()
    options = (controller, terrain, terrain_seed, disable_leg, manipulator, posture, robot, model,
               member, learn, search_holes, stroke, legs)  # fmt: skip
    ctrl, sim = setup_walk(*options)
    ctrl, planar_path = planar_setup(ctrl, sim, path, command)
    extra = {"terrain_spec": terrain, "terrain_seed": terrain_seed, "engine": "mujoco"}
    planar = path is not None or command is not None
    if planar:
        extra.update({"path": path} if path is not None else {"command": command})
    reference, _ = setup_walk(*options)  # the same controller, for the kinematic run alone
    reference, _ = planar_setup(reference, sim, path, command)
    res = walk(sim, ctrl, steps, config, seed=seed, progress=progress(), extra_config=extra,
               reference=reference, planar=planar)  # fmt: skip
    trace = res.trace
    if trace is None:  # walk records by default
        raise RuntimeError("the physics walk recorded no trace")
    if planar_path is not None:
        trace = replace(trace, path=planar_path.points.copy())
    out.mkdir(parents=True, exist_ok=True)
    trace.save(out / "trace.npz")
    summary = {"controller": controller, "terrain": terrain, "terrain_seed": terrain_seed,
               **res.summary()}  # fmt: skip
    summary["gait"] = summarise(trace)["gait"]
    if planar_path is not None:
        from gaitsynth.robot.paths import path_errors, trace_pose

        x, y, yaw = trace_pose(trace)
        x = x + float(trace.body_x_initial) - res.extras["start_x_m"]  # from MuJoCo's start
        summary.update({"path": path, **path_errors(planar_path, x, y, yaw)})
    elif command is not None:
        summary["command"] = command
    atomic_write_text(out / "summary.json", dump(summary) + "\n")
    if plots:
        from gaitsynth.viz.plots import save_run_plots

        save_run_plots(trace, out)
    if as_json:
        print(json.dumps(summary, default=float))
    else:
        print(
            f"{controller} on {terrain} (physics): kinematic {res.kinematic_distance:.3f} m, "
            f"physics {res.physics_distance:.3f} m (ratio {res.ratio:.3f}), "
            f"fell {res.fell}, max tilt {res.max_tilt_deg:.1f} deg, "
            f"foot slip {1000 * res.mean_foot_slip:.2f} mm/step, "
            f"contact agreement {res.contact_agreement:.3f}"
        )
        print(f"wrote {out}/trace.npz, summary.json" + (" and plots" if plots else ""))


@app.command("dynamics")
def dynamics_cmd(
    steps: Annotated[
        int,
        typer.Option(
            metavar="N", callback=within(50, 100_000), help="control steps of the walk, 50..100000"
        ),
    ] = 1200,
    seconds: Annotated[
        float,
        typer.Option(
            metavar="S", callback=within(1.0, 600.0), help="seconds of body tracking, 1..600"
        ),
    ] = 6.0,
    as_json: AsJsonOpt = False,
    physics: PhysicsOpt = None,
    path: PathOpt = None,
    command: CommandOpt = None,
) -> None:
    """Check the section-3.1 dynamics against MuJoCo: predicted stance joint torques on a
    slow tripod walk (torque_rel_rms) and a computed-torque controller tracking a body
    sway on six feet (tracking_rms_m)."""
    from gaitsynth.physics.walk import mujoco_module

    config = load_physics_config(physics)
    mujoco_module()
    from gaitsynth.experiments.dynamics_check import torque_check, tracking_check

    res = {**torque_check(steps, config, progress()), **tracking_check(seconds, config)}
    if as_json:
        print(json.dumps(res))
    else:
        print(
            f"stance torques: relative rms error {res['torque_rel_rms']:.3f} (internal forces "
            f"alone {res['internal_rel_rms']:.3f}); body tracking: rms "
            f"{1000 * res['tracking_rms_m']:.2f} mm"
        )
