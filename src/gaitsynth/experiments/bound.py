"""What is reachable at all: CMA-ES over the synthesizer's learnable parameters (the nine
consequent parameters (c, sL, sR) of St, Tr and Sw, shared by the legs), each candidate
scored as the learning study scores a robot: one session from random starts, learning
and exploration off, the mean reward over steps WARMUP..STEPS, over a batch of seeds.
The best candidate found is a lower bound on what the parameterisation holds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.experiments.learning import STEPS, WARMUP, evaluate, scores
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.rewards import REWARD_NAMES
from gaitsynth.synth.rules import CONSEQUENT_INIT
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig

GENERATIONS = 12
POPSIZE = 8
SIGMA0 = 0.5
MIN_SPREAD = 0.05


def consequents(x: np.ndarray) -> np.ndarray:
    """A candidate (9,) as consequent labels (3, 3) = (c, sL, sR); spreads >= MIN_SPREAD."""
    p = np.asarray(x, dtype=float).reshape(3, 3).copy()
    p[:, 1:] = np.maximum(np.abs(p[:, 1:]), MIN_SPREAD)
    return p


def score(candidates: list[np.ndarray], reward: str, seeds: int) -> list[float]:
    """Mean evaluation reward of each candidate over seeds 0..seeds-1 (the same starts for
    every candidate), all candidates in one batch."""
    robot = RobotConfig()
    synth = GaitSynthesizer(
        robot, SynthesizerConfig(reward=reward), list(range(seeds)) * len(candidates)
    )
    for k, x in enumerate(candidates):  # params (B, legs, labels, 3), a block per candidate
        synth.garic.asn.params[k * seeds : (k + 1) * seeds] = consequents(x)
    r = np.asarray(scores(evaluate(synth))["reward"]).reshape(len(candidates), seeds)
    return [float(v) for v in r.mean(axis=1)]


def search(reward: str, seeds: int, seed: int = 0) -> dict[str, Any]:
    """CMA-ES from the thesis's start (Fig. 3.6), maximising the evaluation reward."""
    import cma

    x0 = CONSEQUENT_INIT.reshape(-1)
    es = cma.CMAEvolutionStrategy(
        x0, SIGMA0, {"popsize": POPSIZE, "seed": seed + 1, "verbose": -9, "maxiter": GENERATIONS}
    )
    start = score([x0], reward, seeds)[0]
    best_x, best = x0, start
    curve = []
    while not es.stop():
        xs = es.ask()
        f = score(xs, reward, seeds)
        es.tell(xs, [-v for v in f])
        k = int(np.argmax(f))
        if f[k] > best:
            best_x, best = np.asarray(xs[k]), f[k]
        curve.append(best)
    return {
        "start": start,
        "bound": best,
        "best_consequents": consequents(best_x).tolist(),
        "curve": curve,
        "evaluations": POPSIZE * len(curve),
    }


def bound(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    res: dict[str, Any] = {"rewards": {r: search(r, seeds) for r in REWARD_NAMES}}
    md = [
        f"CMA-ES (the `cma` package; population {POPSIZE}, up to {GENERATIONS} generations, "
        f"sigma0 {SIGMA0}) over the nine consequent parameters, each candidate scored on "
        f"{seeds} seeds: one session of {STEPS} steps from random starts, learning and "
        f"exploration off, mean reward over steps {WARMUP}..{STEPS} (as "
        "`experiment learning` scores).",
        "",
        "| reward | untrained rule base | bound (best found) | candidates scored | best "
        "(c, sL, sR) of St / Tr / Sw |",
        "|---|---|---|---|---|",
    ]
    for reward, x in res["rewards"].items():
        labels = " / ".join(
            "(" + ", ".join(f"{v:.2f}" for v in row) + ")" for row in x["best_consequents"]
        )
        md.append(
            f"| {reward} | {x['start']:.4f} | {x['bound']:.4f} | {x['evaluations']} | {labels} |"
        )
    gains = {r: x["bound"] - x["start"] for r, x in res["rewards"].items()}
    md += [
        "",
        "Gain of the bound over the untrained rule base: "
        + ", ".join(f"{r} {g:+.4f}" for r, g in gains.items())
        + ". The parameters hold at least this much more than the untrained rule base "
        "(a lower bound: CMA-ES may not have found the best, and it is scored on the seeds "
        "it searched on); a learner that ends below it leaves that much unlearnt.",
    ]
    return res, md
