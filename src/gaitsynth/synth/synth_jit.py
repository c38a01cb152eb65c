"""The synthesizer's elementwise steps compiled with numba: the legs' label memberships
(``rules.leg_memberships_both``), the modes that task shares ask for
(``synthesizer.modes_from_share``), the GEM's inputs (``synthesizer.evaluation_inputs``)
and the rewards' failure rule (``rewards._stopped``), each one loop, bit for bit the
NumPy code: the same operations on the same operands, no sums, arrays laid out as NumPy
lays its results out (C order). Compiled on first use and cached beside this file
(numba's ``cache=True``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numba
import numpy as np

from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.stability import np_clip

if TYPE_CHECKING:
    from gaitsynth.robot.simulator import HexapodState


@numba.njit(cache=True)
def memberships_both(tip_x, mode, disabled, c, sl, sr, swing_label):  # noqa: ANN001, ANN201
    """Phase-gated and free memberships (B, n, L) each of tip x (B, n) to the labels
    (c, sL, sR, swing flag: (L,) each), as ``rules.leg_memberships_both``."""
    nb, n = tip_x.shape
    n_lab = c.size
    gated = np.empty((nb, n, n_lab))
    free = np.empty((nb, n, n_lab))
    for b in range(nb):
        for i in range(n):
            m = mode[b, i]
            in_stance = m == -2 or m == -1 or m == 1
            in_swing = m == 2 or m == 1 or m == -1
            off = disabled[b, i]
            x = tip_x[b, i]
            for lab in range(n_lab):
                d = x - c[lab]
                mu = np_clip(1.0 + d / sl[lab] if d < 0 else 1.0 - d / sr[lab], 0.0, 1.0)
                match = in_swing if swing_label[lab] else in_stance
                gated[b, i, lab] = 1.0 if off else (mu if match else 0.0)
                free[b, i, lab] = 1.0 if off else mu
    return gated, free


@numba.njit(cache=True)
def modes_from_share(mode, share, t21, t_21):  # noqa: ANN001, ANN201
    """Desired modes (B, n) int8 of task shares (B, n), thresholds (B,) each, as
    ``synthesizer.modes_from_share``."""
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


@numba.njit(cache=True)
def evaluation_inputs(tip, vel, mode, aep, z_top, swing_speed, vertical_speed):  # noqa: ANN001, ANN201
    """The GEM's inputs (B, 8 n + 1), as ``synthesizer.evaluation_inputs``."""
    nb, n = mode.shape
    out = np.empty((nb, 8 * n + 1))
    for b in range(nb):
        for i in range(n):
            k, m = 8 * i, mode[b, i]
            out[b, k] = tip[b, i, 0] / aep
            out[b, k + 1] = tip[b, i, 2] / z_top
            out[b, k + 2] = vel[b, i, 0] / swing_speed
            out[b, k + 3] = vel[b, i, 2] / vertical_speed
            out[b, k + 4] = 1.0 if m == -2 else 0.0
            out[b, k + 5] = 1.0 if m == -1 else 0.0
            out[b, k + 6] = 1.0 if m == 2 else 0.0
            out[b, k + 7] = 1.0 if m == 1 else 0.0
        out[b, 8 * n] = 1.0
    return out


def modes_from_share_of(
    mode: np.ndarray, share: np.ndarray, t21: float | np.ndarray, t_21: float | np.ndarray
) -> np.ndarray | None:
    """``modes_from_share`` by the kernel, for thresholds that are scalars or one per
    robot ((B, 1)); None for others (per leg), which the NumPy code broadcasts."""
    b = np.shape(mode)[0]
    up, down = _threshold_row(t21, b), _threshold_row(t_21, b)
    if up is None or down is None:
        return None
    c = np.ascontiguousarray
    return modes_from_share(c(mode), c(share, dtype=float), up, down)


def _threshold_row(t: float | np.ndarray, b: int) -> np.ndarray | None:
    """A threshold, scalar or (B, 1), as a (B,) row; None for any other shape."""
    a = t if isinstance(t, np.ndarray) else np.asarray(t, dtype=float)
    if a.ndim == 0:
        return np.full(b, float(a))
    if a.shape == (b, 1):
        return np.ascontiguousarray(a.reshape(-1), dtype=float)
    return None


def evaluation_inputs_of(
    tip: np.ndarray, vel: np.ndarray, mode: np.ndarray, robot: RobotConfig
) -> np.ndarray:
    """``evaluation_inputs`` of a state's tips, tip velocities and modes, by the kernel."""
    c, r = np.ascontiguousarray, robot
    return evaluation_inputs(
        c(tip, dtype=float), c(vel, dtype=float), c(mode), r.aep, r.z_top, r.swing_speed,
        r.vertical_speed,
    )  # fmt: skip


@numba.njit(cache=True)
def stopped(mode, vz, tip_x, end, cm, speed):  # noqa: ANN001, ANN201
    """``rewards._stopped``: (B,) Cm <= 0 or v_B <= 0 while no swinging leg waits at its
    AEP (mode 1, tip moving down, tip x >= end - 1e-12; ``end`` (B,) each robot's AEP)."""
    nb, n = mode.shape
    out = np.empty(nb, dtype=np.bool_)
    for b in range(nb):
        waiting = False
        for i in range(n):
            if mode[b, i] == 1 and vz[b, i] < 0 and tip_x[b, i] >= end[b] - 1e-12:
                waiting = True
        out[b] = (cm[b] <= 0 or speed[b] <= 0) and not waiting
    return out


@numba.njit(cache=True)
def counted(mode, rec, mod, t21, t_21, disabled):  # noqa: ANN001, ANN201
    """The joint lift's modes of the applied task shares ``mod`` (B, n) and where those
    of the recommended ``rec`` differ from them on the legs in the gait (the outputs
    whose perturbation mattered, ``GaitSynthesizer.act``'s counts): two
    ``modes_from_share`` and their comparison, thresholds (B,) each."""
    applied = modes_from_share(mode, mod, t21, t_21)
    wished = modes_from_share(mode, rec, t21, t_21)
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


@numba.njit(cache=True)
def memberships_and_inputs(tip_x, mode, disabled, c, sl, sr, swing_label, tip, vel, aep,  # noqa: ANN001, ANN201
                           z_top, swing_speed, vertical_speed):  # fmt: skip
    """``memberships_both`` and ``evaluation_inputs`` in one call."""
    gated, free = memberships_both(tip_x, mode, disabled, c, sl, sr, swing_label)
    return gated, free, evaluation_inputs(tip, vel, mode, aep, z_top, swing_speed, vertical_speed)


def observed(
    labels: tuple[np.ndarray, ...], tip_x: np.ndarray, state: HexapodState, robot: RobotConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The label memberships of tip x (B, n), phase gated and not (the label arrays
    ``rules.label_arrays``), and the GEM's inputs of ``state``, by one kernel."""
    c, r = np.ascontiguousarray, robot
    return memberships_and_inputs(
        c(tip_x, dtype=float), c(state.mode), c(state.disabled, dtype=bool), *labels,
        c(state.tip, dtype=float), c(state.tip_velocity, dtype=float), r.aep, r.z_top,
        r.swing_speed, r.vertical_speed,
    )  # fmt: skip


@numba.njit(cache=True)
def mixed_rewards(kinds, mode, vel, tip, end, aep, cm, speed, margin, v_scale, cm_max, bound):  # noqa: ANN001, ANN201
    """Each robot's built-in reward by its kind (B,) (``synth.rewards``): 0 speed
    (v_B / ``v_scale``), 1 margin (Cm / ``cm_max``), 2 speed-margin (v_B / ``v_scale``, a
    failure also where Cm < ``bound``), 3 stability (min(Sm, kinematic margins)
    ``margin`` (B,) / ``cm_max``); r = -1 at a failure, the failure rule as ``stopped``
    has it (``end`` (B,) each robot's AEP, or (0,) for ``aep`` itself). r and the
    failure flags (B,) each, every robot's the bits of its reward over the batch."""
    nb, n = mode.shape
    r = np.empty(nb)
    failure = np.empty(nb, dtype=np.bool_)
    for b in range(nb):
        e = end[b] if end.size else aep
        waiting = False
        for i in range(n):
            if mode[b, i] == 1 and vel[b, i, 2] < 0 and tip[b, i, 0] >= e - 1e-12:
                waiting = True
        bad = (cm[b] <= 0 or speed[b] <= 0) and not waiting
        kind = kinds[b]
        if kind == 2:
            bad = bad or cm[b] < bound
        failure[b] = bad
        if bad:
            r[b] = -1.0
        elif kind == 1:
            r[b] = cm[b] / cm_max
        elif kind == 3:
            r[b] = margin[b] / cm_max
        else:
            r[b] = speed[b] / v_scale
    return r, failure
