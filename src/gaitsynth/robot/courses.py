"""Courses: one terrain per robot of a batch, so that runs on several courses walk as
one batch (``Simulator(courses=...)``)."""

from __future__ import annotations

import numpy as np

from gaitsynth.robot.terrain import Terrain, highest, track_span


class Courses:
    """One course per robot of a batch: ``height`` and ``max_height`` on (B, ...) arrays
    look robot b up on ``terrains[b]``, with the values its own ``Terrain`` gives, bit
    for bit (the same breakpoint index, counted instead of searched, and the same
    heights), so that runs on several courses walk as one batch."""

    def __init__(self, terrains: tuple[Terrain, ...]) -> None:
        if not terrains:
            raise ValueError("a batch of courses needs at least one terrain")
        self.terrains = tuple(terrains)
        #: each side's breakpoints (B, K), padded with +inf, and heights (B, K + 1)
        self.tables = {side: self._table(side) for side in ("left", "right")}

    def _table(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Breakpoints (B, K) padded with +inf and heights (B, K + 1) of every course."""
        profiles = [t.profile(side) for t in self.terrains]
        k = max(1, max(len(xs) for xs, _ in profiles))
        xs_all = np.full((len(profiles), k), np.inf)
        hs_all = np.zeros((len(profiles), k + 1))
        for b, (xs, hs) in enumerate(profiles):
            xs_all[b, : len(xs)] = xs
            hs_all[b, : len(hs)] = hs
        return xs_all, hs_all

    def _index(self, x: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Each robot's ``searchsorted(xs, x, 'right')`` on its own course (the number of
        its breakpoints <= x), and the robot index broadcast like x."""
        xs, _ = self.tables[side]
        if x.shape[0] != xs.shape[0]:
            raise ValueError(f"{xs.shape[0]} courses, but a batch of {x.shape[0]} robots")
        row = np.arange(xs.shape[0]).reshape(-1, *([1] * (x.ndim - 1)))
        pad = xs.reshape(xs.shape[0], *([1] * (x.ndim - 1)), xs.shape[1])
        return (pad <= x[..., None]).sum(axis=-1), np.broadcast_to(row, x.shape)

    def height(self, x: np.ndarray, left: np.ndarray) -> np.ndarray:
        """Ground height (m) at world x (B, ...) under left (True) or right feet, robot b
        on course b."""
        x = np.asarray(x, dtype=float)
        left = np.broadcast_to(np.asarray(left, dtype=bool), x.shape)
        out = np.empty(x.shape)
        for flag, side in ((True, "left"), (False, "right")):
            idx, row = self._index(x, side)
            h = self.tables[side][1][row, idx]
            out[left == flag] = h[left == flag]
        return out

    def max_height(self, a: np.ndarray, b: np.ndarray, left: np.ndarray) -> np.ndarray:
        """Highest ground (m) over world x in [min(a,b), max(a,b)] on a foot's track,
        robot b on course b (``Terrain.max_height``)."""
        lo, hi, left = track_span(a, b, left)
        out = np.empty(lo.shape)
        for flag, side in ((True, "left"), (False, "right")):
            hs = self.tables[side][1]
            ia, row = self._index(lo, side)
            ib, _ = self._index(hi, side)
            best = highest(lambda i: hs[row, i], ia, ib)  # noqa: B023 (called here)
            out[left == flag] = best[left == flag]
        return out
