"""What is reachable at all: CMA-ES over the synthesizer's learnable parameters (the nine
consequent parameters (c, sL, sR) of St, Tr and Sw, shared by the legs, the travel
reserve, RESERVE_UNIT metres a unit, clipped at 0, and the gait stroke, Sd less
STROKE_UNIT Sd a unit, within [STROKE_MIN, 1] Sd, as the study's learner learns), each candidate
scored as the learning study scores a robot: one session from random starts, learning
and exploration off, the mean reward over steps WARMUP..STEPS, over a batch of seeds.
The best candidate found is a lower bound on what the parameterisation holds for those
starts; scored again on held-out seeds (HELD_OUT + 0..seeds-1, starts it never saw), it
says how much of that carries over to a new start, which is what a learner faces."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.experiments.learning import LEARNER, SESSIONS, WORKERS, learner_scores, lift_of
from gaitsynth.experiments.parallel import run_tasks
from gaitsynth.learners import SIGMA0
from gaitsynth.robot.config import RobotConfig
from gaitsynth.scoring import STEPS, WARMUP, evaluate, scores
from gaitsynth.synth.rules import CONSEQUENT_INIT
from gaitsynth.synth.search_training import consequents
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.task.rewards import REWARD_NAMES

GENERATIONS = 12
POPSIZE = 8
HELD_OUT = 1000  #: the held-out seeds are HELD_OUT, HELD_OUT + 1, ...
LIFT = lift_of(LEARNER)  #: the bound is for the synthesizer the study's learner runs
RESERVE_UNIT = 0.05  #: m of travel reserve per unit of the tenth coordinate (sigma0: 2.5 cm)
STROKE_UNIT = 0.25  #: Sd of gait stroke per unit of the eleventh coordinate (sigma0: Sd / 8)
STROKE_MIN = 0.25  #: the shortest gait stroke a candidate gets, a fraction of Sd
N_PARAMS = 11  #: the coordinates of a candidate


def reserve_of(x: np.ndarray) -> float:
    """The travel reserve (m) of candidate ``x`` (11,): its tenth coordinate, >= 0."""
    return max(float(x[9]), 0.0) * RESERVE_UNIT


def stroke_of(x: np.ndarray, sd: float) -> float:
    """The gait stroke (m) of candidate ``x`` (11,): Sd (1 - STROKE_UNIT x[10]), within
    [STROKE_MIN, 1] Sd (x[10] <= 0: Sd, the thesis's)."""
    return sd * float(np.clip(1.0 - STROKE_UNIT * max(float(x[10]), 0.0), STROKE_MIN, 1.0))


def per_seed(
    candidates: list[np.ndarray], reward: str, seeds: list[int], skip: int = 0
) -> np.ndarray:
    """(candidates, seeds) evaluation reward of each candidate on each seed (the same
    starts for every candidate), all candidates in one batch; ``skip``: evaluate from each
    seed's start after ``skip`` sessions' starts (as `experiment learning` does after its
    training sessions)."""
    robot = RobotConfig()
    cfg = SynthesizerConfig(reward=reward, lift=LIFT)
    synth = GaitSynthesizer(robot, cfg, seeds * len(candidates))
    n = len(seeds)
    for k, x in enumerate(candidates):  # params (B, legs, labels, 3), a block per candidate
        synth.garic.asn.params[k * n : (k + 1) * n] = consequents(x[:9])
        synth.travel_reserve[k * n : (k + 1) * n] = reserve_of(x)
        synth.stroke[k * n : (k + 1) * n] = stroke_of(x, robot.stroke)
    synth.skip_starts(skip)
    return np.asarray(scores(evaluate(synth))["reward"]).reshape(len(candidates), n)


def score(candidates: list[np.ndarray], reward: str, seeds: int) -> list[float]:
    """Mean evaluation reward of each candidate over seeds 0..seeds-1."""
    return [float(v) for v in per_seed(candidates, reward, list(range(seeds))).mean(axis=1)]


def search(reward: str, seeds: int, seed: int = 0) -> dict[str, Any]:
    """CMA-ES from the thesis's start (Fig. 3.6), maximising the evaluation reward."""
    import cma

    # the thesis's labels, no reserve, the full stroke
    x0 = np.concatenate([CONSEQUENT_INIT.reshape(-1), [0.0, 0.0]])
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
    held_seeds = list(range(HELD_OUT, HELD_OUT + seeds))
    held = per_seed([x0, best_x], reward, held_seeds, skip=SESSIONS)
    learners = {n: learner_scores(reward, seeds, n, HELD_OUT) for n in ("thesis", LEARNER)}
    return {
        "held_out": {
            "untrained": float(held[0].mean()),
            **{n: float(np.mean(v)) for n, v in learners.items()},  # the registry's names
            "bound": float(held[1].mean()),
        },
        "held_out_better": int((held[1] > held[0]).sum()),
        "start": start,
        "bound": best,
        "best_consequents": consequents(best_x[:9]).tolist(),
        "best_reserve": reserve_of(best_x),
        "best_stroke": stroke_of(best_x, RobotConfig().stroke),
        "curve": curve,
        "evaluations": POPSIZE * len(curve),
    }


def bound(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    found: dict[str, Any] = {}
    run_tasks(
        search,
        [(r, seeds) for r in REWARD_NAMES],
        lambda task, x: found.__setitem__(task[0], x),
        executor="processes" if WORKERS > 1 else "serial",
        workers=WORKERS,
    )
    res: dict[str, Any] = {"lift": LIFT, "rewards": {r: found[r] for r in REWARD_NAMES}}
    md = [
        f"CMA-ES (the `cma` package; population {POPSIZE}, up to {GENERATIONS} generations, "
        f"sigma0 {SIGMA0}) over the nine consequent parameters, the travel reserve "
        f"({RESERVE_UNIT} m a unit, clipped at 0) and the gait stroke (Sd less {STROKE_UNIT} "
        f"Sd a unit, within [{STROKE_MIN}, 1] Sd), under the {LIFT} lift "
        f"(the one `experiment learning`'s learner `{LEARNER}` runs), each candidate scored on "
        f"{seeds} seeds: one session of {STEPS} steps from random starts, learning and "
        f"exploration off, mean reward over steps {WARMUP}..{STEPS} (as "
        "`experiment learning` scores).",
        "",
        "| reward | untrained rule base | bound (best found) | held out: untrained / thesis "
        f"(joint lift) / {LEARNER} / best found | held out: best found better | candidates "
        "scored | best (c, sL, sR) of St / Tr / Sw | best travel reserve (m) | best gait "
        "stroke (m) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for reward, x in res["rewards"].items():
        labels = " / ".join(
            "(" + ", ".join(f"{v:.2f}" for v in row) + ")" for row in x["best_consequents"]
        )
        md.append(
            f"| {reward} | {x['start']:.4f} | {x['bound']:.4f} | "
            + " / ".join(f"{v:.4f}" for v in x["held_out"].values())
            + f" | {x['held_out_better']}/{seeds} | {x['evaluations']} | {labels} | "
            f"{x['best_reserve']:.3f} | {x['best_stroke']:.3f} |"
        )
    gains = {r: x["bound"] - x["start"] for r, x in res["rewards"].items()}
    md += [
        "",
        "Gain of the bound over the untrained rule base: "
        + ", ".join(f"{r} {g:+.4f}" for r, g in gains.items())
        + ". The parameters hold at least this much more than the untrained rule base "
        "(a lower bound: CMA-ES may not have found the best, and it is scored on the seeds "
        "it searched on); a learner that ends below it leaves that much unlearnt. Held out: "
        f"seeds {HELD_OUT}..{HELD_OUT + seeds - 1}, whose starts the search never saw, each "
        "scored as `experiment learning` scores (from the start after its "
        f"{SESSIONS} training sessions): the untrained labels, the thesis's GARIC (under "
        f"its joint lift) and `{LEARNER}` trained there, and the best-found labels -- how "
        "much of the bound carries over to a new start, which is what a learner faces.",
    ]
    return res, md
