"""The support polygon's margins compiled with numba: ``stability.support_geometry``,
``stability.margin_exceeds`` and the audit ``stability.cog_in_support`` robot by robot
in one loop, bit for bit the NumPy code (the audit: its booleans).

Why it is the same bits: the NumPy code is elementwise arithmetic, ``hypot`` and
minima; the loop below does the same operations on the same operands in the same
order (no sums; a minimum does not depend on the order for the values it meets), and
numba's ``math.hypot`` is libm's, as NumPy's is (``gaitsynth.portable``). Compiled on
first use and cached beside this file (numba's ``cache=True``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

_EPS = 1e-12


# NumPy's tie rules, where the sign of a zero depends on them (robot.simulator_jit)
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
def geometry_row(px, py, sup, pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s):  # noqa: ANN001, ANN201, PLR0913
    """One robot (px, py, sup: (n,) each): Sm, front and rear margins and the number of
    supporting feet; e_*: scratch arrays of one entry per ordered pair. The distance to
    the nearest hull segment is worked out only outside the polygon, the front and rear
    margins only inside it: where the NumPy code reads them."""
    big = np.inf
    n_feet = 0
    for f in range(sup.size):
        n_feet += sup[f]
    s_min, m = big, 0
    for p in range(pi.size):
        pix, piy, dx, dy, edge, safe_len, s = _edge(px, py, sup, pi[p], pj[p], others[p])
        if edge:
            e_x[m], e_y[m], e_dx[m], e_dy[m], e_len[m], e_s[m] = pix, piy, dx, dy, safe_len, s
            m += 1
            s_min = min(s_min, s)
    if n_feet < 3:
        return -np.inf, -np.inf, -np.inf, n_feet
    if m > 0 and s_min > 0:  # inside
        fr, re = big, big
        for q in range(m):
            nx = e_dy[q] / e_len[q]
            if nx > _EPS:
                fr = min(fr, e_s[q] / nx)
            if nx < -_EPS:
                re = min(re, e_s[q] / -nx)
        return s_min, fr, re, n_feet
    dist = big  # outside: minus the distance to the nearest hull segment
    for q in range(m):
        x, y, dx, dy = e_x[q], e_y[q], e_dx[q], e_dy[q]
        t = min(max(-(x * dx + y * dy) / e_len[q] ** 2, 0.0), 1.0)
        dist = min(dist, math.hypot(x + t * dx, y + t * dy))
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
def exceeds_row(px, py, sup, need, pi, pj, others):  # noqa: ANN001, ANN201
    """One robot (px, py, sup: (n,) each): Sm > need (> 0), as ``stability.margin_exceeds``."""
    n_feet = 0
    for f in range(sup.size):
        n_feet += sup[f]
    if n_feet < 3:
        return False
    s_min, any_edge = np.inf, False
    for p in range(pi.size):
        _, _, _, _, edge, _, s = _edge(px, py, sup, pi[p], pj[p], others[p])
        if edge:
            any_edge = True
            s_min = min(s_min, s)
    return any_edge and s_min > 0 and s_min > need


@numba.njit(cache=True)
def margin_exceeds_jit(px, py, sup, need, pi, pj, others):  # noqa: ANN001, ANN201
    """(B,) bool: Sm > need[b] (need > 0), as ``stability.margin_exceeds``."""
    out = np.zeros(sup.shape[0], dtype=np.bool_)
    for b in range(sup.shape[0]):
        out[b] = exceeds_row(px[b], py[b], sup[b], need[b], pi, pj, others)
    return out


@numba.njit(cache=True)
def cog_in_support_jit(feet, support, tol):  # noqa: ANN001, ANN201
    """``stability.cog_in_support`` robot by robot: feet (B, n, 2), support (B, n) bool;
    the same triangles' arithmetic on the same operands, a robot's search stopping at
    the first triangle that holds the origin (the NumPy code ORs them all)."""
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
    """``stability.sm_margin`` (T,) of (T,) Sm and (T, n) legs: the support legs'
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
