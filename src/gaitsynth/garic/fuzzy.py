"""Fuzzy building blocks of GARIC (thesis section 2.3.2), plain vectorised functions.

Every function broadcasts over leading axes and raises ValueError on bad input.
"""

from __future__ import annotations

import numpy as np


def check_spreads(s_left: np.ndarray, s_right: np.ndarray) -> None:
    """ValueError unless every triangular membership spread is > 0."""
    if np.any(np.asarray(s_left) <= 0) or np.any(np.asarray(s_right) <= 0):
        raise ValueError("triangular membership spreads must be > 0")


def triangular(x: np.ndarray, c: np.ndarray, s_left: np.ndarray, s_right: np.ndarray) -> np.ndarray:
    """Triangular membership mu_V(x), V = (c, sL, sR) (eq. 2.8).

    1 - |x - c| / sL on [c - sL, c], 1 - |x - c| / sR on [c, c + sR], 0 elsewhere.
    """
    x = np.asarray(x, dtype=float)
    c = np.asarray(c, dtype=float)
    s_left = np.asarray(s_left, dtype=float)
    s_right = np.asarray(s_right, dtype=float)
    check_spreads(s_left, s_right)
    return triangular_unchecked(x, c, s_left, s_right)


def triangular_unchecked(
    x: np.ndarray, c: np.ndarray, s_left: np.ndarray, s_right: np.ndarray
) -> np.ndarray:
    """``triangular`` on float arrays whose spreads the caller checked (``check_spreads``)."""
    d = x - c
    mu = np.where(d < 0, 1.0 + d / s_left, 1.0 - d / s_right)
    return np.clip(mu, 0.0, 1.0)


def triangular_inverse(
    w: np.ndarray, c: np.ndarray, s_left: np.ndarray, s_right: np.ndarray
) -> np.ndarray:
    """Per-rule defuzzification mu^-1_Y(w) = c + 0.5 (sR - sL)(1 - w) (eq. 2.10)."""
    w = np.asarray(w, dtype=float)
    if np.any((w < 0) | (w > 1)):
        raise ValueError("firing strengths must lie in [0, 1]")
    return np.asarray(c) + 0.5 * (np.asarray(s_right) - np.asarray(s_left)) * (1.0 - w)


def softmin(mu: np.ndarray, k: float, axis: int = -1, mask: np.ndarray | None = None) -> np.ndarray:
    """Differentiable conjunction sum(mu e^{-k mu}) / sum(e^{-k mu}) (eq. 2.9, with the
    sign of the exponent corrected so that k -> infinity gives min).  Entries where
    ``mask`` is False take no part (a rule's don't-care inputs)."""
    if not k > 0:
        raise ValueError(f"softmin hardness k must be > 0, got {k}")
    mu = np.asarray(mu, dtype=float)
    if mask is not None:
        mask = np.broadcast_to(np.asarray(mask, dtype=bool), mu.shape)
        if not np.all(mask.any(axis=axis)):
            raise ValueError("softmin needs at least one entry along the axis")
        return softmin_masked(mu, k, mask, axis)
    lo = mu.min(axis=axis, keepdims=True)
    e = np.exp(-k * (mu - lo))  # shifted for stability; the ratio is unchanged
    return (mu * e).sum(axis=axis) / e.sum(axis=axis)


def softmin_masked(mu: np.ndarray, k: float, mask: np.ndarray, axis: int = -1) -> np.ndarray:
    """``softmin`` with a mask, unchecked: float ``mu``, a bool ``mask`` that broadcasts to
    it with an entry along ``axis`` everywhere, k > 0 (for callers that checked once)."""
    lo = np.where(mask, mu, np.inf).min(axis=axis, keepdims=True)
    e = np.where(mask, np.exp(-k * (np.where(mask, mu, lo) - lo)), 0.0)
    return (mu * e).sum(axis=axis) / e.sum(axis=axis)


def softmin_grad(mu: np.ndarray, k: float, axis: int = -1) -> np.ndarray:
    """d softmin / d mu_i = e_i (1 - k (mu_i - w)) / sum(e), same shape as mu."""
    mu = np.asarray(mu, dtype=float)
    lo = mu.min(axis=axis, keepdims=True)
    e = np.exp(-k * (mu - lo))
    s = e.sum(axis=axis, keepdims=True)
    w = (mu * e).sum(axis=axis, keepdims=True) / s
    return e * (1.0 - k * (mu - w)) / s
