"""Periodic wave-gait patterns (thesis sections 2.2.3 and 3.2.1, Fig. 2.2 / 3.4).

A pattern is an ordered cycle of leg groups: the legs of a group swing together,
the groups swing one after the other.  Metachronal waves run hind to front on each
side; their overlap gives the family: the one-leg wave gait (six groups, duty
factor 5/6), the tetrapods (three pairs, 2/3) and the tripod (two triples, 1/2).

For any leg count (``metachronal``, ``fixed_gaits``) the same waves are built from the
mounts: the one-leg wave gait of n groups, and the two- and three-group gaits (the
tripod's and the tetrapod's kin) where static stability allows
(docs/decisions/n-legged-gaits.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.robot.config import LEG_NAMES, RobotConfig, side_rows, wave_groups
from gaitsynth.robot.stability import support_geometry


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
        if len({len(g) for g in groups}) > 1:
            return self._unequal_tip_x(robot, groups, q, phi, length)
        x = np.empty(robot.n_legs)
        for p, idx in enumerate(groups):
            if p == q or g_count == 1:
                x[idx] = robot.aep - length + phi * length
            else:
                age = (q - p) % g_count - 1  # whole swings since this group landed
                x[idx] = robot.aep - length + (g_count - 1 - age - phi) / (g_count - 1) * length
        return x

    @staticmethod
    def _unequal_tip_x(
        robot: RobotConfig, groups: list[np.ndarray], q: int, phi: float, length: float
    ) -> np.ndarray:
        """``tip_x`` of groups of unequal sizes k_p, on the velocity law's cycle (eq. 3.39:
        a swing of s_p moves the n - k_p stance legs back d_p = s_p k_p / (n - k_p)): a
        group lifts s_p = W (n - k_p) / n behind the AEP, W = sum d_p, the smallest group
        stepping ``length``; equal groups give the formula of ``tip_x``."""
        n, g_count = robot.n_legs, len(groups)
        k = np.array([len(g) for g in groups], dtype=float)
        s = length * (n - k) / (n - k.min())
        d = s * k / (n - k)
        x = np.empty(n)
        for p, idx in enumerate(groups):
            if p == q:
                x[idx] = robot.aep - s[p] + phi * s[p]
                continue
            since = [(p + j) % g_count for j in range(1, (q - p) % g_count)]
            x[idx] = robot.aep - sum(d[r] for r in since) - phi * d[q]
        return x

    def min_margin(
        self, robot: RobotConfig, samples: int = 41, stroke: float | None = None
    ) -> float:
        """The smallest stability margin Sm (m) of the stance legs alone over the nominal
        cycle (``tip_x`` at ``samples`` swing fractions of every group; negative: the
        CoG leaves the support polygon)."""
        groups = self.group_indices(robot)
        off = robot.foot_xy_offset()
        feet, support = [], []
        for q in range(len(groups)):
            for phi in np.linspace(0.0, 1.0, samples):
                x = self.tip_x(robot, q, phi, stroke)
                feet.append(off + np.stack([x, np.zeros_like(x)], axis=1))
                sup = np.ones(robot.n_legs, bool)
                sup[groups[q]] = False
                support.append(sup)
        geo = support_geometry(np.array(feet), np.array(support))
        return float(geo.stability_margin.min())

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

#: the six-legged gaits' names by their group count; other counts name gaits by it
SIX_LEG_NAMES = {2: "tripod", 3: "tetrapod", 6: "wave"}


def gait_name(robot: RobotConfig, n_groups: int) -> str:
    """The name of a G-group wave gait: the thesis's on the six-legged robot (tripod,
    tetrapod, wave), else ``wave`` for one leg at a time and ``two-group`` or
    ``three-group``."""
    if robot.n_legs == 6 and n_groups in SIX_LEG_NAMES:
        return SIX_LEG_NAMES[n_groups]
    if n_groups == robot.n_legs:
        return "wave"
    return {2: "two-group", 3: "three-group"}.get(n_groups, f"{n_groups}-group")


def metachronal(robot: RobotConfig, n_groups: int, offset: int) -> GaitPattern:
    """A G-group wave gait: on each side a metachronal wave runs hind to front, one group
    a leg (the j-th leg from the rear of a side swings in group j mod G), and the left
    wave lags the right by ``offset`` groups.  On the six-legged robot G = 2, offset 1
    is the tripod, G = 3, offset 1 the tetrapod of Fig. 3.4D, G = 6, offset 3 the wave
    gait (their groups as sets).  ConfigError if a group would be empty."""
    if n_groups < 2:
        raise ConfigError(f"a wave gait has at least 2 groups, got {n_groups}")
    groups = wave_groups(robot, n_groups, offset)
    if any(not g for g in groups):
        raise ConfigError(
            f"a {n_groups}-group wave gait with offset {offset} leaves a group empty on "
            f"{robot.n_legs} legs"
        )
    return GaitPattern(gait_name(robot, n_groups), tuple(tuple(g) for g in groups))


def fixed_gaits(robot: RobotConfig) -> dict[str, GaitPattern]:
    """The fixed wave gaits of a robot, fastest first: the two- and three-group gaits
    that are statically stable (the stance legs hold the CoG strictly inside at every
    phase of the nominal cycle; the three-group gait at the first stable offset), and
    the one-leg wave gait, kept whatever its margin (the slowest: where it is not
    stable, no fixed wave gait is).  The six-legged robot's are ``PATTERNS``."""
    if robot.leg_names == LEG_NAMES and robot.legs == RobotConfig().legs:
        return {p.name: p for p in (TRIPOD, TETRAPOD, WAVE)}
    out: dict[str, GaitPattern] = {}
    right, _ = side_rows(robot)
    for g_count in (2, 3):
        for offset in range(1, g_count):
            try:
                p = metachronal(robot, g_count, offset)
            except ConfigError:
                continue
            if p.min_margin(robot) > 1e-9:
                out[p.name] = p
                break
    out["wave"] = metachronal(robot, robot.n_legs, len(right))
    return out
