"""Training the gait synthesizer in sessions (thesis section 5.1).

Each session starts the robots from random tip positions with every leg in mode -2
and runs ``steps`` steps; the learned parameters carry over from session to session.
``seeds`` robots train as one batch, each from its own seed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from tqdm.auto import tqdm

from gaitsynth.analysis import analyse_gait
from gaitsynth.errors import ConfigError
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import Terrain, flat_terrain
from gaitsynth.runner import run
from gaitsynth.synth.synthesizer import GaitSynthesizer
from gaitsynth.trace import Trace


@dataclass(frozen=True)
class SessionResult:
    """One robot's session: its trace and the gait over the last ``window`` steps."""

    seed: int
    session: int
    trace: Trace
    gait: str
    mean_speed: float
    mean_cm: float


def session_summary(trace: Trace, window: int) -> tuple[str, float, float]:
    start = max(0, trace.steps - window)
    name = analyse_gait(trace, start=start).name
    return name, float(np.mean(trace.speed[start:])), float(np.mean(trace.cm[start:]))


def train(
    synth: GaitSynthesizer,
    sessions: int,
    steps: int,
    *,
    terrain: Terrain | None = None,
    sim_config: SimulatorConfig | None = None,
    window: int = 500,
    progress: bool = False,
) -> list[list[SessionResult]]:
    """Run ``sessions`` sessions; returns ``results[robot][session]``."""
    if sessions < 1:
        raise ConfigError(f"sessions must be >= 1, got {sessions}")
    if steps < 1:
        raise ConfigError(f"steps must be >= 1, got {steps}")
    sim = Simulator(
        robot=synth.robot, config=sim_config or SimulatorConfig(), terrain=terrain or flat_terrain()
    )
    out: list[list[SessionResult]] = [[] for _ in synth.seeds]
    bar = tqdm(range(sessions), desc="training", unit="session", disable=not progress)
    for k in bar:
        res = run(
            sim,
            synth,
            steps,
            batch=len(synth.seeds),
            extra_config={"session": k, "synthesizer": synth.config.model_dump(mode="json")},
        )
        for b, tr in enumerate(res.traces):
            own = synth.config_of(b)
            if own is not synth.config:  # a merged batch: the robot's own settings
                tr = replace(tr, config={**tr.config, "synthesizer": own.model_dump(mode="json")})
            name, speed, cm = session_summary(tr, window)
            out[b].append(SessionResult(synth.seeds[b], k, tr, name, speed, cm))
    return out
