"""Task shares to operation modes (thesis section 3.2.2): what a leg is asked to do
next, from the share of the task the gait synthesizer gives it, and which of the
synthesizer's perturbations changed a leg's mode (the joint lift's counts)."""

from __future__ import annotations

import numba
import numpy as np
from numba.extending import overload


def modes_from_share(
    mode: np.ndarray, share: np.ndarray, t21: float | np.ndarray, t_21: float | np.ndarray
) -> np.ndarray:
    """Operation modes (B, n) int8 wished for by task shares M (B, n) (section 3.2.2,
    typos corrected): a stance leg (-2, -1) -2 if M < T(-2,-1) ``t_21`` else -1, a swing
    leg (2, 1) 2 if M > T(2,1) ``t21`` else 1, others as they are. Thresholds scalars or
    one per robot ((B,) or (B, 1)); in compiled code (B,) each."""
    b = np.shape(mode)[0]
    c = np.ascontiguousarray
    return _modes_from_share(c(mode), c(share, dtype=float), _threshold_row(t21, b),
                             _threshold_row(t_21, b))  # fmt: skip


@numba.njit(cache=True)
def _modes_from_share(mode, share, t21, t_21):  # noqa: ANN001, ANN202
    """``modes_from_share`` of thresholds (B,) each."""
    nb, n = mode.shape
    out = np.empty((nb, n), dtype=np.int8)
    for b in range(nb):
        for i in range(n):
            m, s = mode[b, i], share[b, i]
            if m == -2 or m == -1:
                out[b, i] = -2 if s < t_21[b] else -1
            elif m == 1 or m == 2:
                out[b, i] = 2 if s > t21[b] else 1
            else:
                out[b, i] = m
    return out


@overload(modes_from_share)
def _compiled_modes_from_share(mode, share, t21, t_21):  # noqa: ANN001, ANN202
    """``modes_from_share`` called from compiled code: thresholds (B,) each."""
    return lambda mode, share, t21, t_21: _modes_from_share(mode, share, t21, t_21)


def _threshold_row(t: float | np.ndarray, b: int) -> np.ndarray:
    """A threshold, scalar, (B,) or (B, 1), as a (B,) row; ValueError for other shapes."""
    a = t if isinstance(t, np.ndarray) else np.asarray(t, dtype=float)
    if a.ndim == 0:
        return np.full(b, float(a))
    if a.shape in ((b,), (b, 1)):
        return np.ascontiguousarray(a.reshape(-1), dtype=float)
    raise ValueError(f"a threshold is a scalar or one per robot ((B,) or (B, 1)), got {a.shape}")


@numba.njit(cache=True)
def counted(mode, rec, mod, t21, t_21, disabled):  # noqa: ANN001, ANN201
    """The joint lift's modes of the applied task shares ``mod`` (B, n) and where those
    of the recommended ``rec`` differ from them on the legs in the gait (the outputs
    whose perturbation mattered, ``GaitSynthesizer.act``'s counts): two
    ``modes_from_share`` and their comparison, thresholds (B,) each."""
    applied = _modes_from_share(mode, mod, t21, t_21)
    wished = _modes_from_share(mode, rec, t21, t_21)
    mask = np.empty(mode.shape, dtype=np.bool_)
    for b in range(mode.shape[0]):
        for i in range(mode.shape[1]):
            mask[b, i] = wished[b, i] != applied[b, i] and not disabled[b, i]
    return applied, mask


def counted_of(
    mode: np.ndarray, rec: np.ndarray, mod: np.ndarray, t21: np.ndarray, t_21: np.ndarray,
    disabled: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """``counted`` of a state's modes and lost legs, thresholds (B,) each."""
    c = np.ascontiguousarray
    return counted(c(mode), c(rec, dtype=float), c(mod, dtype=float), c(t21, dtype=float),
                   c(t_21, dtype=float), c(disabled, dtype=bool))  # fmt: skip
