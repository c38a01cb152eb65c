"""Thesis section 3.1 in code: legged support as grasping.

Frames: world Cw (z up), body CB at the CoG; every vector here is in world axes with
its origin at the CoG unless said. Contact model: point contact with friction, so the
basis B_i of each foot is the 3 x 3 identity and a foot force is a 3-vector.

* ``grasp_map`` G (6 x 3k): the body wrench [f; tau] of foot forces F = [F_1..F_k] is
  G F (the thesis's eq. 3.28, -G_T F_T = [f; tau], with F_T the forces of the body on
  the legs, i.e. -F).
* ``distribute`` F = G^+ w: the foot forces that give the wrench w with no internal
  forces (the minimum-norm solution is orthogonal to null(G), which holds exactly the
  internal forces that squeeze the feet against each other).
* ``leg_jacobian`` J(q) (3 x 3 per leg): tip velocity = J q' (eq. 3.20's J_leg).
* ``joint_torques``: the joint torques of a stance leg in static balance with its foot
  force and its links' weights, tau = -J^T F_foot + sum_c J_c^T m_c g (eq. 3.37 with
  q'' = q' = 0), and ``computed_torque``: eq. 3.38's law with the PD-corrected desired
  body acceleration of eq. 3.36 (the legs' own inertia neglected: 0.6 kg a leg)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.robot.config import RobotConfig

G = 9.81  #: gravity, m/s^2


def skew(p: np.ndarray) -> np.ndarray:
    """(..., 3, 3) cross-product matrices: skew(p) @ f = p x f."""
    p = np.asarray(p, dtype=float)
    z = np.zeros(p.shape[:-1])
    return np.stack([
        np.stack([z, -p[..., 2], p[..., 1]], -1),
        np.stack([p[..., 2], z, -p[..., 0]], -1),
        np.stack([-p[..., 1], p[..., 0], z], -1),
    ], -2)  # fmt: skip


def grasp_map(feet: np.ndarray) -> np.ndarray:
    """G (6, 3k) of k foot positions (k, 3) relative to the CoG, m: wrench = G @ F."""
    feet = np.asarray(feet, dtype=float)
    k = feet.shape[0]
    top = np.tile(np.eye(3), (1, k))
    bottom = np.concatenate(list(skew(feet)), axis=1) if k else np.zeros((3, 0))
    return np.concatenate([top, bottom], axis=0)


def distribute(feet: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """Foot forces (k, 3), N, giving ``wrench`` (6,) [force N; moment N m about the CoG]
    with no internal forces: F = G^+ w. ValueError with fewer than three feet in a line
    (G of rank < 6 cannot balance a general wrench)."""
    g = grasp_map(feet)
    if np.linalg.matrix_rank(g) < 6:
        raise ValueError(f"{len(feet)} feet cannot balance a general wrench (rank of G < 6)")
    return (np.linalg.pinv(g) @ np.asarray(wrench, dtype=float)).reshape(-1, 3)


def _point(robot: RobotConfig, q: np.ndarray, side: np.ndarray, a1: float, a2: float,
           a3: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Position (..., 3) in the leg frame and Jacobian (..., 3, 3) of the point at
    reach a1 + a2 cos q2 + a3 cos(q2 + q3), height a2 sin q2 + a3 sin(q2 + q3) from the
    coxa joint (the tip: a1 = coxa, a2 = femur, a3 = tibia)."""
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    s1, c1 = np.sin(q1), np.cos(q1)
    r = a1 + a2 * np.cos(q2) + a3 * np.cos(q2 + q3)
    h = a2 * np.sin(q2) + a3 * np.sin(q2 + q3)
    dr2 = -a2 * np.sin(q2) - a3 * np.sin(q2 + q3)
    dr3 = -a3 * np.sin(q2 + q3)
    dh2 = a2 * np.cos(q2) + a3 * np.cos(q2 + q3)
    dh3 = a3 * np.cos(q2 + q3)
    pos = np.stack([s1 * r, side * (c1 * r - robot.foot_spread), h + robot.hip_height], -1)
    zero = np.zeros_like(q1)
    jac = np.stack([
        np.stack([c1 * r, s1 * dr2, s1 * dr3], -1),
        np.stack([-side * s1 * r, side * c1 * dr2, side * c1 * dr3], -1),
        np.stack([zero, dh2, dh3], -1),
    ], -2)  # fmt: skip
    return pos, jac


def leg_jacobian(robot: RobotConfig, q: np.ndarray, side: np.ndarray | None = None) -> np.ndarray:
    """J (..., n, 3, 3): leg-frame tip velocity (m/s) = J @ joint rates (rad/s)."""
    side = robot.sides().astype(float) if side is None else np.asarray(side, dtype=float)
    return _point(robot, np.asarray(q, dtype=float), side, robot.coxa, robot.femur,
                  robot.tibia)[1]  # fmt: skip


@dataclass(frozen=True)
class LinkMasses:
    """Masses (kg) and their points along each leg (the MJCF's capsules' centres)."""

    points: tuple[tuple[float, float, float], ...]  #: (a1, a2, a3) as in ``_point``
    masses: tuple[float, ...]

    @classmethod
    def of(cls, robot: RobotConfig, p: PhysicsConfig) -> LinkMasses:
        c, f, t, rf = robot.coxa, robot.femur, robot.tibia, p.foot_radius
        return cls(
            points=((c / 2, 0.0, 0.0), (c, f / 2, 0.0), (c, f, (t - rf) / 2), (c, f, t)),
            masses=(p.coxa_mass, p.femur_mass, p.tibia_mass, 0.001),
        )


def link_points(robot: RobotConfig, q: np.ndarray,
                links: LinkMasses) -> list[tuple[np.ndarray, np.ndarray]]:  # fmt: skip
    """``_point`` (position, Jacobian) of each of ``links``' points, legs' joint angles q."""
    side = robot.sides().astype(float)
    return [_point(robot, q, side, a1, a2, a3) for a1, a2, a3 in links.points]


def leg_gravity_torques(robot: RobotConfig, q: np.ndarray, links: LinkMasses,
                        rot: np.ndarray | None = None,
                        points: list[tuple[np.ndarray, np.ndarray]] | None = None,
                        ) -> np.ndarray:  # fmt: skip
    """Joint torques (n, 3), N m, that hold each leg's links against gravity; ``rot``:
    the body's rotation (body -> world), level if None; ``points``: ``link_points``
    where the caller has them."""
    up = np.array([0.0, 0.0, 1.0]) if rot is None else np.asarray(rot).T @ [0.0, 0.0, 1.0]
    tau = np.zeros((robot.n_legs, 3))
    points = link_points(robot, q, links) if points is None else points
    for (_, jc), m in zip(points, links.masses, strict=True):
        tau += np.einsum("nij,i->nj", jc, m * G * up)
    return tau


def joint_torques(robot: RobotConfig, q: np.ndarray, foot_force: np.ndarray, links: LinkMasses,
                  rot: np.ndarray | None = None, jac: np.ndarray | None = None,
                  gravity: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """Static joint torques (n, 3), N m: tau = -J^T R^T F + gravity of the links, with
    F (n, 3) the ground's force on each foot in world axes (zero for a swing leg);
    ``jac`` and ``gravity``: J(q) and the links' torques where the caller has them."""
    f_body = foot_force if rot is None else foot_force @ np.asarray(rot)  # R^T F per leg
    jac = leg_jacobian(robot, q) if jac is None else jac
    grav = leg_gravity_torques(robot, q, links, rot) if gravity is None else gravity
    return -np.einsum("nij,ni->nj", jac, f_body) + grav


def computed_torque(
    robot: RobotConfig,
    q: np.ndarray,
    feet: np.ndarray,
    stance: np.ndarray,
    mass: float,
    inertia: np.ndarray,
    acc: np.ndarray,
    ang_acc: np.ndarray,
    links: LinkMasses,
    rot: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 3.38 with the legs' inertia neglected: the wrench that gives the body the
    (PD-corrected, eq. 3.36) acceleration ``acc`` (3,) and angular acceleration
    ``ang_acc`` (3,) against gravity, w = [m (a + g z); I alpha], distributed over the
    ``stance`` feet (positions (n, 3) relative to the CoG, world axes) without internal
    forces, mapped to joint torques. Returns (torques (n, 3), foot forces (n, 3))."""
    w = np.concatenate([mass * (np.asarray(acc) + [0.0, 0.0, G]), inertia @ ang_acc])
    forces = np.zeros((robot.n_legs, 3))
    forces[stance] = distribute(feet[stance], w)
    return joint_torques(robot, q, forces, links, rot), forces
