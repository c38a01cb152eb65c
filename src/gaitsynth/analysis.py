"""Gait analysis of a trace (thesis section 2.2.3): duty factors, which legs swing
together, stride and step length, a gait name, and run summaries.

Gait names: ``tripod`` (the two triples {R1, L2, R3} and {L1, R2, L3} alternate),
``tetrapod`` (three left-right pairs), ``wave`` (one leg at a time), ``standing``
(the body does not move), ``irregular`` (anything else, or not periodic).  A robot of
another leg count walks ``wave``, ``two-group`` (the tripod's kin: the two groups of
alternating neighbours) or ``three-group`` (the tetrapod's kin: three groups, each
side's legs spread evenly over them); docs/decisions/gait-names.md.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from gaitsynth.robot import stability
from gaitsynth.robot.config import LEG_NAMES, RobotConfig, side_rows, wave_groups
from gaitsynth.robot.stability import cog_in_support
from gaitsynth.trace import Trace

TRIPOD_GROUPS = (frozenset({"R1", "L2", "R3"}), frozenset({"L1", "R2", "L3"}))
#: nominal duty-factor windows of each periodic gait name
DUTY_RANGES = {"tripod": (0.40, 0.65), "tetrapod": (0.58, 0.76), "wave": (0.76, 0.92)}
#: the same windows for other leg counts (the wave's about its nominal (n - 1) / n)
DUTY_RANGES_N = {"two-group": DUTY_RANGES["tripod"], "three-group": DUTY_RANGES["tetrapod"]}


def duty_range(name: str, n_legs: int) -> tuple[float, float]:
    """The mean duty-factor window of a gait name on an n-legged robot: ``DUTY_RANGES``
    on six legs; the wave's on n legs is (n - 1) / n - 0.07 to + 0.09 (six legs: 0.76 to
    0.92), at most 0.97."""
    if n_legs == 6 or name not in ("wave", *DUTY_RANGES_N):
        return DUTY_RANGES[name]
    if name == "wave":
        nominal = (n_legs - 1) / n_legs
        return (round(nominal - 0.07, 6), round(min(nominal + 0.09, 0.97), 6))
    return DUTY_RANGES_N[name]


@dataclass(frozen=True)
class GaitReport:
    """What a window of a trace shows about the gait."""

    name: str
    duty_factor: dict[str, float | None]  #: stance fraction per leg (None: out of the gait)
    groups: list[list[str]]  #: legs that swing together
    periodic: bool
    cycles: dict[str, int]  #: complete cycles per leg in the window
    cycle_time: float | None  #: mean cycle time, s
    stride_length: float | None  #: body travel per leg cycle, m
    step_length: dict[
        str, float | None
    ]  #: mean stance stroke per leg (x at touchdown - lift-off), m
    window: tuple[int, int]

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["window"] = list(self.window)
        return d


def _swing_mask(trace: Trace) -> np.ndarray:
    return np.isin(trace.modes, (1, 2))


def analyse_gait(trace: Trace, start: int = 0, stop: int | None = None) -> GaitReport:
    """Duty factors, groups, periodicity and a name over steps [start, stop)."""
    stop = trace.steps if stop is None else min(stop, trace.steps)
    start = max(0, min(start, stop))
    legs = list(trace.legs)
    swing = _swing_mask(trace)[start:stop]
    off = trace.disabled[start:stop].any(axis=0)
    body = np.concatenate([[trace.body_x_initial], trace.body_x])[start : stop + 1]
    tip_x = trace.tip[start:stop, :, 0]
    t_len = stop - start
    duty: dict[str, float | None] = {}
    cycles: dict[str, int] = {}
    periods: list[float] = []
    cvs: list[float] = []
    strides: list[float] = []
    steps_len: dict[str, float | None] = {}
    for i, leg in enumerate(legs):
        if off[i] or t_len == 0:
            duty[leg], cycles[leg], steps_len[leg] = None, 0, None
            continue
        s = swing[:, i]
        prev = np.concatenate([[s[0]], s[:-1]])
        lifts = np.flatnonzero(s & ~prev)
        downs = np.flatnonzero(~s & prev)
        cycles[leg] = max(len(lifts) - 1, 0)
        if len(lifts) >= 2:
            a, b = lifts[0], lifts[-1]
            duty[leg] = float(1.0 - s[a:b].mean())
            per = np.diff(lifts)
            periods.extend(per.tolist())
            cvs.append(float(per.std() / per.mean()))
            strides.extend((body[lifts[1:]] - body[lifts[:-1]]).tolist())
        else:
            duty[leg] = float(1.0 - s.mean())
        # stance stroke: x just before lift-off minus x at the touchdown before it
        lens = []
        for lo in lifts:
            before = downs[downs < lo]
            if len(before) and before[-1] >= 1 and lo >= 1:
                lens.append(tip_x[before[-1] - 1, i] - tip_x[lo - 1, i])
        steps_len[leg] = float(np.mean(lens)) if lens else None
    groups = _groups(swing, legs, off)
    moved = float(body[-1] - body[0]) if len(body) else 0.0
    active = [leg for i, leg in enumerate(legs) if not off[i]]
    enough = all(cycles[leg] >= 2 for leg in active) if active else False
    duties = [duty[leg] for leg in active if duty[leg] is not None]
    periodic = bool(
        enough and cvs and max(cvs) <= 0.15 and duties and (max(duties) - min(duties)) <= 0.1
    )
    stroke = float(trace.config.get("robot", {}).get("stroke", 0.4))
    six = tuple(sorted(legs)) == tuple(sorted(LEG_NAMES))
    if moved <= 0.01 * stroke:
        name = "standing"
    elif not periodic or len(active) != len(legs):
        name = "wave" if periodic and all(len(g) == 1 for g in groups) else "irregular"
        if name == "wave" and not _in_range(duties, "wave", len(legs)):
            name = "irregular"
    else:
        name = _name(groups, duties) if six else _name_n(groups, duties, trace.robot)
    dt = trace.dt
    return GaitReport(
        name=name,
        duty_factor=duty,
        groups=groups,
        periodic=periodic,
        cycles=cycles,
        cycle_time=float(np.mean(periods) * dt) if periods else None,
        stride_length=float(np.mean(strides)) if strides else None,
        step_length=steps_len,
        window=(start, stop),
    )


def _in_range(duties: list[float], name: str, n_legs: int = 6) -> bool:
    lo, hi = duty_range(name, n_legs)
    return bool(duties) and lo <= float(np.mean(duties)) <= hi


def _name_n(groups: list[list[str]], duties: list[float], robot: RobotConfig) -> str:
    """The name of a periodic gait of every leg of a robot that is not the hexapod."""
    n = robot.n_legs
    sets = {frozenset(g) for g in groups}
    if len(groups) == n and _in_range(duties, "wave", n):
        return "wave"
    two = {frozenset(g) for g in wave_groups(robot, 2, 1)}
    if len(groups) == 2 and sets == two and _in_range(duties, "two-group", n):
        return "two-group"
    right, left = side_rows(robot)
    fair = {(len(right) // 3), -(-len(right) // 3)}, {(len(left) // 3), -(-len(left) // 3)}
    if (
        len(groups) == 3
        and all(
            len(set(g) & set(right)) in fair[0] and len(set(g) & set(left)) in fair[1]
            for g in groups
        )
        and _in_range(duties, "three-group", n)
    ):
        return "three-group"
    return "irregular"


def _name(groups: list[list[str]], duties: list[float]) -> str:
    sets = {frozenset(g) for g in groups}
    if sets == set(TRIPOD_GROUPS) and _in_range(duties, "tripod"):
        return "tripod"
    if (
        len(groups) == 3
        and all(len(g) == 2 and {leg[0] for leg in g} == {"L", "R"} for g in groups)
        and _in_range(duties, "tetrapod")
    ):
        return "tetrapod"
    if len(groups) == 6 and _in_range(duties, "wave"):
        return "wave"
    return "irregular"


def _groups(swing: np.ndarray, legs: list[str], off: np.ndarray) -> list[list[str]]:
    """Legs whose swing phases overlap mostly (Jaccard >= 0.7) swing together."""
    n = len(legs)
    parent = list(range(n))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i in range(n):
        for j in range(i + 1, n):
            if off[i] or off[j]:
                continue
            inter = np.sum(swing[:, i] & swing[:, j])
            union = np.sum(swing[:, i] | swing[:, j])
            if union and inter / union >= 0.7:
                parent[find(i)] = find(j)
    out: dict[int, list[str]] = {}
    for i in range(n):
        if not off[i]:
            out.setdefault(find(i), []).append(legs[i])
    return sorted(out.values(), key=lambda g: legs.index(g[0]))


def support_feet(trace: Trace) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body-frame foot xy at the start (T, n, 2) and end (T, n, 2) of each step, and the
    support set (T, n) of the step (stance modes with contact); the leg frames moved
    where the run moved the working spaces (``workspace_offsets``)."""
    off = workspace_offsets(trace)  # (T + 1, n, 2): before the first step, then each row's
    tips = np.concatenate([trace.tip_initial[None], trace.tip], axis=0)
    start = off[:-1] + tips[:-1, :, :2]
    end = off[1:] + tips[1:, :, :2]
    support = np.isin(trace.modes, (-2, -1)) & trace.contact
    return start, end, support


def workspace_offsets(trace: Trace) -> np.ndarray:
    """(T + 1, n, 2) body-frame xy of each leg frame's origin before the first step and
    at the end of each step: the robot's, moved from a step on by the shift the run's
    config records there (``respreads``: ``Simulator.respread``)."""
    off = np.broadcast_to(trace.robot.foot_xy_offset(), (trace.steps + 1, len(trace.legs), 2))
    moves = trace.config.get("respreads") or []
    if not moves:
        return off
    off = off.copy()
    for mv in moves:  # in force from row step on (row 0 of ``off`` is before step 0)
        off[int(mv["step"]) + 1 :, :, 0] = trace.robot.foot_xy_offset()[:, 0] + np.asarray(
            mv["shift"], dtype=float
        )
    return off


def sm_margin(trace: Trace) -> np.ndarray:
    """(T,) ``stability.sm_margin`` of each step, m: what the ``stability`` reward pays."""
    return stability.sm_margin(
        trace.sm, trace.tip[..., 0], trace.modes, trace.contact, trace.disabled, trace.robot.pep
    )


def stability_violations(trace: Trace, tol: float = 1e-9) -> int:
    """Steps in which the body moved with the CoG outside the support polygon (by more
    than ``tol`` m), by a brute-force test at the start and at the end of each step.
    The body may travel up to the boundary: Cm is the distance it can still travel."""
    start, end, support = support_feet(trace)
    moved = trace.speed > 0
    ok = cog_in_support(start, support, tol) & cog_in_support(end, support, tol)
    return int(np.sum(moved & ~ok))


def first_cycle_end(trace: Trace) -> int:
    """Step by which every leg in the gait has completed one swing (lift and touchdown);
    if some leg never does, the first step at which the body moved (0 if it never did)."""
    swing = _swing_mask(trace)
    done = np.zeros(trace.steps, dtype=bool)
    ends = []
    for i in range(len(trace.legs)):
        if trace.disabled[:, i].any():
            continue
        s = swing[:, i]
        prev = np.concatenate([[False], s[:-1]])
        downs = np.flatnonzero(~s & prev)
        lifts = np.flatnonzero(s & ~prev)
        if not len(lifts) or not len(downs[downs > lifts[0]]):
            ends = None
            break
        ends.append(int(downs[downs > lifts[0]][0]))
    if ends:
        return max(ends)
    del done
    moved = np.flatnonzero(trace.speed > 0)
    return int(moved[0]) if len(moved) else 0


def runs_of(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first index, length) of each run of True in a 1-D boolean array."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [(int(a), int(b - a)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def longest_run(mask: np.ndarray) -> int:
    """The length of the longest run of True in a 1-D boolean array (0 if none)."""
    return max((n for _, n in runs_of(mask)), default=0)


def stalled_mask(trace: Trace) -> np.ndarray:
    """(T,) steps in which nothing moved: v_B = 0 and no tip moved relative to the body."""
    tips = np.concatenate([trace.tip_initial[None], trace.tip], axis=0)
    still = np.all(np.abs(np.diff(tips, axis=0)) < 1e-12, axis=(1, 2))
    return (trace.speed <= 0) & still


def stuck_from(trace: Trace, min_steps: int = 100) -> int | None:
    """First step of the final stall, if the run ends with at least ``min_steps`` steps in
    which nothing moved (stuck for good); None otherwise."""
    st = stalled_mask(trace)
    if len(st) < min_steps or not st[-min_steps:].all():
        return None
    moving = np.flatnonzero(~st)
    return int(moving[-1] + 1) if len(moving) else 0


def hung_in_hole(trace: Trace, min_steps: int = 20) -> bool:
    """Whether some foot lowered into a hole deeper than reach: a tip descending (mode 1)
    without contact at the bottom of its working space for ``min_steps`` steps in a row."""
    bottom = trace.robot.z_bottom + 1e-9
    hang = (trace.modes == 1) & ~trace.contact & (trace.tip[..., 2] <= bottom)  # (T, n)
    run = np.zeros(hang.shape[1], dtype=np.int64)
    for row in hang:
        run = np.where(row, run + 1, 0)
        if np.any(run >= min_steps):
            return True
    return False


def velocity_law_check(trace: Trace) -> dict[str, float | int]:
    """Eq. 3.39 at every step: with k legs swinging forward at rho and the other enabled
    legs supporting, v_B = k rho / (n - k), unless the critical margin clipped it."""
    robot = trace.robot
    rho, dt = robot.swing_speed, trace.dt
    vx = trace.tip_velocity[..., 0]
    swing = _swing_mask(trace)
    at_rho = swing & np.isclose(vx, rho, rtol=0, atol=1e-9)
    support = np.isin(trace.modes, (-2, -1)) & trace.contact
    active = ~trace.disabled
    k = at_rho.sum(axis=1)
    n_sup = support.sum(axis=1)
    clean = np.all(~active | at_rho | support, axis=1) & (k > 0) & (n_sup > 0)
    expected = np.where(clean, k * rho / np.maximum(n_sup, 1), 0.0)
    clipped = np.isclose(trace.speed * dt, trace.cm, rtol=0, atol=1e-12) & (
        trace.speed < expected - 1e-12
    )
    checked = clean & ~clipped
    resid = np.abs(trace.speed - expected)[checked]
    return {
        "steps_checked": int(checked.sum()),
        "steps_clipped": int((clean & clipped).sum()),
        "max_residual": float(resid.max()) if resid.size else 0.0,
    }


def predicted_speed(trace: Trace, group_size: int) -> float:
    """Mean body speed a fixed wave gait's cycle timing predicts on flat ground, m/s:
    per group, Sd / rho of swing at v_B = k rho / (n - k), then the descent stop."""
    robot = trace.robot
    sim = trace.simulator
    n = len(trace.legs)
    k = group_size
    ground = robot.hip_height - robot.height(sim.posture)
    swing_steps = np.ceil(robot.stroke / (robot.swing_speed * sim.dt) - 1e-9)
    rise = (robot.z_top - ground) / (robot.vertical_speed * sim.dt)
    descent_steps = np.ceil(rise - 1e-9)
    travel = robot.stroke * k / (n - k)
    return float(travel / ((swing_steps + descent_steps) * sim.dt))


def summarise(trace: Trace, window: int | None = None) -> dict[str, Any]:
    """The run figures of ``gaitsynth run --json``."""
    steps = trace.steps
    distance = float(trace.body_x[-1] - trace.body_x_initial) if steps else 0.0
    first = first_cycle_end(trace) if steps else 0
    stalled = stalled_mask(trace) if steps else np.zeros(0, bool)
    start = 0 if window is None else max(0, steps - window)
    gait = analyse_gait(trace, start=start)
    goal = trace.terrain.length
    reached = np.flatnonzero(trace.body_x >= goal)
    return {
        "steps": steps,
        "distance": distance,
        "mean_speed": distance / (steps * trace.dt) if steps else 0.0,
        "stalled_steps": int(stalled[first:].sum()),
        "stuck_from": stuck_from(trace) if steps else None,
        "first_cycle_end": first,
        "min_cm": float(trace.cm.min()) if steps else 0.0,
        "mean_cm": float(trace.cm.mean()) if steps else 0.0,
        "stability_violations": stability_violations(trace) if steps else 0,
        "blocked_steps": int(trace.blocked.any(axis=1).sum()),
        "reached_goal": bool(len(reached)),
        "time_to_goal": float(trace.t[reached[0]]) if len(reached) else None,
        "gait": {
            "name": gait.name,
            "duty_factor": gait.duty_factor,
            "groups": gait.groups,
            "periodic": gait.periodic,
            "cycle_time": gait.cycle_time,
            "stride_length": gait.stride_length,
            "step_length": gait.step_length,
        },
    }
