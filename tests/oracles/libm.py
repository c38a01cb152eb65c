"""libm's elementwise functions on NumPy arrays, for the references: NumPy picks its
``exp`` loops by CPU (its AVX-512 ones differ from libm's in the last bit), while the
compiled kernels call libm, so a reference compared bit for bit takes libm's too."""

from __future__ import annotations

import math

import numpy as np

_exp = np.frompyfunc(math.exp, 1, 1)


def exp(x: np.ndarray) -> np.ndarray:
    """libm's exp of every element of ``x`` (float64, the shape of ``x``)."""
    return np.asarray(_exp(np.asarray(x, dtype=float)), dtype=float)
