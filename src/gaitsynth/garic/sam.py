"""Stochastic action modifier (GARIC's SAM; the thesis's GMM), batch-first.

The applied action is Normal(F, sigma) with sigma = alpha exp(-r_hat(t-1)); the
modification made at t-1 is judged by r_hat(t), giving the gradient estimate
dv/dp ~ r_hat(t) (F'(t-1) - F(t-1)) / sigma(t-1), chained through dF/dp (eq. 3.43).
"""

from __future__ import annotations

import numpy as np

#: exponent bound of sigma = alpha exp(-r_hat): keeps sigma finite after long failures
R_HAT_CLIP = 10.0


def exploration_sigma(alpha: float | np.ndarray, r_hat: np.ndarray) -> np.ndarray:
    """sigma = alpha exp(-r_hat) per robot (B,), with r_hat clipped to +-R_HAT_CLIP;
    alpha a scalar or one per robot (B,)."""
    if np.any(np.asarray(alpha) < 0):
        raise ValueError(f"alpha must be >= 0, got {alpha}")
    return alpha * np.exp(-np.clip(np.asarray(r_hat, dtype=float), -R_HAT_CLIP, R_HAT_CLIP))


def perturb(
    recommended: np.ndarray, sigma: np.ndarray, rngs: list[np.random.Generator]
) -> np.ndarray:
    """F' ~ Normal(F, sigma): one draw per output from each robot's own generator
    (written into the rows of one array: the draws of ``standard_normal(n)``)."""
    noise = np.empty((len(rngs), recommended.shape[1]))
    for g, row in zip(rngs, noise, strict=True):
        g.standard_normal(out=row)
    return recommended + sigma[:, None] * noise


def gradient_estimate(
    r_hat: np.ndarray,
    modified: np.ndarray,
    recommended: np.ndarray,
    sigma: np.ndarray,
    grad: np.ndarray,
    counts: np.ndarray,
) -> np.ndarray:
    """Estimated dv/dp (B, n_out, L, 3) (eq. 3.43).

    ``modified``/``recommended``/``sigma``/``grad`` are from t-1, ``r_hat`` from t;
    ``counts`` (B, n_out) masks the outputs whose perturbation mattered (for gaits:
    it changed a leg's mode; the minimum-deviation rule of section 3.2.4).
    """
    coef = gradient_coefficient(r_hat, modified, recommended, sigma, counts)
    return coef[:, :, None, None] * grad


def gradient_coefficient(
    r_hat: np.ndarray,
    modified: np.ndarray,
    recommended: np.ndarray,
    sigma: np.ndarray,
    counts: np.ndarray,
) -> np.ndarray:
    """r_hat(t) (F'(t-1) - F(t-1)) / sigma(t-1) per output (B, n_out), 0 where masked or
    sigma = 0: eq. 3.43's factor of dF/dp (``gradient_estimate`` multiplies it out)."""
    safe = np.where(sigma > 0, sigma, 1.0)[:, None]
    s = np.where(counts & (sigma[:, None] > 0), (modified - recommended) / safe, 0.0)
    return np.asarray(r_hat)[:, None] * s
