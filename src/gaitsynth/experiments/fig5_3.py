"""Thesis Figs. 5.3-5.5: speed with punishment below a Cm bound, starting from a tripod.
The search learner (the default, ``gaitsynth.experiments.learners``) walks its
sessions with exploration off; its labels are searched from random starts, as always."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np

from gaitsynth.analysis import (
    TRIPOD_GROUPS,
    analyse_gait,
)
from gaitsynth.experiments.common import mean_of, step_length
from gaitsynth.experiments.learners import DEFAULT, Setting, online, side_by_side, trained_all
from gaitsynth.gaits.patterns import TRIPOD
from gaitsynth.viz.plots import (
    cm_plot,
    save_figure,
    speed_plot,
    tip_x_plot,
)

REWARDS = ("speed", "speed-margin")
#: the synthesizers' settings, one per reward, from a tripod (``learners.Setting``)
SETTINGS = tuple(Setting(reward=r, start=TRIPOD) for r in REWARDS)


def fig5_3(out: Path, seeds: int, terrains: int, learner: str = DEFAULT) -> tuple[dict, list[str]]:
    return side_by_side(out, learner, partial(_fig5_3, seeds=seeds), seeds, list(SETTINGS))


def _fig5_3(out: Path, learner: str, prefix: str, *, seeds: int) -> tuple[dict, list[str]]:
    rs, rm = trained_all(learner, seeds, list(SETTINGS))
    res: dict = {}
    for name, r in (("speed", rs), ("speed-margin", rm)):
        last = [x[-1] for x in r]
        res[name] = {
            "mean_step_length": mean_of(step_length(x.trace) for x in last),
            "periodic": int(sum(analyse_gait(x.trace, start=1500).periodic for x in last)),
            "tripod": int(sum(x.gait == "tripod" for x in last)),
            "tripod_groups": int(sum(_tripod_groups(x.trace) for x in last)),
            "mean_cm": float(np.mean([x.mean_cm for x in last])),
        }
    tr = rm[0][-1].trace
    fig = speed_plot(tr)
    ax = fig.axes[0]
    ax.clear()
    ax.plot(tr.t, tr.extras["r_hat"], lw=0.7)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("internal reinforcement r_hat")
    fig.suptitle("Fig. 5.3: internal reinforcement (seed 0, speed-margin)")
    save_figure(fig, out / "r_hat.png")
    save_figure(cm_plot(tr), out / "cm.png")
    save_figure(tip_x_plot(tr), out / "tip_x.png")
    s, m = res["speed"], res["speed-margin"]
    shorter = (m["mean_step_length"] or 1) < (s["mean_step_length"] or 0)
    agrees = bool(shorter and m["periodic"] >= 0.9 * seeds)
    verdict = "agrees" if agrees else "does not agree"
    steps = [f"{x:.3f}" if x is not None else "-" for x in (m["mean_step_length"],
                                                            s["mean_step_length"])]  # fmt: skip
    claims = [{
        "claim": "punishment below a Cm bound: a periodic tripod (90 % of seeds) with "
        "shorter steps", "agrees": agrees,
        "figure": f"step {steps[0]} m against speed's {steps[1]} m, "
        f"periodic {m['periodic']}/{seeds}",
    }]  # fmt: skip
    how = "learning on" if online(learner) else "searched labels, learning and exploration off"
    md = [
        f"Starting from a tripod, {seeds} seeds, 3 sessions x 2000 steps ({how}; last session).",
        "",
        "| reward | mean step length (m) | periodic | tripod | tripod leg groups | mean Cm (m) |",
        "|---|---|---|---|---|---|",
    ]
    for name, x in res.items():
        sl = f"{x['mean_step_length']:.3f}" if x["mean_step_length"] is not None else "-"
        md.append(
            f"| {name} | {sl} | {x['periodic']}/{seeds} | {x['tripod']}/{seeds} | "
            f"{x['tripod_groups']}/{seeds} | {x['mean_cm']:.3f} |"
        )
    md += [
        "",
        f"Thesis: punishment below a Cm bound keeps a periodic tripod with shorter steps. "
        f"Shorter steps: {'yes' if shorter else 'no'}; still periodic: "
        f"{m['periodic']}/{seeds} ({verdict}). 'Tripod leg groups': the legs still swing in "
        "the two tripod groups, whether or not the cycle time is regular (periodic: cycle "
        "time varying by at most 15 %).",
        f"Figures (seed 0, speed-margin): `{prefix}r_hat.png`, `{prefix}cm.png`, "
        f"`{prefix}tip_x.png`.",
    ]
    return {**res, "claims": claims}, md


def _tripod_groups(tr) -> bool:
    """Whether the legs swing in the two tripod groups over the last 500 steps."""
    groups = analyse_gait(tr, start=max(0, tr.steps - 500)).groups
    return {frozenset(g) for g in groups} == set(TRIPOD_GROUPS)
