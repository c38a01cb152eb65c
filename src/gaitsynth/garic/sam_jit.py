"""The SAM's draws compiled with numba: every robot's standard normals in one call, from
its own NumPy generator (numba's ``Generator.standard_normal`` is NumPy's ziggurat on the
same bit generator, so it returns NumPy's numbers and advances the same state, which the
Python generator then shows). ``generator_list`` hands numba the generators once, so
that a step does not pay for converting each of them (about 17 us a generator).
``sam.perturb`` checks the draws against NumPy's once per process and keeps NumPy's where
they differ. Compiled on first use and cached beside this file (numba's ``cache=True``).
"""

from __future__ import annotations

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
