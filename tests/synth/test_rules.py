"""The rule base generated from wave-gait patterns (thesis 3.2.1)."""

import numpy as np
import pytest

from gaitsynth.errors import ConfigError
from gaitsynth.gaits.patterns import TETRAPOD, TRIPOD
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.rules import (
    CONSEQUENT_NAMES,
    THESIS_ORDER,
    TRIPOD_STROKES,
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


def _coded(pattern, stroke=4):
    """A pattern's rules as the thesis prints them: labels in (R3, R2, R1, L3, L2, L1)."""
    order = [ROBOT.leg_index(n) for n in THESIS_ORDER]
    return [
        (tuple(names[i] for i in order), tuple(CONSEQUENT_NAMES[c[i]] for i in order))
        for names, c in pattern_rules(pattern, ROBOT, stroke)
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
    by_name = {p.name: p for p in grb.patterns + grb.dropped}
    for name, stroke in grb.variants:
        assert is_statically_stable(by_name[name], ROBOT, stroke=stroke)
    for p in grb.dropped:
        strokes = TRIPOD_STROKES if len(p.groups) == 2 else (4,)
        assert not any(is_statically_stable(p, ROBOT, stroke=k) for k in strokes)
    # the alternating tripod at every stroke, each tetrapod at the full stroke only
    assert [k for n, k in grb.variants if n == "tripod R1R3L2|R2L1L3"] == [4, 3, 2, 1]
    assert all(k == 4 for n, k in grb.variants if n.startswith("tetrapod"))
    # a stroke of s quarters gives 2 (s + 1) tripod rules, a tetrapod 9 (no duplicates)
    assert grb.rules.n_rules == sum(
        2 * (k + 1) if n.startswith("tripod") else 9 for n, k in grb.variants
    )


def test_shorter_tripod_strokes_end_at_the_aep_and_lift_when_the_other_group_lands():
    for stroke, last_stance in ((3, "D"), (2, "C"), (1, "B")):
        rules = _coded(TRIPOD, stroke)
        assert len(rules) == 2 * (stroke + 1)
        first, last = rules[0][0], rules[stroke][0]
        assert first == tuple("FGHIJ"[4 - stroke] + "A") * 3  # swing starts short of F
        assert last == tuple("J" + last_stance) * 3
        assert rules[stroke][1] == ("Tr",) * 6  # both groups change over together
        assert all("Tr" not in c for _, c in rules[:stroke])


def test_bad_strokes_are_refused():
    with pytest.raises(ConfigError, match="stroke must be 1..4"):
        pattern_rules(TRIPOD, ROBOT, 5)
    with pytest.raises(ConfigError, match="only for two-group gaits"):
        pattern_rules(TETRAPOD, ROBOT, 2)
    with pytest.raises(ConfigError, match="distinct"):
        build_rule_base(ROBOT, tripod_strokes=(4, 4))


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


def test_both_memberships_at_once_equal_the_triangles():
    """``leg_memberships_both`` is the phase-gated and the ungated memberships from one
    evaluation of the triangles, equal bit for bit to ``triangular``; bad spreads raise."""
    from dataclasses import replace

    from gaitsynth.garic.fuzzy import triangular
    from gaitsynth.synth.rules import leg_memberships_both

    labels = position_labels(ROBOT)
    rng = np.random.default_rng(0)
    x = rng.uniform(-0.25, 0.25, (7, 6))
    mode = rng.choice([-2, -1, 1, 2, 0], (7, 6))
    off = rng.random((7, 6)) < 0.2
    gated, free = leg_memberships_both(labels, x, mode, off)
    c = np.array([lab.c for lab in labels])
    sl = np.array([lab.s_left for lab in labels])
    sr = np.array([lab.s_right for lab in labels])
    tri = triangular(x[..., None], c, sl, sr)
    assert np.array_equal(free, np.where(off[..., None], 1.0, tri))
    assert np.array_equal(gated, leg_memberships(labels, x, mode, off))
    assert np.array_equal(free, leg_memberships(labels, x, mode, off, phase_gated=False))
    assert gated.sum() < free.sum()  # the phase gate removes memberships
    bad = (replace(labels[0], s_left=0.0), *labels[1:])
    with pytest.raises(ValueError, match="spreads"):
        leg_memberships_both(bad, x, mode, off)


@pytest.mark.parametrize("batch", [1, 9, 64])
def test_memberships_on_the_corners_of_the_labels_equal_the_reference(batch):
    """The memberships kernel against the NumPy reference (``tests/oracles/rules.py``):
    tips on a label's centre and corners (memberships of exactly 1 and 0), lost legs,
    every mode."""
    from gaitsynth.synth.rules import leg_memberships_both
    from oracles import rules as oracle

    labels = position_labels(ROBOT)
    rng = np.random.default_rng(batch)
    n = ROBOT.n_legs
    x = rng.uniform(ROBOT.pep - 0.02, ROBOT.aep + 0.02, (batch, n))
    corners = np.array(
        [v for lab in labels for v in (lab.c, lab.c - lab.s_left, lab.c + lab.s_right)]
    )
    pick = rng.random((batch, n)) < 0.4
    x[pick] = rng.choice(corners, int(pick.sum()))
    x[:, 0], x[:, 1] = labels[2].c, labels[2].c + labels[2].s_right  # 1 and 0 for sure
    mode = rng.choice(np.array([-2, -1, 1, 2, 0], np.int8), (batch, n))
    mode[:, :2] = -2
    disabled = mode == 0
    got = leg_memberships_both(labels, x, mode, disabled)
    want = oracle.leg_memberships_both(labels, x, mode, disabled)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-12)
    assert (got[1] == 1.0).any() and (got[1] == 0.0).any()  # the corners were met
