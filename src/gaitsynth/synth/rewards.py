"""Reinforcement signals for the gait synthesizer (thesis sections 3.2.3 and 5.2).

Each is a plug-in ``reward(state, robot) -> (r, failure)`` over the batch.  Common to
all: r = -1 (a failure) when Cm = 0 or v_B = 0, except while a swinging leg waits at
its AEP (it is descending onto a foothold).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.robot import stability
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
    descending = (state.mode == 1) & (state.tip_velocity[..., 2] < 0)
    end = robot.aep if state.swing_end is None else state.swing_end[:, None]
    return np.any(descending & (state.tip[..., 0] >= end - 1e-12), axis=1)


def _stopped(state: HexapodState, robot: RobotConfig) -> np.ndarray:
    """(B,) the robot stands (Cm = 0 or v_B = 0) while no leg waits at its AEP: a failure.
    Compiled (``synth_jit.stopped``) where numba is, the same booleans."""
    if stability.USE_JIT:
        synth_jit = stability.kernels("gaitsynth.synth.synth_jit")

        c, b = np.ascontiguousarray, state.mode.shape[0]
        end = np.full(b, robot.aep) if state.swing_end is None else c(state.swing_end, dtype=float)
        return synth_jit.stopped(c(state.mode), c(state.tip_velocity[..., 2], dtype=float),
                                 c(state.tip[..., 0], dtype=float), end,
                                 c(state.cm, dtype=float), c(state.speed, dtype=float))  # fmt: skip
    return ((state.cm <= 0) | (state.speed <= 0)) & ~waiting_at_aep(state, robot)


_Pair = tuple[np.ndarray, np.ndarray]  #: (r (B,), failure (B,) bool)


class _Stopping:
    """A reward of this module: r and the failure flags from the state and the failure
    rule's verdict ``stopped`` (``_stopped``), which ``RewardsByName`` works out once
    for all the rewards of a batch."""

    name: str

    def __call__(self, state: HexapodState, robot: RobotConfig) -> tuple[np.ndarray, np.ndarray]:
        kind = KINDS.get(type(self), -1)  # a subclass's own ``given``: NumPy's code
        if stability.USE_JIT and kind >= 0:  # the same bits, one kernel
            kinds = np.full(state.mode.shape[0], kind, dtype=np.int8)
            return _mixed(kinds, state, robot, getattr(self, "bound", 0.0))
        return self.given(state, robot, _stopped(state, robot))

    def given(
        self, state: HexapodState, robot: RobotConfig, stopped: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError


class SpeedReward(_Stopping):
    """r = v_B / rho (eq. 5.1): the tripod's speed earns 1."""

    name = "speed"

    def given(self, state: HexapodState, robot: RobotConfig, stopped: np.ndarray) -> _Pair:
        return np.where(stopped, -1.0, state.speed / robot.swing_speed), stopped


class MarginReward(_Stopping):
    """r = Cm / Cm_max, Cm_max = Sd (section 5.2)."""

    name = "margin"

    def given(self, state: HexapodState, robot: RobotConfig, stopped: np.ndarray) -> _Pair:
        return np.where(stopped, -1.0, state.cm / robot.cm_max), stopped


class StabilityReward(_Stopping):
    """r = min(Sm, kinematic margins of the support legs) / Cm_max: Cm with the stability
    margin Sm (distance to any edge of the support polygon) in place of the front margin,
    the thesis's words for Cm in 5.2 ("the minimum of stability margin and kinematic
    margin").  Unlike ``margin`` it also sees the side edges of the support polygon."""

    name = "stability"

    def given(self, state: HexapodState, robot: RobotConfig, stopped: np.ndarray) -> _Pair:
        m = sm_margin(
            state.sm, state.tip[..., 0], state.mode, state.contact, state.disabled, robot.pep
        )
        return np.where(stopped, -1.0, m / robot.cm_max), stopped


#: m: the speed-margin reward's default bound on Cm, a quarter of the default stroke Sd
#: (docs/decisions/speed-margin-bound.md: the smallest bound in 0.05 m steps that
#: a speed-trained robot does not already keep on nearly every step)
CM_BOUND = 0.10


class SpeedMarginReward(_Stopping):
    """r = v_B / rho, and r = -1 whenever Cm is below ``bound`` (m) (section 5.2, Fig. 5.3)."""

    name = "speed-margin"

    def __init__(self, bound: float = CM_BOUND) -> None:
        if not bound > 0:
            raise ConfigError(f"the Cm bound must be > 0, got {bound}")
        self.bound = bound

    def given(self, state: HexapodState, robot: RobotConfig, stopped: np.ndarray) -> _Pair:
        bad = stopped | (state.cm < self.bound)
        return np.where(bad, -1.0, state.speed / robot.swing_speed), bad


#: the rewards ``synth_jit.mixed_rewards`` computes, by its kind
KINDS: dict[type, int] = {SpeedReward: 0, MarginReward: 1, SpeedMarginReward: 2,
                           StabilityReward: 3}  # fmt: skip


class RewardsByName:
    """Each robot's reward by its own name ((B,) names): every reward the batch names
    taken over the batch, each robot's picked (a reward is robot by robot, so a robot
    gets the same bits as in a batch of its own); the caller's ``default`` plug-in for
    ``default_name``, alone and unmasked when every robot names it. The names' groups
    are kept while the names' bits stand (compared, not tracked: the array is the
    caller's; ``np.unique`` over strings every step cost 2 % of ``experiment all``), and
    the failure rule is worked out once for this module's rewards."""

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

    def kinds(self, groups: list[tuple[str, np.ndarray]], default: Reward) -> np.ndarray | None:
        """Each robot's ``synth_jit.mixed_rewards`` kind (B,) int8 (kept with the groups),
        or None where a group's reward is not one of this module's exactly (a plug-in, a
        subclass) or a speed-margin reward's bound is not ``cm_bound``."""
        hit = self._kinds_kept
        if hit is not None and hit[0] is groups and hit[1] is default:
            return hit[2]
        kinds: np.ndarray | None = np.zeros(groups[0][1].shape, dtype=np.int8)
        for name, m in groups:
            reward = default if name == self.default_name else self._made.get(name)
            if reward is None:
                reward = self._made[name] = make_reward(name, self.cm_bound)
            kind = KINDS.get(type(reward), -1)
            if kind < 0 or (kind == 2 and reward.bound != self.cm_bound):  # type: ignore[attr-defined]
                kinds = None
                break
            kinds[m] = kind  # type: ignore[index]
        self._kinds_kept = (groups, default, kinds)
        return kinds

    def __call__(
        self, names: np.ndarray, state: HexapodState, robot: RobotConfig, default: Reward
    ) -> tuple[np.ndarray, np.ndarray]:
        groups = self.groups(names)
        if not groups or (len(groups) == 1 and groups[0][0] == self.default_name):
            return default(state, robot)
        if stability.USE_JIT and (kinds := self.kinds(groups, default)) is not None:
            return _mixed(kinds, state, robot, self.cm_bound)
        r = np.empty(names.shape)
        failure = np.empty(names.shape, dtype=bool)
        stopped = None
        for name, m in groups:
            if name == self.default_name:
                reward = default
            elif (reward := self._made.get(name)) is None:
                reward = self._made[name] = make_reward(name, self.cm_bound)
            if isinstance(reward, _Stopping):
                stopped = _stopped(state, robot) if stopped is None else stopped
                rr, ff = reward.given(state, robot, stopped)
            else:  # a plug-in of the caller's
                rr, ff = reward(state, robot)
            np.copyto(r, rr, where=m)  # r[m] = rr[m] without the two temporaries
            np.copyto(failure, ff, where=m)
        return r, failure


def _mixed(kinds: np.ndarray, state: HexapodState, robot: RobotConfig, bound: float) -> _Pair:
    """The built-in rewards of robots of several kinds (``RewardsByName.kinds``) in one
    kernel (``synth_jit.mixed_rewards``), the stability reward's margin only if some
    robot learns from it: each robot's the bits of its own reward."""
    synth_jit = stability.kernels("gaitsynth.synth.synth_jit")

    c = np.ascontiguousarray
    end = np.zeros(0) if state.swing_end is None else c(state.swing_end, dtype=float)
    margin = np.zeros(0)
    if (kinds == 3).any():
        margin = c(sm_margin(state.sm, state.tip[..., 0], state.mode, state.contact,
                             state.disabled, robot.pep), dtype=float)  # fmt: skip
    return synth_jit.mixed_rewards(
        kinds, c(state.mode), c(state.tip_velocity, dtype=float), c(state.tip, dtype=float),
        end, robot.aep, c(state.cm, dtype=float), c(state.speed, dtype=float), margin,
        robot.swing_speed, robot.cm_max, bound,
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
