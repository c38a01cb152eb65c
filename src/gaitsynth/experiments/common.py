"""What the experiments share: building synthesizers, naming outcomes, averaging."""

from __future__ import annotations

import numpy as np

from gaitsynth.analysis import analyse_gait


def step_length(tr) -> float | None:
    """Mean step length (m) over the legs in the last 500 steps of a trace."""
    rep = analyse_gait(tr, start=max(0, tr.steps - 500))
    v = [x for x in rep.step_length.values() if x is not None]
    return float(np.mean(v)) if v else None


def mean_of(values) -> float | None:
    """Mean of the values that are not None; None when there are none."""
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None
