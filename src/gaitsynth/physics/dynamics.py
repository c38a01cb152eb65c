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

import functools
import math
from dataclasses import dataclass

import numba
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
    feet = np.ascontiguousarray(feet, dtype=float)
    g = np.zeros((6, 3 * feet.shape[0]))
    _grasp_jit(feet, g)
    return g


@numba.njit(cache=True)
def _grasp_jit(feet, g):  # noqa: ANN001, ANN202 - numba types
    """Fill g (6, 3k), zeros, with [I I ...; skew(p_1) skew(p_2) ...] of feet (k, 3)."""
    for i in range(feet.shape[0]):
        x, y, z = feet[i, 0], feet[i, 1], feet[i, 2]
        c = 3 * i
        g[0, c] = g[1, c + 1] = g[2, c + 2] = 1.0
        g[3, c + 1], g[3, c + 2] = -z, y
        g[4, c], g[4, c + 2] = z, -x
        g[5, c], g[5, c + 1] = -y, x


#: a rank taken from the pseudo-inverse's singular values only where the smallest one
#: clears ``matrix_rank``'s tolerance by this factor (far beyond the two LAPACK paths'
#: differences, a few ulps of the largest); nearer to it ``matrix_rank`` decides
RANK_MARGIN = 1e3
_EPS = float(np.finfo(float).eps)


def pseudo_inverse(g: np.ndarray) -> tuple[np.ndarray, bool]:
    """``np.linalg.pinv(g)`` (the same operations, the same bits) and whether g (6, m)
    has rank 6 (``np.linalg.matrix_rank(g) == 6``), from one SVD where it decides."""
    u, s, vt = np.linalg.svd(g, full_matrices=False)  # s descending: s[0] is its max
    if not s.size:  # no foot
        return np.linalg.pinv(g), False
    full = len(s) >= 6 and bool(s[5] > RANK_MARGIN * s[0] * max(g.shape) * _EPS)
    full = full or (len(s) >= 6 and int(np.linalg.matrix_rank(g)) == 6)
    # np.linalg.pinv's own steps from here on (rcond 1e-15): 1 / s where s is large, 0
    # elsewhere, times u^T (compiled, laid out as NumPy lays out that product), then
    # v s^+ u^T in NumPy
    scaled = np.empty(u.shape)
    _inverse_scale_jit(s, u, scaled)
    return np.matmul(np.transpose(vt), np.transpose(scaled)), full


@numba.njit(cache=True)
def _inverse_scale_jit(s, u, out):  # noqa: ANN001, ANN202 - numba types
    """out (m, k) = u (m, k) times 1 / s (k,) per column, 0 where s <= 1e-15 s[0]:
    (s^+ u^T)^T, np.linalg.pinv's cut-off and products."""
    cut = 1e-15 * s[0]
    for i in range(s.size):
        inv = 1.0 / s[i] if s[i] > cut else 0.0
        for j in range(u.shape[0]):
            out[j, i] = inv * u[j, i]


def distribute(feet: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """Foot forces (k, 3), N, giving ``wrench`` (6,) [force N; moment N m about the CoG]
    with no internal forces: F = G^+ w. ValueError with fewer than three feet in a line
    (G of rank < 6 cannot balance a general wrench)."""
    pinv, full = pseudo_inverse(grasp_map(feet))
    if not full:
        raise ValueError(f"{len(feet)} feet cannot balance a general wrench (rank of G < 6)")
    return (pinv @ np.asarray(wrench, dtype=float)).reshape(-1, 3)


def _points(robot: RobotConfig, q: np.ndarray, side: np.ndarray,
            arms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Positions (K, ..., 3) in the leg frame and Jacobians (K, ..., 3, 3) of K points,
    the k-th at reach a1 + a2 cos q2 + a3 cos(q2 + q3), height a2 sin q2 + a3 sin(q2 +
    q3) from the coxa joint, (a1, a2, a3) = ``arms[k]`` (the tip: coxa, femur, tibia);
    joint angles q (..., 3), ``side`` +1/-1 broadcast against q's leading axes."""
    q = np.asarray(q, dtype=float)
    lead = q.shape[:-1]
    flat = np.ascontiguousarray(q.reshape(-1, 3))
    side = np.asarray(side, dtype=float)
    side = side if side.shape == lead else np.broadcast_to(side, lead)
    sides = np.ascontiguousarray(side.ravel())
    arms = np.ascontiguousarray(arms, dtype=float)
    pos = np.empty((len(arms), len(flat), 3))
    jac = np.empty((len(arms), len(flat), 3, 3))
    _points_jit(flat, sides, arms, float(robot.foot_spread), float(robot.hip_height), pos, jac)
    return pos.reshape((len(arms),) + lead + (3,)), jac.reshape((len(arms),) + lead + (3, 3))


@numba.njit(cache=True)
def _points_jit(q, side, arms, spread, hip, pos, jac):  # noqa: ANN001, ANN202 - numba types
    """``_points`` of M legs' angles q (M, 3) and sides (M,) into pos (K, M, 3) and jac
    (K, M, 3, 3): r = a1 + a2 cos q2 + a3 cos(q2 + q3), h = a2 sin q2 + a3 sin(q2 + q3),
    the point (sin q1 r, side (cos q1 r - spread), h + hip) and its derivatives by q;
    libm's sin and cos (NumPy's float64 loops give the same bits)."""
    for m in range(q.shape[0]):
        s1, c1 = math.sin(q[m, 0]), math.cos(q[m, 0])
        q23 = q[m, 1] + q[m, 2]
        s2, c2, s23, c23 = math.sin(q[m, 1]), math.cos(q[m, 1]), math.sin(q23), math.cos(q23)
        sd = side[m]
        for k in range(arms.shape[0]):
            a1, a2, a3 = arms[k, 0], arms[k, 1], arms[k, 2]
            r = a1 + a2 * c2 + a3 * c23
            dr2 = -a2 * s2 - a3 * s23
            dr3 = -a3 * s23
            pos[k, m, 0] = s1 * r
            pos[k, m, 1] = sd * (c1 * r - spread)
            pos[k, m, 2] = (a2 * s2 + a3 * s23) + hip
            jac[k, m, 0, 0] = c1 * r
            jac[k, m, 0, 1] = s1 * dr2
            jac[k, m, 0, 2] = s1 * dr3
            jac[k, m, 1, 0] = -sd * s1 * r
            jac[k, m, 1, 1] = sd * c1 * dr2
            jac[k, m, 1, 2] = sd * c1 * dr3
            jac[k, m, 2, 0] = 0.0
            jac[k, m, 2, 1] = a2 * c2 + a3 * c23
            jac[k, m, 2, 2] = a3 * c23


def _point(robot: RobotConfig, q: np.ndarray, side: np.ndarray, a1: float, a2: float,
           a3: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Position (..., 3) in the leg frame and Jacobian (..., 3, 3) of the point at
    reach a1 + a2 cos q2 + a3 cos(q2 + q3), height a2 sin q2 + a3 sin(q2 + q3) from the
    coxa joint (the tip: a1 = coxa, a2 = femur, a3 = tibia)."""
    pos, jac = _points(robot, q, side, np.array([[a1, a2, a3]], dtype=float))
    return pos[0], jac[0]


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


def link_points(robot: RobotConfig, q: np.ndarray, links: LinkMasses, tip: bool = False,
                side: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Positions (K, ..., n, 3) and Jacobians (K, ..., n, 3, 3) of ``links``' K points
    (``_points``), legs' joint angles q (..., n, 3); with ``tip`` the tip's as a last,
    (K + 1)-th row (its position is ``forward_kinematics``'s, its Jacobian
    ``leg_jacobian``'s, to the bit); ``side``: the robot's (n,) +1/-1 as floats where
    the caller has them."""
    arms = _arms(links.points, (robot.coxa, robot.femur, robot.tibia) if tip else None)
    side = robot.sides().astype(float) if side is None else side
    return _points(robot, np.asarray(q, dtype=float), side, arms)


@functools.lru_cache(maxsize=64)
def _arms(points: tuple[tuple[float, float, float], ...],
          tip: tuple[float, float, float] | None) -> np.ndarray:  # fmt: skip
    """(K, 3) or, with the ``tip``'s, (K + 1, 3) arms of ``_points``, read only."""
    arms = np.array(points + (tip,) if tip is not None else points, dtype=float)
    arms.flags.writeable = False  # shared by every call
    return arms


def leg_gravity_torques(robot: RobotConfig, q: np.ndarray, links: LinkMasses,
                        rot: np.ndarray | None = None,
                        points: tuple[np.ndarray, np.ndarray] | None = None,
                        ) -> np.ndarray:  # fmt: skip
    """Joint torques (n, 3), N m, that hold each leg's links against gravity; ``rot``:
    the body's rotation (body -> world), level if None; ``points``: ``link_points``
    where the caller has them (their first K rows are read)."""
    up = np.array([0.0, 0.0, 1.0]) if rot is None else np.asarray(rot).T @ [0.0, 0.0, 1.0]
    k = len(links.masses)
    jc = (link_points(robot, q, links) if points is None else points)[1]
    tau = np.zeros((robot.n_legs, 3))
    _gravity_jit(jc, k, np.array([m * G for m in links.masses]), up, tau)
    return tau


@numba.njit(cache=True)
def _gravity_jit(jc, k, mg, up, tau):  # noqa: ANN001, ANN202 - numba types
    """Add to tau (n, 3), zeros, the first ``k`` links' torques J_c^T (m_c g up) (link
    Jacobians jc (K, n, 3, 3), weights mg (k,) N, the body-frame ``up`` (3,)), one link
    at a time in the links' order; each torque's terms in the order of the link's rows
    (``np.einsum``'s, the same bits)."""
    for c in range(k):
        w0, w1, w2 = mg[c] * up[0], mg[c] * up[1], mg[c] * up[2]
        for n in range(tau.shape[0]):
            for j in range(3):
                tau[n, j] += jc[c, n, 0, j] * w0 + jc[c, n, 1, j] * w1 + jc[c, n, 2, j] * w2


def joint_torques(robot: RobotConfig, q: np.ndarray, foot_force: np.ndarray, links: LinkMasses,
                  rot: np.ndarray | None = None, jac: np.ndarray | None = None,
                  gravity: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """Static joint torques (n, 3), N m: tau = -J^T R^T F + gravity of the links, with
    F (n, 3) the ground's force on each foot in world axes (zero for a swing leg);
    ``jac`` and ``gravity``: J(q) and the links' torques where the caller has them."""
    f_body = foot_force if rot is None else foot_force @ np.asarray(rot)  # R^T F per leg
    jac = leg_jacobian(robot, q) if jac is None else jac
    grav = leg_gravity_torques(robot, q, links, rot) if gravity is None else gravity
    out = np.empty(np.shape(grav))
    _torques_jit(jac, f_body, grav, out)
    return out


@numba.njit(cache=True)
def _torques_jit(jac, f, grav, out):  # noqa: ANN001, ANN202 - numba types
    """out (n, 3) = -J^T f + grav per leg (jac (n, 3, 3), f (n, 3) body frame, grav
    (n, 3)), each J^T f's terms in the order of J's rows (``np.einsum``'s, the bits)."""
    for n in range(out.shape[0]):
        for j in range(3):
            out[n, j] = -(jac[n, 0, j] * f[n, 0] + jac[n, 1, j] * f[n, 1]
                          + jac[n, 2, j] * f[n, 2]) + grav[n, j]  # fmt: skip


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
