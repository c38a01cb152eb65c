"""Measure the gait synthesizer over many seeds (issue 3's figures; thesis 5.1-5.2).

Usage: python scripts/synthesizer_study.py OUT_DIR [--seeds 20] [--parts e1,e2,e3,e4,e5,e6]

Writes OUT_DIR/study.json and OUT_DIR/study.md.  Every figure is over all seeds;
nothing is picked.  The gait of a session is named over its last 500 steps.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from gaitsynth.analysis import analyse_gait, sm_margin
from gaitsynth.config import RobotConfig
from gaitsynth.controllers.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.experiments import fixed_gaits_by_stroke, stroke_table
from gaitsynth.fileio import atomic_write_text
from gaitsynth.garic.agent import GaricConfig
from gaitsynth.patterns import TRIPOD
from gaitsynth.rules import CONSEQUENT_INIT, CONSEQUENT_NAMES, build_rule_base
from gaitsynth.training import train

FIG5_1 = {  # thesis Fig. 5.1 rows: (alpha, T21, T-2-1)
    "A": (0.5, 0.5, -0.5),
    "B": (0.01, 0.3, -0.3),
    "C": (0.15, 0.5, -0.1),
    "D": (0.15, 0.1, -0.5),
    "E": (0.15, 0.1, -0.1),
}
PERIODIC_OTHER = {"tetrapod", "wave"}


def outcome(name: str) -> str:
    if name == "tripod":
        return "tripod"
    if name in PERIODIC_OTHER:
        return "other periodic"
    return name  # irregular or standing


def run_set(
    alpha,
    t21,
    t_21,
    seeds,
    sessions,
    reward="speed",
    learning=True,
    start=None,
    garic=None,
    rule_base=None,
):
    g = GaricConfig(alpha=alpha, **(garic or {}))
    if not learning:
        g = g.model_copy(update={"beta": 0.0, "beta_h": 0.0, "eta": 0.0})
    cfg = SynthesizerConfig(garic=g, swing_threshold=t21, stance_threshold=t_21, reward=reward)
    synth = GaitSynthesizer(RobotConfig(), cfg, list(range(seeds)), rule_base, start=start)
    res = train(synth, sessions, 2000)
    rows = []
    for runs in res:
        per = []
        for r in runs:
            tr = r.trace
            rep = analyse_gait(tr, start=tr.steps - 500)
            steps = [v for v in rep.step_length.values() if v is not None]
            per.append(
                {
                    "gait": r.gait,
                    "mean_speed": r.mean_speed,
                    "mean_cm": r.mean_cm,
                    "mean_sm_margin": float(sm_margin(tr)[-500:].mean()),
                    "periodic": rep.periodic,
                    "stride_length": rep.stride_length,
                    "step_length": float(np.mean(steps)) if steps else None,
                }
            )
        rows.append({"seed": runs[0].seed, "sessions": per})
    return rows


def distribution(rows, session=-1):
    out = {"tripod": 0, "other periodic": 0, "irregular": 0, "standing": 0}
    for r in rows:
        out[outcome(r["sessions"][session]["gait"])] += 1
    return out


def higher_cm(speed_rows, margin_rows) -> int:
    """Seeds whose margin-trained last session has a higher mean Cm than speed-trained."""
    return sum(
        m["sessions"][-1]["mean_cm"] > s["sessions"][-1]["mean_cm"]
        for s, m in zip(speed_rows, margin_rows, strict=True)
    )


def first_tripod(rows):
    firsts = []
    for r in rows:
        idx = [k for k, s in enumerate(r["sessions"]) if s["gait"] == "tripod"]
        firsts.append(idx[0] + 1 if idx else None)
    return firsts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--parts", default="e1,e2,e3,e4,e5,e6")
    args = ap.parse_args()
    parts = set(args.parts.split(","))
    n = args.seeds
    out: dict = {"seeds": n}
    md = [f"# Gait synthesizer over {n} seeds", ""]
    t0 = time.perf_counter()
    if "e1" in parts or "e2" in parts:
        speed = run_set(0.15, 0.1, -0.1, n, 3)
        out["e1_speed"] = speed
        d = distribution(speed)
        firsts = first_tripod(speed)
        reached = [f for f in firsts if f is not None]
        md += [
            "## Speed reward, (0.15, 0.1, -0.1), 3 sessions x 2000 steps",
            "",
            f"- last session: {d}",
            f"- tripod fraction (last session): {d['tripod'] / n:.2f}",
            f"- seeds that showed a tripod in some session: {len(reached)}/{n}; median first "
            f"session among them: {statistics.median(reached) if reached else '-'}",
            f"- per session: {[distribution(speed, k) for k in range(3)]}",
            "",
        ]
    if "e2" in parts:
        margin = run_set(0.15, 0.1, -0.1, n, 3, reward="margin")
        out["e2_margin"] = margin
        d = distribution(margin)
        better = 0
        for s, m in zip(speed, margin, strict=True):
            ms, mm = s["sessions"][-1], m["sessions"][-1]
            if mm["gait"] in PERIODIC_OTHER and mm["mean_cm"] > ms["mean_cm"]:
                better += 1
        gaits = [m["sessions"][-1]["gait"] for m in margin]
        md += [
            "## Margin reward, same seeds and settings",
            "",
            f"- last session: {d}",
            f"- mean Cm (m): margin {np.mean([m['sessions'][-1]['mean_cm'] for m in margin]):.4f}"
            f" vs speed {np.mean([s['sessions'][-1]['mean_cm'] for s in speed]):.4f}",
            f"- mean speed (m/s): margin "
            f"{np.mean([m['sessions'][-1]['mean_speed'] for m in margin]):.4f} vs speed "
            f"{np.mean([s['sessions'][-1]['mean_speed'] for s in speed]):.4f}",
            f"- seeds with a slower periodic gait (tetrapod/wave) and higher Cm than the same "
            f"seed's speed-trained gait: {better}/{n}",
            f"- gaits: { {g: gaits.count(g) for g in sorted(set(gaits))} }",
            f"- seeds whose margin-trained gait has the higher Cm, whatever the gait: "
            f"{higher_cm(speed, margin)}/{n}",
            "",
            "Other learning settings, margin against speed trained with the same settings "
            "(seeds with the higher Cm under margin / mean Cm margin vs speed, m):",
            "",
        ]
        out["e2_variants"] = {}
        for label, garic in (
            ("longer horizon, gamma 0.99", {"gamma": 0.99}),
            ("faster GSM, eta 0.02", {"eta": 0.02}),
            ("both", {"gamma": 0.99, "eta": 0.02}),
        ):
            vs = run_set(0.15, 0.1, -0.1, n, 3, garic=garic)
            vm = run_set(0.15, 0.1, -0.1, n, 3, reward="margin", garic=garic)
            out["e2_variants"][label] = {"speed": vs, "margin": vm}
            md.append(
                f"- {label}: {higher_cm(vs, vm)}/{n}; "
                f"{np.mean([m['sessions'][-1]['mean_cm'] for m in vm]):.4f} vs "
                f"{np.mean([m['sessions'][-1]['mean_cm'] for m in vs]):.4f}; margin gaits "
                f"{distribution(vm)}"
            )
        # Cm read with the stability margin: the stability reward, min(Sm, kinematic) / Sd
        stab = run_set(0.15, 0.1, -0.1, n, 3, reward="stability")
        out["e2_stability"] = stab
        sm_better = sum(
            b["sessions"][-1]["gait"] in PERIODIC_OTHER
            and b["sessions"][-1]["mean_sm_margin"] > s["sessions"][-1]["mean_sm_margin"]
            for s, b in zip(speed, stab, strict=True)
        )
        sm_higher = sum(
            b["sessions"][-1]["mean_sm_margin"] > s["sessions"][-1]["mean_sm_margin"]
            for s, b in zip(speed, stab, strict=True)
        )
        md.append(
            f"- stability reward, min(Sm, kinematic margins) / Sd: gaits {distribution(stab)}; "
            f"seeds with the larger such margin than speed-trained {sm_higher}/{n}, of them "
            f"slower periodic gaits {sm_better}/{n}; mean "
            f"{np.mean([b['sessions'][-1]['mean_sm_margin'] for b in stab]):.4f} vs speed "
            f"{np.mean([s['sessions'][-1]['mean_sm_margin'] for s in speed]):.4f} m"
        )
        # longer training: 10 sessions
        s10 = run_set(0.15, 0.1, -0.1, n, 10)
        m10 = run_set(0.15, 0.1, -0.1, n, 10, reward="margin")
        per = [
            sum(
                m["sessions"][k]["mean_cm"] > s["sessions"][k]["mean_cm"]
                for s, m in zip(s10, m10, strict=True)
            )
            for k in range(10)
        ]
        out["e2_ten_sessions_margin_higher"] = per
        md.append(f"- 10 sessions, seeds with the higher Cm under margin, per session: {per}")
        fixed = fixed_gaits_by_stroke()
        out["e2_fixed_by_stroke"] = fixed
        md += [
            "",
            "Fixed gaits at strokes ending at the AEP, mean Cm (m) / speed (m/s) / "
            "min(Sm, kinematic margins) (m), steps 500-2000 (Cm and speed: "
            "`gaitsynth run --controller G --stroke M --json`; all three: "
            "`gaitsynth experiment fig5_2`):",
            "",
            *stroke_table(
                fixed,
                lambda c: f"{c['mean_cm']:.4f} / {c['mean_speed']:.4f} / {c['mean_sm_margin']:.4f}",
            ),
            "",
        ]
    for part, learning in (("e3", True), ("e4", False)):
        if part not in parts:
            continue
        md += [
            "## Thesis Fig. 5.1 parameter sets, 10 sessions, learning "
            + ("on" if learning else "off"),
            "",
            "| set | (alpha, T21, T-2-1) | last session: tripod / other periodic / "
            "irregular / standing | tripod in session 1..10 |",
            "|---|---|---|---|",
        ]
        res = {}
        for key, (a, t21, t_21) in FIG5_1.items():
            rows = run_set(a, t21, t_21, n, 10, learning=learning)
            res[key] = rows
            d = distribution(rows)
            per = [distribution(rows, k)["tripod"] for k in range(10)]
            md.append(
                f"| {key} | ({a}, {t21}, {t_21}) | {d['tripod']} / {d['other periodic']} / "
                f"{d['irregular']} / {d['standing']} | {per} |"
            )
        out[f"{part}_fig5_1"] = res
        md.append("")
    if "e5" in parts:
        rows_s = run_set(0.15, 0.1, -0.1, n, 3, start=TRIPOD)
        rows_m = run_set(0.15, 0.1, -0.1, n, 3, reward="speed-margin", start=TRIPOD)
        out["e5_from_tripod"] = {"speed": rows_s, "speed-margin": rows_m}

        def stat(rows, key):
            v = [r["sessions"][-1][key] for r in rows if r["sessions"][-1][key] is not None]
            return (float(np.mean(v)) if v else float("nan")), len(v)

        md += [
            "## Starting from a tripod: speed vs speed with punishment below Cm 0.05 m",
            "",
            "| reward | mean step length (m) | mean stride (m) | periodic | tripod | mean Cm |",
            "|---|---|---|---|---|---|",
        ]
        for name, rows in (("speed", rows_s), ("speed-margin", rows_m)):
            sl, n_sl = stat(rows, "step_length")
            st, _ = stat(rows, "stride_length")
            per = sum(r["sessions"][-1]["periodic"] for r in rows)
            tri = sum(r["sessions"][-1]["gait"] == "tripod" for r in rows)
            cm = np.mean([r["sessions"][-1]["mean_cm"] for r in rows])
            md.append(
                f"| {name} | {sl:.3f} ({n_sl} seeds) | {st:.3f} | {per}/{n} | {tri}/{n} | "
                f"{cm:.3f} |"
            )
        md.append("")
    if "e6" in parts:
        # what the learnable parameters can reach: each consequent parameter moved alone
        # (all legs alike), learning off, speed reward (with learning off the reward only
        # sets r_hat, hence sigma)
        base = build_rule_base(RobotConfig())
        md += [
            "## What the learnable consequents can reach (learning off, one parameter moved)",
            "",
            "Each row moves one parameter (c, sL, sR) of one consequent label, for every leg, "
            "from its start (Fig. 3.6: centres -2, 0, 2, spreads 2), then walks 3 sessions "
            "x 2000 steps without learning. Last session:",
            "",
            "| label | parameter | value | mean Cm (m) | mean speed (m/s) | tripod / other "
            "periodic / irregular / standing |",
            "|---|---|---|---|---|---|",
        ]
        scan = []
        moves: list[tuple] = [(None, None, None)]
        moves += [(lab, 0, CONSEQUENT_INIT[lab, 0] + d) for lab in range(3) for d in (-1.0, 1.0)]
        moves += [(lab, col, val) for lab in range(3) for col in (1, 2) for val in (1.0, 4.0)]
        for lab, col, val in moves:
            init = CONSEQUENT_INIT.copy()
            if lab is not None:
                init[lab, col] = val
            rb = dataclasses.replace(
                base, rules=dataclasses.replace(base.rules, consequent_init=init)
            )
            rows = run_set(0.15, 0.1, -0.1, n, 3, learning=False, rule_base=rb)
            d = distribution(rows)
            cm = float(np.mean([r["sessions"][-1]["mean_cm"] for r in rows]))
            v = float(np.mean([r["sessions"][-1]["mean_speed"] for r in rows]))
            name = "-" if lab is None else CONSEQUENT_NAMES[lab]
            par = "start" if lab is None else ("c", "sL", "sR")[col]
            scan.append(
                {
                    "label": name,
                    "parameter": par,
                    "value": val,
                    "mean_cm": cm,
                    "mean_speed": v,
                    "last_session": d,
                }
            )
            md.append(
                f"| {name} | {par} | {'' if val is None else val} | {cm:.4f} | {v:.4f} | "
                f"{d['tripod']} / {d['other periodic']} / {d['irregular']} / {d['standing']} |"
            )
        out["e6_consequent_scan"] = scan
        best = max(scan, key=lambda r: r["mean_cm"])
        md += [
            "",
            f"Highest mean Cm: {best['mean_cm']:.4f} m ({best['label']} {best['parameter']} "
            f"{best['value']}); the start gives {scan[0]['mean_cm']:.4f} m.",
            "",
        ]
    out["wall_time_s"] = time.perf_counter() - t0
    md.append(f"Wall time: {out['wall_time_s']:.0f} s.")
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "study.json", json.dumps(out, indent=1, default=float))
    atomic_write_text(args.out / "study.md", "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    sys.exit(main())
