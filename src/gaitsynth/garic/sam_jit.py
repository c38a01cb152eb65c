"""The SAM's draws compiled with numba: every robot's standard normals in one call, from
its own NumPy generator (numba's ``Generator.standard_normal`` is NumPy's ziggurat on the
same bit generator, so it returns NumPy's numbers and advances the same state, which the
Python generator then shows). ``generator_list`` hands numba the generators once, so
that a step does not pay for converting each of them (about 17 us a generator).
``sam.perturb`` checks the draws against NumPy's once per process and keeps NumPy's where
they differ. Also sigma = alpha exp(-r_hat) and eq. 3.43's factor, elementwise, the NumPy
code's operations in its order (``sam.exploration_sigma``, ``sam.gradient_coefficient``).
Compiled on first use and cached beside this file (numba's ``cache=True``).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.typed import List


def generator_list(rngs: list[np.random.Generator]) -> List:
    """The generators as a numba typed list (references to the same generators)."""
    out = List()
    for g in rngs:
        out.append(g)
    return out


@numba.njit(cache=True)
def standard_normals(gens, out):  # noqa: ANN001, ANN201
    """Row k of ``out`` (B, n) from generator k, in order: ``gens[k].standard_normal(n)``."""
    for k in range(len(gens)):
        g = gens[k]
        for j in range(out.shape[1]):
            out[k, j] = g.standard_normal()


@numba.njit(cache=True)
def exploration_sigma(alpha, r_hat, clip):  # noqa: ANN001, ANN201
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
def gradient_coefficient(r_hat, modified, recommended, sigma, counts):  # noqa: ANN001, ANN201
    """r_hat (F' - F) / sigma (B, n_out), 0 x r_hat where masked or sigma <= 0, as
    ``sam.gradient_coefficient``: elementwise, its operations in its order."""
    nb, n = modified.shape
    out = np.empty((nb, n))
    for b in range(nb):
        sg = sigma[b]
        safe = sg if sg > 0 else 1.0
        for j in range(n):
            s = (modified[b, j] - recommended[b, j]) / safe if counts[b, j] and sg > 0 else 0.0
            out[b, j] = r_hat[b] * s
    return out
