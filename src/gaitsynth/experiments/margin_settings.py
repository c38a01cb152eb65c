"""Study: can other learning settings, or longer training, make the margin reward give
more critical margin than the speed reward (thesis 5.2)?"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.learners import synthesizer
from gaitsynth.scoring import distribution
from gaitsynth.synth.training import SessionResult, train

STEPS = 2000  # steps per session

VARIANTS: tuple[tuple[str, dict[str, float]], ...] = (
    ("thesis settings", {}),
    ("longer horizon, gamma 0.99", {"gamma": 0.99}),
    ("faster GSM, eta 0.02", {"eta": 0.02}),
    ("both", {"gamma": 0.99, "eta": 0.02}),
)
LONG = 10  # sessions of the longer training


def _higher(speed: list[list[SessionResult]], margin: list[list[SessionResult]], k: int) -> int:
    """Seeds whose margin-trained session k has a higher mean Cm than speed-trained."""
    return int(sum(m[k].mean_cm > s[k].mean_cm for s, m in zip(speed, margin, strict=True)))


def margin_settings(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    res: dict[str, Any] = {"variants": {}}
    md = [
        f"{seeds} seeds, 3 sessions x {STEPS} steps from random starts; the margin reward "
        "against the speed reward trained with the same settings and seeds (last session, "
        "last 500 steps).",
        "",
        "| settings | seeds with the higher Cm under margin | mean Cm margin / speed (m) | "
        "margin gaits: tripod / other periodic / irregular / standing |",
        "|---|---|---|---|",
    ]
    for label, garic in VARIANTS:
        vs = train(synthesizer(seeds, garic=garic), 3, STEPS)
        vm = train(synthesizer(seeds, reward="margin", garic=garic), 3, STEPS)
        d = distribution(vm)
        x = {
            "garic": garic,
            "margin_cm_higher": _higher(vs, vm, -1),
            "mean_cm_margin": float(np.mean([m[-1].mean_cm for m in vm])),
            "mean_cm_speed": float(np.mean([s[-1].mean_cm for s in vs])),
            "margin_last_session": d,
        }
        res["variants"][label] = x
        md.append(
            f"| {label} | {x['margin_cm_higher']}/{seeds} | {x['mean_cm_margin']:.4f} / "
            f"{x['mean_cm_speed']:.4f} | {d['tripod']} / {d['other periodic']} / "
            f"{d['irregular']} / {d['standing']} |"
        )
    s10 = train(synthesizer(seeds), LONG, STEPS)
    m10 = train(synthesizer(seeds, reward="margin"), LONG, STEPS)
    per = [_higher(s10, m10, k) for k in range(LONG)]
    res["long_training_margin_cm_higher"] = per
    best = max(x["margin_cm_higher"] for x in res["variants"].values())
    md += [
        "",
        f"{LONG} sessions with the thesis settings, seeds with the higher Cm under margin, per "
        f"session: {per}.",
        "",
        f"At most {max(best, *per)}/{seeds} seeds have the higher Cm under the margin reward, "
        "in any setting or session: "
        + (
            "no better than a coin toss, so the margin reward does not shape the gait here."
            if max(best, *per) <= 0.6 * seeds
            else "the margin reward raises the margin in most seeds."
        ),
    ]
    return res, md
