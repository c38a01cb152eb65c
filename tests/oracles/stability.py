"""A plain NumPy reference of ``gaitsynth.robot.stability``'s kernels, for tests only: the
support polygon's margins from every ordered pair of feet tested against every other
supporting foot (the kernels skip the pair's own two), the brute-force triangle audit,
and the stability reward's margin. Vectorised over the batch, no shortcuts."""

from __future__ import annotations

import numpy as np

EPS = 1e-12


def hull_edges(p: np.ndarray, support: np.ndarray) -> tuple[np.ndarray, ...]:
    """For feet ``p`` (B, n, 2) relative to the CoG: the ordered pairs' start points
    (pix, piy), vectors (dx, dy), which are hull edges (every other supporting foot on
    their left, counter-clockwise), their lengths (1 where no edge) and the CoG's signed
    distance s from each pair's line (> 0 on its left), (B, P) each."""
    n = p.shape[1]
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    px, py = p[..., 0], p[..., 1]
    pix, piy = px[:, i], py[:, i]
    dx, dy = px[:, j] - pix, py[:, j] - piy
    length = np.hypot(dx, dy)
    cross = dx[..., None] * (py[:, None, :] - piy[..., None]) - dy[..., None] * (
        px[:, None, :] - pix[..., None]
    )  # (B, P, n): every foot, the pair's own included (exactly 0 there)
    left = (cross >= -1e-9 * np.maximum(length, EPS)[..., None]) | ~support[:, None, :]
    edge = support[:, i] & support[:, j] & (length > EPS) & left.all(axis=2)
    safe = np.where(edge, length, 1.0)
    s = (dx * -piy - dy * -pix) / safe
    return pix, piy, dx, dy, edge, safe, s


def support_geometry(
    feet: np.ndarray, support: np.ndarray, cog: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sm, front and rear margins (B,) each, m, and the number of supporting feet (B,):
    Sm the CoG's distance to the hull boundary, > 0 inside, minus the distance to the
    nearest hull segment outside, -inf under three feet; front / rear the distance along
    +x / -x to the boundary inside, Sm outside."""
    feet = np.asarray(feet, dtype=float)
    support = np.asarray(support, dtype=bool)
    p = feet if cog is None else feet - np.asarray(cog, dtype=float)[:, None, :]
    pix, piy, dx, dy, edge, safe, s = hull_edges(p, support)
    n_feet = support.sum(axis=1)
    s_min = np.where(edge, s, np.inf).min(axis=1)
    inside = (n_feet >= 3) & edge.any(axis=1) & (s_min > 0)
    t = np.clip(-(pix * dx + piy * dy) / safe**2, 0.0, 1.0)
    dist = np.where(edge, np.hypot(pix + t * dx, piy + t * dy), np.inf).min(axis=1)
    sm = np.where(n_feet >= 3, np.where(inside, s_min, -dist), -np.inf)
    nx = dy / safe  # the outward normal's x: (dy, -dx) / |d|
    with np.errstate(divide="ignore", invalid="ignore"):
        front = np.where(edge & (nx > EPS), s / nx, np.inf).min(axis=1)
        rear = np.where(edge & (nx < -EPS), s / -nx, np.inf).min(axis=1)
    return sm, np.where(inside, front, sm), np.where(inside, rear, sm), n_feet


def cog_in_support(feet: np.ndarray, support: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """(B,) bool: the origin in some triangle of three supporting feet, within about
    ``tol`` (m) of its edges."""
    feet = np.asarray(feet, dtype=float)
    support = np.asarray(support, dtype=bool)
    b, n, _ = feet.shape

    def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    out = np.zeros(b, dtype=bool)
    for a in range(n):
        for c in range(a + 1, n):
            for e in range(c + 1, n):
                ok = support[:, a] & support[:, c] & support[:, e]
                pa, pc, pe = feet[:, a], feet[:, c], feet[:, e]
                sign = np.sign(cross(pc - pa, pe - pa))
                inside = sign != 0
                for u, v in ((pa, pc), (pc, pe), (pe, pa)):
                    inside &= cross(v - u, -u) * sign >= -tol * np.hypot(*(v - u).T)
                out |= ok & inside
    return out


def sm_margin(
    sm: np.ndarray,
    tip_x: np.ndarray,
    mode: np.ndarray,
    contact: np.ndarray,
    disabled: np.ndarray,
    pep: float,
) -> np.ndarray:
    """max(min(Sm, x - PEP of the support legs: modes -2 / -1 in contact, in the gait),
    0), m; NaN propagates."""
    support = ((mode == -2) | (mode == -1)) & contact & ~disabled
    km = np.where(support, np.asarray(tip_x, dtype=float) - pep, np.inf).min(axis=1)
    return np.maximum(np.minimum(sm, km), 0.0)
