"""Courses: one terrain per robot of a batch, so that runs on several courses walk as
one batch (``Simulator(courses=...)``)."""

from __future__ import annotations

import numpy as np

from gaitsynth.robot.terrain import Heightfield, Terrain


def heightfield_tables(grounds: tuple[Heightfield, ...]) -> tuple[np.ndarray, ...]:
    """The heightfields of R courses as one set of padded tables: x edges (R, Kx) and y
    edges (R, Ky) padded with +inf (so a count of edges <= x never reaches a padded
    one), heights (R, Ky + 1, Kx + 1) (course r's own in its corner); Kx, Ky >= 1."""
    kx = max(1, max(g.xs.size for g in grounds))
    ky = max(1, max(g.ys.size for g in grounds))
    xs, ys = np.full((len(grounds), kx), np.inf), np.full((len(grounds), ky), np.inf)
    hs = np.zeros((len(grounds), ky + 1, kx + 1))
    for r, g in enumerate(grounds):
        xs[r, : g.xs.size], ys[r, : g.ys.size] = g.xs, g.ys
        hs[r, : g.ys.size + 1, : g.xs.size + 1] = g.heights
    return xs, ys, hs


class Courses:
    """One course per robot of a batch: ``height`` and ``max_height`` on (B, ...) arrays
    look robot b up on ``terrains[b].ground``, its own values bit for bit; ``tables``
    all the courses' heightfields as the simulator's kernel reads them."""

    def __init__(self, terrains: tuple[Terrain, ...]) -> None:
        if not terrains:
            raise ValueError("a batch of courses needs at least one terrain")
        self.terrains = tuple(terrains)
        #: x edges (B, Kx) and y edges (B, Ky) padded with +inf, heights (B, Ky+1, Kx+1)
        self.tables = heightfield_tables(tuple(t.ground for t in self.terrains))

    def _check(self, x: np.ndarray) -> None:
        if x.shape[:1] != (len(self.terrains),):
            raise ValueError(f"{len(self.terrains)} courses, but a batch of "
                             f"{x.shape[0] if x.ndim else 1} robots")  # fmt: skip

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height (m) at world (x, y) (B, ...), robot b on course b."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        self._check(x)
        return np.stack([t.ground.height(x[b], y[b]) for b, t in enumerate(self.terrains)])

    def max_height(
        self, x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray
    ) -> np.ndarray:
        """Highest ground (m) over the box spanned by world (x0, y0) and (x1, y1) (B, ...),
        robot b on course b (``Heightfield.max_height``)."""
        x0, y0, x1, y1 = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                               for v in (x0, y0, x1, y1)))  # fmt: skip
        self._check(x0)
        return np.stack([t.ground.max_height(x0[b], y0[b], x1[b], y1[b])
                         for b, t in enumerate(self.terrains)])  # fmt: skip
