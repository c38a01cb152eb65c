"""Measure the gait synthesizer over many seeds (issue 3's figures; thesis 5.1-5.2).

Usage: python scripts/synthesizer_study.py OUT_DIR [--seeds 20] [--parts e1,e2,e3,e4,e5]

Writes OUT_DIR/study.json and OUT_DIR/study.md.  Every figure is over all seeds;
nothing is picked.  The gait of a session is named over its last 500 steps.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from gaitsynth.analysis import analyse_gait
from gaitsynth.config import RobotConfig
from gaitsynth.controllers.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.garic.agent import GaricConfig
from gaitsynth.patterns import TRIPOD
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


def run_set(alpha, t21, t_21, seeds, sessions, reward="speed", learning=True, start=None):
    g = GaricConfig(alpha=alpha)
    if not learning:
        g = g.model_copy(update={"beta": 0.0, "beta_h": 0.0, "eta": 0.0})
    cfg = SynthesizerConfig(garic=g, swing_threshold=t21, stance_threshold=t_21, reward=reward)
    synth = GaitSynthesizer(RobotConfig(), cfg, list(range(seeds)), start=start)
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
    ap.add_argument("--parts", default="e1,e2,e3,e4,e5")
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
    out["wall_time_s"] = time.perf_counter() - t0
    md.append(f"Wall time: {out['wall_time_s']:.0f} s.")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "study.json").write_text(json.dumps(out, indent=1, default=float))
    (args.out / "study.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    sys.exit(main())
