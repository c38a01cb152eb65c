"""Thesis Fig. 5.2: speed against margin reward; and what a margin reward could reach at
all (each fixed gait at strokes of 4/4 .. 1/4 Sd). The search learner (the default,
``gaitsynth.experiments.learners``) walks its sessions with exploration off: the gait
the learnt labels give, not their noise."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from gaitsynth.analysis import (
    sm_margin,
)
from gaitsynth.experiments.learners import DEFAULT, Setting, online, side_by_side, trained_all
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.runner import run
from gaitsynth.scoring import distribution
from gaitsynth.synth.training import SessionResult
from gaitsynth.viz.plots import (
    cm_plot,
    gait_diagram,
    save_figure,
    speed_plot,
)

STROKE_QUARTERS = (4, 3, 2, 1)


def fixed_gaits_by_stroke(steps: int = 2000, warmup: int = 500) -> dict[str, dict[str, dict]]:
    """Mean Cm and speed of each fixed gait (tripod, tetrapod, wave) at strokes of 4/4 ..
    1/4 Sd ending at the AEP, on flat ground, over steps warmup..steps; and the mean of
    min(stability margin Sm, kinematic margins), Cm with Sm in place of the front margin."""
    robot = RobotConfig()
    out: dict[str, dict[str, dict]] = {}
    for gait in ("tripod", "tetrapod", "wave"):
        out[gait] = {}
        for k in STROKE_QUARTERS:
            stroke = robot.stroke * k / 4
            tr = run(Simulator(robot), FixedGaitController(gait, stroke=stroke), steps).traces[0]
            out[gait][f"{k}/4"] = {
                "stroke_m": stroke,
                "mean_cm": float(tr.cm[warmup:].mean()),
                "mean_speed": float(tr.speed[warmup:].mean()),
                # the thesis's words: "the minimum of stability margin and kinematic margin"
                "mean_sm_margin": float(sm_margin(tr)[warmup:].mean()),
            }
    return out


def stroke_table(fixed: dict[str, dict[str, dict]], cell: Callable[[dict], str]) -> list[str]:
    """A markdown table of ``fixed_gaits_by_stroke`` output: a row per gait, a column per
    stroke, each cell ``cell(figures)``."""
    lines = [
        "| gait | " + " | ".join(f"stroke {k}/4 Sd" for k in STROKE_QUARTERS) + " |",
        "|---|" + "---|" * len(STROKE_QUARTERS),
    ]
    for gait, row in fixed.items():
        lines.append(
            f"| {gait} | " + " | ".join(cell(row[f"{k}/4"]) for k in STROKE_QUARTERS) + " |"
        )
    return lines


def _late_mean_x(r: SessionResult, window: int = 500) -> float:
    return float(r.trace.tip[-window:, :, 0].mean())


REWARDS = ("speed", "margin", "stability")
SESSIONS, STEPS = 3, 2000  #: the synthesizers' sessions: how many, steps each
#: the synthesizers' settings, one per reward (``learners.Setting``)
SETTINGS = tuple(Setting(reward=r) for r in REWARDS)


def fig5_2(out: Path, seeds: int, terrains: int, learner: str = DEFAULT) -> tuple[dict, list[str]]:
    fixed = fixed_gaits_by_stroke()
    run = partial(_fig5_2, seeds=seeds, fixed=fixed, sessions=SESSIONS, steps=STEPS)
    res, md = side_by_side(out, learner, run, seeds, list(SETTINGS))
    return {**res, "fixed_by_stroke": fixed}, md


def _fig5_2(
    out: Path, learner: str, prefix: str, *, seeds: int, fixed: dict[str, dict[str, dict]],
    sessions: int, steps: int,
) -> tuple[dict, list[str]]:  # fmt: skip
    rs, rm, rb = trained_all(learner, seeds, list(SETTINGS), sessions, steps)
    slower = sum(
        m[-1].gait in ("tetrapod", "wave") and m[-1].mean_cm > s[-1].mean_cm
        for s, m in zip(rs, rm, strict=True)
    )
    higher = sum(m[-1].mean_cm > s[-1].mean_cm for s, m in zip(rs, rm, strict=True))

    def late_sm(x: SessionResult) -> float:
        return float(sm_margin(x.trace)[-500:].mean())

    stab_slower = sum(
        b[-1].gait in ("tetrapod", "wave") and late_sm(b[-1]) > late_sm(s[-1])
        for s, b in zip(rs, rb, strict=True)
    )
    res = {
        name: {
            "last_session": distribution(r),
            "mean_cm": float(np.mean([x[-1].mean_cm for x in r])),
            "mean_speed": float(np.mean([x[-1].mean_speed for x in r])),
            "mean_sm_margin": float(np.mean([late_sm(x[-1]) for x in r])),
        }
        for name, r in (("speed", rs), ("margin", rm), ("stability", rb))
    }
    res["stability_slower_with_higher_sm_margin"] = int(stab_slower)
    res["slower_with_higher_cm"] = int(slower)
    res["margin_cm_higher"] = int(higher)
    # what sets a seed's Cm: where its legs sit (mean tip x, eq. 3.39 lets it only rise)
    cm_all = [x[-1].mean_cm for x in (*rs, *rm)]
    mx_all = [_late_mean_x(x[-1]) for x in (*rs, *rm)]
    res["corr_cm_mean_tip_x"] = (
        float(np.corrcoef(cm_all, mx_all)[0, 1]) if np.std(cm_all) > 0 else None
    )
    res["mean_tip_x_rose"] = int(
        sum(
            _late_mean_x(x[-1]) >= float(x[-1].trace.tip_initial[:, 0].mean()) - 1e-9
            for x in (*rs, *rm)
        )
    )
    for name, r in (("speed", rs), ("margin", rm)):
        tr = r[0][-1].trace
        for tag, f in (("gait", gait_diagram), ("speed", speed_plot), ("cm", cm_plot)):
            save_figure(f(tr, start=tr.steps - 500), out / f"{name}_{tag}.png")
    how = "learning on" if online(learner) else "searched labels, learning and exploration off"
    md = [
        f"{seeds} seeds, {sessions} sessions x {steps} steps ({how}); last 500 steps of the "
        "last session.",
        "",
        "| reward | tripod / other periodic / irregular / standing | mean Cm (m) | "
        "mean speed (m/s) | mean min(Sm, kinematic margins) (m) |",
        "|---|---|---|---|---|",
    ]
    for name in ("speed", "margin", "stability"):
        d = res[name]["last_session"]
        md.append(
            f"| {name} | {d['tripod']} / {d['other periodic']} / {d['irregular']} / "
            f"{d['standing']} | {res[name]['mean_cm']:.4f} | {res[name]['mean_speed']:.4f} | "
            f"{res[name]['mean_sm_margin']:.4f} |"
        )
    ok = slower >= 0.9 * seeds
    tripods = res["speed"]["last_session"]["tripod"]
    res["claims"] = [
        {"claim": "speed reward: the tripod (90 % of seeds)", "figure":
         f"tripod {tripods}/{seeds}", "agrees": bool(tripods >= 0.9 * seeds)},
        {"claim": "margin reward: a slower periodic gait with a larger Cm (90 % of seeds)",
         "figure": f"{slower}/{seeds} seeds", "agrees": bool(ok)},
    ]  # fmt: skip
    md += [
        "",
        f"Thesis: speed gives the tripod, margin a slower tetrapod with larger Cm. Seeds "
        f"whose margin-trained gait is a slower periodic gait with a higher Cm than the "
        f"same seed's speed-trained gait: {slower}/{seeds} (goal 90 %): "
        f"{'agrees' if ok else 'does not agree'}.",
        f"Seeds whose margin-trained gait has the higher Cm, whatever the gait: "
        f"{higher}/{seeds}. The `stability` reward pays min(Sm, kinematic margins) / Sd "
        "instead (Cm read with the stability margin, below); seeds whose gait under it is "
        "a slower periodic gait with a larger such margin than the speed-trained gait: "
        f"{stab_slower}/{seeds}.",
        "",
        "What the margin reward could reach: the fixed gaits at strokes ending at the AEP "
        "(flat ground, steps 500-2000), mean Cm (m) / mean speed (m/s):",
        "",
        *stroke_table(fixed, lambda c: f"{c['mean_cm']:.4f} / {c['mean_speed']:.4f}"),
    ]
    tripod_wins = [
        k
        for k in STROKE_QUARTERS
        if all(
            fixed["tripod"][f"{k}/4"]["mean_cm"] >= fixed[g][f"{k}/4"]["mean_cm"]
            for g in ("tetrapod", "wave")
        )
    ]
    best = max(
        ((g, k) for g in fixed for k in STROKE_QUARTERS),
        key=lambda gk: fixed[gk[0]][f"{gk[1]}/4"]["mean_cm"],
    )
    speed_cm = res["speed"]["mean_cm"]
    beat = [
        f"{g} {k}/4"
        for g in ("tetrapod", "wave")
        for k in STROKE_QUARTERS
        if fixed[g][f"{k}/4"]["mean_cm"] > speed_cm
    ]
    md += [
        "",
        "The same runs with the stability margin Sm (shortest distance to any edge of the "
        "support polygon) in place of the front margin, min(Sm, kinematic margins) (m), "
        "the thesis's words for Cm in 5.2 (\"the minimum of stability margin and kinematic "
        "margin\"); our Cm, which also limits the body's travel, uses the front margin:",
        "",
        *stroke_table(fixed, lambda c: f"{c['mean_sm_margin']:.4f}"),
    ]
    slower_wins = [
        k
        for k in STROKE_QUARTERS
        if fixed["wave"][f"{k}/4"]["mean_sm_margin"]
        > fixed["tetrapod"][f"{k}/4"]["mean_sm_margin"]
        > fixed["tripod"][f"{k}/4"]["mean_sm_margin"]
    ]
    md += [
        "",
        f"The tripod has the highest Cm of the three at strokes "
        f"{', '.join(f'{k}/4' for k in tripod_wins) or 'none'} of {len(STROKE_QUARTERS)}; "
        f"the highest Cm of all is the {best[0]}'s at stroke {best[1]}/4. Slower gaits "
        f"with a higher Cm than the speed-trained gaits' mean ({speed_cm:.4f} m): "
        f"{', '.join(beat) or 'none'} - short strokes near the AEP, which a robot reaches "
        "from a random start (legs' mean tip x near 0) only by drifting its legs forward: "
        "the velocity law lets the legs' mean tip x rise (when Cm stops the body while "
        "tips swing) and never fall. Over both rewards' "
        f"{2 * seeds} last sessions the legs' mean tip x rose in {res['mean_tip_x_rose']}, "
        "and a seed's mean Cm goes with its legs' mean tip x (correlation "
        + (
            f"{res['corr_cm_mean_tip_x']:.3f}"
            if res["corr_cm_mean_tip_x"] is not None
            else "undefined"
        )
        + "). With Sm in place of the front margin the slower the gait, the larger its "
        f"margin at strokes {', '.join(f'{k}/4' for k in slower_wins) or 'none'}: that "
        "reading would give the thesis's margin tetrapod a reason, but the learning would "
        "still have to steer the stroke; here the margin-trained gait has the higher Cm "
        f"in {higher}/{seeds} seeds.",
        "",
        "Figures (seed 0): "
        + ", ".join(
            f"`{prefix}{n}_{t}.png`" for n in ("speed", "margin") for t in ("gait", "speed", "cm")
        )  # fmt: skip
        + ".",
    ]
    return res, md
