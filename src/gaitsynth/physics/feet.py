"""The plan's feet closed on the body (issue 40 item 4): the plan's tips follow the
physical feet where they disagree, a stance leg that lost its ground is given back to
the search, and the stance legs level the body over their feet.

Each function is the math of one ``PhysicsConfig`` option; ``physics.walk`` applies
them (docs/decisions/plan-follows-feet.md, body-levelling.md). Arrays are one robot's:
(n,) per leg, (n, 3) leg-frame tips (m; the leg frame as ``PhysicsWorld.pose`` gives
the physical tips: the body frame, offset to each leg's working-space centre)."""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.robot.stability import others, pairs, support_geometry_jit

SUPPORT, RECOVER = -2, 2  #: the simulator's modes (robot.simulator)


def follow_feet(plan_x: np.ndarray, foot_x: np.ndarray, follow: np.ndarray,
                band: float) -> np.ndarray:  # fmt: skip
    """Leg-frame tip x (n,) of the plan, each ``follow`` leg's held within ``band`` (m)
    of its physical foot's ``foot_x`` (n,): x_plan' = x_foot + clip(x_plan - x_foot,
    -band, band). Inside the band (the servos' tracking error) the plan is untouched;
    beyond it (the body slid over the feet, a foot slipped) the plan's tip is where the
    foot is, so the ground the plan looks up under it is the ground under the foot."""
    out = plan_x.copy()
    f = follow & np.isfinite(foot_x)
    out[f] = foot_x[f] + np.clip(plan_x[f] - foot_x[f], -band, band)
    return out


def count_unsupported(count: np.ndarray, unsupported: np.ndarray) -> np.ndarray:
    """Consecutive steps (n,) int that each leg has been ``unsupported`` (a stance mode,
    no contact): one more where it is, 0 where it is not."""
    return np.where(unsupported, count + 1, 0)


def pose_error(body_z: float, rot: np.ndarray, height: float) -> np.ndarray:
    """The body's height error below ``height`` (world z, m) as a plane over the body
    frame: e(x, y) = e0 + e1 x + e2 y (m, m/m, m/m) is how far the body's point (x, y, 0)
    sits below where a level body at ``height`` has it: its world z is
    ``body_z + R20 x + R21 y`` (``rot`` R (3, 3), body to world)."""
    return np.array([height - body_z, -rot[2, 0], -rot[2, 1]])


def level_update(correction: np.ndarray, error: np.ndarray, gain: float, limit: float,
                 reach: np.ndarray) -> np.ndarray:  # fmt: skip
    """The levelling's correction plane (3,) after one step: the last one plus ``gain``
    times the body's ``error`` plane (``pose_error``), each coefficient kept within what
    moves a foot at most ``limit`` m (``reach`` (2,): the largest |x|, |y| of a foot in
    the body frame, m). An integral loop: the servos' steady error under load (which
    grows on a corner whose foot lost its ground) is taken out, at a rate 1 - gain a
    step, without the one-step delay's oscillation that a proportional loop of gain
    near 1 has."""
    c = correction + gain * error
    bound = np.array([limit, limit / max(reach[0], 1e-9), limit / max(reach[1], 1e-9)])
    return np.clip(c, -bound, bound)


def level_offsets(foot_xy: np.ndarray, correction: np.ndarray, limit: float) -> np.ndarray:
    """Leg-frame z offsets (n,) m of the stance feet at body-frame ``foot_xy`` (n, 2) for
    the levelling's ``correction`` plane (3,): where the body sits low the foot reaches
    down (the leg extends): -(c0 + c1 x + c2 y), at most ``limit`` either way."""
    c = correction
    return -np.clip(c[0] + c[1] * foot_xy[:, 0] + c[2] * foot_xy[:, 1], -limit, limit)


def measured_margin(feet_xy: np.ndarray, com_xy: np.ndarray, loaded: np.ndarray) -> float:
    """The signed stability margin (m) of the measured robot: its centre of mass
    ``com_xy`` (2,) (the links' masses in, world x, y) against the polygon of the
    ``loaded`` (n,) feet at world ``feet_xy`` (n, 2); negative outside it or with fewer
    than three loaded feet (``robot.stability.support_geometry``)."""
    sup = np.ascontiguousarray(loaded, dtype=bool)
    return float(_margin_jit(feet_xy, com_xy, sup, *pairs(sup.size), others(sup.size)))


@numba.njit(cache=True)
def _margin_jit(feet_xy, com_xy, loaded, pi, pj, other):  # noqa: ANN001, ANN202 - numba types
    """``measured_margin``: the feet about the CoM (feet_xy - com_xy) as one robot's row
    of ``support_geometry_jit``."""
    n = loaded.size
    px, py = np.empty((1, n)), np.empty((1, n))
    for i in range(n):
        px[0, i] = feet_xy[i, 0] - com_xy[0]
        py[0, i] = feet_xy[i, 1] - com_xy[1]
    return support_geometry_jit(px, py, loaded.reshape(1, n), pi, pj, other)[0][0]


def catch(desired: np.ndarray, mode: np.ndarray, failing: bool) -> np.ndarray:
    """The desired modes (n,) after the support reflex (``PhysicsConfig.catch``): while
    the measured support is ``failing`` (the centre of mass not over the loaded feet),
    no stance leg lifts (desired -2) and every rising leg (mode 2) descends where it is
    (desired 1), to land under the body and carry it; else ``desired`` unchanged."""
    if not failing:
        return desired
    out = np.array(desired, copy=True)
    stance = (mode == SUPPORT) | (mode == SUPPORT + 1)
    out[stance] = SUPPORT
    out[mode == RECOVER] = RECOVER - 1
    return out
