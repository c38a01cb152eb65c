"""The rule base after legs leave the gait for good (thesis 6.2), and where the legs
left work.

A permanent loss makes the robot a robot of the legs left. Their rule base is generated
by the thesis's own method (``rules.build_rule_base``) for a robot of those legs alone,
at their own mounts, with each side's working spaces re-spread first: a side that lost
a leg moves its legs' working spaces forward or back together, so that the side's span
is centred on the CoG again, as far as each leg's reach allows (``respread_shift``).
The pattern family of the legs left is every cyclic order of one-leg waves on five
legs (``rules.wave_family``): it is the same for any naming of the legs, so no map onto
``RobotConfig.with_legs(5)``'s legs is needed; the stability filter runs on the legs'
own geometry. The rules are then written over all the robot's legs, the lost legs
left out of every rule (antecedent -1) and recommended stance (never applied: a leg out
of the gait takes no mode), so that GARIC keeps its networks (docs/decisions/leg-loss-switch.md).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.garic.asn import RuleBase
from gaitsynth.robot.config import LegMount, RobotConfig
from gaitsynth.synth.rules import STANCE, GaitRuleBase, build_rule_base


def reach_allowance(robot: RobotConfig) -> float:
    """How far (m) a leg's working space may move along the body axis from under its
    coxa joint with every point still reachable (``RobotConfig``'s reach check, its
    far edge Sd/2 + dx from the joint), rounded down to the millimetre; 0 if none."""
    z_abs_max = max(abs(-robot.hip_height - robot.lift_range / 2),
                    abs(-robot.hip_height + robot.lift_range / 2))  # fmt: skip
    legs = robot.femur + robot.tibia
    if z_abs_max >= legs:
        return 0.0
    r = robot.coxa + math.sqrt(legs**2 - z_abs_max**2)  # horizontal reach from the coxa
    if r <= robot.foot_spread:
        return 0.0
    h = math.sqrt(r**2 - robot.foot_spread**2)
    return max(0.0, math.floor((h - robot.stroke / 2) * 1000 - 1e-9) / 1000)


def respread_shift(robot: RobotConfig, out: frozenset[str]) -> np.ndarray:
    """(n,) m: how far each leg's working space moves forward (body x) once the legs
    ``out`` have left the gait: on each side that lost a leg, its legs left all move
    by the same amount (their spacing kept: their working spaces do not come to
    overlap), towards the side's span centred on the CoG (x = 0), at most
    ``reach_allowance``; zero on a side that lost none."""
    shift = np.zeros(robot.n_legs)
    allow = reach_allowance(robot)
    for side in (-1, 1):
        legs = [m for m in robot.legs if m.side == side]
        if not any(m.name in out for m in legs):
            continue
        left = [m for m in legs if m.name not in out]
        if not left:
            continue
        dx = float(np.clip(-np.mean([m.x for m in left]), -allow, allow))
        for m in left:
            shift[robot.leg_index(m.name)] = dx
    return shift


def remaining_robot(robot: RobotConfig, out: frozenset[str], shift: np.ndarray) -> RobotConfig:
    """The robot of the legs left (those not in ``out``), each leg's working space moved
    forward by its ``shift`` (m): in the kinematic model a leg is its working space, so
    the mount stands for the working space's centre (the reach from the real coxa joint
    is ``reach_allowance``'s check)."""
    legs = tuple(
        LegMount(name=m.name, x=round(m.x + float(shift[i]), 12) + 0.0, y=m.y)
        for i, m in enumerate(robot.legs)
        if m.name not in out
    )
    return robot.model_copy(update={"legs": legs})


@functools.lru_cache(maxsize=64)
def rules_without(
    robot: RobotConfig, out: frozenset[str], tripod_strokes: tuple[int, ...]
) -> tuple[GaitRuleBase, np.ndarray] | None:
    """The rule base of the legs left once ``out`` left the gait, over all the robot's
    legs (the lost ones in no rule), and the working spaces' shift (n,) m it was built
    for (``respread_shift``); None where the method gives none (no stable pattern, or no
    pattern on the label grid for that many legs: four, or seven). Kept per robot and
    legs (about a second a rule base)."""
    unknown = sorted(set(out) - set(robot.leg_names))
    if unknown:
        raise ConfigError(f"unknown legs {unknown} (expected some of {', '.join(robot.leg_names)})")
    if not out or len(out) > robot.n_legs - 3:
        return None
    shift = respread_shift(robot, out)
    try:
        rem = remaining_robot(robot, out, shift)
        grb = build_rule_base(rem, tripod_strokes=tripod_strokes)
    except ConfigError:
        return None
    cols = np.array([robot.leg_index(name) for name in rem.leg_names])
    r = grb.rules
    ants = np.full((r.n_rules, robot.n_legs), -1, dtype=np.int64)
    cons = np.full((r.n_rules, robot.n_legs), STANCE, dtype=np.int64)
    ants[:, cols] = r.antecedents
    cons[:, cols] = r.consequents
    rules = RuleBase(
        antecedents=ants,
        consequents=cons,
        consequent_init=r.consequent_init,
        antecedent_names=r.antecedent_names,
        consequent_names=r.consequent_names,
        rule_sources=r.rule_sources,
        output_gate=tuple(range(robot.n_legs)),
    )
    shift.flags.writeable = False  # shared by every synthesizer that asks
    return GaitRuleBase(rules, grb.labels, grb.patterns, grb.dropped, grb.variants), shift
