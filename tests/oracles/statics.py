"""References in NumPy and plain Python for the physics walk's kernels: a leg point's
position and Jacobian (``gaitsynth.physics.dynamics._points_jit``) and the foot switches
read from MuJoCo's contacts (``gaitsynth.physics.walk._read_contacts``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from gaitsynth.robot.config import RobotConfig


def point(robot: RobotConfig, q: np.ndarray, a1: float, a2: float,
          a3: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Position (..., n, 3) and Jacobian (..., n, 3, 3) of the point at reach a1 + a2 cos
    q2 + a3 cos(q2 + q3), height a2 sin q2 + a3 sin(q2 + q3) from the coxa joint, one
    NumPy operation at a time."""
    side = robot.sides().astype(float)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    s1, c1 = np.sin(q1), np.cos(q1)
    r = a1 + a2 * np.cos(q2) + a3 * np.cos(q2 + q3)
    h = a2 * np.sin(q2) + a3 * np.sin(q2 + q3)
    dr2 = -a2 * np.sin(q2) - a3 * np.sin(q2 + q3)
    dr3 = -a3 * np.sin(q2 + q3)
    pos = np.stack([s1 * r, side * (c1 * r - robot.foot_spread), h + robot.hip_height], -1)
    zero = np.zeros_like(q1)
    jac = np.stack([
        np.stack([c1 * r, s1 * dr2, s1 * dr3], -1),
        np.stack([-side * s1 * r, side * c1 * dr2, side * c1 * dr3], -1),
        np.stack([zero, a2 * np.cos(q2) + a3 * np.cos(q2 + q3), a3 * np.cos(q2 + q3)], -1),
    ], -2)  # fmt: skip
    return pos, jac


def contacts(world: Any, touching: np.ndarray) -> tuple[np.ndarray, bool, np.ndarray]:
    """``PhysicsWorld.contacts(touching)`` and the ``touch`` it leaves, as a loop over
    MuJoCo's contact structs in Python."""
    d = world.data
    feet = d.site_xpos[world.tip_site]
    dist = feet[:, 2] - world.sim.terrain.ground.height(feet[:, 0], feet[:, 1])
    body_down = False
    for c in d.contact[: d.ncon] if d.ncon else ():
        g1, g2 = int(c.geom1), int(c.geom2)
        other = g2 if world.ground[g1] else g1 if world.ground[g2] else -1
        if other < 0:
            continue
        body_down |= other == world.torso_geom
        hit = np.flatnonzero(world.foot == other)
        if hit.size:
            dist[hit[0]] = min(dist[hit[0]], float(c.dist))
    on = dist <= world.p.contact_tolerance
    touch = on.copy()
    on |= touching & (dist <= world.p.contact_release)
    return on, body_down, touch
