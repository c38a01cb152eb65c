"""Does the learning matter on the gait? Paired over seeds: the same seeds and starts
trained with learning on and with every learning rate at zero, for every reward, then
one evaluation session each with learning and exploration off (so that neither side is
scored with its noise)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import wilcoxon

from gaitsynth.analysis import sm_margin
from gaitsynth.experiments.common import distribution, synthesizer
from gaitsynth.garic.agent import PRESETS, GaricConfig
from gaitsynth.synth.rewards import REWARD_NAMES
from gaitsynth.synth.synthesizer import GaitSynthesizer
from gaitsynth.synth.training import SessionResult, train

SESSIONS = 3  # training sessions before the evaluation session
STEPS = 2000  # steps per session
WARMUP = 500  # evaluation steps not scored (the walk from the random start)
#: the learner: GARIC settings of the gait synthesizer for the "traces" core
TRACES: dict[str, Any] = {"beta": 0.05, "beta_h": 0.01, "eta": 0.002}
LEARNER = "traces"
#: each margin reward's own margin measure, read on an evaluation trace
MARGIN_OF = {"margin": "mean_cm", "speed-margin": "mean_cm", "stability": "mean_sm_margin"}


def learner_overrides(name: str = LEARNER) -> dict[str, Any]:
    """GARIC settings (over GaricConfig's defaults) of the synthesizer for learner ``name``
    (a key of garic.PRESETS; the traces learner with this study's rates)."""
    return {**PRESETS[name], **(TRACES if name != "thesis" else {})}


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
    synth = synthesizer(seeds, reward=reward, garic=learner_overrides(name), first_seed=first_seed)
    train(synth, SESSIONS, STEPS)
    return scores(evaluate(synth))["reward"]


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
        synth = synthesizer(seeds, reward=reward, learning=learning, garic=learner_overrides(name))
        train(synth, SESSIONS, STEPS)
        ev = evaluate(synth)
        out[side] = {**scores(ev), "gaits": distribution([[r] for r in ev])}
    on, off = out["on"]["reward"], out["off"]["reward"]
    out["learned_better"] = int(sum(a > b for a, b in zip(on, off, strict=True)))
    out["p_value"] = paired_p(on, off)
    return out


def learning(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    settings = GaricConfig(**learner_overrides()).model_dump()
    res: dict[str, Any] = {"learner": LEARNER, "settings": settings}
    res["rewards"] = {r: run_reward(r, seeds) for r in REWARD_NAMES}
    speed_on = res["rewards"]["speed"]["on"]
    for reward, key in MARGIN_OF.items():
        mine = res["rewards"][reward]["on"][key]
        res["rewards"][reward]["margin_above_speed"] = int(
            sum(a > b for a, b in zip(mine, speed_on[key], strict=True))
        )
    md = [
        f"Learner `{LEARNER}` (docs/garic.md). {seeds} seeds, {SESSIONS} training sessions x "
        f"{STEPS} steps from random starts, then one evaluation session with learning and "
        f"exploration off, scored over its steps {WARMUP}..{STEPS}; learning off: the same "
        "seeds and starts with every learning rate at zero.",
        "",
        "| reward | mean reward on / off | learned better | p (Wilcoxon) | mean Cm on / off "
        "(m) | mean Sm margin on / off (m) | speed on / off (m/s) | gaits on; off (tripod / "
        "other periodic / irregular / standing) | margin above speed-trained |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for reward, x in res["rewards"].items():
        on, off = x["on"], x["off"]
        d, e = on["gaits"], off["gaits"]
        p = f"{x['p_value']:.3g}" if x["p_value"] is not None else "-"
        above = f"{x['margin_above_speed']}/{seeds}" if "margin_above_speed" in x else "-"
        md.append(
            f"| {reward} | {np.mean(on['reward']):.4f} / {np.mean(off['reward']):.4f} | "
            f"{x['learned_better']}/{seeds} | {p} | {np.mean(on['mean_cm']):.4f} / "
            f"{np.mean(off['mean_cm']):.4f} | {np.mean(on['mean_sm_margin']):.4f} / "
            f"{np.mean(off['mean_sm_margin']):.4f} | {np.mean(on['speed']):.4f} / "
            f"{np.mean(off['speed']):.4f} | {d['tripod']} / {d['other periodic']} / "
            f"{d['irregular']} / {d['standing']}; {e['tripod']} / {e['other periodic']} / "
            f"{e['irregular']} / {e['standing']} | {above} |"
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
        "per reward and side. Without exploration nothing breaks a deadlock: three or four "
        "legs wish to lift (mode -1) while the mode -2 legs alone would not hold the CoG, "
        "so none lifts (the physical check of section 3.2.1), the body does not move "
        "(eq. 3.39) and the rules keep wishing the same; or a leg at its AEP lifts and "
        "lands in place over and over. Two standing robots score alike (-1 a step), so "
        "they count for neither side.",
    ]
    return res, md
