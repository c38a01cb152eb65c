"""The gait synthesizer's rule base, generated from wave-gait patterns (thesis 3.2.1).

The stroke is covered by fuzzy position labels (Fig. 3.5): stance labels A..E at
x = AEP, AEP - Sd/4, ..., PEP, and for swing one grid per gait family, F..J at
PEP, PEP + Sd/4, ..., AEP (tripod grid) and K, L, M at PEP, 0, AEP (tetrapod grid).
A label matches only a leg in its own phase.

Each pattern's cycle is sampled on that grid: while group q swings, its legs sit on
the swing labels one after the other and every stance leg moves Sd/4 per sample.
Each sample is a rule: IF each leg is in its label THEN each leg does next what the
pattern does -- Stance while it keeps supporting, Swing while it keeps swinging,
Transition at the end of either (at the AEP for a swing leg, at the PEP for a stance
leg).  A tripod gives 2 x 5 = 10 rules, a tetrapod 3 x 3 = 9.

Tripods are also generated with shorter strokes that end at the AEP (the "changing
overlapping areas" of section 3.2.1): a stroke of s quarters of Sd runs the stance
legs from A down to the s-th stance label and the swing legs over the last s + 1
swing labels, giving 2 (s + 1) rules whose Transition says "lift when the other
group reaches the AEP" wherever the stance group is.  Under the velocity law the
mean tip x of the legs never decreases (the stance legs give back exactly what the
swing legs take, and lose less when Cm stops the body), so a robot whose legs have
drifted forward can only walk a stroke that ends at the AEP; docs/decisions/short-tripod-strokes.md.

The family: every split of the six legs into two triples (tripods) and into three
left-right pairs in either cyclic order (tetrapods); kept only if the support
polygon of the stance legs holds the CoG strictly inside at every phase of the
cycle for the configured robot.

Any other leg count n (section 6.1: the method holds for every legged robot) gets the
same method from its own wave-gait patterns (``two_group_family``,
``three_group_family``): every split of the legs into two halves, and into three
groups that each take a fair share of either side's legs, in either cyclic order;
the same labels, sampling and stability filter (docs/decisions/n-legged-rule-base.md).
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numba
import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.gaits.patterns import GaitPattern, gait_name
from gaitsynth.garic.asn import RuleBase
from gaitsynth.garic.fuzzy import check_spreads
from gaitsynth.robot.config import LEG_NAMES, RobotConfig, side_rows
from gaitsynth.robot.stability import np_clip

STANCE, TRANSITION, SWING = 0, 1, 2
CONSEQUENT_NAMES = ("St", "Tr", "Sw")
#: initial task-share labels on -2..2 (Fig. 3.6): (c, sL, sR)
CONSEQUENT_INIT = np.array([[-2.0, 2.0, 2.0], [0.0, 2.0, 2.0], [2.0, 2.0, 2.0]])
#: the thesis prints label vectors in this leg order
THESIS_ORDER = ("R3", "R2", "R1", "L3", "L2", "L1")


@dataclass(frozen=True)
class PositionLabel:
    """A fuzzy position label: phase (0 stance, 1 swing), centre and spreads (m)."""

    name: str
    phase: int
    c: float
    s_left: float
    s_right: float


def position_labels(robot: RobotConfig) -> tuple[PositionLabel, ...]:
    """A..E (stance), F..J (swing, tripod grid), K..M (swing, tetrapod grid); on five
    legs also N, O (swing, the one-leg wave's grid: PEP and AEP, spread Sd) and P, Q, R
    (swing, the three-group gait's pairs: 3 Sd/4 in three samples, AEP - 3 Sd/4 to the
    AEP, spread 3 Sd/8)."""
    sd, aep, pep = robot.stroke, robot.aep, robot.pep
    q = sd / 4
    labels = [PositionLabel(n, 0, aep - j * q, q, q) for j, n in enumerate("ABCDE")]
    labels += [PositionLabel(n, 1, pep + j * q, q, q) for j, n in enumerate("FGHIJ")]
    labels += [PositionLabel(n, 1, pep + j * sd / 2, sd / 2, sd / 2) for j, n in enumerate("KLM")]
    if robot.n_legs == WAVE_ON_GRID:
        labels += [PositionLabel(n, 1, pep + j * sd, sd, sd) for j, n in enumerate("NO")]
        h = 1.5 * q
        labels += [PositionLabel(n, 1, aep - 3 * q + j * h, h, h) for j, n in enumerate("PQR")]
    return tuple(labels)


#: the leg count whose one-leg wave gait steps on the label grid (a stance leg moves
#: Sd / (n - 1) = Sd/4 a swing)
WAVE_ON_GRID = 5
#: groups in the pattern -> its swing labels: a stance leg moves Sd / (G - 1) a swing,
#: Sd/4 a sample on m = 1 + 4 / (G - 1) swing samples, labels Sd / (m - 1) apart with
#: that spread (the five-legged wave's two: N, O; docs/decisions/n-legged-rule-base.md)
_SWING_GRID = {2: "FGHIJ", 3: "KLM", WAVE_ON_GRID: "NO"}
#: (swing length, samples) in quarters of Sd -> the swing labels of a pattern of
#: unequal groups: the five-legged three-group gait's pairs step 3 Sd/4 in three
#: samples (P, Q, R), its single leg Sd in two (N, O; docs/decisions/leg-loss-switch.md)
_UNEQUAL_GRID = {(3, 3): "PQR", (4, 2): "NO"}
FULL_STROKE = 4  #: strokes are counted in quarters of Sd (the stance label spacing)
#: tripod strokes in the default rule base: every stroke the quarter grid can express
TRIPOD_STROKES = (4, 3, 2, 1)


def tripod_family() -> list[GaitPattern]:
    """Every split of the six legs into two triples (10 tripods), R1's triple first."""
    legs = ("R1", "R2", "R3", "L1", "L2", "L3")
    out = []
    for trio in itertools.combinations(legs, 3):
        if "R1" not in trio:
            continue  # each split once
        rest = tuple(x for x in legs if x not in trio)
        out.append(GaitPattern("tripod " + "".join(trio) + "|" + "".join(rest), (trio, rest)))
    return out


def tetrapod_family() -> list[GaitPattern]:
    """Every split of the legs into three left-right pairs (R1, R2, R3 each with a left
    leg), in either cyclic order (12 tetrapods)."""
    out = []
    for perm in itertools.permutations(("L1", "L2", "L3")):
        pairs = [("R1", perm[0]), ("R2", perm[1]), ("R3", perm[2])]
        for order in ((0, 1, 2), (0, 2, 1)):
            groups = tuple(pairs[i] for i in order)
            out.append(GaitPattern("tetrapod " + ">".join("".join(g) for g in groups), groups))
    return out


def _is_six(robot: RobotConfig) -> bool:
    return robot.leg_names == LEG_NAMES


def label_order(robot: RobotConfig) -> tuple[str, ...]:
    """Legs in the order the thesis prints label vectors: each side hind to front, the
    right side first (``THESIS_ORDER`` on six legs)."""
    right, left = side_rows(robot)
    return tuple(reversed(right)) + tuple(reversed(left))


def two_group_family(robot: RobotConfig) -> list[GaitPattern]:
    """Every split of the robot's legs into two halves, each split once (the first leg's
    half first); ``tripod_family`` on six legs; none for an odd count (unequal groups:
    their nominal cycle is off the label grid)."""
    if _is_six(robot):
        return tripod_family()
    legs = robot.leg_names
    n, name = len(legs), gait_name(robot, 2)
    if n % 2:
        return []
    out = []
    for first in itertools.combinations(legs, n // 2):
        if legs[0] not in first:
            continue
        rest = tuple(x for x in legs if x not in first)
        out.append(GaitPattern(f"{name} {''.join(first)}|{''.join(rest)}", (first, rest)))
    return out


def _fair(count: int, n_groups: int) -> set[int]:
    return {count // n_groups, -(-count // n_groups)}


def three_group_family(robot: RobotConfig) -> list[GaitPattern]:
    """Every split of the robot's legs into three groups, each holding a fair share of
    either side's legs (floor or ceil of a third: one right and one left leg on six
    legs), in either cyclic order; ``tetrapod_family`` on six legs; none unless three
    divides the count or the groups' unequal cycle is on the label grid (five legs:
    pairs step 3 Sd/4, the single leg Sd, every stance step a multiple of Sd/4;
    ``unequal_grid``)."""
    if _is_six(robot):
        return tetrapod_family()
    if robot.n_legs % 3 and robot.n_legs != WAVE_ON_GRID:
        return []
    right, left = side_rows(robot)
    name = gait_name(robot, 3)

    def fair_maps(row: tuple[str, ...]) -> list[tuple[int, ...]]:
        sizes = _fair(len(row), 3)
        return [
            a
            for a in itertools.product(range(3), repeat=len(row))
            if all(a.count(g) in sizes for g in range(3))
        ]

    out, seen = [], set()
    for ra in fair_maps(right):
        for la in fair_maps(left):
            groups = [
                tuple(
                    [r for r, g in zip(right, ra, strict=True) if g == k]
                    + [x for x, g in zip(left, la, strict=True) if g == k]
                )
                for k in range(3)
            ]
            if any(not g for g in groups):
                continue
            for order in ((0, 1, 2), (0, 2, 1)):
                cyc = [groups[i] for i in order]
                # one cycle, whichever group it starts from
                key = min(tuple(tuple(sorted(g)) for g in cyc[r:] + cyc[:r]) for r in range(3))
                if key in seen:
                    continue
                seen.add(key)
                pattern = GaitPattern(f"{name} " + ">".join("".join(g) for g in cyc), tuple(cyc))
                if len({len(g) for g in cyc}) == 1 or unequal_grid(pattern, robot) is not None:
                    out.append(pattern)
    return out


def unequal_grid(pattern: GaitPattern, robot: RobotConfig) -> list[tuple[str, int, int]] | None:
    """Per group of a pattern of unequal groups at the full stroke: its swing labels,
    its swing length and the stance legs' step while it swings, in quarters of Sd (the
    velocity law's cycle, ``GaitPattern.tip_x``: a group of k legs steps
    W (n - k) / n, moving the others W k / n); None where some length or step is off
    the quarter grid or its swing has no labels (``_UNEQUAL_GRID``)."""
    n = robot.n_legs
    k = np.array([len(g) for g in pattern.groups], dtype=float)
    s = FULL_STROKE * (n - k) / (n - k.min())  # swing lengths, quarters
    d = s * k / (n - k)  # stance steps, quarters
    out = []
    for sq, dq in zip(s, d, strict=True):
        si, di = int(round(sq)), int(round(dq))
        if abs(sq - si) > 1e-9 or abs(dq - di) > 1e-9 or (si, di + 1) not in _UNEQUAL_GRID:
            return None
        out.append((_UNEQUAL_GRID[(si, di + 1)], si, di))
    return out


def wave_family(robot: RobotConfig) -> list[GaitPattern]:
    """Every one-leg wave gait whose stance step is on the label grid (n - 1 divides the
    stroke's four quarters, n > 3: the five-legged robot's): one leg a group, every
    cyclic order of the legs (the first leg's group first). Empty for other counts."""
    legs = robot.leg_names
    n = len(legs)
    if n <= 3 or n not in _SWING_GRID:
        return []
    name = gait_name(robot, n)
    return [
        GaitPattern(f"{name} " + ">".join((legs[0], *rest)), tuple((x,) for x in (legs[0], *rest)))
        for rest in itertools.permutations(legs[1:])
    ]


def check_tripod_strokes(strokes: tuple[int, ...], name: str = "tripod_strokes") -> tuple[int, ...]:
    """``strokes`` if they are distinct and each 1..4 quarters of Sd, else ConfigError."""
    strokes = tuple(strokes)
    if (
        not strokes
        or len(set(strokes)) != len(strokes)
        or any(not 1 <= k <= FULL_STROKE for k in strokes)
    ):
        raise ConfigError(
            f"{name} must be distinct values in 1..{FULL_STROKE} (quarters of Sd), got {strokes}"
        )
    return strokes


def _check_stroke(pattern: GaitPattern, stroke: int) -> None:
    if not 1 <= stroke <= FULL_STROKE:
        raise ConfigError(f"stroke must be 1..{FULL_STROKE} quarters of Sd, got {stroke}")
    if len(pattern.groups) != 2 and stroke != FULL_STROKE:
        raise ConfigError(
            f"pattern {pattern.name!r}: shorter strokes exist only for two-group gaits "
            "(the tetrapod's swing grid K, L, M has no quarter steps)"
        )


def cycle_positions(
    pattern: GaitPattern, robot: RobotConfig, q: int, phi: float, stroke: int = FULL_STROKE
) -> np.ndarray:
    """(n,) nominal tip x of every leg while group q swings, at swing fraction phi, for a
    stroke of ``stroke`` quarters of Sd that ends at the AEP."""
    _check_stroke(pattern, stroke)
    return pattern.tip_x(robot, q, phi, robot.stroke * stroke / FULL_STROKE)


def is_statically_stable(
    pattern: GaitPattern, robot: RobotConfig, samples: int = 41, stroke: int = FULL_STROKE
) -> bool:
    """Whether the stance legs alone keep the CoG strictly inside at every phase (kept
    per pattern, robot, samples and stroke, all frozen: every synthesizer's rule base
    asks the same questions, about 0.1 s of them)."""
    return _statically_stable(pattern, robot, samples, stroke)


@functools.lru_cache(maxsize=4096)
def _statically_stable(pattern: GaitPattern, robot: RobotConfig, samples: int, stroke: int) -> bool:
    _check_stroke(pattern, stroke)
    length = robot.stroke * stroke / FULL_STROKE
    return pattern.min_margin(robot, samples, length) > 1e-9


@dataclass(frozen=True)
class GaitRuleBase:
    """The rule base plus what it came from: labels, kept and dropped patterns."""

    rules: RuleBase
    labels: tuple[PositionLabel, ...]
    patterns: tuple[GaitPattern, ...]
    dropped: tuple[GaitPattern, ...]
    #: (pattern name, stroke in quarters of Sd) of every stable variant that gave rules
    variants: tuple[tuple[str, int], ...] = ()


def pattern_rules(
    pattern: GaitPattern, robot: RobotConfig, stroke: int = FULL_STROKE
) -> list[tuple[list[str], list[int]]]:
    """(antecedent label names per leg, consequents per leg) of one pattern's samples,
    for a stroke of ``stroke`` quarters of Sd ending at the AEP (two-group gaits)."""
    groups = pattern.group_indices(robot)
    g_count = len(groups)
    _check_stroke(pattern, stroke)
    if len({len(g) for g in groups}) > 1:  # unequal groups: each its own swing grid
        per = unequal_grid(pattern, robot)
        if per is None:
            raise ConfigError(f"pattern {pattern.name!r}: its unequal groups are off the grid")
        grids, lifts = [p[0] for p in per], [p[1] for p in per]
    else:
        if g_count not in _SWING_GRID:
            raise ConfigError(f"pattern {pattern.name!r}: no label grid for {g_count} groups")
        grid = _SWING_GRID[g_count]
        if g_count == 2:
            grid = grid[FULL_STROKE - stroke :]  # the last stroke + 1 swing labels
        grids, lifts = [grid] * g_count, [stroke] * g_count
    owner = {int(i): p for p, idx in enumerate(groups) for i in idx}
    quarter = robot.stroke / 4
    out = []
    for q in range(g_count):
        grid = grids[q]
        m = len(grid)
        for s in range(m):
            phi = s / (m - 1)
            x = cycle_positions(pattern, robot, q, phi, stroke)
            names, cons = [], []
            for i in range(robot.n_legs):
                if i in groups[q]:
                    names.append(grid[s])
                    cons.append(TRANSITION if s == m - 1 else SWING)
                else:
                    j = int(round((robot.aep - x[i]) / quarter))
                    names.append("ABCDE"[j])
                    cons.append(TRANSITION if j == lifts[owner[i]] else STANCE)
            out.append((names, cons))
    return out


def build_rule_base(
    robot: RobotConfig | None = None,
    patterns: list[GaitPattern] | None = None,
    tripod_strokes: tuple[int, ...] = TRIPOD_STROKES,
) -> GaitRuleBase:
    """The GSM rule base from the wave-gait family (or the given patterns): every
    statically stable (pattern, stroke) variant, tripods at ``tripod_strokes`` quarters
    of Sd, tetrapods at the full stroke."""
    robot = robot or RobotConfig()
    tripod_strokes = check_tripod_strokes(tripod_strokes)
    family = (
        patterns
        if patterns is not None
        else two_group_family(robot) + three_group_family(robot) + wave_family(robot)
    )
    if not family:
        raise ConfigError(
            f"no wave-gait pattern on the label grid for {robot.n_legs} legs (equal groups: "
            "two need an even count, three a multiple of three, one-leg waves five legs)"
        )
    variants: list[tuple[GaitPattern, int]] = []
    for p in family:
        strokes = tripod_strokes if len(p.groups) == 2 else (FULL_STROKE,)
        variants += [(p, k) for k in strokes if is_statically_stable(p, robot, stroke=k)]
    kept = [p for p in family if any(v[0] is p for v in variants)]
    dropped = [p for p in family if p not in kept]
    if not kept:
        raise ConfigError(
            f"no statically stable gait pattern for this {robot.n_legs}-legged robot "
            "(each leaves the CoG outside the stance legs' polygon at some phase)"
        )
    labels = position_labels(robot)
    index = {lab.name: k for k, lab in enumerate(labels)}
    ants, conss, sources = [], [], []
    seen: set[tuple] = set()
    for p, k in variants:
        source = p.name if k == FULL_STROKE else f"{p.name} (stroke {k}/{FULL_STROKE})"
        for names, cons in pattern_rules(p, robot, k):
            key = (tuple(names), tuple(cons))
            if key in seen:
                continue
            seen.add(key)
            ants.append([index[n] for n in names])
            conss.append(cons)
            sources.append(source)
    rules = RuleBase(
        antecedents=np.array(ants, dtype=np.int64),
        consequents=np.array(conss, dtype=np.int64),
        consequent_init=CONSEQUENT_INIT.copy(),
        antecedent_names=tuple(lab.name for lab in labels),
        consequent_names=CONSEQUENT_NAMES,
        rule_sources=tuple(sources),
        output_gate=tuple(range(robot.n_legs)),
    )
    return GaitRuleBase(
        rules=rules,
        labels=labels,
        patterns=tuple(kept),
        dropped=tuple(dropped),
        variants=tuple((p.name, k) for p, k in variants),
    )


@functools.lru_cache(maxsize=64)
def _label_arrays(
    labels: tuple[PositionLabel, ...],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The labels' centres, spreads and swing flags (L,) each, checked once per label set."""
    c = np.array([lab.c for lab in labels], dtype=float)
    sl = np.array([lab.s_left for lab in labels], dtype=float)
    sr = np.array([lab.s_right for lab in labels], dtype=float)
    swing_label = np.array([lab.phase == 1 for lab in labels])
    check_spreads(sl, sr)
    for a in (c, sl, sr, swing_label):
        a.flags.writeable = False  # shared by every call with these labels
    return c, sl, sr, swing_label


#: the last label tuple's arrays by identity: ``_label_arrays``' cache hashes the 13
#: labels of a rule base at every call (7 us a step for one robot); a tuple of frozen
#: labels is the same labels as long as it is the same object
_LAST_LABELS: list[tuple[tuple[PositionLabel, ...], tuple[np.ndarray, ...]]] = []


def label_arrays(labels: tuple[PositionLabel, ...]) -> tuple[np.ndarray, ...]:
    """The labels' centres, spreads and swing flags (L,) each (read only), checked."""
    if _LAST_LABELS and _LAST_LABELS[0][0] is labels:
        return _LAST_LABELS[0][1]
    arrays = _label_arrays(tuple(labels))
    if isinstance(labels, tuple):  # immutable: kept by identity (a list is not)
        _LAST_LABELS[:] = [(labels, arrays)]
    return arrays


@numba.njit(cache=True)
def memberships_both(tip_x, mode, disabled, c, sl, sr, swing_label):  # noqa: ANN001, ANN201
    """Phase-gated and free memberships (B, n, L) each of tip x (B, n, m) to the labels
    (centres c, spreads sL, sR (m) and swing flags: (L,) each), legs' modes (B, n) and
    lost legs (B, n) (``leg_memberships``); arrays in C order."""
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


def leg_memberships_both(
    labels: tuple[PositionLabel, ...],
    tip_x: np.ndarray,
    mode: np.ndarray,
    disabled: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``leg_memberships`` phase gated and not, (B, n, L) each, from one evaluation of the
    labels' triangles (``memberships_both``)."""
    c = np.ascontiguousarray
    return memberships_both(c(tip_x, dtype=float), c(mode), c(disabled, dtype=bool),
                            *label_arrays(labels))  # fmt: skip


def leg_memberships(
    labels: tuple[PositionLabel, ...],
    tip_x: np.ndarray,
    mode: np.ndarray,
    disabled: np.ndarray,
    phase_gated: bool = True,
) -> np.ndarray:
    """Antecedent memberships mu (B, n, L) of each leg to each position label.

    A label matches only a leg in its phase: stance labels legs in modes -2, -1 and 1,
    swing labels legs in modes 2, 1 and -1.  The transition modes (-1: about to
    lift, 1: about to land) match both, so that a group caught half-way through its
    switch (some legs landed, the others still descending) still fires the rule of
    the next phase.  A leg out of the gait matches every label fully: it does not
    constrain the rules.
    """
    gated, free = leg_memberships_both(labels, tip_x, mode, disabled)
    return gated if phase_gated else free


def rule_table(grb: GaitRuleBase, robot: RobotConfig | None = None) -> str:
    """The rule table as text, legs in the thesis's order (R3 R2 R1 L3 L2 L1; on other
    leg counts each side hind to front, ``label_order``)."""
    robot = robot or RobotConfig()
    legs = label_order(robot)
    order = [robot.leg_index(n) for n in legs]
    r = grb.rules
    names = r.antecedent_names
    n = len(legs)
    w_ant, w_con = max(18, 2 * n - 1), max(24, 4 * n)
    head = f"{'#':>3}  {'antecedents':<{w_ant}}  {'consequents':<{w_con}}  pattern"
    lines = [f"legs: {' '.join(legs)}", head, "-" * len(head)]
    for k in range(r.n_rules):
        ant = " ".join(names[r.antecedents[k, i]] for i in order)
        con = " ".join(f"{CONSEQUENT_NAMES[r.consequents[k, i]]:<3}" for i in order)
        lines.append(f"{k + 1:>3}  {ant:<{w_ant}}  {con:<{w_con}}  {r.rule_sources[k]}")
    two, three, wave = (gait_name(robot, g) for g in (2, 3, robot.n_legs))
    waves = sum(p.name.startswith(wave + " ") for p in grb.patterns + grb.dropped)
    lines.append("")
    lines.append(
        f"{r.n_rules} rules from {len(grb.patterns)} statically stable patterns "
        f"({len(grb.variants)} pattern-stroke variants) "
        f"({sum(p.name.startswith(two + ' ') for p in grb.patterns)} {two}, "
        f"{sum(p.name.startswith(three + ' ') for p in grb.patterns)} {three}"
        + (f", {sum(p.name.startswith(wave + ' ') for p in grb.patterns)} {wave}" if waves else "")
        + f"); dropped as unstable: {len(grb.dropped)}"
    )
    return "\n".join(lines)
