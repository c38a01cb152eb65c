"""Reinforcement signals for the gait synthesizer (thesis sections 3.2.3 and 5.2).

Each is a plug-in ``reward(state, robot) -> (r, failure)`` over the batch.  Common to
all: r = -1 (a failure) when Cm = 0 or v_B = 0, except while a swinging leg waits at
its AEP (it is descending onto a foothold).
"""

from __future__ import annotations

from typing import Protocol

import numba
import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import HexapodState
from gaitsynth.robot.stability import sm_margin


class Reward(Protocol):
    """A reward plug-in: a ``name`` and a call over the batch (module docstring)."""

    name: str

    def __call__(self, state: HexapodState, robot: RobotConfig) -> tuple[np.ndarray, np.ndarray]:
        """(r (B,), failure (B,) bool) for the step that led to ``state``."""
        ...


def waiting_at_aep(state: HexapodState, robot: RobotConfig) -> np.ndarray:
    """(B,) some swinging leg waits at its AEP: it is descending there (mode 1, tip moving
    down) towards a foothold.  A tip that rests (at the top, or at the bottom of a hole
    it cannot reach through) is not waiting: standing still then is a failure.  With a
    gait stroke (``HexapodState.swing_end``) its swings end, and legs wait, at its AEP'."""
    c = np.ascontiguousarray
    return waiting(c(state.mode), c(state.tip_velocity, dtype=float), c(state.tip, dtype=float),
                   _swing_end(state), robot.aep)  # fmt: skip


def _swing_end(state: HexapodState) -> np.ndarray:
    """Each robot's AEP' (B,) for the kernels, or (0,) where every robot's is the AEP."""
    end = state.swing_end
    return np.zeros(0) if end is None else np.ascontiguousarray(end, dtype=float)


@numba.njit(cache=True)
def waits(mode, vel, tip, b, end):  # noqa: ANN001, ANN201
    """Whether a swinging leg of robot b waits at its AEP ``end`` (m): mode 1, tip moving
    down (``vel`` (B, n, 3), m/s), tip x (``tip`` (B, n, 3), m) >= end - 1e-12."""
    for i in range(mode.shape[1]):
        if mode[b, i] == 1 and vel[b, i, 2] < 0 and tip[b, i, 0] >= end - 1e-12:
            return True
    return False


@numba.njit(cache=True)
def waiting(mode, vel, tip, end, aep):  # noqa: ANN001, ANN201
    """``waits`` (B,) of every robot: ``end`` (B,) each robot's AEP', or (0,) for ``aep``."""
    nb = mode.shape[0]
    out = np.empty(nb, dtype=np.bool_)
    for b in range(nb):
        out[b] = waits(mode, vel, tip, b, end[b] if end.size else aep)
    return out


@numba.njit(cache=True)
def mixed_rewards(kinds, mode, vel, tip, end, aep, cm, speed, margin, v_scale, cm_max, bound):  # noqa: ANN001, ANN201
    """Each robot's built-in reward by its kind (B,) (``BuiltinReward.kind``): 0 speed
    (v_B / ``v_scale``), 1 margin (Cm / ``cm_max``), 2 speed-margin (v_B / ``v_scale``, a
    failure also where Cm < ``bound``), 3 stability (min(Sm, kinematic margins)
    ``margin`` (B,) / ``cm_max``). r = -1 at a failure: Cm <= 0 or v_B <= 0 while no
    swinging leg ``waits`` at its AEP (``end`` (B,) each robot's AEP', or (0,) for
    ``aep``). r and the failure flags (B,) each; a robot's reward reads its own row only."""
    nb = mode.shape[0]
    r = np.empty(nb)
    failure = np.empty(nb, dtype=np.bool_)
    for b in range(nb):
        bad = (cm[b] <= 0 or speed[b] <= 0) and not waits(
            mode, vel, tip, b, end[b] if end.size else aep
        )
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


_Pair = tuple[np.ndarray, np.ndarray]  #: (r (B,), failure (B,) bool)


class BuiltinReward:
    """A reward of this module: ``mixed_rewards`` of its ``kind`` for every robot. The
    failure rule (module docstring) is common to all."""

    name: str
    kind: int
    bound = 0.0  #: m: the speed-margin reward's Cm bound (unused by the others)

    def __call__(self, state: HexapodState, robot: RobotConfig) -> _Pair:
        return _mixed(np.full(state.mode.shape[0], self.kind, dtype=np.int8), state, robot,
                      self.bound)  # fmt: skip


class SpeedReward(BuiltinReward):
    """r = v_B / rho (eq. 5.1): the tripod's speed earns 1."""

    name, kind = "speed", 0


class MarginReward(BuiltinReward):
    """r = Cm / Cm_max, Cm_max = Sd (section 5.2)."""

    name, kind = "margin", 1


class StabilityReward(BuiltinReward):
    """r = min(Sm, kinematic margins of the support legs) / Cm_max: Cm with the stability
    margin Sm (distance to any edge of the support polygon) in place of the front margin,
    the thesis's words for Cm in 5.2 ("the minimum of stability margin and kinematic
    margin").  Unlike ``margin`` it also sees the side edges of the support polygon."""

    name, kind = "stability", 3


#: m: the speed-margin reward's default bound on Cm, a quarter of the default stroke Sd
#: (docs/decisions/speed-margin-bound.md: the smallest bound in 0.05 m steps that
#: a speed-trained robot does not already keep on nearly every step)
CM_BOUND = 0.10


class SpeedMarginReward(BuiltinReward):
    """r = v_B / rho, and r = -1 whenever Cm is below ``bound`` (m) (section 5.2, Fig. 5.3)."""

    name, kind = "speed-margin", 2

    def __init__(self, bound: float = CM_BOUND) -> None:
        if not bound > 0:
            raise ConfigError(f"the Cm bound must be > 0, got {bound}")
        self.bound = bound


#: the rewards ``mixed_rewards`` computes, by its kind (these classes exactly: a
#: subclass may have its own call)
KINDS: dict[type, int] = {k: k.kind for k in (SpeedReward, MarginReward, SpeedMarginReward,
                                               StabilityReward)}  # fmt: skip


class RewardsByName:
    """Each robot's reward by its own name ((B,) names): the caller's ``default``
    plug-in for ``default_name``, alone when every robot names it; built-in rewards
    only, in one ``mixed_rewards``; else every reward the batch names taken over the
    batch, each robot's picked (a reward is robot by robot, so a robot gets the same bits
    as in a batch of its own). The names' groups are kept while the names' bits stand
    (compared, not tracked: the array is the caller's)."""

    def __init__(self, default_name: str, cm_bound: float) -> None:
        self.default_name, self.cm_bound = default_name, cm_bound
        self._made: dict[str, Reward] = {}
        self._kept: tuple[tuple, list[tuple[str, np.ndarray]]] | None = None
        self._kinds_kept: tuple[list, Reward, np.ndarray | None] | None = None

    def groups(self, names: np.ndarray) -> list[tuple[str, np.ndarray]]:
        """The rewards ``names`` holds, sorted, each with its robots (B,) bool."""
        key = (names.dtype.str, names.shape, names.tobytes())
        if self._kept is None or self._kept[0] != key:
            groups = [(str(n), names == n) for n in np.unique(names)]
            for _, m in groups:
                m.flags.writeable = False  # reused while the names stand
            self._kept = (key, groups)
        return self._kept[1]

    def _reward(self, name: str, default: Reward) -> Reward:
        """The reward of robots that name ``name``: ``default`` for ``default_name``."""
        if name == self.default_name:
            return default
        if (reward := self._made.get(name)) is None:
            reward = self._made[name] = make_reward(name, self.cm_bound)
        return reward

    def kinds(self, groups: list[tuple[str, np.ndarray]], default: Reward) -> np.ndarray | None:
        """Each robot's ``mixed_rewards`` kind (B,) int8 (kept with the groups), or None
        where a group's reward is not one of this module's exactly (a plug-in, a
        subclass) or a speed-margin reward's bound is not ``cm_bound``."""
        hit = self._kinds_kept
        if hit is not None and hit[0] is groups and hit[1] is default:
            return hit[2]
        kinds: np.ndarray | None = np.zeros(groups[0][1].shape, dtype=np.int8)
        for name, m in groups:
            reward = self._reward(name, default)
            kind = KINDS.get(type(reward), -1)
            if kind < 0 or (kind == 2 and reward.bound != self.cm_bound):  # type: ignore[attr-defined]
                kinds = None
                break
            kinds[m] = kind  # type: ignore[index]
        self._kinds_kept = (groups, default, kinds)
        return kinds

    def __call__(
        self, names: np.ndarray, state: HexapodState, robot: RobotConfig, default: Reward
    ) -> _Pair:
        groups = self.groups(names)
        if not groups or (len(groups) == 1 and groups[0][0] == self.default_name):
            return default(state, robot)
        if (kinds := self.kinds(groups, default)) is not None:
            return _mixed(kinds, state, robot, self.cm_bound)
        r = np.empty(names.shape)
        failure = np.empty(names.shape, dtype=bool)
        for name, m in groups:
            rr, ff = self._reward(name, default)(state, robot)
            np.copyto(r, rr, where=m)  # r[m] = rr[m] without the two temporaries
            np.copyto(failure, ff, where=m)
        return r, failure


def _mixed(kinds: np.ndarray, state: HexapodState, robot: RobotConfig, bound: float) -> _Pair:
    """``mixed_rewards`` of robots of the built-in ``kinds`` (B,) int8, the stability
    reward's margin worked out only if some robot learns from it."""
    c = np.ascontiguousarray
    margin = np.zeros(0)
    if (kinds == 3).any():
        margin = c(sm_margin(state.sm, state.tip[..., 0], state.mode, state.contact,
                             state.disabled, robot.pep), dtype=float)  # fmt: skip
    return mixed_rewards(
        kinds, c(state.mode), c(state.tip_velocity, dtype=float), c(state.tip, dtype=float),
        _swing_end(state), robot.aep, c(state.cm, dtype=float), c(state.speed, dtype=float),
        margin, robot.swing_speed, robot.cm_max, bound,
    )  # fmt: skip


def make_reward(name: str, cm_bound: float = CM_BOUND) -> Reward:
    """The built-in reward ``name`` (one of ``REWARD_NAMES``; ``cm_bound``, m: the
    speed-margin reward's bound); ConfigError naming the choices otherwise."""
    if name == "speed":
        return SpeedReward()
    if name == "margin":
        return MarginReward()
    if name == "speed-margin":
        return SpeedMarginReward(cm_bound)
    if name == "stability":
        return StabilityReward()
    raise ConfigError(f"unknown reward {name!r} (expected {', '.join(REWARD_NAMES)})")


#: the reward plug-ins ``make_reward`` knows
REWARD_NAMES = ("speed", "margin", "speed-margin", "stability")
