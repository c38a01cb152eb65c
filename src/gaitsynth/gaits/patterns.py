"""Periodic wave-gait patterns (thesis sections 2.2.3 and 3.2.1, Fig. 2.2 / 3.4).

A pattern is an ordered cycle of leg groups: the legs of a group swing together,
the groups swing one after the other.  Metachronal waves run hind to front on each
side; their overlap gives the family: the one-leg wave gait (six groups, duty
factor 5/6), the tetrapods (three pairs, 2/3) and the tripod (two triples, 1/2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.robot.config import RobotConfig


@dataclass(frozen=True)
class GaitPattern:
    """An ordered cycle of leg groups that swing together (leg names)."""

    name: str
    groups: tuple[tuple[str, ...], ...]

    def __post_init__(self) -> None:
        legs = [leg for g in self.groups for leg in g]
        if len(set(legs)) != len(legs):
            raise ConfigError(f"gait pattern {self.name!r}: a leg appears in two groups")
        if not self.groups or any(not g for g in self.groups):
            raise ConfigError(f"gait pattern {self.name!r}: empty group")

    @property
    def duty_factor(self) -> float:
        """Nominal stance fraction of the cycle, (G - 1) / G for G equal groups."""
        g = len(self.groups)
        return (g - 1) / g

    def group_indices(self, robot: RobotConfig) -> list[np.ndarray]:
        missing = {leg for g in self.groups for leg in g} ^ set(robot.leg_names)
        if missing:
            raise ConfigError(
                f"gait pattern {self.name!r} does not cover the robot's legs: {sorted(missing)}"
            )
        return [np.array([robot.leg_index(leg) for leg in g]) for g in self.groups]

    def tip_x(
        self, robot: RobotConfig, q: int, phi: float, stroke: float | None = None
    ) -> np.ndarray:
        """(n,) nominal leg-frame tip x while group q swings, at swing fraction phi in
        [0, 1], for a stroke of ``stroke`` m (default Sd) that ends at the AEP: the
        swinging group runs from AEP - stroke to the AEP, a group that landed k swings
        ago is stroke (k + phi) / (G - 1) behind the AEP."""
        length = robot.stroke if stroke is None else float(stroke)
        if not 0 < length <= robot.stroke + 1e-12:
            raise ConfigError(f"stroke must be in (0, Sd = {robot.stroke:g}] m, got {length:g}")
        groups = self.group_indices(robot)
        g_count = len(groups)
        x = np.empty(robot.n_legs)
        for p, idx in enumerate(groups):
            if p == q or g_count == 1:
                x[idx] = robot.aep - length + phi * length
            else:
                age = (q - p) % g_count - 1  # whole swings since this group landed
                x[idx] = robot.aep - length + (g_count - 1 - age - phi) / (g_count - 1) * length
        return x

    def initial_tip_x(self, robot: RobotConfig, stroke: float | None = None) -> np.ndarray:
        """(n,) leg-frame tip x at the start of a cycle of stroke ``stroke`` m (default
        Sd): group 0 at AEP - stroke about to lift, group g at AEP - stroke + g stroke /
        (G - 1), the group that landed last at the AEP.  Under the velocity law (eq. 3.39)
        a fixed gait keeps the stroke it starts with."""
        return self.tip_x(robot, 0, 0.0, stroke)


TRIPOD = GaitPattern("tripod", (("R1", "L2", "R3"), ("L1", "R2", "L3")))
#: the tetrapod of thesis Fig. 3.4D: pairs R3+L1, R2+L3, R1+L2, swinging in that order
TETRAPOD = GaitPattern("tetrapod", (("R3", "L1"), ("R2", "L3"), ("R1", "L2")))
#: one-leg wave gait: a metachronal wave hind to front on the right, then on the left
WAVE = GaitPattern("wave", (("R3",), ("R2",), ("R1",), ("L3",), ("L2",), ("L1",)))

PATTERNS: dict[str, GaitPattern] = {p.name: p for p in (TRIPOD, TETRAPOD, WAVE)}
