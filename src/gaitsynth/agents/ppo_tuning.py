"""The PPO baseline's tuning pass: SB3's defaults first, then a few one-at-a-time
changes, each trained on the speed and the stability rewards over seeds and scored on
the held-out robots that ``gaitsynth compare`` uses; the candidate with the best mean
held-out reward over both rewards is the one that ``ppo.SETTINGS`` should hold.

    python -m gaitsynth.agents.ppo_tuning --budget 200000 --seeds 2 --out DIR [--workers 2]

writes DIR/runs/CANDIDATE-REWARD-seedK.json (a rerun resumes), DIR/results.json and
DIR/report.md, and prints the chosen candidate."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.experiments.parallel import executor_of, run_tasks
from gaitsynth.fileio import atomic_write_text

#: SB3 defaults, then one change at a time from the short rollout (one update per 4,096
#: robot-steps instead of 32,768): a larger step size, an entropy bonus, a narrower
#: starting Gaussian (std 0.37 instead of 1 on actions in [-2, 2] whose thresholds are
#: at +-0.1 to +-0.5)
CANDIDATES: dict[str, dict[str, Any]] = {
    "sb3-defaults": {},
    "rollout-256": {"n_steps": 256, "batch_size": 256},
    "rollout-256-lr-1e-3": {"n_steps": 256, "batch_size": 256, "learning_rate": 1e-3},
    "rollout-256-ent-0.01": {"n_steps": 256, "batch_size": 256, "ent_coef": 0.01},
    "rollout-256-logstd--1": {"n_steps": 256, "batch_size": 256, "log_std_init": -1.0},
}
REWARDS = ("speed", "stability")


def _recorded(name: str) -> dict[str, Any]:
    """The settings a run of candidate ``name`` records, as JSON reads them back."""
    from gaitsynth.agents import ppo

    return json.loads(json.dumps(ppo.run_settings(CANDIDATES[name])))


def run_one(name: str, reward: str, budget: int, seed: int) -> dict[str, Any]:
    from gaitsynth.agents import ppo

    res = ppo.learn(reward, budget, seed, settings=CANDIDATES[name])
    return {**asdict(res), "candidate": name, "budget": budget, "final_reward": res.final_reward}


def tune(budget: int, seeds: int, out: Path, executor: str = "serial", workers: int = 1
         ) -> dict[str, Any]:  # fmt: skip
    runs: dict[tuple[str, str, int], dict[str, Any]] = {}
    todo = []
    for name in CANDIDATES:
        for reward in REWARDS:
            for s in range(seeds):
                p = out / "runs" / f"{name}-{reward}-seed{s}.json"
                d = json.loads(p.read_text()) if p.exists() else None
                if d and d["budget"] == budget and d["settings"] == _recorded(name):
                    runs[(name, reward, s)] = d
                else:
                    todo.append((name, reward, budget, s))

    def finish(t: tuple[Any, ...], d: dict[str, Any]) -> None:
        name, reward, _, s = t
        atomic_write_text(out / "runs" / f"{name}-{reward}-seed{s}.json", json.dumps(d) + "\n")
        runs[(name, reward, s)] = d
        print(f"{name} {reward} seed {s}: {d['final_reward']:+.4f} ({d['wall_s']:.0f} s)",
              flush=True)  # fmt: skip

    run_tasks(run_one, todo, finish, executor=executor, workers=workers)
    table: dict[str, Any] = {}
    for name in CANDIDATES:
        row = {r: [runs[(name, r, s)]["final_reward"] for s in range(seeds)] for r in REWARDS}
        wall = [runs[(name, r, s)]["wall_s"] for r in REWARDS for s in range(seeds)]
        table[name] = {
            "settings": CANDIDATES[name],
            "per_reward": {r: float(np.mean(v)) for r, v in row.items()},
            "per_seed": row,
            "mean": float(np.mean([np.mean(v) for v in row.values()])),
            "wall_s": float(np.mean(wall)),
        }
    best = max(table, key=lambda n: table[n]["mean"])
    res = {"budget": budget, "seeds": seeds, "rewards": list(REWARDS), "candidates": table,
           "chosen": best}  # fmt: skip
    atomic_write_text(out / "results.json", json.dumps(res, indent=2) + "\n")
    atomic_write_text(out / "report.md", "\n".join(report(res)) + "\n")
    return res


def report(res: dict[str, Any]) -> list[str]:
    md = [
        "# PPO tuning pass",
        "",
        f"Regenerate: `python -m gaitsynth.agents.ppo_tuning --budget {res['budget']} "
        f"--seeds {res['seeds']} --out OUT`.",
        "",
        f"Each candidate trains {res['seeds']} times (seeds 0..{res['seeds'] - 1}) for "
        f"{res['budget']} robot-steps on each reward, 16 environments, torch on one thread; "
        "score: mean reward of the held-out robots of `gaitsynth compare` (the Gaussian's "
        "mean as the action). Chosen: the best mean over both rewards.",
        "",
        "| candidate | changes from SB3 defaults | speed | stability | mean | wall s |",
        "|---|---|---|---|---|---|",
    ]
    for name, x in res["candidates"].items():
        ch = ", ".join(f"{k} {v}" for k, v in x["settings"].items()) or "none"
        per = " | ".join(
            f"{x['per_reward'][r]:.3f} ({', '.join(f'{v:.2f}' for v in x['per_seed'][r])})"
            for r in res["rewards"]
        )
        mark = " **chosen**" if name == res["chosen"] else ""
        md.append(f"| {name}{mark} | {ch} | {per} | {x['mean']:.3f} | {x['wall_s']:.0f} |")
    return md


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m gaitsynth.agents.ppo_tuning",
                                 description=__doc__.split("\n\n")[0])  # fmt: skip
    ap.add_argument("--budget", type=int, default=200_000, help="robot-steps per run")
    ap.add_argument("--seeds", type=int, default=2, help="runs per candidate and reward")
    ap.add_argument("--out", type=Path, default=Path("ppo-tuning-out"), help="output folder")
    ap.add_argument("--workers", type=int, default=1, help="local processes")
    a = ap.parse_args(argv)
    try:
        if not 1 <= a.budget <= 10**8 or not 1 <= a.seeds <= 1000:
            raise ConfigError("--budget must be in [1, 1e8] and --seeds in [1, 1000]")
        executor, n = executor_of(a.workers, None, None)
        res = tune(a.budget, a.seeds, a.out, executor, n)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"chosen: {res['chosen']}; wrote {a.out}/results.json and report.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
