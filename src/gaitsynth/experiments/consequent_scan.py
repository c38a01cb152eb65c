"""Study: what the learnable consequents can reach at all. Each row moves one parameter
(c, sL or sR) of one consequent label, for every leg alike, from its start (thesis
Fig. 3.6: centres -2, 0, 2, spreads 2), then walks without learning."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.learners import synthesizer
from gaitsynth.robot.config import RobotConfig
from gaitsynth.scoring import distribution
from gaitsynth.synth.rules import CONSEQUENT_INIT, CONSEQUENT_NAMES, build_rule_base
from gaitsynth.synth.training import train

STEPS = 2000  # steps per session


def moves() -> list[tuple[int | None, int | None, float | None]]:
    """(label, column, value) of each row; the first row is the start."""
    out: list[tuple[int | None, int | None, float | None]] = [(None, None, None)]
    out += [(lab, 0, float(CONSEQUENT_INIT[lab, 0] + d)) for lab in range(3) for d in (-1.0, 1.0)]
    out += [(lab, col, val) for lab in range(3) for col in (1, 2) for val in (1.0, 4.0)]
    return out


def consequent_scan(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    base = build_rule_base(RobotConfig())
    md = [
        f"Speed reward, {seeds} seeds, learning off (the reward sets only r_hat, hence the "
        f"exploration), 3 sessions x {STEPS} steps from random starts; last session:",
        "",
        "| label | parameter | value | mean Cm (m) | mean speed (m/s) | tripod / other "
        "periodic / irregular / standing |",
        "|---|---|---|---|---|---|",
    ]
    scan: list[dict[str, Any]] = []
    for lab, col, val in moves():
        init = CONSEQUENT_INIT.copy()
        if lab is not None:
            init[lab, col] = val
        rb = dataclasses.replace(base, rules=dataclasses.replace(base.rules, consequent_init=init))
        r = train(synthesizer(seeds, learning=False, rule_base=rb), 3, STEPS)
        d = distribution(r)
        cm = float(np.mean([x[-1].mean_cm for x in r]))
        v = float(np.mean([x[-1].mean_speed for x in r]))
        name = "-" if lab is None else CONSEQUENT_NAMES[lab]
        par = "start" if col is None else ("c", "sL", "sR")[col]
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
    best = max(scan, key=lambda x: x["mean_cm"])
    most_other = max(x["last_session"]["other periodic"] for x in scan)
    md += [
        "",
        f"Highest mean Cm: {best['mean_cm']:.4f} m ({best['label']} {best['parameter']} "
        f"{best['value']}); the start gives {scan[0]['mean_cm']:.4f} m. No setting gives a "
        f"slower periodic gait (tetrapod or wave) in more than {most_other}/{seeds} seeds.",
    ]
    return {"scan": scan}, md
