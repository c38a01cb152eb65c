"""What the experiments share: building synthesizers, naming outcomes, averaging."""

from __future__ import annotations

from typing import Any

import numpy as np

from gaitsynth.analysis import analyse_gait
from gaitsynth.gaits.patterns import GaitPattern
from gaitsynth.garic.agent import GaricConfig
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.rules import GaitRuleBase
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import SessionResult

OUTCOMES = ("tripod", "other periodic", "irregular", "standing")


def outcome(name: str) -> str:
    """A gait's name as one of ``OUTCOMES``."""
    return {"tripod": "tripod", "tetrapod": "other periodic", "wave": "other periodic"}.get(
        name, name
    )


def garic_config(
    alpha: float = 0.15, learning: bool = True, garic: dict[str, Any] | None = None
) -> GaricConfig:
    """The GARIC settings of ``synthesizer``: the thesis's, alpha given, ``garic``
    overriding; ``learning=False`` sets every learning rate to zero."""
    g = GaricConfig(**{"alpha": alpha, **(garic or {})})
    if not learning:
        g = g.model_copy(update={"beta": 0.0, "beta_h": 0.0, "eta": 0.0})
    return g


def synthesizer(
    seeds: int,
    alpha: float = 0.15,
    t21: float = 0.1,
    t_21: float = -0.1,
    reward: str = "speed",
    learning: bool = True,
    start: GaitPattern | None = None,
    garic: dict[str, Any] | None = None,
    rule_base: GaitRuleBase | None = None,
    first_seed: int = 0,
    lift: str = "joint",
    lift_margin: float = 0.0,
) -> GaitSynthesizer:
    """``seeds`` gait synthesizers (seeds first_seed, first_seed + 1, ...) with the
    thesis's settings unless given; ``learning=False`` sets every learning rate to zero;
    ``garic`` overrides GARIC settings; ``lift``, ``lift_margin`` (m): SynthesizerConfig's."""
    g = garic_config(alpha, learning, garic)
    cfg = SynthesizerConfig(
        garic=g,
        swing_threshold=t21,
        stance_threshold=t_21,
        reward=reward,
        lift=lift,
        lift_margin=lift_margin,
    )
    seed_list = list(range(first_seed, first_seed + seeds))
    return GaitSynthesizer(RobotConfig(), cfg, seed_list, rule_base, start=start)


def distribution(results: list[list[SessionResult]], session: int = -1) -> dict[str, int]:
    """How many seeds end a session (default: the last) in each of ``OUTCOMES``."""
    d = dict.fromkeys(OUTCOMES, 0)
    for runs in results:
        d[outcome(runs[session].gait)] += 1
    return d


def step_length(tr) -> float | None:
    """Mean step length (m) over the legs in the last 500 steps of a trace."""
    rep = analyse_gait(tr, start=max(0, tr.steps - 500))
    v = [x for x in rep.step_length.values() if x is not None]
    return float(np.mean(v)) if v else None


def mean_of(values) -> float | None:
    """Mean of the values that are not None; None when there are none."""
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None
