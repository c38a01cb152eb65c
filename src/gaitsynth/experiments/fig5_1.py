"""Thesis Fig. 5.1: exploration scale alpha and the thresholds T(2,1), T(-2,-1), speed
reward, from random starts.

With the search learner (the default, ``gaitsynth.experiments.learners``) each row's
labels are searched under the row's thresholds, and its sessions walk with the GMM's
exploration at the row's alpha, learning off: alpha is then the noise of the gait, not
of a learning signal (docs/decisions/fig5-1-alpha.md)."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.experiments.common import mean_of, step_length
from gaitsynth.experiments.learners import DEFAULT, Setting, online, side_by_side, trained_all
from gaitsynth.scoring import distribution
from gaitsynth.viz.plots import (
    save_figure,
    speed_plot,
)

#: the thesis's Fig. 5.1 rows: (alpha, T(2,1), T(-2,-1))
FIG5_1 = {
    "A": (0.5, 0.5, -0.5),
    "B": (0.01, 0.3, -0.3),
    "C": (0.15, 0.5, -0.1),
    "D": (0.15, 0.1, -0.5),
    "E": (0.15, 0.1, -0.1),
}


#: the synthesizers' settings, one per row (``learners.Setting``)
SETTINGS = tuple(Setting(alpha=a, t21=t21, t_21=t_21) for a, t21, t_21 in FIG5_1.values())


def fig5_1(
    out: Path, seeds: int, terrains: int, learner: str = DEFAULT, sessions: int = 3
) -> tuple[dict, list[str]]:
    settings = list(SETTINGS)
    run = partial(_fig5_1, seeds=seeds, sessions=sessions)
    return side_by_side(out, learner, run, seeds, settings)


def _fig5_1(
    out: Path, learner: str, prefix: str, *, seeds: int, sessions: int
) -> tuple[dict, list[str]]:
    res: dict[str, Any] = {}
    figs = []
    walked = trained_all(learner, seeds, list(SETTINGS), sessions, 2000, explore=True)
    for (key, (a, t21, t_21)), r in zip(FIG5_1.items(), walked, strict=True):
        last = [runs[-1] for runs in r]
        res[key] = {
            "params": [a, t21, t_21],
            "last_session": distribution(r),
            "tripod_per_session": [distribution(r, k)["tripod"] for k in range(sessions)],
            "mean_step_length": mean_of(step_length(x.trace) for x in last),
            "stalled_fraction": float(np.mean([np.mean(x.trace.speed == 0) for x in last])),
            "mean_speed": float(np.mean([x.mean_speed for x in last])),
        }
        fig = speed_plot(last[0].trace)
        fig.suptitle(f"Fig. 5.1 {key}: alpha={a}, T21={t21}, T-2-1={t_21} (seed 0, last session)")
        figs.append(prefix + save_figure(fig, out / f"speed_{key}.png").name)
    e = res["E"]
    claims = [
        (
            "A",
            "too much exploration: never settles into a periodic gait",
            res["A"]["last_session"]["irregular"] >= seeds / 2,
        ),
        (
            "B",
            "too little exploration: gets stuck standing",
            res["B"]["last_session"]["standing"] >= seeds / 2,
        ),
        (
            "C",
            "high T21: very small steps",
            (res["C"]["mean_step_length"] or 1) < 0.8 * (e["mean_step_length"] or 0),
        ),
        (
            "D",
            "low T-2-1: long stops, stuck standing",
            res["D"]["stalled_fraction"] > 1.25 * e["stalled_fraction"],
        ),
        (
            "E",
            "tripod by the third training session (goal: >= 90 % of seeds)",
            e["last_session"]["tripod"] >= 0.9 * seeds,
        ),
    ]
    how = (
        f"{sessions} sessions x 2000 steps from random starts, learning on"
        if online(learner)
        else f"labels searched under each row's thresholds, then {sessions} sessions x 2000 "
        "steps from random starts, learning off, exploration at the row's alpha"
    )
    md = [
        f"Speed reward, {seeds} seeds, {how}.",
        "",
        "| set | (alpha, T21, T-2-1) | tripod / other periodic / irregular / standing | "
        "mean step (m) | stalled | thesis claim | agrees |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, claim, ok in claims:
        x = res[key]
        d = x["last_session"]
        step = f"{x['mean_step_length']:.3f}" if x["mean_step_length"] is not None else "-"
        md.append(
            f"| {key} | {tuple(x['params'])} | {d['tripod']} / {d['other periodic']} / "
            f"{d['irregular']} / {d['standing']} | {step} | {x['stalled_fraction']:.2f} | "
            f"{claim} | {'yes' if ok else 'no'} |"
        )
        x["claim"], x["agrees"] = claim, bool(ok)
    res["claims"] = [
        {"claim": f"{key}: {claim}", "figure": _figure(key, res[key], seeds), "agrees": bool(ok)}
        for key, claim, ok in claims
    ]
    md += ["", "Figures: " + ", ".join(f"`{f}`" for f in figs)]
    return res, md


def _figure(key: str, x: dict[str, Any], seeds: int) -> str:
    """The measured figure behind row ``key``'s claim, in words."""
    d = x["last_session"]
    if key == "A":
        return f"irregular {d['irregular']}/{seeds}"
    if key == "B":
        return f"standing {d['standing']}/{seeds}"
    if key == "C":
        step = x["mean_step_length"]
        return f"mean step {step:.3f} m" if step is not None else "no steps"
    if key == "D":
        return f"stalled {x['stalled_fraction']:.2f}"
    return f"tripod {d['tripod']}/{seeds}"
