"""The MuJoCo ground as ``gaitsynth.physics.mjcf`` built it before the heightfield
(session 28): each track's profile as boxes, the left track's first. Course-of-tracks
models must keep these geoms to the character."""

from __future__ import annotations

import numpy as np

from gaitsynth.physics.mjcf import APRON, GROUND_BOTTOM, HALF_WIDTH
from gaitsynth.robot.terrain import Terrain


def _f(v: float) -> str:
    return f"{v:.6g}"


def _vec(*v: float) -> str:
    return " ".join(_f(x) for x in v)


def track_boxes(terrain: Terrain, rf: float) -> list[str]:
    out = []
    for side, y0 in (("left", HALF_WIDTH / 2), ("right", -HALF_WIDTH / 2)):
        xs, hs = terrain.profile(side)
        edges = np.concatenate([[-APRON], xs, [terrain.length + APRON]])
        for k in range(len(edges) - 1):
            a, b = float(edges[k]), float(edges[k + 1])
            if b <= a:
                continue
            top = float(hs[k]) - rf
            cz, hz = (top + GROUND_BOTTOM) / 2, (top - GROUND_BOTTOM) / 2
            out.append(
                f'<geom name="ground_{side}_{k}" type="box" pos="{_vec((a + b) / 2, y0, cz)}" '
                f'size="{_vec((b - a) / 2, HALF_WIDTH / 2, hz)}" rgba="0.72 0.68 0.6 1" '
                'contype="1" conaffinity="1" condim="3"/>'
            )
    return out
