"""``gaitsynth rules`` and ``gaitsynth train``: the rule base and training."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from gaitsynth.cli.common import (
    DEFAULT,
    AsJsonOpt,
    LearnerOpt,
    LegsOpt,
    LiftOpt,
    RewardOpt,
    RobotOpt,
    SeedsOpt,
    TripodStrokesOpt,
    app,
    dump,
    out_option,
    progress,
    robot_of,
    seed_option,
    strokes,
    within,
)
from gaitsynth.errors import MAX_ROBOTS, MAX_STEPS, ConfigError
from gaitsynth.fileio import atomic_write_text
from gaitsynth.task.rewards import CM_BOUND


@app.command("rules")
def rules_cmd(
    robot: RobotOpt = None,
    tripod_strokes: TripodStrokesOpt = "4,3,2,1",
    legs: LegsOpt = None,
) -> None:
    """Print the gait synthesizer's rule base: labels per leg and the pattern of each rule."""
    from gaitsynth.synth.rules import build_rule_base, rule_table

    robot_cfg = robot_of(robot, legs)
    quarters = strokes(tripod_strokes)
    print(rule_table(build_rule_base(robot_cfg, tripod_strokes=quarters), robot_cfg))


@app.command("train")
def train_cmd(
    reward: RewardOpt = "speed",
    sessions: Annotated[
        int, typer.Option(metavar="N", callback=within(1, MAX_ROBOTS), help="training sessions")
    ] = 3,
    steps: Annotated[
        int, typer.Option(metavar="N", callback=within(1, MAX_STEPS), help="steps per session")
    ] = 2000,
    seed: Annotated[
        int,
        seed_option(
            "seed of the first robot; the --seeds robots, trained as one batch, take "
            "seeds SEED..SEED+N-1"
        ),  # fmt: skip
    ] = 0,
    seeds: SeedsOpt = 1,
    robot: RobotOpt = None,
    legs: LegsOpt = None,
    alpha: Annotated[float, typer.Option(metavar="A", help="exploration scale alpha")] = 0.15,
    swing_threshold: Annotated[float, typer.Option(metavar="T", help="T(2,1)")] = 0.1,
    stance_threshold: Annotated[float, typer.Option(metavar="T", help="T(-2,-1)")] = -0.1,
    cm_bound: Annotated[
        float, typer.Option(metavar="M", help="Cm bound of the speed-margin reward, m")
    ] = CM_BOUND,
    learner: LearnerOpt = DEFAULT,
    learn: Annotated[
        bool,
        typer.Option(
            help="the learner learns: online in every session, or by its searches before "
            "them (--no-learn: every learning rate is zero and nothing is searched, a "
            "control run)"
        ),
    ] = True,
    window: Annotated[
        int,
        typer.Option(
            metavar="N",
            callback=within(1, MAX_STEPS),
            help="steps at the end of a session whose gait is named",
        ),
    ] = 500,
    start: Annotated[
        str,
        typer.Option(metavar="random|tripod|tetrapod", help="initial tip positions per session"),
    ] = "random",
    tripod_strokes: TripodStrokesOpt = "4,3,2,1",
    lift: LiftOpt = None,
    out: Annotated[Path, out_option("model.npz, results.json and the traces")] = Path("train-out"),
    traces: Annotated[bool, typer.Option(help="write a trace per robot and session")] = True,
    engine: Annotated[
        str,
        typer.Option(
            metavar="kinematic|mujoco",
            help="what the search learner's rollouts and the sessions walk on: the kinematic "
            "simulator, or MuJoCo physics (the plan on the kinematic model, the body's "
            "measured speed scored; the search learner only)",
        ),
    ] = "kinematic",
    threads: Annotated[
        int,
        typer.Option(metavar="N", callback=within(1, 256),
                     help="--engine mujoco: physics walks at a time (the same bits for any N)"),
    ] = 1,  # fmt: skip
    generations: Annotated[
        int | None,
        typer.Option(metavar="N", callback=within(1, 10_000),
                     help="the search learner's generations (default: the engine's, 12 or 6)"),
    ] = None,  # fmt: skip
    pairs: Annotated[
        int | None,
        typer.Option(metavar="N", callback=within(1, 1000),
                     help="antithetic pairs a generation (default: the engine's, 4 or 2)"),
    ] = None,  # fmt: skip
    rollout_steps: Annotated[
        int | None,
        typer.Option(metavar="N", callback=within(2, 100_000),
                     help="steps a rollout, the first 30 % not scored (default: the "
                     "engine's, 1000 for both)"),
    ] = None,  # fmt: skip
    grid_starts: Annotated[
        int | None,
        typer.Option(metavar="N", callback=within(1, 1000),
                     help="fresh starts each stroke and reserve is scored on (default: the "
                     "engine's, 8 or 2)"),
    ] = None,  # fmt: skip
    as_json: AsJsonOpt = False,
) -> None:
    """Train gait synthesizers from random starts (thesis 5.1); write model.npz, traces and
    results.json into OUT. --engine mujoco searches and walks the sessions on physics
    (the search learner, a speed reward)."""
    from gaitsynth.synth.checkpoint import save_checkpoint
    from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
    from gaitsynth.synth.training import train

    robot_cfg = robot_of(robot, legs)
    if alpha < 0:
        raise ConfigError(f"--alpha must be >= 0, got {alpha}")
    if stance_threshold >= swing_threshold:
        raise ConfigError("--stance-threshold must be below --swing-threshold")
    from gaitsynth.task.rewards import make_reward

    if cm_bound <= 0:
        raise ConfigError(f"--cm-bound must be > 0, got {cm_bound}")
    make_reward(reward, cm_bound)  # an unknown name fails before any work
    from gaitsynth import learners as registry

    x = registry.learner(learner, registry.SYNTHESIZER_LEARNERS)
    if engine not in registry.ENGINES:
        raise ConfigError(f"unknown --engine {engine!r} (expected {', '.join(registry.ENGINES)})")
    if engine == "mujoco" and x.online:
        raise ConfigError(f"--engine mujoco trains the search learner only, not {learner!r}")
    if engine == "mujoco":
        from gaitsynth.experiments.physics_search import check_reward
        from gaitsynth.physics.instability import mujoco_module

        mujoco_module()  # ConfigError naming the extra, before any work
        check_reward([reward])
    scale = registry.scale_of(engine)
    given = {"generations": generations, "pairs": pairs}
    sized = {**given, "rollout-steps": rollout_steps, "grid-starts": grid_starts}
    if x.online and any(v is not None for v in sized.values()):
        name = next(k for k, v in sized.items() if v is not None)
        raise ConfigError(f"--{name} sizes the search learner's searches, not {learner!r}'s")
    if any(v is not None for v in given.values()):
        scale = scale.model_copy(update={"search": scale.search.model_copy(
            update={k: v for k, v in given.items() if v is not None})})  # fmt: skip
    if rollout_steps is not None:
        scale = scale.model_copy(update={"rollout_steps": rollout_steps,
                                         "rollout_warmup": (3 * rollout_steps) // 10})  # fmt: skip
    if grid_starts is not None:
        scale = scale.model_copy(update={"stroke_starts": grid_starts,
                                         "reserve_starts": grid_starts})  # fmt: skip
    lift = registry.lift_of(learner, lift)
    base = registry.garic_config(alpha, learning=learn and x.online, garic=x.garic)
    cfg = SynthesizerConfig(
        garic=base,
        swing_threshold=swing_threshold,
        stance_threshold=stance_threshold,
        reward=reward,
        cm_bound=cm_bound,
        tripod_strokes=strokes(tripod_strokes),
        lift=lift,
    )
    from gaitsynth.gaits.patterns import PATTERNS

    if start != "random" and start not in PATTERNS:
        raise ConfigError(f"unknown --start {start!r} (expected random, tripod, tetrapod, wave)")
    synth = GaitSynthesizer(
        robot_cfg, cfg, list(range(seed, seed + seeds)), start=PATTERNS.get(start)
    )
    tally = None
    if not x.online and learn:
        from gaitsynth.experiments.learning import search

        tally = search(synth, progress=progress(), engine=engine, scale=scale, threads=threads)
    walks = None
    if engine == "mujoco":
        from gaitsynth.experiments.physics_search import physics_sessions

        results, walks = physics_sessions(synth, sessions, steps, window=window,
                                          threads=threads)  # fmt: skip
    else:
        results = train(synth, sessions, steps, window=window, progress=progress())
    out.mkdir(parents=True, exist_ok=True)
    save_checkpoint(synth, out / "model.npz")
    per_seed = []
    for runs in results:
        if traces:
            for r in runs:
                r.trace.save(out / f"seed{r.seed}" / f"session{r.session}.npz")
        sessions_out = [
            {"gait": r.gait, "mean_speed": r.mean_speed, "mean_cm": r.mean_cm} for r in runs
        ]
        if walks is not None:  # the physics runs' own figures beside them
            for d, w in zip(sessions_out, walks[len(per_seed)], strict=True):
                d.update(physics_distance=w.physics_distance, fell=w.fell,
                         unstable=w.unstable, warnings=dict(w.warnings))  # fmt: skip
        per_seed.append({"seed": runs[0].seed, "sessions": sessions_out})
    report = {
        "reward": reward,
        "alpha": alpha,
        "swing_threshold": swing_threshold,
        "stance_threshold": stance_threshold,
        "learning": learn,
        "learner": learner,
        "lift": lift,
        "sessions": sessions,
        "steps": steps,
        "window": window,
        "start": start,
        "seeds": per_seed,
    }
    if engine != "kinematic":  # a kinematic run's file as it was (absent: kinematic)
        report["engine"] = engine
    if not x.online and learn:
        report["search"] = {**scale.model_dump(), "robot_steps_per_robot": scale.robot_steps()}
        if tally is not None:
            report["search"]["physics_rollouts"] = tally
    atomic_write_text(out / "results.json", dump(report) + "\n")
    if as_json:
        print(json.dumps(report, default=float))
    else:
        last = [s["sessions"][-1]["gait"] for s in per_seed]
        counts = {g: last.count(g) for g in sorted(set(last))}
        print(f"trained {seeds} robot(s), {sessions} x {steps} steps; last-session gaits {counts}")
        print(f"wrote {out}/model.npz, results.json" + (" and traces" if traces else ""))
