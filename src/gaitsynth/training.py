"""Training the gait synthesizer in sessions, and its checkpoints (thesis section 5.1).

Each session starts the robots from random tip positions with every leg in mode -2
and runs ``steps`` steps; the learned parameters carry over from session to session.
``seeds`` robots train as one batch, each from its own seed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from gaitsynth.analysis import analyse_gait
from gaitsynth.config import RobotConfig, SimulatorConfig
from gaitsynth.controllers.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.errors import ConfigError, FileFormatError
from gaitsynth.fileio import read_npz, save_npz
from gaitsynth.runner import run
from gaitsynth.simulator import Simulator
from gaitsynth.terrain import Terrain, flat_terrain
from gaitsynth.trace import Trace

CHECKPOINT_FORMAT = "gaitsynth-synthesizer/1"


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
    """Run ``sessions`` sessions; returns results[robot][session]."""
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
            name, speed, cm = session_summary(tr, window)
            out[b].append(SessionResult(synth.seeds[b], k, tr, name, speed, cm))
    return out


# ----- checkpoints ------------------------------------------------------------------------
def save_checkpoint(synth: GaitSynthesizer, path: str | Path) -> Path:
    """Every learned parameter, the configuration and a format version, atomically."""
    meta = {
        "format": CHECKPOINT_FORMAT,
        "robot": synth.robot.model_dump(mode="json"),
        "synthesizer": synth.config.model_dump(mode="json"),
        "seeds": synth.seeds,
        # generator states, so that a loaded model continues exactly where it stopped
        "rng_explore": [g.bit_generator.state for g in synth.garic.rngs],
        "rng_start": [g.bit_generator.state for g in synth._start_rngs],
    }
    arrays = dict(synth.garic.state_dict())
    arrays["antecedents"] = np.asarray(synth.rule_base.rules.antecedents)
    arrays["consequent_labels"] = np.asarray(synth.rule_base.rules.consequents)
    arrays["meta"] = np.array(json.dumps(meta))
    return save_npz(path, arrays)


def load_checkpoint(
    path: str | Path, learn: bool = True, explore: bool = True, member: int | None = None
) -> GaitSynthesizer:
    """A synthesizer with the saved parameters (all robots, or only robot ``member``).

    FileFormatError (one line) for a missing, truncated or foreign file."""
    p = Path(path)
    raw = read_npz(p, "checkpoint")
    try:
        meta: dict[str, Any] = json.loads(str(raw["meta"]))
    except (KeyError, ValueError):
        raise FileFormatError(f"checkpoint {p}: not a gaitsynth checkpoint (no metadata)") from None
    if meta.get("format") != CHECKPOINT_FORMAT:
        raise FileFormatError(
            f"checkpoint {p}: format must be {CHECKPOINT_FORMAT!r}, got {meta.get('format')!r}"
        )
    try:
        robot = RobotConfig.model_validate(meta["robot"])
        # checkpoints written before the shorter tripod strokes had full strokes only
        config = SynthesizerConfig.model_validate({"tripod_strokes": (4,), **meta["synthesizer"]})
        seeds = [int(s) for s in meta["seeds"]]
        params = {k: raw[k] for k in ("consequents", "aen_a", "aen_b", "aen_c")}
        rng_explore = list(meta["rng_explore"])
        rng_start = list(meta["rng_start"])
    except (KeyError, ValueError) as exc:
        raise FileFormatError(f"checkpoint {p}: incomplete ({exc})") from None
    if member is not None:
        if not 0 <= member < len(seeds):
            raise ConfigError(f"--member must be in 0..{len(seeds) - 1}, got {member}")
        seeds = [seeds[member]]
        params = {k: v[member : member + 1] for k, v in params.items()}
        rng_explore = rng_explore[member : member + 1]
        rng_start = rng_start[member : member + 1]
    synth = GaitSynthesizer(robot, config, seeds, learn=learn, explore=explore)
    rules = synth.rule_base.rules
    if (
        np.shape(raw.get("antecedents")) != np.shape(rules.antecedents)
        or not np.array_equal(raw["antecedents"], rules.antecedents)
        or not np.array_equal(raw["consequent_labels"], rules.consequents)
    ):
        raise FileFormatError(f"checkpoint {p}: its rule base differs from this version's")
    try:
        synth.garic.load_state_dict(params)
        for g, st in zip(synth.garic.rngs, rng_explore, strict=True):
            g.bit_generator.state = st
        for g, st in zip(synth._start_rngs, rng_start, strict=True):
            g.bit_generator.state = st
    except (ValueError, TypeError, KeyError) as exc:
        raise FileFormatError(f"checkpoint {p}: {exc}") from None
    return synth
