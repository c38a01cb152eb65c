"""Checkpoints of a gait synthesizer: every learned parameter, its configuration and its
random generators' states in one ``.npz`` file, written atomically."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.errors import ConfigError, FileFormatError
from gaitsynth.fileio import read_npz, save_npz
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig

CHECKPOINT_FORMAT = "gaitsynth-synthesizer/1"


def save_checkpoint(synth: GaitSynthesizer, path: str | Path) -> Path:
    """Every learned parameter, the configuration and a format version, atomically.
    The robots' rewards, thresholds and alpha must be the configuration's (it is what is saved)."""
    cfg = synth.config
    if (
        np.any(synth.swing_threshold != cfg.swing_threshold)
        or np.any(synth.stance_threshold != cfg.stance_threshold)
        or np.any(synth.reward_name != cfg.reward)
        or np.any(synth.alpha != cfg.garic.alpha)
    ):
        raise ValueError("a checkpoint keeps one configuration: these robots' settings differ")
    meta = {
        "format": CHECKPOINT_FORMAT,
        "robot": synth.robot.model_dump(mode="json"),
        "synthesizer": synth.config.model_dump(mode="json"),
        "seeds": synth.seeds,
        # generator states, so that a loaded model continues exactly where it stopped
        "rng_explore": [g.bit_generator.state for g in synth.garic.rngs],
        "rng_start": [g.bit_generator.state for g in synth.start_rngs],
    }
    arrays = dict(synth.garic.state_dict())
    arrays["travel_reserve"] = np.asarray(synth.travel_reserve, dtype=float)
    arrays["stroke"] = np.asarray(synth.stroke, dtype=float)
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
        # checkpoints written before the travel reserve keep the thesis's law (zero)
        reserve = np.asarray(raw.get("travel_reserve", np.zeros(len(seeds))))
        # and those written before the gait stroke step on the full stroke Sd
        stroke = np.asarray(raw.get("stroke", np.full(len(seeds), robot.stroke)))
        rng_explore = list(meta["rng_explore"])
        rng_start = list(meta["rng_start"])
    except (KeyError, ValueError) as exc:
        raise FileFormatError(f"checkpoint {p}: incomplete ({exc})") from None
    for k, v in {**params, "travel_reserve": reserve, "stroke": stroke}.items():
        if not np.issubdtype(np.asarray(v).dtype, np.number) or not np.all(np.isfinite(v)):
            raise FileFormatError(f"checkpoint {p}: parameter {k} has non-finite values")
    if reserve.shape != (len(seeds),) or np.any(reserve < 0):
        raise FileFormatError(f"checkpoint {p}: travel_reserve must be {len(seeds)} values >= 0")
    if stroke.shape != (len(seeds),) or np.any(stroke <= 0) or np.any(stroke > robot.stroke):
        raise FileFormatError(
            f"checkpoint {p}: stroke must be {len(seeds)} values in (0, {robot.stroke:g}] m"
        )
    if member is not None:
        if not 0 <= member < len(seeds):
            raise ConfigError(f"--member must be in 0..{len(seeds) - 1}, got {member}")
        seeds = [seeds[member]]
        params = {k: v[member : member + 1] for k, v in params.items()}
        reserve = reserve[member : member + 1]
        stroke = stroke[member : member + 1]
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
    synth.travel_reserve = reserve.astype(float)
    synth.stroke = stroke.astype(float)
    try:
        synth.garic.load_state_dict(params)
        for g, st in zip(synth.garic.rngs, rng_explore, strict=True):
            g.bit_generator.state = st
        for g, st in zip(synth.start_rngs, rng_start, strict=True):
            g.bit_generator.state = st
    except (ValueError, TypeError, KeyError) as exc:
        raise FileFormatError(f"checkpoint {p}: {exc}") from None
    return synth
