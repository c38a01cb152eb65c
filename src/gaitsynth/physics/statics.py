"""Static joint torques of a measured pose (section 3.1): the loaded feet carrying the
robot's weight without internal forces (``dynamics.distribute``), plus the links' own
weight in every leg (eq. 3.37 with q'' = q' = 0).

Two users: ``gaitsynth dynamics``'s torque check predicts MuJoCo's servo torques with
``static_torques``; the walks add ``servo_feedforward`` to the position servos'
command, so that a stance leg carries its share of the weight without the servo's
static error (without it the body sits 6-7 mm under its planned height, and a
descending foot 1 cm above the ground in the plan is sensed touching a step early)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numba
import numpy as np

from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.physics.dynamics import (
    G,
    LinkMasses,
    distribute,
    joint_torques,
    leg_gravity_torques,
    link_points,
)
from gaitsynth.robot.config import RobotConfig


class PhysicsWorld(Protocol):
    """What the statics read of a MuJoCo world (``physics.walk.PhysicsWorld``): its data,
    the legs' joint addresses (n, 3) in qpos, the torso's body id, the leg frames'
    origins (n, 3) in the body frame (``leg_origins``) and the legs' sides (n,), +1.0
    left, -1.0 right."""

    data: Any
    qadr: np.ndarray
    torso: int
    leg_origin: np.ndarray
    side: np.ndarray


def joint_state(world: PhysicsWorld) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Measured joint angles (n, 3), body rotation (3, 3), body position (3,)."""
    d = world.data
    q = d.qpos[world.qadr.ravel()].reshape(-1, 3)
    return q, d.xmat[world.torso].reshape(3, 3).copy(), d.xpos[world.torso].copy()


def leg_origins(robot: RobotConfig) -> np.ndarray:
    """(n, 3) body-frame position of each leg frame's origin (working-space centre), m."""
    return np.concatenate(
        [robot.foot_xy_offset(), np.full((robot.n_legs, 1), -robot.hip_height)], 1
    )


def feet_and_cog(
    robot: RobotConfig,
    q: np.ndarray,
    rot: np.ndarray,
    pos: np.ndarray,
    links: LinkMasses,
    p: PhysicsConfig,
    points: tuple[np.ndarray, np.ndarray] | None = None,
    origin: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Feet (n, 3) relative to the whole robot's CoG in world axes, that CoG, and the
    total mass, from our kinematics and the measured pose; ``points``:
    ``dynamics.link_points(..., tip=True)`` where the caller has them, ``origin``:
    ``leg_origins``."""
    origin = leg_origins(robot) if origin is None else origin
    pts = (link_points(robot, q, links, tip=True) if points is None else points)[0]
    # every point in world axes about the body at once (one product: the bits of a
    # product per link), then the weighted sum and the feet about the CoG compiled
    turned = (pts + origin) @ np.asarray(rot).T
    feet = np.empty(origin.shape)
    cog = np.empty(3)
    masses = np.array(links.masses)
    total = _cog_jit(turned, np.asarray(pos, dtype=float), masses, float(p.body_mass),
                     float(robot.n_legs), feet, cog)  # fmt: skip
    return feet, cog, total


@numba.njit(cache=True)
def _cog_jit(turned, pos, masses, body_mass, n_legs, feet, cog):  # noqa: ANN001, ANN202
    """The CoG (into ``cog`` (3,)) and total mass (returned) of the body at ``pos`` (3,)
    and the K links whose points about the body in world axes are turned[:K] (K + 1,
    n, 3), each link's n points summed in order, the links' moments added in order;
    the feet (into ``feet`` (n, 3)): turned[K] + pos - cog."""
    k = masses.size
    total = body_mass
    m0, m1, m2 = body_mass * pos[0], body_mass * pos[1], body_mass * pos[2]
    for c in range(k):
        total += masses[c] * n_legs
        s0, s1, s2 = turned[c, 0, 0] + pos[0], turned[c, 0, 1] + pos[1], turned[c, 0, 2] + pos[2]
        for i in range(1, turned.shape[1]):
            s0 += turned[c, i, 0] + pos[0]
            s1 += turned[c, i, 1] + pos[1]
            s2 += turned[c, i, 2] + pos[2]
        m0, m1, m2 = m0 + masses[c] * s0, m1 + masses[c] * s1, m2 + masses[c] * s2
    cog[0], cog[1], cog[2] = m0 / total, m1 / total, m2 / total
    for i in range(feet.shape[0]):
        for j in range(3):
            feet[i, j] = turned[k, i, j] + pos[j] - cog[j]
    return total


@dataclass(frozen=True)
class MeasuredPose:
    """What the static torques read of one measured pose."""

    q: np.ndarray  #: (n, 3) joint angles, rad
    rot: np.ndarray  #: (3, 3) body rotation, body -> world
    feet: np.ndarray  #: (n, 3) feet relative to the robot's CoG, world axes, m
    mass: float  #: the whole robot's, kg
    jac: np.ndarray  #: (n, 3, 3) leg Jacobians
    gravity: np.ndarray  #: (n, 3) joint torques holding the links, N m

    @classmethod
    def of(cls, robot: RobotConfig, world: PhysicsWorld, links: LinkMasses,
           p: PhysicsConfig) -> MeasuredPose:  # fmt: skip
        q, rot, pos = joint_state(world)
        points = link_points(robot, q, links, tip=True, side=world.side)
        feet, _, mass = feet_and_cog(robot, q, rot, pos, links, p, points, world.leg_origin)
        return cls(q, rot, feet, mass, points[1][len(links.masses)],
                   leg_gravity_torques(robot, q, links, rot, points))  # fmt: skip

    def torques(self, robot: RobotConfig, links: LinkMasses, forces: np.ndarray) -> np.ndarray:
        return joint_torques(robot, self.q, forces, links, self.rot, self.jac, self.gravity)

    def weight_forces(self, loaded: np.ndarray) -> np.ndarray | None:
        """Foot forces (n, 3), N, world axes: the ``loaded`` feet carrying the robot's
        weight without internal forces; None where fewer than three feet, or feet in a
        line, carry it (no static balance)."""
        if np.count_nonzero(loaded) < 3:
            return None
        forces = np.zeros((len(loaded), 3))
        try:
            forces[loaded] = distribute(self.feet[loaded], np.array([0, 0, self.mass * G, 0, 0, 0]))
        except ValueError:  # the loaded feet in a line
            return None
        return forces


def static_torques(robot: RobotConfig, pose: MeasuredPose, links: LinkMasses,
                   loaded: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """Joint torques (n, 3), N m, of the pose with the ``loaded`` (n,) feet carrying the
    robot's weight without internal forces (links' weight in every leg); None where
    they cannot (``MeasuredPose.weight_forces``)."""
    forces = pose.weight_forces(loaded)
    return None if forces is None else pose.torques(robot, links, forces)


def servo_feedforward(robot: RobotConfig, pose: MeasuredPose, links: LinkMasses,
                      loaded: np.ndarray) -> np.ndarray:  # fmt: skip
    """Joint torques (n, 3), N m, for the servos to add: ``static_torques`` where the
    loaded feet hold the weight pushing on the ground (every normal force >= 0, i.e.
    the CoG over their support polygon), else the links' weight alone (a foot cannot
    pull, and a distribution that asks it to would throw the body)."""
    forces = pose.weight_forces(loaded)
    if forces is None or np.any(forces[loaded, 2] < 0.0):
        return pose.gravity
    return pose.torques(robot, links, forces)
