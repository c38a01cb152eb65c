"""What a controller may ask of the body's travel besides the modes (ours): a travel
reserve, the critical margin the body keeps while it travels, and a gait stroke, the
centred part of the working range the legs step in (``Simulator.step``)."""

from __future__ import annotations

import numpy as np

from gaitsynth.robot.config import RobotConfig


def check_reserve(reserve: np.ndarray, batch: int) -> np.ndarray:
    """The travel reserve (B,) m as floats; ValueError unless finite and >= 0."""
    reserve = np.asarray(reserve, dtype=float)
    if reserve.shape != (batch,):
        raise ValueError(f"travel reserve of shape ({batch},) expected, got {reserve.shape}")
    if not np.all(np.isfinite(reserve) & (reserve >= 0)):
        raise ValueError("the travel reserve must be finite and >= 0 (m)")
    return reserve


def check_stroke(stroke: np.ndarray, batch: int, sd: float) -> np.ndarray:
    """The gait stroke (B,) m as floats; ValueError unless each is in (0, Sd]."""
    stroke = np.asarray(stroke, dtype=float)
    if stroke.shape != (batch,):
        raise ValueError(f"gait stroke of shape ({batch},) expected, got {stroke.shape}")
    if not np.all(np.isfinite(stroke) & (stroke > 0) & (stroke <= sd)):
        raise ValueError(f"the gait stroke must be in (0, Sd = {sd:g}] (m)")
    return stroke


def stroke_window(robot: RobotConfig, stroke: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(PEP', AEP') (B, 1) each, m: the gait strokes ``stroke`` (B,) centred in the legs'
    working range [PEP, AEP]."""
    mid, half = (robot.aep + robot.pep) / 2, np.asarray(stroke, dtype=float)[:, None] / 2
    return mid - half, mid + half


def onto_stroke(robot: RobotConfig, x: np.ndarray, stroke: np.ndarray) -> np.ndarray:
    """Leg-frame x (B, n) in [PEP, AEP] scaled about the middle onto each robot's gait
    stroke (B,) m: [PEP, AEP] -> [PEP', AEP']."""
    mid = (robot.aep + robot.pep) / 2
    return mid + (x - mid) * (np.asarray(stroke, dtype=float) / robot.stroke)[:, None]


def from_stroke(robot: RobotConfig, x: np.ndarray, stroke: np.ndarray) -> np.ndarray:
    """The inverse of ``onto_stroke``, clipped to [PEP, AEP]: [PEP', AEP'] -> [PEP, AEP]."""
    mid = (robot.aep + robot.pep) / 2
    scale = (robot.stroke / np.asarray(stroke, dtype=float))[:, None]
    return np.clip(mid + (x - mid) * scale, robot.pep, robot.aep)
