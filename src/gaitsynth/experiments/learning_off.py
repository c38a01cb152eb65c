"""Study: does the learning change the gait? The thesis's Fig. 5.1 settings over 10
sessions, once with learning on and once with every learning rate at zero (same seeds,
same random starts)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.experiments.fig5_1 import FIG5_1
from gaitsynth.learners import synthesizer
from gaitsynth.scoring import distribution
from gaitsynth.synth.training import train

STEPS = 2000  # steps per session

SESSIONS = 10


def learning_off(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    res: dict[str, Any] = {}
    md = [
        f"Speed reward, {seeds} seeds (0..{seeds - 1}), {SESSIONS} sessions x {STEPS} steps "
        "from random starts; the same seeds and starts with learning on and off. The gait of a "
        "session is named over its last 500 steps.",
    ]
    for label, learning in (("on", True), ("off", False)):
        md += [
            "",
            f"Learning {label}:",
            "",
            "| set | (alpha, T21, T-2-1) | last session: tripod / other periodic / "
            f"irregular / standing | tripod in session 1..{SESSIONS} |",
            "|---|---|---|---|",
        ]
        res[label] = {}
        for key, (a, t21, t_21) in FIG5_1.items():
            r = train(synthesizer(seeds, a, t21, t_21, learning=learning), SESSIONS, STEPS)
            d = distribution(r)
            per = [distribution(r, k)["tripod"] for k in range(SESSIONS)]
            res[label][key] = {
                "params": [a, t21, t_21],
                "last_session": d,
                "tripod_per_session": per,
                "mean_speed": float(np.mean([x[-1].mean_speed for x in r])),
                "mean_cm": float(np.mean([x[-1].mean_cm for x in r])),
            }
            md.append(
                f"| {key} | ({a}, {t21}, {t_21}) | {d['tripod']} / {d['other periodic']} / "
                f"{d['irregular']} / {d['standing']} | {per} |"
            )
    on, off = res["on"], res["off"]
    tri_on = {k: on[k]["last_session"]["tripod"] for k in FIG5_1}
    tri_off = {k: off[k]["last_session"]["tripod"] for k in FIG5_1}
    more = [k for k in FIG5_1 if tri_on[k] > tri_off[k]]
    fewer = [k for k in FIG5_1 if tri_on[k] < tri_off[k]]
    mean_on = float(np.mean([np.mean(on[k]["tripod_per_session"]) for k in FIG5_1]))
    mean_off = float(np.mean([np.mean(off[k]["tripod_per_session"]) for k in FIG5_1]))
    res["sets_more_tripods_with_learning"] = more
    res["sets_fewer_tripods_with_learning"] = fewer
    res["mean_tripods_per_session"] = {"on": mean_on, "off": mean_off}
    md += [
        "",
        f"Sets with more tripods in the last session with learning on: "
        f"{', '.join(more) or 'none'}; with fewer: {', '.join(fewer) or 'none'}. Tripods per "
        f"session, mean over the sets and sessions: {mean_on:.1f} with learning on, "
        f"{mean_off:.1f} with learning off (of {seeds}). "
        + (
            "The rule base, not the learning, decides the gait here."
            if abs(mean_on - mean_off) < 0.1 * seeds
            else "The learning changes how often a tripod emerges."
        ),
    ]
    return res, md
