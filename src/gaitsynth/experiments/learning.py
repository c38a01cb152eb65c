"""Does the learning matter on the gait? Paired over seeds: the same seeds and starts
trained with learning on and with learning off, for every reward, then one evaluation
session each with learning and exploration off (so that neither side is scored with
its noise), from the start that follows the training sessions' starts.

Learners (``gaitsynth.learners``, the registry): ``search`` (the default: the gait
stroke by a grid search, the consequent labels by parameter-exploring search, then the
travel reserve by a grid search, ``gaitsynth.synth.search_training``, under the priority
lift), and the online GARIC learners ``traces`` and ``thesis`` (SESSIONS sessions of
STEPS steps, the thesis's joint lift). Learning off: the untrained rule base under the
same lift rule."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.experiments.parallel import run_tasks
from gaitsynth.garic.agent import GaricConfig
from gaitsynth.learners import synthesizer
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.scoring import STEPS, WARMUP, distribution, evaluate, scores
from gaitsynth.synth.search_training import Ground, improve, improve_robot_steps
from gaitsynth.synth.synthesizer import GaitSynthesizer
from gaitsynth.synth.training import train
from gaitsynth.task.rewards import CM_BOUND, REWARD_NAMES

SESSIONS = 3  # training sessions before the evaluation session
#: evaluation walks per seed, from its next starts: a seed's score is their mean (one start
#: decides much of a walk's margins, docs/decisions/eval-starts.md)
EVAL_STARTS = 8
#: the study's learners: those of the registry that learn a gait synthesizer
LEARNERS = registry.SYNTHESIZER_LEARNERS
LEARNER = registry.DEFAULT  #: the study's learner
WORKERS = 2  #: processes the study's rewards run on
#: each margin reward's own margin measure, read on an evaluation trace
MARGIN_OF = {"margin": "mean_cm", "speed-margin": "mean_cm", "stability": "mean_sm_margin"}


def learner_overrides(name: str = "traces") -> dict[str, Any]:
    """GARIC settings (over GaricConfig's defaults) of the synthesizer for learner ``name``
    (the registry's; ``search`` learns no GARIC rate, so its settings are the thesis's)."""
    return dict(registry.learner(name, LEARNERS).garic)


def lift_of(name: str) -> str:
    """The lift rule (SynthesizerConfig.lift) learner ``name`` runs under: its default."""
    return registry.lift_of(name)


def settings(name: str = LEARNER) -> dict[str, Any]:
    """What a run of learner ``name`` is: its GARIC settings, lift rule and budget."""
    out: dict[str, Any] = {
        "garic": GaricConfig(**learner_overrides(name)).model_dump(),
        "lift": lift_of(name),
    }
    if name == "search":
        out["search"] = registry.SEARCH.model_dump()
        out["rollout_steps"], out["rollout_warmup"] = registry.ROLLOUT
        out["stroke_grid"], out["stroke_starts"] = list(registry.STROKES[0]), registry.STROKES[1]
        out["reserve_grid"], out["reserve_starts"] = list(registry.RESERVE[0]), registry.RESERVE[1]
    else:
        out["sessions"], out["steps"] = SESSIONS, STEPS
    return out


def search(
    synth: GaitSynthesizer,
    progress: bool = False,
    *,
    engine: str = "kinematic",
    scale: registry.SearchScale | None = None,
    threads: int = 1,
    grounds: list[Ground] | None = None,
    sim_config: SimulatorConfig | None = None,
) -> dict[str, int] | None:
    """The search learner's searches on ``synth``'s robots
    (``gaitsynth.synth.search_training.improve``) at ``scale`` (default: the registry's
    for ``engine``), on flat ground or ``grounds``: on the kinematic simulator, or on
    MuJoCo (``engine="mujoco"``, rollouts on ``threads`` threads,
    ``gaitsynth.experiments.physics_search``), whose walks' tally it returns."""
    s = registry.scale_of(engine) if scale is None else scale
    rollouts = None
    if engine == "mujoco":
        from gaitsynth.experiments.physics_search import PhysicsRollouts, check_reward

        check_reward(synth.reward_name)
        rollouts = PhysicsRollouts(threads=threads)
    improve(synth, s.search, steps=s.rollout_steps, warmup=s.rollout_warmup,
            grid=registry.RESERVE[0], starts=s.reserve_starts, strokes=registry.STROKES[0],
            stroke_starts=s.stroke_starts, grounds=grounds, sim_config=sim_config,
            progress=progress, rollouts=rollouts)  # fmt: skip
    return None if rollouts is None else rollouts.tally()


def trained(
    reward: str, seeds: int, name: str = LEARNER, learning: bool = True, first_seed: int = 0
) -> GaitSynthesizer:
    """``seeds`` synthesizers (seeds first_seed, ...) trained by learner ``name`` (or left
    untrained, ``learning=False``), their start streams past the SESSIONS training
    starts, so that the next session starts where this study evaluates."""
    registry.learner(name, LEARNERS)
    synth = synthesizer(
        seeds,
        reward=reward,
        learning=learning,
        garic=learner_overrides(name),
        lift=lift_of(name),
        first_seed=first_seed,
    )
    if name != "search":
        train(synth, SESSIONS, STEPS)
        return synth
    if learning:
        search(synth)
    synth.skip_starts(SESSIONS)
    return synth


def learner_scores(reward: str, seeds: int, name: str, first_seed: int = 0) -> list[float]:
    """Evaluation reward per seed of learner ``name`` (the registry's) trained and
    scored as this study does, on seeds first_seed, first_seed + 1, ..."""
    return scores(evaluate(trained(reward, seeds, name, first_seed=first_seed)))["reward"]


def paired_p(on: list[float], off: list[float]) -> float | None:
    """Two-sided Wilcoxon signed-rank p-value of on against off (None if all equal)."""
    from scipy.stats import wilcoxon  # here: scipy.stats takes a second to import

    d = np.asarray(on) - np.asarray(off)
    if np.all(d == 0):
        return None
    return float(wilcoxon(on, off).pvalue)


def run_reward(reward: str, seeds: int, name: str = LEARNER) -> dict[str, Any]:
    """Learning on and off for one reward; the evaluation scores (per seed, the mean over
    its EVAL_STARTS walks) and the gaits of all walks of both."""
    out: dict[str, Any] = {}
    first: dict[str, list[float]] = {}
    for side, learning in (("on", True), ("off", False)):
        synth = trained(reward, seeds, name, learning)
        ev = evaluate(synth, EVAL_STARTS)
        walks = scores(ev)
        out[side] = {
            k: np.asarray(v).reshape(seeds, EVAL_STARTS).mean(axis=1).tolist()
            for k, v in walks.items()
        }
        out[side]["gaits"] = distribution([[r] for r in ev])
        out[side]["travel_reserve"] = synth.travel_reserve.tolist()
        out[side]["stroke"] = synth.stroke.tolist()
        first[side] = walks["reward"][::EVAL_STARTS]
    on, off = out["on"]["reward"], out["off"]["reward"]
    out["learned_better"] = int(sum(a > b for a, b in zip(on, off, strict=True)))
    out["tied"] = int(sum(a == b for a, b in zip(on, off, strict=True)))
    out["p_value"] = paired_p(on, off)
    # the same count on each seed's first evaluation start alone (one walk a seed)
    out["learned_better_first_start"] = int(
        sum(a > b for a, b in zip(first["on"], first["off"], strict=True))
    )
    return out


def learning(
    out: Path, seeds: int, terrains: int, name: str = LEARNER, workers: int | None = None
) -> tuple[dict, list[str]]:
    workers = WORKERS if workers is None else workers
    res: dict[str, Any] = {"learner": name, "settings": settings(name), "rewards": {}}
    tasks = [(r, seeds, name) for r in REWARD_NAMES]
    run_tasks(
        run_reward,
        tasks,
        lambda task, x: res["rewards"].__setitem__(task[0], x),
        executor="processes" if workers > 1 else "serial",
        workers=workers,
    )
    res["rewards"] = {r: res["rewards"][r] for r in REWARD_NAMES}
    above_speed(res)
    return res, report(res, seeds, name)


def above_speed(res: dict[str, Any]) -> None:
    """Add to the study's results each margin reward's ``margin_above_speed`` (seeds whose
    own margin measure beats the speed-trained robot's) and speed-margin's
    ``bound_kept_above_speed`` and ``bound_kept_tied``."""
    speed_on = res["rewards"]["speed"]["on"]
    for reward, key in MARGIN_OF.items():
        mine = res["rewards"][reward]["on"][key]
        res["rewards"][reward]["margin_above_speed"] = int(
            sum(a > b for a, b in zip(mine, speed_on[key], strict=True))
        )
    # the speed-margin reward asks for Cm >= its bound, not for a high Cm: the share of
    # steps that keep it, against the speed-trained robot's (docs/decisions/bound-kept-measure.md)
    sm = res["rewards"]["speed-margin"]
    kept = list(zip(sm["on"]["cm_kept"], speed_on["cm_kept"], strict=True))
    sm["bound_kept_above_speed"] = int(sum(a > b for a, b in kept))
    sm["bound_kept_tied"] = int(sum(a == b for a, b in kept))


def report(res: dict[str, Any], seeds: int, name: str = LEARNER) -> list[str]:
    """The study's report (markdown lines) from its results."""
    speed_on = res["rewards"]["speed"]["on"]
    walks = f"{seeds * EVAL_STARTS} walks"
    if name == "search":
        sc, (n, w) = registry.SEARCH, registry.ROLLOUT
        strokes, reserve = registry.STROKES, registry.RESERVE
        how = (
            f"per seed, first the gait stroke from {', '.join(f'{v:g}' for v in strokes[0])} "
            f"Sd, the best mean score on {strokes[1]} fresh starts, kept if it beats Sd on "
            f"{strokes[1]} more; then {sc.generations} generations of {sc.pairs} antithetic "
            f"pairs of deterministic rollouts on that stroke ({n} steps from fresh random "
            f"starts, scored over steps {w}..{n}), then the learnt labels against the "
            f"untrained ones on {sc.validation * sc.pairs} fresh starts, the untrained kept "
            f"unless beaten; then the travel reserve from "
            f"{', '.join(f'{v:g}' for v in reserve[0])} m as the stroke was picked (at most "
            f"{improve_robot_steps(sc, n, *reserve, *strokes):,} robot-steps in all), "
            "under the priority lift (gaitsynth.synth.lifting)"
        )
    else:
        how = f"{SESSIONS} training sessions x {STEPS} steps from random starts"
    md = [
        f"Learner `{name}` (docs/garic.md): {how}. Then each seed walks {EVAL_STARTS} "
        f"evaluation sessions of {STEPS} steps with learning and exploration off, from the "
        f"{EVAL_STARTS} starts that follow the training starts, each scored over its steps "
        f"{WARMUP}..{STEPS}; a seed's figures are the means over its {EVAL_STARTS} walks. "
        "Learning off: the same seeds and starts, the untrained rule base under the same "
        "lift rule.",
        "",
        "| reward | mean reward on / off | learned better | learned better on the first "
        "start alone | p (Wilcoxon) | mean Cm on / off (m) | mean Sm margin on / off (m) | "
        f"speed on / off (m/s) | gaits of the {walks} on; off (tripod / other periodic / "
        "irregular / standing) | margin above speed-trained | gait stroke learnt: mean "
        "(m); seeds < Sd | travel reserve learnt: mean (m); seeds > 0 |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    sd = RobotConfig().stroke
    for reward, x in res["rewards"].items():
        on, off = x["on"], x["off"]
        d, e = on["gaits"], off["gaits"]
        p = f"{x['p_value']:.3g}" if x["p_value"] is not None else "-"
        above = f"{x['margin_above_speed']}/{seeds}" if "margin_above_speed" in x else "-"
        if "bound_kept_above_speed" in x:
            above += (
                f" (Cm >= {CM_BOUND:g} m kept longer: {x['bound_kept_above_speed']}/{seeds}, "
                f"{x['bound_kept_tied']} tied; share of steps kept on / speed-trained "
                f"{np.mean(x['on']['cm_kept']):.3f} / {np.mean(speed_on['cm_kept']):.3f})"
            )
        tied = f" ({x['tied']} tied)" if x["tied"] else ""
        res_on = np.asarray(on.get("travel_reserve", [0.0]))
        reserve = f"{res_on.mean():.3f}; {int((res_on > 0).sum())}"
        st_on = np.asarray(on.get("stroke", [sd]))
        stroke = f"{st_on.mean():.3f}; {int((st_on < sd).sum())}"
        md.append(
            f"| {reward} | {np.mean(on['reward']):.4f} / {np.mean(off['reward']):.4f} | "
            f"{x['learned_better']}/{seeds}{tied} | {x['learned_better_first_start']}/{seeds} "
            f"| {p} | {np.mean(on['mean_cm']):.4f} / "
            f"{np.mean(off['mean_cm']):.4f} | {np.mean(on['mean_sm_margin']):.4f} / "
            f"{np.mean(off['mean_sm_margin']):.4f} | {np.mean(on['speed']):.4f} / "
            f"{np.mean(off['speed']):.4f} | {d['tripod']} / {d['other periodic']} / "
            f"{d['irregular']} / {d['standing']}; {e['tripod']} / {e['other periodic']} / "
            f"{e['irregular']} / {e['standing']} | {above} | {stroke} | {reserve} |"
        )
    slower = [r for r, x in res["rewards"].items() if x["on"]["gaits"]["other periodic"] > 0]
    stand = [x[s]["gaits"]["standing"] for x in res["rewards"].values() for s in ("on", "off")]
    md += [
        "",
        "Goals: learned better in >= 90 % of seeds for every reward, and each margin "
        "reward's own margin above the speed-trained robot's in >= 90 %. Slower periodic "
        "gaits (tetrapod, wave) after learning: "
        + (
            ", ".join(f"{r} ({res['rewards'][r]['on']['gaits']['other periodic']})" for r in slower)
            or "none"
        )
        + f". Standing through the evaluation: {min(stand)} to {max(stand)} of the {walks} "
        "per reward and side. "
        + (
            "Under the joint lift nothing but exploration breaks a deadlock: three or four "
            "legs wish to lift (mode -1) while the mode -2 legs alone would not hold the "
            "CoG, so none lifts (the physical check of section 3.2.1), the body does not "
            "move (eq. 3.39) and the rules keep wishing the same; or a leg at its AEP lifts "
            "and lands in place over and over. Two standing robots score alike (-1 a step), "
            "so they count for neither side."
            if lift_of(name) == "joint"
            else "The priority lift resolves the deadlocks of the joint lift (legs lift one "
            "at a time in task-share order while the rest hold the CoG; none lifts at its "
            "AEP; a robot with no leg swinging and none wishing to lift makes every stance "
            "leg a candidate), so what the learning changes is the gait, not whether the "
            "robot walks. A tie: the final checks kept the full stroke, the untrained "
            "labels and no reserve (a seed that counts as not better). The gait stroke is "
            "the part of the working range the legs step in, centred: a shorter one keeps "
            "the support polygon about the CoG and the legs off the PEP, at the cost of "
            "speed; a robot on one stands up in it. The travel reserve is the critical "
            "margin the body keeps while it travels: with one, the body waits for the swing "
            "legs, and the legs' mean tip x, which sets Cm, moves forward (docs/garic.md)."
        ),
    ]
    return md
