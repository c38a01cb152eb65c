"""``gaitsynth experiment NAME``: the thesis's chapter-5 experiments over many seeds.

Each experiment writes into OUT/NAME: thesis-style figures (PNG), ``results.json`` with
every number its report states, and ``report.md`` that puts our figures beside the
thesis's claims and says where they agree.  Nothing is picked: every figure is over all
seeds (and courses); the example plots show seed 0.
"""

from __future__ import annotations

import copy
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.analysis import (
    TRIPOD_GROUPS,
    analyse_gait,
    hung_in_hole,
    sm_margin,
    stability_violations,
    summarise,
)
from gaitsynth.config import RobotConfig, SimulatorConfig
from gaitsynth.controllers import FixedGaitController
from gaitsynth.controllers.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.fileio import atomic_write_text
from gaitsynth.garic.agent import GaricConfig
from gaitsynth.patterns import TRIPOD
from gaitsynth.plots import cm_plot, gait_diagram, save_figure, speed_plot, tip_x_plot, tip_xz_plot
from gaitsynth.runner import run
from gaitsynth.simulator import LegEvent, Simulator
from gaitsynth.terrain import generate_rough_terrain
from gaitsynth.training import SessionResult, train

FIG5_1 = {
    "A": (0.5, 0.5, -0.5),
    "B": (0.01, 0.3, -0.3),
    "C": (0.15, 0.5, -0.1),
    "D": (0.15, 0.1, -0.5),
    "E": (0.15, 0.1, -0.1),
}
OUTCOMES = ("tripod", "other periodic", "irregular", "standing")


def outcome(name: str) -> str:
    return {"tripod": "tripod", "tetrapod": "other periodic", "wave": "other periodic"}.get(
        name, name
    )


def synthesizer(
    seeds: int, alpha=0.15, t21=0.1, t_21=-0.1, reward="speed", learning=True, start=None
) -> GaitSynthesizer:
    g = GaricConfig(alpha=alpha)
    if not learning:
        g = g.model_copy(update={"beta": 0.0, "beta_h": 0.0, "eta": 0.0})
    cfg = SynthesizerConfig(garic=g, swing_threshold=t21, stance_threshold=t_21, reward=reward)
    return GaitSynthesizer(RobotConfig(), cfg, list(range(seeds)), start=start)


def distribution(results: list[list[SessionResult]], session: int = -1) -> dict[str, int]:
    d = dict.fromkeys(OUTCOMES, 0)
    for runs in results:
        d[outcome(runs[session].gait)] += 1
    return d


def _step_length(tr) -> float | None:
    rep = analyse_gait(tr, start=max(0, tr.steps - 500))
    v = [x for x in rep.step_length.values() if x is not None]
    return float(np.mean(v)) if v else None


def _mean(values) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


def fig5_1(out: Path, seeds: int, terrains: int, sessions: int = 3) -> tuple[dict, list[str]]:
    res: dict[str, Any] = {}
    figs = []
    for key, (a, t21, t_21) in FIG5_1.items():
        r = train(synthesizer(seeds, a, t21, t_21), sessions, 2000)
        last = [runs[-1] for runs in r]
        res[key] = {
            "params": [a, t21, t_21],
            "last_session": distribution(r),
            "tripod_per_session": [distribution(r, k)["tripod"] for k in range(sessions)],
            "mean_step_length": _mean(_step_length(x.trace) for x in last),
            "stalled_fraction": float(np.mean([np.mean(x.trace.speed == 0) for x in last])),
            "mean_speed": float(np.mean([x.mean_speed for x in last])),
        }
        fig = speed_plot(last[0].trace)
        fig.suptitle(f"Fig. 5.1 {key}: alpha={a}, T21={t21}, T-2-1={t_21} (seed 0, last session)")
        figs.append(save_figure(fig, out / f"speed_{key}.png").name)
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
            "tripod by the third session (goal: >= 90 % of seeds)",
            e["last_session"]["tripod"] >= 0.9 * seeds,
        ),
    ]
    md = [
        f"Speed reward, {seeds} seeds, {sessions} sessions x 2000 steps from random starts.",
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
    md += ["", "Figures: " + ", ".join(f"`{f}`" for f in figs)]
    return res, md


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


def fig5_2(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    rs = train(synthesizer(seeds), 3, 2000)
    rm = train(synthesizer(seeds, reward="margin"), 3, 2000)
    rb = train(synthesizer(seeds, reward="stability"), 3, 2000)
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
    fixed = fixed_gaits_by_stroke()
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
    res["fixed_by_stroke"] = fixed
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
    md = [
        f"{seeds} seeds, 3 sessions x 2000 steps; last 500 steps of the last session.",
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
        "Figures (seed 0): `speed_gait.png`, `speed_speed.png`, `speed_cm.png`, "
        "`margin_gait.png`, `margin_speed.png`, `margin_cm.png`.",
    ]
    return res, md


def fig5_3(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    rs = train(synthesizer(seeds, start=TRIPOD), 3, 2000)
    rm = train(synthesizer(seeds, reward="speed-margin", start=TRIPOD), 3, 2000)
    res = {}
    for name, r in (("speed", rs), ("speed-margin", rm)):
        last = [x[-1] for x in r]
        res[name] = {
            "mean_step_length": _mean(_step_length(x.trace) for x in last),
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
    verdict = "agrees" if shorter and m["periodic"] >= 0.9 * seeds else "does not agree"
    md = [
        f"Starting from a tripod, {seeds} seeds, 3 sessions x 2000 steps (last session).",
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
        "Figures (seed 0, speed-margin): `r_hat.png`, `cm.png`, `tip_x.png`.",
    ]
    return res, md


def _tripod_groups(tr) -> bool:
    """Whether the legs swing in the two tripod groups over the last 500 steps."""
    groups = analyse_gait(tr, start=max(0, tr.steps - 500)).groups
    return {frozenset(g) for g in groups} == set(TRIPOD_GROUPS)


def _smooth_gait(tr) -> str | None:
    rough_end = tr.terrain.rough_end
    if rough_end is None:
        return None
    idx = np.flatnonzero(tr.body_x > rough_end + 1.0)
    if len(idx) < 300:
        return None
    return analyse_gait(tr, start=int(idx[0])).name


def fig5_6(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    trained = synthesizer(seeds)
    train(trained, 3, 2000)
    lowered = SimulatorConfig(posture="lowered")
    steps = 6000
    rows: dict[str, list[dict]] = {
        "synthesizer": [],
        "fixed tripod": [],
        "fixed tetrapod": [],
        "fixed tripod + search": [],
    }
    for k in range(terrains):
        ground = generate_rough_terrain(k)
        sim = Simulator(terrain=ground, config=lowered)
        trs = run(sim, copy.deepcopy(trained), steps, batch=seeds).traces
        for t in trs:
            s = summarise(t)
            s["smooth_gait"] = _smooth_gait(t)
            rows["synthesizer"].append(s)
        for name, g, search in (
            ("fixed tripod", "tripod", False),
            ("fixed tetrapod", "tetrapod", False),
            ("fixed tripod + search", "tripod", True),
        ):
            t = run(sim, FixedGaitController(g, search_holes=search), steps).traces[0]
            rows[name].append({**summarise(t), "hung_in_hole": hung_in_hole(t)})
            if k == 0 and name == "fixed tripod":
                save_figure(tip_xz_plot(t), out / "tripod_tip_xz.png")
                save_figure(gait_diagram(t), out / "tripod_gait.png")
        if k == 0:
            save_figure(tip_xz_plot(trs[0]), out / "synth_tip_xz.png")
            save_figure(gait_diagram(trs[0]), out / "synth_gait.png")
            save_figure(cm_plot(trs[0]), out / "synth_cm.png")
            save_figure(tip_x_plot(trs[0]), out / "synth_tip_x.png")
            from gaitsynth.demo import _replays

            _replays(trs[0], out / "replay_synth")
    res: dict[str, Any] = {}
    md = [
        f"{terrains} seeded rough courses (rough section then smooth ground), lowered "
        f"posture, {steps} steps; the synthesizer ({seeds} seeds) trained on flat ground "
        "first, learning on while it walks.",
        "",
        "| controller | runs | crossed | mean time to cross (s) | mean speed (m/s) | "
        "mean stalled steps | stability violations |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, ss in rows.items():
        done = [s for s in ss if s["reached_goal"]]
        res[name] = {
            "runs": len(ss),
            "crossed": len(done),
            "mean_time_to_cross": _mean(s["time_to_goal"] for s in done),
            "mean_speed": float(np.mean([s["mean_speed"] for s in ss])),
            "mean_stalled": float(np.mean([s["stalled_steps"] for s in ss])),
            "violations": int(sum(s["stability_violations"] for s in ss)),
        }
        x = res[name]
        ttc = f"{x['mean_time_to_cross']:.1f}" if x["mean_time_to_cross"] is not None else "-"
        md.append(
            f"| {name} | {x['runs']} | {x['crossed']} | {ttc} | {x['mean_speed']:.4f} | "
            f"{x['mean_stalled']:.0f} | {x['violations']} |"
        )
    smooth = [s["smooth_gait"] for s in rows["synthesizer"] if s["smooth_gait"] is not None]
    res["synthesizer"]["tripod_on_smooth_part"] = [sum(g == "tripod" for g in smooth), len(smooth)]
    pits = [k for k in range(terrains) if generate_rough_terrain(k).has_pits]
    tri_stuck = [s["stuck_from"] is not None for s in rows["fixed tripod"]]
    tri_hung = [s["hung_in_hole"] for s in rows["fixed tripod"]]
    stuck_when_hung = sum(a and b for a, b in zip(tri_hung, tri_stuck, strict=True))
    res["fixed tripod"]["courses_with_pit"] = len(pits)
    res["fixed tripod"]["foot_in_hole"] = int(sum(tri_hung))
    res["fixed tripod"]["stuck_when_foot_in_hole"] = int(stuck_when_hung)
    res["fixed tripod"]["stuck_for_good"] = int(sum(tri_stuck))
    ok = res["synthesizer"]["crossed"] >= 0.9 * res["synthesizer"]["runs"]
    sy, fs = res["synthesizer"], res["fixed tripod + search"]
    md += [
        "",
        "A foot of the synthesizer that finds no ground searches: it is lifted, moved back "
        "Sd/4 and lowered again (docs/decisions.md). 'fixed tripod + search' is the fixed "
        "tripod with the same search, to show what the search alone buys; 'fixed tripod' "
        "is the thesis's classical controller, which waits for good.",
        "",
        f"Synthesizer runs back in a tripod on the smooth part (of those that reached "
        f"it): {sum(g == 'tripod' for g in smooth)}/{len(smooth)}. Courses with a pit: "
        f"{len(pits)}/{terrains}; a fixed-tripod foot lowered into a hole deeper than "
        f"reach on {sum(tri_hung)}/{terrains}, and the fixed tripod is stuck for good on "
        f"{stuck_when_hung} of those ({sum(tri_stuck)}/{terrains} courses in all).",
        f"Thesis: the fixed tripod stalls, the synthesizer crosses (goal: >= 90 % of runs): "
        f"{'agrees' if ok else 'does not agree'}.",
        f"With the same search the fixed tripod crosses {fs['crossed']}/{fs['runs']} courses "
        f"against the synthesizer's {sy['crossed']}/{sy['runs']} runs: "
        + (
            "the search, not the learning, is what gets the feet out of the holes here."
            if fs["crossed"] / fs["runs"] >= sy["crossed"] / sy["runs"]
            else "the synthesizer adds to what the search alone does."
        ),
        "Figures (course 0; synthesizer seed 0): `tripod_tip_xz.png`, `tripod_gait.png`, "
        "`synth_tip_xz.png`, `synth_gait.png`, `synth_cm.png`, `synth_tip_x.png`, "
        "`replay_synth/replay.html`.",
    ]
    return res, md


def fig5_12(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    trained = synthesizer(seeds)
    train(trained, 3, 2000)
    res: dict[str, Any] = {}
    md = [
        f"Flat ground, {seeds} synthesizers trained first (speed reward), learning on.",
        "",
        "| case | controller | moving over the next 1000 steps | mean speed (m/s) | "
        "stability violations | periodic |",
        "|---|---|---|---|---|---|",
    ]
    for case, ev, lo in (
        ("R1 manipulator from the start", LegEvent(leg="R1", kind="manipulator"), 0),
        ("R1 lost at step 500", LegEvent(leg="R1", step=500), 500),
    ):
        sim = Simulator(events=(ev,))
        trs = run(sim, copy.deepcopy(trained), lo + 1000, batch=seeds).traces
        sp = [float(np.mean(t.speed[lo:])) for t in trs]
        fx = run(sim, FixedGaitController("tripod"), lo + 1000).traces[0]
        res[case] = {
            "synthesizer": {
                "moving": int(sum(v > 0 for v in sp)),
                "mean_speed": float(np.mean(sp)),
                "violations": int(sum(stability_violations(t) for t in trs)),
                "periodic": int(sum(analyse_gait(t, start=lo).periodic for t in trs)),
            },
            "fixed tripod": {
                "moving": int(np.mean(fx.speed[lo:]) > 0),
                "mean_speed": float(np.mean(fx.speed[lo:])),
                "violations": stability_violations(fx),
                "periodic": int(analyse_gait(fx, start=lo).periodic),
            },
        }
        x, f = res[case]["synthesizer"], res[case]["fixed tripod"]
        md.append(
            f"| {case} | synthesizer | {x['moving']}/{seeds} | {x['mean_speed']:.4f} | "
            f"{x['violations']} | {x['periodic']}/{seeds} |"
        )
        md.append(
            f"| {case} | fixed tripod | {f['moving']}/1 | {f['mean_speed']:.4f} | "
            f"{f['violations']} | {f['periodic']}/1 |"
        )
        tag = "manipulator" if lo == 0 else "lost"
        save_figure(gait_diagram(trs[0]), out / f"{tag}_synth_gait.png")
        save_figure(gait_diagram(fx), out / f"{tag}_tripod_gait.png")
        if lo:
            from gaitsynth.demo import _replays

            _replays(trs[0], out / "replay_lost")
    ok = all(
        res[c]["synthesizer"]["moving"] >= 0.9 * seeds and res[c]["synthesizer"]["violations"] == 0
        for c in res
    )
    md += [
        "",
        "Thesis: the synthesizer keeps walking on five legs, not always periodically; "
        f"goal: moving in >= 90 % of seeds with zero violations: "
        f"{'agrees' if ok else 'does not agree'}.",
        "Figures (seed 0): `manipulator_*_gait.png`, `lost_*_gait.png`, `replay_lost/replay.html`.",
    ]
    return res, md


EXPERIMENTS: dict[str, Callable[[Path, int, int], tuple[dict, list[str]]]] = {
    "fig5_1": fig5_1,
    "fig5_2": fig5_2,
    "fig5_3": fig5_3,
    "fig5_6": fig5_6,
    "fig5_12": fig5_12,
}
TITLES = {
    "fig5_1": "Fig. 5.1: exploration scale and thresholds",
    "fig5_2": "Fig. 5.2: speed against margin reward",
    "fig5_3": "Figs. 5.3-5.5: speed with punishment below a Cm bound, from a tripod",
    "fig5_6": "Figs. 5.6-5.11: rough ground, fixed gaits against the synthesizer",
    "fig5_12": "Figs. 5.12-5.13: R1 as a manipulator, and lost",
}


def run_experiment(name: str, out: Path, seeds: int = 10, terrains: int = 5) -> dict[str, Any]:
    """Run one experiment into out/name; returns its results (also in results.json)."""
    folder = out / name
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    res, md = EXPERIMENTS[name](folder, seeds, terrains)
    res["wall_time_s"] = time.perf_counter() - t0
    res["seeds"], res["terrains"] = seeds, terrains
    atomic_write_text(folder / "results.json", json.dumps(res, indent=1, default=float) + "\n")
    text = "\n".join(
        [f"# {TITLES[name]}", "", *md, "", f"Wall time: {res['wall_time_s']:.0f} s.", ""]
    )
    atomic_write_text(folder / "report.md", text)
    return res
