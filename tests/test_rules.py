"""The rule base generated from wave-gait patterns (thesis 3.2.1)."""

import numpy as np

from gaitsynth.config import RobotConfig
from gaitsynth.patterns import TETRAPOD, TRIPOD
from gaitsynth.rules import (
    CONSEQUENT_NAMES,
    THESIS_ORDER,
    build_rule_base,
    is_statically_stable,
    leg_memberships,
    pattern_rules,
    position_labels,
    rule_table,
    tetrapod_family,
    tripod_family,
)

ROBOT = RobotConfig()


def _coded(pattern):
    """A pattern's rules as the thesis prints them: labels in (R3, R2, R1, L3, L2, L1)."""
    order = [ROBOT.leg_index(n) for n in THESIS_ORDER]
    return [
        (tuple(names[i] for i in order), tuple(CONSEQUENT_NAMES[c[i]] for i in order))
        for names, c in pattern_rules(pattern, ROBOT)
    ]


def test_tripod_reproduces_the_thesis_sequence():
    rules = _coded(TRIPOD)
    assert len(rules) == 10  # "10 rules cover a tripod gait pattern"
    labels = [r[0] for r in rules]
    assert labels[:5] == [
        tuple("FAFAFA"),
        tuple("GBGBGB"),
        tuple("HCHCHC"),
        tuple("IDIDID"),
        tuple("JEJEJE"),
    ]
    assert labels[5:] == [
        tuple("AFAFAF"),
        tuple("BGBGBG"),
        tuple("CHCHCH"),
        tuple("DIDIDI"),
        tuple("EJEJEJ"),
    ]
    assert rules[4][1] == ("Tr",) * 6  # end of swing and end of stance together
    assert rules[0][1] == ("Sw", "St") * 3


def test_tetrapod_reproduces_the_thesis_sequence_and_example_rule():
    rules = dict(_coded(TETRAPOD))
    assert len(rules) == 9  # "9 for tetrapod gait patterns"
    for seq in ("KCACAK", "LDBDBL", "MECECM", "AKCKCA", "BLDLDB", "DBLBLD", "ECMCME"):
        assert tuple(seq) in rules
    # the thesis's example: if R3 E, R2 C, R1 M, L3 C, L2 M, L1 E then Tr St Tr St Tr Tr
    assert rules[tuple("ECMCME")] == ("Tr", "St", "Tr", "St", "Tr", "Tr")


def test_family_is_filtered_by_static_stability():
    grb = build_rule_base(ROBOT)
    kept = {p.name for p in grb.patterns}
    assert len(tripod_family()) == 10 and len(tetrapod_family()) == 12
    assert len(grb.patterns) + len(grb.dropped) == 22
    assert "tripod R1R3L2|R2L1L3" in kept  # the alternating tripod
    assert "tripod R1R2R3|L1L2L3" not in kept  # one side at a time cannot stand
    assert any(set(p.groups) == set(TETRAPOD.groups) for p in grb.patterns)
    for p in grb.patterns:
        assert is_statically_stable(p, ROBOT)
    for p in grb.dropped:
        assert not is_statically_stable(p, ROBOT)
    assert grb.rules.n_rules == 10 * sum(
        p.name.startswith("tripod") for p in grb.patterns
    ) + 9 * sum(p.name.startswith("tetrapod") for p in grb.patterns)


def test_rule_table_lists_every_rule_with_its_pattern():
    grb = build_rule_base(ROBOT)
    text = rule_table(grb, ROBOT)
    assert text.splitlines()[0] == "legs: R3 R2 R1 L3 L2 L1"
    assert f"{grb.rules.n_rules} rules from {len(grb.patterns)}" in text
    assert "F A F A F A" in text and "tripod" in text


def test_memberships_respect_phase_and_transition_modes():
    labels = position_labels(ROBOT)
    names = [lab.name for lab in labels]
    x = np.array([[0.2, 0.2, 0.2, 0.2, -0.2, 0.0]])
    mode = np.array([[-2, 2, -1, 1, -2, 2]])
    mu = leg_memberships(labels, x, mode, np.zeros((1, 6), bool))
    a, j, m = names.index("A"), names.index("J"), names.index("M")
    assert mu[0, 0, a] == 1 and mu[0, 0, j] == 0  # stance leg: stance labels only
    assert mu[0, 1, a] == 0 and mu[0, 1, j] == 1 and mu[0, 1, m] == 1  # swing leg
    assert mu[0, 2, a] == 1 and mu[0, 2, j] == 1  # -1: about to lift, both phases
    assert mu[0, 3, a] == 1 and mu[0, 3, j] == 1  # 1: about to land, both phases
    assert mu[0, 4, names.index("E")] == 1
    off = leg_memberships(labels, x, mode, np.array([[True] + [False] * 5]))
    assert np.all(off[0, 0] == 1)  # a leg out of the gait does not constrain rules
