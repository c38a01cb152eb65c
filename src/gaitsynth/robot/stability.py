"""Static stability measures of a walking robot (thesis section 2.2.3, terms 8-12).

All functions work on a leading batch axis of robots: foot positions ``feet`` (B, n, 2)
are horizontal projections in the body frame (CoG at the origin, x along the motion) and
``support`` (B, n) marks the feet that carry the body. Distances are metres.

The kernels (numba, compiled on first use and cached beside this file) go robot by
robot; the simulator's step (``robot.simulator``) and the synthesizer's loops call the
row kernels (``geometry_row``, ``exceeds_row``) and NumPy's tie rules (``np_min``,
``np_max``, ``np_clip``) directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numba
import numpy as np

_EPS = 1e-12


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
def pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ordered pairs (i, j), i != j, of n feet: (P,) int64 each, P = n (n - 1)."""
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    return i, j


@lru_cache(maxsize=16)
def others(n: int) -> np.ndarray:
    """(P, n - 2) int64, read only: for each ordered pair of ``pairs(n)``, the other feet,
    in order."""
    i, j = pairs(n)
    k = np.array([[f for f in range(n) if f not in (a, b)] for a, b in zip(i, j, strict=True)],
                 dtype=np.int64).reshape(len(i), max(n - 2, 0))  # fmt: skip
    k.flags.writeable = False  # shared by every call
    return k


def support_geometry(
    feet: np.ndarray, support: np.ndarray, cog: np.ndarray | None = None
) -> SupportGeometry:
    """Stability, front and rear margins of the support polygon (convex hull of the feet),
    CoG at ``cog`` (B, 2) m (default the origin).

    The hull edges are the ordered foot pairs (i, j) with every other supporting foot
    on their left (counter-clockwise hull); the CoG is inside when it lies strictly left
    of every hull edge.
    """
    feet = np.asarray(feet, dtype=float)
    p = feet if cog is None else feet - np.asarray(cog, dtype=float)[:, None, :]
    n = p.shape[1]
    px, py = np.ascontiguousarray(p[..., 0]), np.ascontiguousarray(p[..., 1])
    sup = np.ascontiguousarray(support, dtype=bool)
    sm, front, rear, n_feet = support_geometry_jit(px, py, sup, *pairs(n), others(n))
    return SupportGeometry(sm, front, rear, n_feet)


def margin_exceeds(feet: np.ndarray, support: np.ndarray, need: float | np.ndarray) -> np.ndarray:
    """(B,) bool: ``support_geometry(feet, support).stability_margin > need``, for
    ``need`` > 0 (m, scalar or (B,)): a lift check, without the margins it does not need
    (outside the polygon, or with fewer than three feet, Sm <= 0 < need)."""
    need = np.asarray(need, dtype=float)
    if not np.all(need > 0):
        raise ValueError("margin_exceeds needs a margin > 0; use support_geometry")
    feet = np.asarray(feet, dtype=float)
    n = feet.shape[1]
    px, py = np.ascontiguousarray(feet[..., 0]), np.ascontiguousarray(feet[..., 1])
    need_b = _kernel_array(need, feet.shape[:1], float)
    sup = np.ascontiguousarray(support, dtype=bool)
    return margin_exceeds_jit(px, py, sup, need_b, *pairs(n), others(n))


def sm_margin(
    sm: np.ndarray,
    tip_x: np.ndarray,
    mode: np.ndarray,
    contact: np.ndarray,
    disabled: np.ndarray,
    pep: float,
) -> np.ndarray:
    """min(stability margin Sm, kinematic margins x - PEP of the support legs), >= 0, m:
    the critical margin with Sm in place of the front margin (the thesis's words in 5.2,
    "the minimum of stability margin and kinematic margin"). Support legs: modes -2 / -1
    in contact, in the gait. Works on a state's (B, n) or a trace's (T, n) legs, with
    Sm (B,) or (T,); NaN propagates."""
    shape = np.shape(mode)
    a = _kernel_array
    return sm_margin_jit(a(sm, shape[:1], float), a(tip_x, shape, float), a(mode, shape, np.int8),
                         a(contact, shape, bool), a(disabled, shape, bool), float(pep))  # fmt: skip


def cog_in_support(feet: np.ndarray, support: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Brute-force check (B,) bool: the CoG (origin) lies in some triangle of three
    supporting feet, i.e. in their convex hull (Caratheodory, in the plane), counting
    points within about ``tol`` (m) of a triangle as in it.

    A CoG strictly inside the hull may lie on an edge of every such triangle (the
    centre of a square), so the test is not strict.  Independent of
    :func:`support_geometry`; used to audit traces and in tests.
    """
    feet = _kernel_array(feet, np.shape(feet), float)
    return cog_in_support_jit(feet, _kernel_array(support, feet.shape[:2], bool), float(tol))


def _kernel_array(a: np.ndarray, shape: tuple[int, ...], dtype: type) -> np.ndarray:
    """``a`` broadcast to ``shape`` as a writable C-ordered array of ``dtype`` (a copy only
    where it is not one already): a kernel's argument of one type, whatever the caller
    passes (numba compiles one specialization per read-only flag)."""
    a = np.asarray(a, dtype=dtype)
    if a.shape != shape:
        a = np.broadcast_to(a, shape)
    a = np.ascontiguousarray(a)
    return a if a.flags.writeable else a.copy()


# ----- the kernels ---------------------------------------------------------------------------


# NumPy's tie rules, where the sign of a zero depends on them (the simulator's step keeps
# them: tests/robot/test_stability.py pins them against NumPy)
@numba.njit(cache=True)
def np_min(a, b):  # noqa: ANN001, ANN201
    return a if a < b else b  # np.minimum: the second on a tie


@numba.njit(cache=True)
def np_max(a, b):  # noqa: ANN001, ANN201
    return a if a > b else b  # np.maximum: the second on a tie


@numba.njit(cache=True)
def np_clip(x, lo, hi):  # noqa: ANN001, ANN201
    return lo if x < lo else (hi if x > hi else x)  # np.clip with scalar bounds


@numba.njit(cache=True)
def _edge(px, py, sup, i, j, ks):  # noqa: ANN001, ANN202 - numba types
    """One ordered pair (i, j) of one robot's feet (px, py, sup: (n,) each): (pix, piy,
    dx, dy, edge, safe_len, s); s only on an edge (its safe length is then its length,
    > 1e-12)."""
    pix, piy = px[i], py[i]
    dx, dy = px[j] - pix, py[j] - piy
    if not (sup[i] and sup[j]):
        return pix, piy, dx, dy, False, 1.0, 0.0
    length = math.hypot(dx, dy)
    if not length > _EPS:
        return pix, piy, dx, dy, False, 1.0, 0.0
    tol = 1e-9 * length  # np.maximum(length, 1e-12): length > 1e-12 here
    for q in range(ks.size):
        k = ks[q]
        if sup[k]:
            cross = dx * (py[k] - piy) - dy * (px[k] - pix)
            if not cross >= -tol:
                return pix, piy, dx, dy, False, 1.0, 0.0
    s = (dx * (-piy) - dy * (-pix)) / length
    return pix, piy, dx, dy, True, length, s


@numba.njit(cache=True)
def _hull(px, py, sup, pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s):  # noqa: ANN001, ANN202, PLR0913
    """One robot's support hull: (smallest signed edge distance, number of hull edges
    written into the scratch arrays e_*, number of supporting feet)."""
    n_feet = 0
    for f in range(sup.size):
        n_feet += sup[f]
    s_min, m = np.inf, 0
    for p in range(pi.size):
        pix, piy, dx, dy, edge, safe_len, s = _edge(px, py, sup, pi[p], pj[p], others[p])
        if edge:
            e_x[m], e_y[m], e_dx[m], e_dy[m], e_len[m], e_s[m] = pix, piy, dx, dy, safe_len, s
            m += 1
            s_min = min(s_min, s)
    return s_min, m, n_feet


@numba.njit(cache=True)
def _outside(m, e_x, e_y, e_dx, e_dy, e_len):  # noqa: ANN001, ANN202
    """The distance (m) from the CoG to the nearest of the m hull segments."""
    dist = np.inf
    for q in range(m):
        x, y, dx, dy = e_x[q], e_y[q], e_dx[q], e_dy[q]
        t = min(max(-(x * dx + y * dy) / e_len[q] ** 2, 0.0), 1.0)
        dist = min(dist, math.hypot(x + t * dx, y + t * dy))
    return dist


@numba.njit(cache=True)
def geometry_row(px, py, sup, pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s):  # noqa: ANN001, ANN201, PLR0913
    """One robot (px, py, sup: (n,) each): Sm, front and rear margins and the number of
    supporting feet; e_*: scratch arrays of one entry per ordered pair. The distance to
    the nearest hull segment is worked out only outside the polygon, the front and rear
    margins only inside it: where they are read."""
    s_min, m, n_feet = _hull(px, py, sup, pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s)
    if n_feet < 3:
        return -np.inf, -np.inf, -np.inf, n_feet
    if m > 0 and s_min > 0:  # inside
        fr, re = np.inf, np.inf
        for q in range(m):
            nx = e_dy[q] / e_len[q]
            if nx > _EPS:
                fr = min(fr, e_s[q] / nx)
            if nx < -_EPS:
                re = min(re, e_s[q] / -nx)
        return s_min, fr, re, n_feet
    dist = _outside(m, e_x, e_y, e_dx, e_dy, e_len)  # outside: minus that distance
    return -dist, -dist, -dist, n_feet


@numba.njit(cache=True)
def geometry_dir_row(px, py, sup, pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s, cx, cy):  # noqa: ANN001, ANN201, PLR0913
    """``geometry_row`` with the front and rear margins along the unit direction (cx, cy)
    and its opposite (the body's direction of travel in the plane; a zero direction
    gives +inf inside). Along +x, (1, 0), the edge normals' x components are e_dy /
    length, to the bit; the straight walk keeps ``geometry_row`` all the same, whose
    inner loop is the cheaper."""
    s_min, m, n_feet = _hull(px, py, sup, pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s)
    if n_feet < 3:
        return -np.inf, -np.inf, -np.inf, n_feet
    if m > 0 and s_min > 0:  # inside
        fr, re = np.inf, np.inf
        for q in range(m):
            nx = (e_dy[q] * cx - e_dx[q] * cy) / e_len[q]
            if nx > _EPS:
                fr = min(fr, e_s[q] / nx)
            if nx < -_EPS:
                re = min(re, e_s[q] / -nx)
        return s_min, fr, re, n_feet
    dist = _outside(m, e_x, e_y, e_dx, e_dy, e_len)
    return -dist, -dist, -dist, n_feet


@numba.njit(cache=True)
def support_geometry_jit(px, py, sup, pi, pj, others):  # noqa: ANN001, ANN201
    """Sm, front and rear margins (B,) each and the number of supporting feet (B,)."""
    nb = sup.shape[0]
    sm, front, rear = np.empty(nb), np.empty(nb), np.empty(nb)
    n_feet = np.zeros(nb, dtype=np.int64)
    npairs = pi.size
    e_x, e_y = np.empty(npairs), np.empty(npairs)
    e_dx, e_dy = np.empty(npairs), np.empty(npairs)
    e_len, e_s = np.empty(npairs), np.empty(npairs)
    for b in range(nb):
        sm[b], front[b], rear[b], n_feet[b] = geometry_row(
            px[b], py[b], sup[b], pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s
        )
    return sm, front, rear, n_feet


@numba.njit(cache=True)
def edge_margin_row(px, py, sup, pi, pj, others):  # noqa: ANN001, ANN201
    """One robot (px, py, sup: (n,) each): the smallest signed distance (m) from the CoG
    to the lines of the support hull's edges (Sm inside, negative outside; -inf with
    fewer than three feet)."""
    n_feet = 0
    for f in range(sup.size):
        n_feet += sup[f]
    if n_feet < 3:
        return -np.inf
    s_min, any_edge = np.inf, False
    for p in range(pi.size):
        _, _, _, _, edge, _, s = _edge(px, py, sup, pi[p], pj[p], others[p])
        if edge:
            any_edge = True
            s_min = min(s_min, s)
    return s_min if any_edge else -np.inf


@numba.njit(cache=True)
def exceeds_row(px, py, sup, need, pi, pj, others):  # noqa: ANN001, ANN201
    """One robot (px, py, sup: (n,) each): Sm > need (> 0), as ``margin_exceeds``."""
    s_min = edge_margin_row(px, py, sup, pi, pj, others)
    return s_min > 0 and s_min > need


@numba.njit(cache=True)
def margin_exceeds_jit(px, py, sup, need, pi, pj, others):  # noqa: ANN001, ANN201
    """(B,) bool: Sm > need[b] (need > 0), as ``margin_exceeds``."""
    out = np.zeros(sup.shape[0], dtype=np.bool_)
    for b in range(sup.shape[0]):
        out[b] = exceeds_row(px[b], py[b], sup[b], need[b], pi, pj, others)
    return out


@numba.njit(cache=True)
def cog_in_support_jit(feet, support, tol):  # noqa: ANN001, ANN201
    """``cog_in_support`` robot by robot: feet (B, n, 2), support (B, n) bool; a
    robot's search stops at the first triangle that holds the origin."""
    nb, n = support.shape
    out = np.zeros(nb, dtype=np.bool_)
    for b in range(nb):
        for a in range(n):
            for c in range(a + 1, n):
                for e in range(c + 1, n):
                    if out[b] or not (support[b, a] and support[b, c] and support[b, e]):
                        continue
                    ax, ay = feet[b, a, 0], feet[b, a, 1]
                    cx, cy = feet[b, c, 0], feet[b, c, 1]
                    ex, ey = feet[b, e, 0], feet[b, e, 1]
                    ux, uy = cx - ax, cy - ay  # pc - pa
                    vx, vy = ex - cx, ey - cy  # pe - pc
                    wx, wy = ax - ex, ay - ey  # pa - pe
                    d1 = ux * -ay - uy * -ax
                    d2 = vx * -cy - vy * -cx
                    d3 = wx * -ey - wy * -ex
                    area = ux * (ey - ay) - uy * (ex - ax)
                    if area != area:  # np.sign(nan) is nan: no comparison holds
                        continue
                    sign = 1.0 if area > 0 else (-1.0 if area < 0 else 0.0)
                    e1 = tol * math.hypot(ux, uy)
                    e2 = tol * math.hypot(vx, vy)
                    e3 = tol * math.hypot(wx, wy)
                    out[b] = (
                        sign != 0.0 and d1 * sign >= -e1 and d2 * sign >= -e2
                        and d3 * sign >= -e3
                    )  # fmt: skip
    return out


@numba.njit(cache=True)
def sm_margin_jit(sm, tip_x, mode, contact, disabled, pep):  # noqa: ANN001, ANN201
    """``sm_margin`` (T,) of (T,) Sm and (T, n) legs: the support legs'
    smallest tip x - pep (+inf where none supports), its minimum with Sm, then with 0
    its maximum, each as NumPy's ``min``, ``minimum`` and ``maximum`` (a NaN wins; the
    values' minimum does not depend on the order; ties keep NumPy's operand)."""
    nt, n = mode.shape
    out = np.empty(nt)
    for t in range(nt):
        km = np.inf
        for i in range(n):
            m = mode[t, i]
            if (m == -2 or m == -1) and contact[t, i] and not disabled[t, i]:
                a = tip_x[t, i] - pep
                if km == km:  # a NaN, once met, stays
                    km = a if (a < km or a != a) else km
        s = sm[t]
        cm = s if (s < km or s != s) else km  # np.minimum(sm, km): km on a tie
        out[t] = cm if (cm > 0.0 or cm != cm) else 0.0  # np.maximum(cm, 0.0)
    return out
