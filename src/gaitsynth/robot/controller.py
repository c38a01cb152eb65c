"""The controller interface.

A controller sees the robots' state (tip positions and velocities in leg frames,
operation modes, contact: the thesis's sensors, section 4.2) and returns, per
robot and leg, the desired operation mode and optionally the task share M that
produced it.  The simulator's physical checks then have the last word.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, fields
from typing import Protocol, runtime_checkable

import numpy as np

from gaitsynth.robot.simulator import HexapodState, Simulator


@dataclass(frozen=True)
class Action:
    """Desired operation modes (B, n) int8, the task shares M (B, n) if any,
    per-robot signals (B,) worth recording (e.g. reward, r_hat), optionally the legs
    (B, n) bool that search for ground when their foot finds none, and optionally the
    travel reserve (B,) m, the critical margin the body keeps while it travels, and the
    gait stroke (B,) m, the part of the working range the legs step in
    (``Simulator.step``), and optionally the body velocity command (B, 3) (vx, vy m/s,
    yaw rate rad/s) the step follows (None: straight ahead, the thesis's walk), and
    optionally the robots (B,) bool whose stalled gait shifts the body on its stance
    legs this step (``Simulator.step``'s ``push``; None: none) and the leg-frame x (B, n)
    its stance feet step back to (``relocate``; NaN or None: none)."""

    modes: np.ndarray
    task_share: np.ndarray | None = None
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    search: np.ndarray | None = None
    travel_reserve: np.ndarray | None = None
    stroke: np.ndarray | None = None
    command: np.ndarray | None = None
    push: np.ndarray | None = None
    relocate: np.ndarray | None = None

    @classmethod
    def made(cls, **values: object) -> Action:
        """``Action(**values)`` with every field given, without the frozen dataclass's
        ``__setattr__`` per field (2.7 -> 1.3 us: a controller makes one every step)."""
        if values.keys() != _ACTION_FIELDS:
            raise TypeError(f"Action.made needs every field: {sorted(_ACTION_FIELDS)}")
        out = object.__new__(cls)
        out.__dict__.update(values)
        return out


_ACTION_FIELDS = {f.name for f in fields(Action)}


@functools.lru_cache(maxsize=8)
def every_leg(shape: tuple[int, int]) -> np.ndarray:
    """(B, n) True: every leg's request (``Action.search``), read only and shared by the
    steps that make it (the simulator only reads it)."""
    out = np.ones(shape, bool)
    out.flags.writeable = False
    return out


@runtime_checkable
class Controller(Protocol):
    """What the simulator loop needs from a gait controller."""

    name: str

    def initial_tip_x(self, sim: Simulator, batch: int, rng: np.random.Generator) -> np.ndarray:
        """(B, n) leg-frame tip x to start from."""
        ...

    def reset(self, sim: Simulator, state: HexapodState) -> None:
        """Prepare for a run that starts in ``state``."""
        ...

    def act(self, state: HexapodState) -> Action:
        """Desired modes for the coming step."""
        ...
