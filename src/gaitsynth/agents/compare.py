"""``gaitsynth compare``: learners side by side on one reward, over seeds, each run a
file (OUT/runs/LEARNER-seedK.json) so that a rerun resumes; learning curves (median and
interquartile range over seeds) as PNG, results.json and report.md."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from tqdm.auto import tqdm

from gaitsynth import learners as registry
from gaitsynth.agents import LEARNERS, LearnResult, learn, run_settings
from gaitsynth.agents.common import (
    EVAL_ROBOTS,
    EVAL_SEED,
    evaluate_rule_base,
    gait_of,
    steps_to,
)
from gaitsynth.errors import ConfigError
from gaitsynth.experiments.parallel import run_tasks
from gaitsynth.fileio import atomic_write_text
from gaitsynth.synth.rules import CONSEQUENT_INIT
from gaitsynth.viz.plots import save_figure


def _path(out: Path, name: str, seed: int) -> Path:
    return out / "runs" / f"{name}-seed{seed}.json"


def _done(out: Path, name: str, reward: str, budget: int, seed: int) -> dict[str, Any] | None:
    """The finished run in OUT/runs, if it is there for this reward, budget and the
    learner's settings of today (PPO's tuning pass changed them once; a stale run must
    not be read)."""
    path = _path(out, name, seed)
    if path.exists():
        d = json.loads(path.read_text())
        same = d.get("budget") == budget and d.get("reward") == reward
        if same and d.get("settings") == run_settings(name):
            return d
    return None


def run_one(name: str, reward: str, budget: int, seed: int) -> dict[str, Any]:
    """One learner run as the JSON-ready dict kept in OUT/runs (a task for any executor)."""
    res: LearnResult = learn(name, reward, budget, seed)
    return {**asdict(res), "budget": budget, "final_reward": res.final_reward}


def summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Median and quartiles of the held-out reward at each curve point over seeds."""
    steps = [n for n, _ in runs[0]["curve"]]
    vals = np.array([[v for _, v in r["curve"]] for r in runs])  # (seeds, points)
    q1, med, q3 = np.percentile(vals, [25, 50, 75], axis=0)
    gaits: dict[str, int] = {}
    for r in runs:
        for g, c in r["gaits"].items():
            gaits[g] = gaits.get(g, 0) + c
    return {
        "curve": [
            {"robot_steps": int(n), "median": float(m), "q1": float(a), "q3": float(b)}
            for n, m, a, b in zip(steps, med, q1, q3, strict=True)
        ],
        "final_reward": float(np.mean([r["final_reward"] for r in runs])),
        "final_per_seed": [r["final_reward"] for r in runs],
        "wall_s": float(np.mean([r["wall_s"] for r in runs])),
        "robot_steps": float(np.mean([r.get("robot_steps", 0) for r in runs])),
        "gait": gait_of(gaits),
        "gaits": gaits,
        "settings": runs[0]["settings"],
    }


def compare(
    learners: list[str],
    reward: str,
    budget: int,
    seeds: int,
    out: Path,
    progress: bool = False,
    *,
    executor: str = "serial",
    workers: int = 1,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Every (learner, seed) run not already in OUT/runs, on ``executor`` (serial, local
    processes, a Dask LocalCluster or the Dask cluster at ``scheduler``), then the
    summary, curves.png, results.json and report.md. A run's result depends on its
    learner, reward, budget and seed only, so the executor does not change it."""
    unknown = [n for n in learners if n not in LEARNERS]
    if unknown:
        raise ConfigError(f"unknown learners {unknown} (expected {', '.join(LEARNERS)})")
    for n in learners:  # a missing extra: one line naming it, before any work
        registry.require(n)
    jobs = [(n, s) for n in learners for s in range(seeds)]
    found = {(n, s): _done(out, n, reward, budget, s) for n, s in jobs}
    todo = [(n, reward, budget, s) for (n, s), d in found.items() if d is None]
    bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc="compare", unit="run",
               disable=not progress)  # fmt: skip

    def finish(task: tuple[Any, ...], d: dict[str, Any]) -> None:
        n, _, _, s = task
        atomic_write_text(_path(out, n, s), json.dumps(d, default=float) + "\n")
        found[(n, s)] = d
        bar.update(1)

    run_tasks(run_one, todo, finish, executor=executor, workers=workers, scheduler=scheduler)
    bar.close()
    runs: dict[str, list[dict[str, Any]]] = {
        n: [found[(n, s)] for s in range(seeds)]
        for n in learners  # type: ignore[misc]
    }
    res: dict[str, Any] = {"reward": reward, "budget": budget, "seeds": seeds}
    final, gaits = evaluate_rule_base(CONSEQUENT_INIT, reward)
    res["untrained"] = {"final_reward": float(np.mean(final)), "gaits": gaits}
    res["learners"] = {n: summary(r) for n, r in runs.items()}
    best = max(x["final_reward"] for x in res["learners"].values())
    target = best - 0.1 * abs(best)
    for x in res["learners"].values():
        curve = [(c["robot_steps"], c["median"]) for c in x["curve"]]
        x["steps_to_90"] = steps_to(curve, target)
    _plot(res, out / "curves.png")
    atomic_write_text(out / "results.json", json.dumps(res, indent=2, default=float) + "\n")
    atomic_write_text(out / "report.md", "\n".join(report(res, learners)) + "\n")
    return res


def _plot(res: dict[str, Any], path: Path) -> None:
    fig = Figure(figsize=(7, 4.2))
    ax = fig.add_subplot(111)
    for name, x in res["learners"].items():
        n = [c["robot_steps"] for c in x["curve"]]
        ax.plot(n, [c["median"] for c in x["curve"]], marker="o", label=name)
        ax.fill_between(n, [c["q1"] for c in x["curve"]], [c["q3"] for c in x["curve"]],
                        alpha=0.2)  # fmt: skip
    ax.set_xlabel("robot-steps of training")
    ax.set_ylabel(f"held-out mean reward ({res['reward']})")
    ax.set_title(f"median and interquartile range over {res['seeds']} seeds")
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path)


def report(res: dict[str, Any], learners: list[str]) -> list[str]:
    md = [
        f"# Learners compared: {res['reward']} reward",
        "",
        f"Regenerate: `gaitsynth compare --learners {','.join(learners)} --reward "
        f"{res['reward']} --budget {res['budget']} --seeds {res['seeds']} --out OUT`.",
        "",
        f"Each learner trains {res['seeds']} times (seeds 0..{res['seeds'] - 1}) for "
        f"{res['budget']} robot-steps; its policy is then scored on {EVAL_ROBOTS} held-out "
        f"robots (seeds {EVAL_SEED}.., new random starts, learning and exploration off, "
        "mean reward over steps 500..2000, as `experiment learning` scores). "
        "Robot-steps to 90 %: the first curve point whose median reaches 90 % of the best "
        "learner's final reward. Robot-steps trained: those the final policy trained "
        "for, mean over seeds (the search learner stops when its searches are done, or "
        "when the next phase would overrun the budget). Wall time: training only, mean "
        "over seeds.",
        "",
        "| learner | how it trains | final reward (mean over seeds) | per seed | robot-steps "
        "to 90 % | robot-steps trained | wall s | gait of the evaluation robots |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, x in res["learners"].items():
        per = ", ".join(f"{v:.3f}" for v in x["final_per_seed"])
        gaits = ", ".join(f"{g} {c}" for g, c in sorted(x["gaits"].items()))
        s90 = x["steps_to_90"] if x["steps_to_90"] is not None else "not reached"
        how = f"{registry.LEARNERS[name].trains}, {registry.LEARNERS[name].lift} lift"
        md.append(
            f"| {name} | {how} | {x['final_reward']:.4f} | {per} | {s90} | "
            f"{x.get('robot_steps', 0):.0f} | {x['wall_s']:.0f} | {gaits} |"
        )
    u = res["untrained"]
    gaits = ", ".join(f"{g} {c}" for g, c in sorted(u["gaits"].items()))
    md.append(
        f"| untrained rule base (no learning, joint lift) | - | {u['final_reward']:.4f} | - "
        f"| - | - | - | {gaits} |"
    )
    md += ["", "![curves](curves.png)"]
    return md
