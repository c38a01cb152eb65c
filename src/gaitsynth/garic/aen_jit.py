"""``ActionEvaluationNetwork.update`` (eqs. 2.5-2.7) compiled with numba: one loop,
bit for bit the NumPy code (elementwise, the same operations on the same operands in the
same order, no sums; ``np.sign`` gives +0 for either zero and NaN for NaN, as ``_sign``
does). Compiled on first use and cached beside this file (numba's ``cache=True``).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _sign(v):  # noqa: ANN001, ANN202
    return 1.0 if v > 0 else (-1.0 if v < 0 else (v if v != v else 0.0))


@numba.njit(cache=True)
def update(a, b, c, r_hat, x, y, beta, beta_h):  # noqa: ANN001, ANN201
    """New weights A (B, h, n), B (B, n), C (B, h) after eqs. 2.5-2.7 with r_hat (B,),
    the previous inputs x (B, n) and hidden outputs y (B, h)."""
    nb, nh, nx = a.shape
    a2, b2, c2 = np.empty_like(a), np.empty_like(b), np.empty_like(c)
    for k in range(nb):
        r = r_hat[k]
        br = beta * r
        for i in range(nx):
            b2[k, i] = b[k, i] + br * x[k, i]
        for j in range(nh):
            yj = y[k, j]
            coef = r * yj * (1.0 - yj) * _sign(c[k, j])
            c2[k, j] = c[k, j] + br * yj
            for i in range(nx):
                a2[k, j, i] = a[k, j, i] + beta_h * (coef * x[k, i])
    return a2, b2, c2
