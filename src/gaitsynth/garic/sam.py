"""Stochastic action modifier (GARIC's SAM; the thesis's GMM), batch-first.

The applied action is Normal(F, sigma) with sigma = alpha exp(-r_hat(t-1)); the
modification made at t-1 is judged by r_hat(t), giving the gradient estimate
dv/dp ~ r_hat(t) (F'(t-1) - F(t-1)) / sigma(t-1), chained through dF/dp (eq. 3.43).

Compiled (numba): the draws come from each robot's own NumPy generator (numba's
``Generator.standard_normal`` is NumPy's ziggurat on the same bit generator, so it
returns NumPy's numbers and advances the same state, which the Python generator then
shows).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.typed import List

#: exponent bound of sigma = alpha exp(-r_hat): keeps sigma finite after long failures
R_HAT_CLIP = 10.0


def exploration_sigma(alpha: float | np.ndarray, r_hat: np.ndarray) -> np.ndarray:
    """sigma = alpha exp(-r_hat) per robot (B,), with r_hat clipped to +-R_HAT_CLIP;
    alpha a scalar or one per robot (B,)."""
    r = np.ascontiguousarray(r_hat, dtype=float)
    a = np.ascontiguousarray(np.broadcast_to(np.asarray(alpha, dtype=float), r.shape))
    sigma, negative = sigmas(a.reshape(-1), r.reshape(-1), R_HAT_CLIP)
    if negative:
        raise ValueError(f"alpha must be >= 0, got {alpha}")
    return sigma.reshape(r.shape)


class Generators:
    """Each robot's generator (B,), and numba's view of them for the compiled draws
    (:func:`standard_normals`): built on first use, again whenever the list holds other
    generators."""

    def __init__(self, rngs: list[np.random.Generator]) -> None:
        self.rngs = rngs
        self._seen: list[np.random.Generator] = []
        self._typed: List | None = None

    def __getstate__(self) -> dict[str, object]:
        """Copies and pickles carry the generators, not numba's view (rebuilt on use)."""
        return {"rngs": self.rngs, "_seen": [], "_typed": None}

    def normals(self, n: int) -> np.ndarray:
        """(B, n): row k the draws of ``rngs[k].standard_normal(n)``, advancing it alike."""
        out = np.empty((len(self.rngs), n))
        if self.rngs:
            standard_normals(self.typed(), out)
        return out

    def typed(self) -> List:
        """The generators as a numba typed list (references to the same generators)."""
        rngs = self.rngs
        if rngs != self._seen or self._typed is None:  # compared by identity: rebuild
            self._seen = list(rngs)
            self._typed = List()
            for g in self._seen:
                self._typed.append(g)
        return self._typed


def perturb(
    recommended: np.ndarray, sigma: np.ndarray, rngs: list[np.random.Generator] | Generators
) -> np.ndarray:
    """F' ~ Normal(F, sigma): one draw per output from each robot's own generator (the
    draws of ``standard_normal(n_out)``, robot by robot)."""
    gens = rngs if isinstance(rngs, Generators) else Generators(list(rngs))
    if len(gens.rngs) != len(recommended):
        raise ValueError(f"{len(gens.rngs)} generators for a batch of {len(recommended)}")
    return perturbed(np.ascontiguousarray(recommended, dtype=float),
                     np.ascontiguousarray(sigma, dtype=float), gens.typed())  # fmt: skip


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
    return estimate(coef, np.ascontiguousarray(grad, dtype=float))


def gradient_coefficient(
    r_hat: np.ndarray,
    modified: np.ndarray,
    recommended: np.ndarray,
    sigma: np.ndarray,
    counts: np.ndarray,
) -> np.ndarray:
    """r_hat(t) (F'(t-1) - F(t-1)) / sigma(t-1) per output (B, n_out), 0 where masked or
    sigma = 0: eq. 3.43's factor of dF/dp (``gradient_estimate`` multiplies it out)."""
    c = np.ascontiguousarray
    return coefficients(c(r_hat, dtype=float), c(modified, dtype=float),
                        c(recommended, dtype=float), c(sigma, dtype=float),
                        c(counts, dtype=bool))  # fmt: skip


# ----- kernels ------------------------------------------------------------------------------
@numba.njit(cache=True)
def standard_normals(gens, out):  # noqa: ANN001, ANN201
    """Row k of ``out`` (B, n) from generator k, in order: ``gens[k].standard_normal(n)``."""
    for k in range(len(gens)):
        g = gens[k]
        for j in range(out.shape[1]):
            out[k, j] = g.standard_normal()


@numba.njit(cache=True)
def perturbed(recommended, sigma, gens):  # noqa: ANN001, ANN201
    """F + sigma N(0, 1) (B, n_out), the draws robot by robot (:func:`standard_normals`)."""
    draws = np.empty(recommended.shape)
    standard_normals(gens, draws)
    out = np.empty(recommended.shape)
    for b in range(recommended.shape[0]):
        for o in range(recommended.shape[1]):
            out[b, o] = recommended[b, o] + sigma[b] * draws[b, o]
    return out


@numba.njit(cache=True)
def sigmas(alpha, r_hat, clip):  # noqa: ANN001, ANN201
    """sigma = alpha exp(-r_hat) (B,), r_hat clipped to +-``clip`` (NaN stays, as in
    ``np.clip``); alpha (B,). Also whether some alpha is < 0 (refused)."""
    nb = r_hat.size
    out = np.empty(nb)
    negative = False
    for b in range(nb):
        if alpha[b] < 0:
            negative = True
        x = r_hat[b]
        x = -clip if x < -clip else (clip if x > clip else x)
        out[b] = alpha[b] * math.exp(-x)
    return out, negative


@numba.njit(cache=True)
def coefficients(r_hat, modified, recommended, sigma, counts):  # noqa: ANN001, ANN201
    """r_hat (F' - F) / sigma (B, n_out), 0 x r_hat where masked or sigma <= 0."""
    nb, n = modified.shape
    out = np.empty((nb, n))
    for b in range(nb):
        sg = sigma[b]
        safe = sg if sg > 0 else 1.0
        for j in range(n):
            s = (modified[b, j] - recommended[b, j]) / safe if counts[b, j] and sg > 0 else 0.0
            out[b, j] = r_hat[b] * s
    return out


@numba.njit(cache=True)
def estimate(coef, grad):  # noqa: ANN001, ANN201
    """coef (B, n_out) times dF/dp (B, n_out, L, 3): eq. 3.43's estimate."""
    out = np.empty_like(grad)
    nb, n_out, n_lab = grad.shape[0], grad.shape[1], grad.shape[2]
    for b in range(nb):
        for o in range(n_out):
            for lab in range(n_lab):
                for q in range(3):
                    out[b, o, lab, q] = coef[b, o] * grad[b, o, lab, q]
    return out
