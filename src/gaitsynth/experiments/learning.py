"""Does the learning matter on the gait? Paired over seeds: the same seeds and starts
trained with learning on and with learning off, for every reward, then one evaluation
session each with learning and exploration off (so that neither side is scored with
its noise), from the start that follows the training sessions' starts.

Learners: ``search`` (the default: the consequent labels learnt by parameter-exploring
search, then the travel reserve by a grid search, ``gaitsynth.synth.search_training``,
with the priority lift), and the online
GARIC learners ``traces`` and ``thesis`` (SESSIONS sessions of STEPS steps, the thesis's
joint lift). Learning off: the untrained rule base under the same lift rule."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import wilcoxon

from gaitsynth.analysis import sm_margin
from gaitsynth.experiments.common import distribution, synthesizer
from gaitsynth.experiments.parallel import run_tasks
from gaitsynth.garic.agent import PRESETS, GaricConfig
from gaitsynth.garic.search import SearchConfig
from gaitsynth.synth.rewards import REWARD_NAMES
from gaitsynth.synth.search_training import (
    RESERVE_GRID,
    RESERVE_STARTS,
    ROLLOUT_STEPS,
    ROLLOUT_WARMUP,
    improve,
    improve_robot_steps,
)
from gaitsynth.synth.synthesizer import GaitSynthesizer
from gaitsynth.synth.training import SessionResult, train

SESSIONS = 3  # training sessions before the evaluation session
STEPS = 2000  # steps per session
WARMUP = 500  # evaluation steps not scored (the walk from the random start)
#: GARIC settings of the gait synthesizer for the "traces" core
TRACES: dict[str, Any] = {"beta": 0.05, "beta_h": 0.01, "eta": 0.002}
LEARNERS = ("search", "traces", "thesis")
LEARNER = "search"  #: the study's learner
WORKERS = 2  #: processes the study's rewards run on
SEARCH = SearchConfig()  #: the search learner's settings
ROLLOUT = (ROLLOUT_STEPS, ROLLOUT_WARMUP)  #: its rollouts: steps, steps not scored
RESERVE = (RESERVE_GRID, RESERVE_STARTS)  #: its travel reserves (m), starts scored on each
#: each margin reward's own margin measure, read on an evaluation trace
MARGIN_OF = {"margin": "mean_cm", "speed-margin": "mean_cm", "stability": "mean_sm_margin"}


def learner_overrides(name: str = "traces") -> dict[str, Any]:
    """GARIC settings (over GaricConfig's defaults) of the synthesizer for learner ``name``
    (a key of garic.PRESETS; the traces learner with this study's rates; ``search``
    learns no GARIC rate, so its settings are the thesis's)."""
    if name == "search":
        return {}
    return {**PRESETS[name], **(TRACES if name != "thesis" else {})}


def lift_of(name: str) -> str:
    """The lift rule (SynthesizerConfig.lift) learner ``name`` runs under."""
    return "priority" if name == "search" else "joint"


def settings(name: str = LEARNER) -> dict[str, Any]:
    """What a run of learner ``name`` is: its GARIC settings, lift rule and budget."""
    out: dict[str, Any] = {
        "garic": GaricConfig(**learner_overrides(name)).model_dump(),
        "lift": lift_of(name),
    }
    if name == "search":
        out["search"] = SEARCH.model_dump()
        out["rollout_steps"], out["rollout_warmup"] = ROLLOUT
        out["reserve_grid"], out["reserve_starts"] = list(RESERVE[0]), RESERVE[1]
    else:
        out["sessions"], out["steps"] = SESSIONS, STEPS
    return out


def trained(
    reward: str, seeds: int, name: str = LEARNER, learning: bool = True, first_seed: int = 0
) -> GaitSynthesizer:
    """``seeds`` synthesizers (seeds first_seed, ...) trained by learner ``name`` (or left
    untrained, ``learning=False``), their start streams past the SESSIONS training
    starts, so that the next session starts where this study evaluates."""
    if name not in LEARNERS:
        raise ValueError(f"unknown learner {name!r} (expected {', '.join(LEARNERS)})")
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
        improve(synth, SEARCH, steps=ROLLOUT[0], warmup=ROLLOUT[1], grid=RESERVE[0],
                starts=RESERVE[1])  # fmt: skip
    synth.skip_starts(SESSIONS)
    return synth


def evaluate(synth: GaitSynthesizer) -> list[SessionResult]:
    """One more session per robot with learning and exploration off."""
    synth.learn, synth.explore = False, False
    try:
        return [runs[0] for runs in train(synth, 1, STEPS)]
    finally:
        synth.learn, synth.explore = True, True


def scores(results: list[SessionResult]) -> dict[str, list[float]]:
    """Per seed, over the evaluation steps after WARMUP: mean reward, Cm, Sm margin, speed."""
    out: dict[str, list[float]] = {"reward": [], "mean_cm": [], "mean_sm_margin": [], "speed": []}
    for r in results:
        tr = r.trace
        out["reward"].append(float(tr.extras["reward"][WARMUP:].mean()))
        out["mean_cm"].append(float(tr.cm[WARMUP:].mean()))
        out["mean_sm_margin"].append(float(sm_margin(tr)[WARMUP:].mean()))
        out["speed"].append(float(tr.speed[WARMUP:].mean()))
    return out


def learner_scores(reward: str, seeds: int, name: str, first_seed: int = 0) -> list[float]:
    """Evaluation reward per seed of learner ``name`` (a key of garic.PRESETS) trained and
    scored as this study does, on seeds first_seed, first_seed + 1, ..."""
    return scores(evaluate(trained(reward, seeds, name, first_seed=first_seed)))["reward"]


def paired_p(on: list[float], off: list[float]) -> float | None:
    """Two-sided Wilcoxon signed-rank p-value of on against off (None if all equal)."""
    d = np.asarray(on) - np.asarray(off)
    if np.all(d == 0):
        return None
    return float(wilcoxon(on, off).pvalue)


def run_reward(reward: str, seeds: int, name: str = LEARNER) -> dict[str, Any]:
    """Learning on and off for one reward; the evaluation scores and gaits of both."""
    out: dict[str, Any] = {}
    for side, learning in (("on", True), ("off", False)):
        synth = trained(reward, seeds, name, learning)
        ev = evaluate(synth)
        out[side] = {**scores(ev), "gaits": distribution([[r] for r in ev])}
        out[side]["travel_reserve"] = synth.travel_reserve.tolist()
    on, off = out["on"]["reward"], out["off"]["reward"]
    out["learned_better"] = int(sum(a > b for a, b in zip(on, off, strict=True)))
    out["tied"] = int(sum(a == b for a, b in zip(on, off, strict=True)))
    out["p_value"] = paired_p(on, off)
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
    speed_on = res["rewards"]["speed"]["on"]
    for reward, key in MARGIN_OF.items():
        mine = res["rewards"][reward]["on"][key]
        res["rewards"][reward]["margin_above_speed"] = int(
            sum(a > b for a, b in zip(mine, speed_on[key], strict=True))
        )
    if name == "search":
        sc, (n, w) = SEARCH, ROLLOUT
        how = (
            f"per seed, {sc.generations} generations of {sc.pairs} antithetic pairs of "
            f"deterministic rollouts ({n} steps from fresh random starts, scored over steps "
            f"{w}..{n}), then the learnt labels against the untrained ones on "
            f"{sc.validation * sc.pairs} fresh starts, the untrained kept unless beaten; "
            f"then the travel reserve from {', '.join(f'{v:g}' for v in RESERVE[0])} m, the "
            f"best mean score on {RESERVE[1]} more fresh starts, kept if it beats 0 on "
            f"{RESERVE[1]} more (at most {improve_robot_steps(SEARCH, n, *RESERVE):,} "
            "robot-steps in all), under the priority "
            "lift (gaitsynth.synth.lifting)"
        )
    else:
        how = f"{SESSIONS} training sessions x {STEPS} steps from random starts"
    md = [
        f"Learner `{name}` (docs/garic.md): {how}. Then one evaluation session of {STEPS} "
        "steps with learning and exploration off, from the start that follows the "
        f"training starts, scored over its steps {WARMUP}..{STEPS}; learning off: the same "
        "seeds and starts, the untrained rule base under the same lift rule.",
        "",
        "| reward | mean reward on / off | learned better | p (Wilcoxon) | mean Cm on / off "
        "(m) | mean Sm margin on / off (m) | speed on / off (m/s) | gaits on; off (tripod / "
        "other periodic / irregular / standing) | margin above speed-trained | travel "
        "reserve learnt: mean (m); seeds > 0 |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for reward, x in res["rewards"].items():
        on, off = x["on"], x["off"]
        d, e = on["gaits"], off["gaits"]
        p = f"{x['p_value']:.3g}" if x["p_value"] is not None else "-"
        above = f"{x['margin_above_speed']}/{seeds}" if "margin_above_speed" in x else "-"
        tied = f" ({x['tied']} tied)" if x["tied"] else ""
        res_on = np.asarray(on.get("travel_reserve", [0.0]))
        reserve = f"{res_on.mean():.3f}; {int((res_on > 0).sum())}"
        md.append(
            f"| {reward} | {np.mean(on['reward']):.4f} / {np.mean(off['reward']):.4f} | "
            f"{x['learned_better']}/{seeds}{tied} | {p} | {np.mean(on['mean_cm']):.4f} / "
            f"{np.mean(off['mean_cm']):.4f} | {np.mean(on['mean_sm_margin']):.4f} / "
            f"{np.mean(off['mean_sm_margin']):.4f} | {np.mean(on['speed']):.4f} / "
            f"{np.mean(off['speed']):.4f} | {d['tripod']} / {d['other periodic']} / "
            f"{d['irregular']} / {d['standing']}; {e['tripod']} / {e['other periodic']} / "
            f"{e['irregular']} / {e['standing']} | {above} | {reserve} |"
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
        + f". Standing through the evaluation: {min(stand)} to {max(stand)} of {seeds} robots "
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
            "robot walks. A tie: the search's final check kept the untrained labels and "
            "the reserve search kept 0 (a seed that counts as not better). The travel "
            "reserve is the critical margin the body keeps while it travels: with one, the "
            "body waits for the swing legs, and the legs' mean tip x, which sets Cm, moves "
            "forward (docs/garic.md)."
        ),
    ]
    return res, md
