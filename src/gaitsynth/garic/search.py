"""Parameter-exploring learning of a rule base (PGPE with antithetic pairs), batch-first.

Sehnke et al. (2010), "Parameter-exploring policy gradients", in the symmetric form of
Salimans et al. (2017): the stochastic modifier explores in the space of the learnable
parameters rather than around each step's recommendation. Each generation draws P
perturbations eps_k ~ N(0, sigma^2 I) per learner, scores theta + eps_k and theta -
eps_k (the plant runs both from the same start: common random numbers), and steps

    theta <- theta + lr * sigma * mean_k[(f+_k - f-_k) / mean_j |f+_j - f-_j|] * eps_k / sigma

(a score difference normalised by the generation's mean absolute difference, so that
lr is a share of sigma whatever the reward's scale). Where a reward has no gradient to
follow, those normalised steps still move theta (a random walk of about lr sigma /
sqrt(P) a generation), so at the end the learnt theta must beat theta0 on fresh starts
(``validation`` generations' worth, theta and theta0 from the same starts) or theta0 is
kept: learning may leave a rule base as it was, never make it worse on those starts.
The rollouts are deterministic
(the recommendation itself is applied), so what is learnt is scored as it will be
used; the critic has no part in it. Why the gait synthesizer needs this: docs/garic.md.
Like the rest of the core it knows nothing of legs: the plant is a scoring function.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydantic import BaseModel, Field

from gaitsynth.errors import STRICT


class SearchConfig(BaseModel):
    """Settings of the parameter-exploring learner (defaults: docs/decisions/search-learner.md)."""

    model_config = STRICT

    generations: int = Field(12, ge=1, le=10_000, description="generations (updates)")
    pairs: int = Field(4, ge=1, le=1000, description="antithetic pairs per generation")
    sigma: float = Field(0.5, gt=0, le=100, description="perturbation scale, parameter units")
    lr: float = Field(0.5, gt=0, le=100, description="step, a share of sigma per generation")
    validation: int = Field(
        2,
        ge=0,
        le=1000,
        description="generations' worth of fresh paired starts on which the learnt theta "
        "must beat theta0 to be kept (0: keep it unchecked)",
    )


#: score(candidates (S, 2P, d), generation) -> (S, 2P) scores, higher is better; column k
#: and P + k are theta + eps_k and theta - eps_k, to be scored from the same start
Score = Callable[[np.ndarray, int], np.ndarray]


def antithetic_step(
    theta: np.ndarray, eps: np.ndarray, f: np.ndarray, sigma: float, lr: float
) -> np.ndarray:
    """One PGPE step for S learners: theta (S, d), eps (S, P, d), f (S, 2P) scores of
    theta + eps (first P) and theta - eps (last P); returns the new theta (S, d)."""
    p = eps.shape[1]
    diff = f[:, :p] - f[:, p:]  # (S, P)
    scale = np.abs(diff).mean(axis=1, keepdims=True)
    w = np.where(scale > 0, diff / np.where(scale > 0, scale, 1.0), 0.0)
    return theta + lr * (w[..., None] * eps).mean(axis=1)


def search(
    theta0: np.ndarray,
    score: Score,
    config: SearchConfig,
    rngs: list[np.random.Generator],
    progress: Callable[[int, np.ndarray], None] | None = None,
) -> np.ndarray:
    """Learn S parameter vectors theta0 (S, d), learner s drawing its perturbations from
    ``rngs[s]``; returns theta (S, d). ``progress(generation, scores)`` is called after
    each generation."""
    theta0 = np.array(theta0, dtype=float)
    theta = theta0.copy()
    if theta.ndim != 2 or len(rngs) != theta.shape[0]:
        raise ValueError(f"theta0 must be (learners, d) with one generator each, got {theta.shape}")
    p, sigma = config.pairs, config.sigma
    for g in range(config.generations):
        eps = np.stack([r.standard_normal((p, theta.shape[1])) for r in rngs]) * sigma
        cand = np.concatenate([theta[:, None] + eps, theta[:, None] - eps], axis=1)
        f = np.asarray(score(cand, g), dtype=float)
        if f.shape != cand.shape[:2]:
            raise ValueError(f"score must return {cand.shape[:2]} scores, got {f.shape}")
        theta = antithetic_step(theta, eps, f, sigma, config.lr)
        if progress is not None:
            progress(g, f)
    if config.validation == 0:
        return theta
    gain = np.zeros(theta.shape[0])
    for v in range(config.validation):
        g = config.generations + v
        cand = np.stack([theta] * p + [theta0] * p, axis=1)  # pair k: theta vs theta0
        f = np.asarray(score(cand, g), dtype=float)
        gain += (f[:, :p] - f[:, p:]).sum(axis=1)
        if progress is not None:
            progress(g, f)
    return np.where((gain > 0)[:, None], theta, theta0)
