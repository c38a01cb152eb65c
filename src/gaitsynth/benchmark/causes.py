"""Why a benchmark walk did not cross, read from what it recorded each control step
(issue 40: where a controller misses the target, the report says why, measured).

A walk's ``StepLog`` holds, per control step, the plan's modes, the foot switches, the
legs out of the gait, blocked swings and ground searches, the plan's advance and the
body's x; on MuJoCo also the body's tilt, whether it touches the ground, its lowest
corner's clearance over the ground under it, and whether the CoG lies over the loaded
feet. ``classify`` names one cause per walk that did not cross, with the figures it was
read from. Nothing is typed in: every cause is a rule over the log, stated here once.

Falls (the step the walk ended):

* ``fall: body down``: the torso touched the ground, the tilt below the limit;
* ``fall: tilt past limit``: the body tilted past 30 deg before touching.

Their figures: the tilt then, the loaded feet then, how many of the ``FALL_WINDOW``
steps before it had the CoG outside the loaded feet's polygon, the least clearance in
that window, the lifts (stance to rising) and the stance legs made descending (released:
``PhysicsConfig.release_steps``) in it, the steps since the last leg event (a loss; None
without one) and the legs in swing then.

Stuck (the last ``STUCK_STEPS`` steps advanced the body less than ``STUCK_ADVANCE``),
the first rule that holds over that window:

* ``stuck: plan walks, body does not``: the plan advanced at least ``STUCK_ADVANCE``
  (the feet slip, or the body is held);
* ``stuck: a swing finds no ground``: a leg in the gait descended (mode 1) without
  touching for over half the window, or searched for ground (a hole under it), a
  stalled gait's steps back not counted;
* ``stuck: a swing blocked``: a swinging leg was held by an obstacle over half the
  window;
* ``stuck: stalled, feet step back``: a stalled gait's stance feet stepped back
  (``lifting.steps_back``: a foot down in a stance mode turns descending) at least
  twice in the window;
* ``stuck: a stance foot without ground``: a leg in a stance mode did not touch for over
  half the window;
* ``stuck: standing, no leg lifts``: every leg in the gait in a stance mode and
  touching for over half the window (the lift rule keeps every leg down);
* ``stuck: other``.

Their figures: the plan's and the body's advance over the window, the legs in the gait,
and whether a leg was lost before the window. A walk neither crossed, fell, stuck nor
flagged is ``time limit: still walking`` (its distance); a flagged one is ``flagged``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

FALL_WINDOW = 20  #: control steps before a fall that its figures look at
SUPPORT, CANDIDATE, DESCEND, RECOVER = -2, -1, 1, 2  #: the simulator's modes

FALL_CAUSES = ("fall: body down", "fall: tilt past limit")
STUCK_CAUSES = (
    "stuck: plan walks, body does not",
    "stuck: a swing finds no ground",
    "stuck: a swing blocked",
    "stuck: stalled, feet step back",
    "stuck: a stance foot without ground",
    "stuck: standing, no leg lifts",
    "stuck: other",
)
OTHER_CAUSES = ("time limit: still walking", "flagged")
CAUSES = FALL_CAUSES + STUCK_CAUSES + OTHER_CAUSES


@dataclass
class StepLog:
    """Per control step of one walk (robot 0): appended by ``add``, read as arrays."""

    legs: tuple[str, ...]
    modes: list[np.ndarray] = field(default_factory=list)  #: (n,) int
    touch: list[np.ndarray] = field(default_factory=list)  #: (n,) bool foot switch
    disabled: list[np.ndarray] = field(default_factory=list)  #: (n,) bool
    blocked: list[np.ndarray] = field(default_factory=list)  #: (n,) bool
    searching: list[np.ndarray] = field(default_factory=list)  #: (n,) bool
    advance: list[float] = field(default_factory=list)  #: the plan's advance, m
    body_x: list[float] = field(default_factory=list)  #: the body's x, m
    tilt_deg: list[float] = field(default_factory=list)  #: MuJoCo only
    body_down: list[bool] = field(default_factory=list)  #: MuJoCo only
    clearance_m: list[float] = field(default_factory=list)  #: MuJoCo only
    cog_inside: list[bool] = field(default_factory=list)  #: MuJoCo only

    def add(self, modes: np.ndarray, touch: np.ndarray, disabled: np.ndarray,
            blocked: np.ndarray, searching: np.ndarray, advance: float,
            body_x: float) -> None:  # fmt: skip
        self.modes.append(np.array(modes, dtype=np.int8))
        self.touch.append(np.array(touch, dtype=bool))
        self.disabled.append(np.array(disabled, dtype=bool))
        self.blocked.append(np.array(blocked, dtype=bool))
        self.searching.append(np.array(searching, dtype=bool))
        self.advance.append(float(advance))
        self.body_x.append(float(body_x))

    def add_body(self, tilt_deg: float, body_down: bool, clearance_m: float,
                 cog_inside: bool) -> None:  # fmt: skip
        self.tilt_deg.append(float(tilt_deg))
        self.body_down.append(bool(body_down))
        self.clearance_m.append(float(clearance_m))
        self.cog_inside.append(bool(cog_inside))


def _names(legs: tuple[str, ...], mask: np.ndarray) -> list[str]:
    return [n for n, m in zip(legs, mask, strict=True) if m]


def fall_cause(log: StepLog, step: int, fall_tilt_deg: float,
               event_steps: list[int]) -> tuple[str, dict[str, Any]]:  # fmt: skip
    """The cause and figures of a fall at control step ``step`` (index into the log)."""
    tilt = log.tilt_deg[step]
    kind = FALL_CAUSES[1] if tilt > fall_tilt_deg else FALL_CAUSES[0]
    lo = max(0, step - FALL_WINDOW + 1)
    modes, touch = log.modes[step], log.touch[step]
    loaded = ((modes == SUPPORT) | (modes == CANDIDATE)) & touch & ~log.disabled[step]
    before = [s for s in event_steps if s <= step]
    prev = np.array(log.modes[max(0, lo - 1) : step])
    now = np.array(log.modes[max(0, lo - 1) + 1 : step + 1])
    was = (prev == SUPPORT) | (prev == CANDIDATE)
    return kind, {
        "tilt_deg": tilt,
        "loaded_feet": int(loaded.sum()),
        "cog_outside_steps": int(sum(not c for c in log.cog_inside[lo : step + 1])),
        "window_steps": step + 1 - lo,
        "min_clearance_m": float(min(log.clearance_m[lo : step + 1])),
        "steps_since_leg_event": step - max(before) if before else None,
        "lifts": int(np.sum(was & (now == RECOVER))),
        "stance_to_descend": int(np.sum(was & (now == DESCEND))),
        "swinging": _names(log.legs, ((modes == DESCEND) | (modes == RECOVER))
                           & ~log.disabled[step]),  # fmt: skip
    }


def steps_back(log: StepLog) -> np.ndarray:
    """(T, n) bool: the steps in which a leg steps back as a stalled gait's stance foot
    does (``Simulator.step``'s ``relocate``): from a stance mode with its foot down it
    turns descending (mode 1: it rises, moves back and lowers) -- a swing starts in
    mode 2, a released stance foot had no ground -- until it is down again."""
    modes = np.array(log.modes)
    touch = np.array(log.touch, dtype=bool)
    out = np.zeros(touch.shape, dtype=bool)
    for t in range(1, len(modes)):
        was = ((modes[t - 1] == SUPPORT) | (modes[t - 1] == CANDIDATE)) & touch[t - 1]
        lowering = modes[t] == DESCEND
        out[t] = lowering & (was | (out[t - 1] & ~touch[t - 1]))
    return out


def stuck_cause(log: StepLog, window: int, min_advance: float,
                event_steps: list[int]) -> tuple[str, dict[str, Any]]:  # fmt: skip
    """The cause and figures of a walk stuck over its last ``window`` steps."""
    sl = slice(len(log.modes) - window, len(log.modes))
    modes, touch = np.array(log.modes[sl]), np.array(log.touch[sl])
    active = ~np.array(log.disabled[sl])
    blocked, searching = np.array(log.blocked[sl]), np.array(log.searching[sl])
    every = steps_back(log)
    first = every & ~np.vstack([np.zeros((1, every.shape[1]), bool), every[:-1]])
    back, starts = every[sl], first[sl]  # stepping back; a step back's first step
    x = log.body_x
    plan = float(np.sum(log.advance[sl]))
    body = x[-1] - x[len(x) - window - 1] if len(x) > window else x[-1] - x[0]
    stance = (modes == SUPPORT) | (modes == CANDIDATE)
    half = window / 2

    def legs(mask: np.ndarray) -> list[str]:
        return _names(log.legs, (mask & active).sum(axis=0) > half)

    no_ground = legs((((modes == DESCEND) & ~touch) | searching) & ~back)  # not a step back
    stepped = _names(log.legs, starts.any(axis=0))
    held = legs(blocked & ((modes == DESCEND) | (modes == RECOVER)))
    unsupported = legs(stance & ~touch)
    standing = int(np.sum(np.all(~active | (stance & touch), axis=1)))
    start = len(log.modes) - window
    figures: dict[str, Any] = {
        "plan_advance_m": plan,
        "body_advance_m": float(body),
        "legs_in_gait": int(active[-1].sum()),
        "leg_lost_before": any(s <= start for s in event_steps),
    }
    if plan >= min_advance:
        return STUCK_CAUSES[0], figures
    if no_ground:
        return STUCK_CAUSES[1], {**figures, "legs": no_ground}
    if held:
        return STUCK_CAUSES[2], {**figures, "legs": held}
    if int(starts.sum()) >= 2:
        return STUCK_CAUSES[3], {**figures, "legs": stepped, "steps_back": int(starts.sum())}
    if unsupported:
        return STUCK_CAUSES[4], {**figures, "legs": unsupported}
    if standing > half:
        return STUCK_CAUSES[5], {**figures, "standing_steps": standing}
    return STUCK_CAUSES[6], figures
