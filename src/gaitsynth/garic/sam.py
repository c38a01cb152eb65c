"""Stochastic action modifier (GARIC's SAM; the thesis's GMM), batch-first.

The applied action is Normal(F, sigma) with sigma = alpha exp(-r_hat(t-1)); the
modification made at t-1 is judged by r_hat(t), giving the gradient estimate
dv/dp ~ r_hat(t) (F'(t-1) - F(t-1)) / sigma(t-1), chained through dF/dp (eq. 3.43).
"""

from __future__ import annotations

import functools

import numpy as np

from gaitsynth.garic import asn

#: exponent bound of sigma = alpha exp(-r_hat): keeps sigma finite after long failures
R_HAT_CLIP = 10.0


def exploration_sigma(alpha: float | np.ndarray, r_hat: np.ndarray) -> np.ndarray:
    """sigma = alpha exp(-r_hat) per robot (B,), with r_hat clipped to +-R_HAT_CLIP;
    alpha a scalar or one per robot (B,). Compiled (``sam_jit``) for alpha (B,), the
    same bits."""
    r = np.asarray(r_hat, dtype=float)
    if asn.USE_JIT and isinstance(alpha, np.ndarray) and alpha.shape == r.shape == (r.size,):
        sam_jit = asn.kernels("gaitsynth.garic.sam_jit")

        c = np.ascontiguousarray
        sigma, negative = sam_jit.exploration_sigma(c(alpha, dtype=float), c(r), R_HAT_CLIP)
        if not negative:
            return sigma
    if np.any(np.asarray(alpha) < 0):
        raise ValueError(f"alpha must be >= 0, got {alpha}")
    return alpha * np.exp(-np.clip(r, -R_HAT_CLIP, R_HAT_CLIP))


class Generators:
    """Each robot's generator (B,), and a compiled view of them for ``perturb``'s draws
    (``sam_jit``) where numba is installed and ``USE_JIT`` (``garic.asn``) is on: built
    on first use, again whenever the list holds other generators."""

    def __init__(self, rngs: list[np.random.Generator]) -> None:
        self.rngs = rngs
        self._seen: list[np.random.Generator] = []
        self._typed: object | None = None

    def __getstate__(self) -> dict[str, object]:
        """Copies and pickles carry the generators, not numba's view (rebuilt on use)."""
        return {"rngs": self.rngs, "_seen": [], "_typed": None}

    def normals(self, n: int) -> np.ndarray:
        """(B, n): row k the draws of ``rngs[k].standard_normal(n)``, advancing it alike."""
        out = np.empty((len(self.rngs), n))
        typed = self._compiled()
        if typed is not None:
            sam_jit = asn.kernels("gaitsynth.garic.sam_jit")

            sam_jit.standard_normals(typed, out)
            return out
        for g, row in zip(self.rngs, out, strict=True):
            g.standard_normal(out=row)
        return out

    def _compiled(self) -> object | None:
        if not (asn.USE_JIT and _draws_agree()):
            return None
        rngs = self.rngs
        if rngs != self._seen:  # generators compare by identity: other objects, rebuild
            sam_jit = asn.kernels("gaitsynth.garic.sam_jit")

            self._seen = list(rngs)
            self._typed = sam_jit.generator_list(self._seen) if rngs else None
        return self._typed


@functools.cache
def _draws_agree() -> bool:
    """numba's ``standard_normal`` against NumPy's: 20,000 draws from two generators in
    the same state, and the states after."""
    sam_jit = asn.kernels("gaitsynth.garic.sam_jit")

    mine, ref = np.random.default_rng(12345), np.random.default_rng(12345)
    out = np.empty((1, 20_000))
    sam_jit.standard_normals(sam_jit.generator_list([mine]), out)
    want = ref.standard_normal(20_000)
    return bool(np.array_equal(out[0], want)) and (
        mine.bit_generator.state == ref.bit_generator.state
    )


def perturb(
    recommended: np.ndarray, sigma: np.ndarray, rngs: list[np.random.Generator] | Generators
) -> np.ndarray:
    """F' ~ Normal(F, sigma): one draw per output from each robot's own generator (the
    draws of ``standard_normal(n_out)``, robot by robot)."""
    gens = rngs if isinstance(rngs, Generators) else Generators(list(rngs))
    if len(gens.rngs) != len(recommended):
        raise ValueError(f"{len(gens.rngs)} generators for a batch of {len(recommended)}")
    return recommended + sigma[:, None] * gens.normals(recommended.shape[1])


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
    sigma = 0: eq. 3.43's factor of dF/dp (``gradient_estimate`` multiplies it out).
    Compiled (``sam_jit``) where numba is, the same bits."""
    shape = np.shape(modified)
    same = np.shape(recommended) == np.shape(counts) == shape and len(shape) == 2
    same = same and np.asarray(counts).dtype == bool  # a mask (NumPy's & of ints differs)
    if asn.USE_JIT and same and np.shape(r_hat) == np.shape(sigma) == shape[:1]:
        sam_jit = asn.kernels("gaitsynth.garic.sam_jit")

        c = np.ascontiguousarray
        return sam_jit.gradient_coefficient(
            c(r_hat, dtype=float), c(modified, dtype=float), c(recommended, dtype=float),
            c(sigma, dtype=float), c(counts, dtype=bool),
        )  # fmt: skip
    safe = np.where(sigma > 0, sigma, 1.0)[:, None]
    s = np.where(counts & (sigma[:, None] > 0), (modified - recommended) / safe, 0.0)
    return np.asarray(r_hat)[:, None] * s
