"""Static stability measures of a walking robot (thesis section 2.2.3, terms 8-12).

All functions are vectorised over a leading batch axis of robots: foot positions
``feet`` (B, n, 2) are horizontal projections in the body frame (CoG at the
origin, x along the motion) and ``support`` (B, n) marks the feet that carry the
body.  Distances are metres.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from functools import lru_cache
from importlib import import_module
from importlib.util import find_spec
from types import ModuleType

import numpy as np

_EPS = 1e-12

#: the compiled path of the robot's and the synthesizer's kernels (``*_jit`` modules of
#: ``robot`` and ``synth``, the ``fast`` extra: numba) where numba is installed, unless
#: GAITSYNTH_JIT=0; the same bits either way (tests/robot/test_stability.py, test_jit_*.py)
USE_JIT = find_spec("numba") is not None and os.environ.get("GAITSYNTH_JIT", "1") != "0"


def kernels(name: str) -> ModuleType:
    """The compiled kernels' module ``name`` (a ``*_jit`` module), imported on first use:
    numba is optional. A function-level import costs about 1.6 us a call even when the
    module is loaded, a dozen times a learning step; this is a dictionary lookup."""
    return sys.modules.get(name) or import_module(name)


@dataclass(frozen=True)
class SupportGeometry:
    """Margins of the support polygon around the CoG, each of shape (B,), m.

    ``stability_margin`` (Sm) is the signed shortest distance from the CoG
    projection to the polygon boundary: > 0 inside, <= 0 outside or on it, -inf
    with fewer than three supporting feet.  ``front_margin`` / ``rear_margin`` are
    the distances along +x / -x from the CoG to the front / rear boundary while
    the CoG is inside, and equal Sm otherwise.
    """

    stability_margin: np.ndarray
    front_margin: np.ndarray
    rear_margin: np.ndarray
    n_feet: np.ndarray

    @property
    def stable(self) -> np.ndarray:
        return self.stability_margin > 0


@lru_cache(maxsize=16)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    return i, j


@lru_cache(maxsize=16)
def _others(n: int) -> np.ndarray:
    """(P, n - 2): for each ordered pair of ``_pairs(n)``, the other feet, in order."""
    i, j = _pairs(n)
    k = np.array([[f for f in range(n) if f not in (a, b)] for a, b in zip(i, j, strict=True)],
                 dtype=np.int64).reshape(len(i), max(n - 2, 0))  # fmt: skip
    k.flags.writeable = False  # shared by every call
    return k


def _hull_edges(
    p: np.ndarray, support: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The ordered foot pairs' start points (pix, piy) and vectors (dx, dy) (B, P) each,
    which of them are hull edges (B, P), their safe lengths, and the CoG's signed
    distance s (B, P) from each pair's line (> 0 on its left); ``p``: feet relative to
    the CoG (B, n, 2). Lengths, and what follows from them, are worked out for pairs of
    supporting feet only (elsewhere 0, safe length 1): nothing reads them off an edge.
    x and y are kept apart (contiguous arrays: the same arithmetic as on (..., 2)
    arrays, faster)."""
    n = p.shape[1]
    i, j = _pairs(n)
    k = _others(n)  # (P, n - 2): feet i and j lie on their own line (cross exactly 0)
    px, py = p[..., 0], p[..., 1]  # (B, n)
    pix, piy = px[:, i], py[:, i]  # (B, P)
    dx, dy = px[:, j] - pix, py[:, j] - piy
    pair = support[:, i] & support[:, j]  # only these can be edges: every use is masked
    length = np.hypot(dx, dy, out=np.zeros_like(dx), where=pair)  # (hypot is slow)
    relx = px[:, k] - pix[:, :, None]  # (B, P, n - 2)
    rely = py[:, k] - piy[:, :, None]
    cross = dx[..., None] * rely - dy[..., None] * relx  # (B, P, n - 2)
    tol = 1e-9 * np.maximum(length, _EPS)[..., None]
    left_ok = (cross >= -tol) | ~support[:, k]
    edge = pair & (length > _EPS) & left_ok.all(axis=2)
    safe_len = np.where(length > _EPS, length, 1.0)
    # signed distance of the CoG (origin) from each edge line, > 0 on the inner side
    s = (dx * (-piy) - dy * (-pix)) / safe_len
    return pix, piy, dx, dy, edge, safe_len, s


def support_geometry(
    feet: np.ndarray, support: np.ndarray, cog: np.ndarray | None = None
) -> SupportGeometry:
    """Stability, front and rear margins of the support polygon (convex hull of the feet).

    The hull edges are the ordered foot pairs (i, j) with every other supporting foot
    on their left (counter-clockwise hull); the CoG is inside when it lies strictly left
    of every hull edge.
    """
    feet = np.asarray(feet, dtype=float)
    support = np.asarray(support, dtype=bool)
    p = feet if cog is None else feet - np.asarray(cog, dtype=float)[:, None, :]
    if USE_JIT:  # the same bits, compiled (any batch: no sums, nothing laid out)
        support_geometry_jit = kernels("gaitsynth.robot.stability_jit").support_geometry_jit

        n = p.shape[1]
        px, py = np.ascontiguousarray(p[..., 0]), np.ascontiguousarray(p[..., 1])
        sm, front, rear, n_feet = support_geometry_jit(
            px, py, np.ascontiguousarray(support), *_pairs(n), _others(n)
        )
        return SupportGeometry(sm, front, rear, n_feet)
    pix, piy, dx, dy, edge, safe_len, s = _hull_edges(p, support)
    big = np.inf
    s_edges = np.where(edge, s, big)
    s_min = s_edges.min(axis=1)
    n_feet = support.sum(axis=1)
    inside = (n_feet >= 3) & edge.any(axis=1) & (s_min > 0)
    # outside: minus the distance to the nearest hull segment
    t = np.clip(-(pix * dx + piy * dy) / safe_len**2, 0.0, 1.0)
    dist = np.hypot(pix + t * dx, piy + t * dy, out=np.full_like(t, big), where=edge).min(axis=1)
    sm = np.where(inside, s_min, -dist)
    sm = np.where(n_feet >= 3, sm, -np.inf)
    # along-axis margins: outward normal n = (dy, -dx)/|d|; exit distance s / n_x
    nx = dy / safe_len
    front = np.where(edge & (nx > _EPS), s / np.where(nx > _EPS, nx, 1.0), big).min(axis=1)
    rear = np.where(edge & (nx < -_EPS), s / np.where(nx < -_EPS, -nx, 1.0), big).min(axis=1)
    front = np.where(inside, front, sm)
    rear = np.where(inside, rear, sm)
    return SupportGeometry(sm, front, rear, n_feet)


def margin_exceeds(feet: np.ndarray, support: np.ndarray, need: float | np.ndarray) -> np.ndarray:
    """(B,) bool: ``support_geometry(feet, support).stability_margin > need``, for
    ``need`` > 0 (m, scalar or (B,)): a lift check, without the margins it does not need
    (outside the polygon, or with fewer than three feet, Sm <= 0 < need)."""
    need = np.asarray(need, dtype=float)
    if not np.all(need > 0):
        raise ValueError("margin_exceeds needs a margin > 0; use support_geometry")
    feet = np.asarray(feet, dtype=float)
    support = np.asarray(support, dtype=bool)
    if USE_JIT:
        margin_exceeds_jit = kernels("gaitsynth.robot.stability_jit").margin_exceeds_jit

        n = feet.shape[1]
        px, py = np.ascontiguousarray(feet[..., 0]), np.ascontiguousarray(feet[..., 1])
        need_b = np.ascontiguousarray(np.broadcast_to(need, feet.shape[:1]))
        return margin_exceeds_jit(
            px, py, np.ascontiguousarray(support), need_b, *_pairs(n), _others(n)
        )
    *_, edge, _, s = _hull_edges(feet, support)
    s_min = np.where(edge, s, np.inf).min(axis=1)
    return (support.sum(axis=1) >= 3) & edge.any(axis=1) & (s_min > 0) & (s_min > need)


def kinematic_margins(tip_x: np.ndarray, pep: float | np.ndarray) -> np.ndarray:
    """Kinematic margin of each leg, x - PEP (B, n), m: travel left before the PEP
    (scalar, or (B, 1): one per robot)."""
    return np.asarray(tip_x, dtype=float) - pep


def critical_margin(
    front_margin: np.ndarray, tip_x: np.ndarray, limited: np.ndarray, pep: float | np.ndarray
) -> np.ndarray:
    """Cm = min(front stability margin, kinematic margins of the ``limited`` legs), (B,), m.

    Not clipped: Cm <= 0 means the body cannot move.  The thesis's legs that limit the
    travel are the stance legs; the simulator adds legs whose swing is blocked.
    """
    km = np.where(limited, kinematic_margins(tip_x, pep), np.inf).min(axis=1)
    return np.minimum(front_margin, km)


def sm_margin(
    sm: np.ndarray,
    tip_x: np.ndarray,
    mode: np.ndarray,
    contact: np.ndarray,
    disabled: np.ndarray,
    pep: float,
) -> np.ndarray:
    """min(stability margin Sm, kinematic margins of the support legs), >= 0, m: Cm with
    Sm in place of the front margin (the thesis's words in 5.2, "the minimum of stability
    margin and kinematic margin").  Support legs: modes -2 / -1 in contact, in the gait.
    Works on a state's (B, n) or a trace's (T, n) arrays; compiled where numba is (the
    same bits: ``stability_jit.sm_margin_jit``)."""
    shape = np.shape(mode)
    if (
        USE_JIT
        and len(shape) == 2
        and np.shape(sm) == shape[:1]
        and (np.shape(tip_x) == np.shape(contact) == np.shape(disabled) == shape)
    ):
        c = np.ascontiguousarray
        return kernels("gaitsynth.robot.stability_jit").sm_margin_jit(
            c(sm, dtype=float), c(tip_x, dtype=float), c(mode), c(contact, dtype=bool),
            c(disabled, dtype=bool), float(pep),
        )  # fmt: skip
    support = ((mode == -2) | (mode == -1)) & contact & ~disabled
    return np.maximum(critical_margin(sm, tip_x, support, pep), 0.0)


def cog_in_support(feet: np.ndarray, support: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Brute-force check (B,) bool: the CoG (origin) lies in some triangle of three
    supporting feet, i.e. in their convex hull (Caratheodory, in the plane), counting
    points within about ``tol`` (m) of a triangle as in it.

    A CoG strictly inside the hull may lie on an edge of every such triangle (the
    centre of a square), so the test is not strict.  Independent of
    :func:`support_geometry`; used to audit traces and in tests. Compiled
    (``stability_jit.cog_in_support_jit``, the same booleans) for feet (B, n, 2).
    """
    feet = np.asarray(feet, dtype=float)
    support = np.asarray(support, dtype=bool)
    b, n, _ = feet.shape
    if USE_JIT and feet.shape[2] == 2 and support.shape == (b, n):  # the same booleans
        cog_in_support_jit = kernels("gaitsynth.robot.stability_jit").cog_in_support_jit

        c = np.ascontiguousarray
        return cog_in_support_jit(c(feet), c(support), float(tol))
    out = np.zeros(b, dtype=bool)
    for a in range(n):
        for c in range(a + 1, n):
            for e in range(c + 1, n):
                ok = support[:, a] & support[:, c] & support[:, e]
                pa, pc, pe = feet[:, a], feet[:, c], feet[:, e]
                d1 = _cross(pc - pa, -pa)
                d2 = _cross(pe - pc, -pc)
                d3 = _cross(pa - pe, -pe)
                area = _cross(pc - pa, pe - pa)
                sign = np.sign(area)
                e1 = tol * np.hypot(*(pc - pa).T)
                e2 = tol * np.hypot(*(pe - pc).T)
                e3 = tol * np.hypot(*(pa - pe).T)
                inside = (sign != 0) & (d1 * sign >= -e1) & (d2 * sign >= -e2) & (d3 * sign >= -e3)
                out |= ok & inside
    return out


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
