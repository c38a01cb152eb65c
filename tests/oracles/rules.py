"""NumPy reference of the rule base's label memberships (``rules.leg_memberships_both``),
as arrays over the batch: the kernel's test oracle."""

from __future__ import annotations

import numpy as np

from gaitsynth.synth.rules import PositionLabel


def leg_memberships_both(
    labels: tuple[PositionLabel, ...], tip_x: np.ndarray, mode: np.ndarray, disabled: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Phase-gated and free memberships (B, n, L) of tip x (B, n) to the labels' triangles:
    stance labels match modes -2, -1, 1, swing labels 2, 1, -1; a lost leg matches all."""
    c = np.array([lab.c for lab in labels])
    sl = np.array([lab.s_left for lab in labels])
    sr = np.array([lab.s_right for lab in labels])
    swing_label = np.array([lab.phase == 1 for lab in labels])
    d = np.asarray(tip_x, dtype=float)[..., None] - c
    mu = np.clip(np.where(d < 0, 1.0 + d / sl, 1.0 - d / sr), 0.0, 1.0)  # (B, n, L)
    in_stance = ((mode == -2) | (mode == -1) | (mode == 1))[..., None]
    in_swing = ((mode == 2) | (mode == 1) | (mode == -1))[..., None]
    match = np.where(swing_label, in_swing, in_stance)
    off = disabled[..., None]
    return np.where(off, 1.0, np.where(match, mu, 0.0)), np.where(off, 1.0, mu)
