"""The support polygon's margins (``robot.stability``): against scipy's Qhull, a ray
march, closed forms, and a plain NumPy reference (tests/oracles/stability.py) on
degenerate polygons; the critical margin the simulator reports; NumPy's tie rules."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial import ConvexHull, QhullError

from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.stability import (
    cog_in_support,
    margin_exceeds,
    np_clip,
    np_max,
    np_min,
    sm_margin,
    support_geometry,
)
from gaitsynth.robot.terrain import Segment, Terrain
from oracles import stability as oracle

coord = st.floats(-1.0, 1.0, allow_nan=False, width=64).map(lambda v: round(v, 3))
feet_st = arrays(np.float64, (6, 2), elements=coord)
mask_st = arrays(np.bool_, (6,), elements=st.booleans())


def _brute_margin(feet: np.ndarray, mask: np.ndarray) -> float | None:
    """Signed distance of the origin to the hull boundary by scipy's Qhull; None if the
    supporting feet span no area."""
    pts = feet[mask]
    if len(pts) < 3:
        return None
    try:
        hull = ConvexHull(pts)
    except QhullError:
        return None  # collinear or coincident
    # equations: n . p + c <= 0 inside, n unit outward normals
    signed = hull.equations[:, :2] @ np.zeros(2) + hull.equations[:, 2]
    if np.all(signed < 0):
        return float(-signed.max())
    # outside: distance to the nearest hull edge segment
    best = np.inf
    v = pts[hull.vertices]
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        d = b - a
        t = np.clip(-(a @ d) / (d @ d), 0, 1)
        best = min(best, float(np.hypot(*(a + t * d))))
    return -best


@settings(max_examples=400, deadline=None)
@given(feet_st, mask_st)
def test_stability_margin_agrees_with_qhull_and_point_in_polygon(feet, mask):
    g = support_geometry(feet[None], mask[None])
    sm = float(g.stability_margin[0])
    ref = _brute_margin(feet, mask)
    inside = bool(cog_in_support(feet[None], mask[None])[0])
    if mask.sum() < 3:
        assert sm == -np.inf and not inside
        return
    if ref is None:  # degenerate polygon (collinear feet): no interior
        assert sm <= 1e-9
        return
    assert abs(sm - ref) < 1e-9
    if abs(ref) > 1e-9:
        assert inside == (ref > 0) == (sm > 0)
    if ref < -1e-9:
        assert not cog_in_support(feet[None], mask[None], tol=1e-12)[0]


@settings(max_examples=300, deadline=None)
@given(feet_st, mask_st)
def test_front_and_rear_margins_agree_with_a_ray_march(feet, mask):
    g = support_geometry(feet[None], mask[None])
    if not g.stable[0] or g.stability_margin[0] < 1e-6:
        assert g.front_margin[0] == g.stability_margin[0]
        return
    # march along +x / -x with the brute-force inside test; the boundary is where it fails
    # (start just off the CoG: a foot standing exactly under it makes t = 0 degenerate)
    ts = np.linspace(1e-4, 3.0, 30000)
    for sign, margin in ((1, g.front_margin[0]), (-1, g.rear_margin[0])):
        shifted = feet[None] - np.stack([sign * ts, np.zeros_like(ts)], axis=1)[:, None, :]
        inside = cog_in_support(shifted, np.broadcast_to(mask, (len(ts), 6)))
        exit_t = ts[np.argmin(inside)]
        assert abs(exit_t - margin) <= 2e-4


def test_tripod_margins_closed_form():
    # default hexapod tripod {R1, L2, R3} with every tip at leg-frame x
    for x in (-0.2, 0.0, 0.2):
        feet = np.array([[0.45 + x, -0.45], [x, 0.45], [-0.45 + x, -0.45]])
        g = support_geometry(feet[None], np.ones((1, 3), bool))
        assert abs(g.front_margin[0] - (0.225 + x)) < 1e-12
        assert abs(g.rear_margin[0] - (0.225 - x)) < 1e-12


def test_batch_axis_is_independent():
    rng = np.random.default_rng(0)
    feet = rng.uniform(-1, 1, (50, 6, 2))
    mask = rng.random((50, 6)) < 0.7
    g = support_geometry(feet, mask)
    for b in range(50):
        gb = support_geometry(feet[b : b + 1], mask[b : b + 1])
        assert gb.stability_margin[0] == g.stability_margin[b]
        assert gb.front_margin[0] == g.front_margin[b]


def test_critical_margin_is_the_minimum_of_front_and_kinematic_margins():
    """The simulator's Cm (a state's ``cm``): min(front margin of the support legs, x - PEP
    of the support legs and of the swing legs held by an obstacle), clipped at 0, on
    thin walls that block swings, with and without gait strokes (Cm stays the margin
    to the PEP, not to the stroke's PEP')."""
    walls = Terrain(name="walls", segments=tuple(
        Segment(kind="bump_high", x=0.2 + 0.05 * k, length=0.002, height=0.02 + 0.01 * (k % 4))
        for k in range(60)))  # fmt: skip
    sim = Simulator(terrain=walls)
    r = sim.robot
    rng = np.random.default_rng(0)
    blocked = 0
    for stroke in (None, np.array([r.stroke, 0.6 * r.stroke, 0.8 * r.stroke])):
        state = sim.reset(rng.uniform(r.pep, r.aep, (3, r.n_legs)))
        for _ in range(400):
            desired = rng.choice(np.array([-2, -1, 1, 2], np.int8), (3, r.n_legs))
            nxt = sim.step(state, desired, np.ones((3, r.n_legs), bool), stroke=stroke)
            support = np.isin(nxt.mode, (-2, -1)) & state.contact & ~nxt.disabled
            front = oracle.support_geometry(sim.feet_xy(state.tip), support)[1]
            limited = support | nxt.blocked
            km = np.where(limited, state.tip[..., 0] - r.pep, np.inf).min(axis=1)
            np.testing.assert_allclose(nxt.cm, np.maximum(np.minimum(front, km), 0.0),
                                       rtol=0, atol=1e-12)  # fmt: skip
            blocked += int(nxt.blocked.any())
            state = nxt
    assert blocked > 0


@settings(max_examples=300, deadline=None)
@given(feet_st, mask_st, st.sampled_from([1e-9, 0.01, 0.1, 0.3]))
def test_the_lift_check_is_the_stability_margin_above_the_need(feet, mask, need):
    """margin_exceeds (the lift checks' shortcut) gives exactly Sm > need."""
    sm = support_geometry(feet[None], mask[None]).stability_margin
    assert margin_exceeds(feet[None], mask[None], need)[0] == (sm[0] > need)


def test_the_lift_check_refuses_a_margin_of_zero():
    feet = np.array([[[1.0, 0.0], [-1.0, 1.0], [-1.0, -1.0]]])
    with pytest.raises(ValueError, match="margin > 0"):
        margin_exceeds(feet, np.ones((1, 3), bool), 0.0)


def _degenerate_feet(rng: np.random.Generator, batch: int, n: int = 6) -> tuple:
    p = rng.uniform(-0.5, 0.5, (batch, n, 2))
    q = batch // 8
    p[:q, n - 1] = p[:q, 0]  # a repeated foot
    p[q : 2 * q, :, 1] = 0.2 * p[q : 2 * q, :, 0] + 0.1  # all on one line
    p[2 * q : 3 * q] = np.round(p[2 * q : 3 * q], 1)  # collinear triples, the CoG on edges
    p[3 * q : 4 * q] += np.array([0.6, 0.0])  # the CoG outside
    p[4 * q : 5 * q, :, 0] = np.where(p[4 * q : 5 * q, :, 0] > 0, 0.0, -0.0)  # zeros of both signs
    return p, rng.random((batch, n)) < 0.7


def _assert_margins_as_the_reference(feet, support, cog=None) -> None:
    got = support_geometry(feet, support, cog)
    want = oracle.support_geometry(feet, support, cog)
    names = ("stability_margin", "front_margin", "rear_margin")
    for name, w in zip(names, want, strict=False):
        np.testing.assert_allclose(getattr(got, name), w, rtol=0, atol=1e-12, err_msg=name)
    np.testing.assert_array_equal(got.n_feet, want[3])


@pytest.mark.parametrize("batch", [1, 2, 17, 400])
def test_margins_equal_the_reference_on_degenerate_polygons(batch):
    """Repeated and collinear feet, the CoG on edges or outside, zeros of both signs, 3, 4
    and 6 legs, an offset CoG: the margins and the foot count of the plain reference
    (every foot tested against every pair's line); the lift check is Sm > need."""
    rng = np.random.default_rng(batch)
    for n in (3, 4, 6):
        feet, support = _degenerate_feet(rng, batch, n)
        cog = rng.uniform(-0.05, 0.05, (batch, 2))
        _assert_margins_as_the_reference(feet, support, cog)
        _assert_margins_as_the_reference(feet, support)
        sm = oracle.support_geometry(feet, support)[0]
        for need in (rng.choice([1e-9, 0.02, 0.1], batch), 0.05):
            clear = np.abs(sm - need) > 1e-12
            got = margin_exceeds(feet, support, need)
            assert got.dtype == bool and got.shape == (batch,)
            np.testing.assert_array_equal(got[clear], (sm > need)[clear])


@settings(max_examples=300, deadline=None)
@given(feet_st, mask_st)
def test_margins_equal_the_reference_on_any_feet(feet, mask):
    _assert_margins_as_the_reference(feet[None], mask[None])


@pytest.mark.parametrize("n", [3, 4, 6, 8])
def test_the_audit_equals_the_reference(n):
    """``cog_in_support`` gives the reference's booleans: feet on a coarse grid (the
    origin on edges and corners), the tolerance from 0 to 1 cm, NaN feet."""
    rng = np.random.default_rng(n)
    feet = rng.normal(0.0, 0.3, (3000, n, 2))
    feet[::3] = np.round(feet[::3] * 4) / 4  # on a 0.25 m grid: the origin on edges
    feet[5::97, 1] = np.nan
    support = rng.random((3000, n)) < 0.7
    for tol in (0.0, 1e-12, 1e-9, 0.01):
        got = cog_in_support(feet, support, tol)
        assert got.dtype == bool
        np.testing.assert_array_equal(got, oracle.cog_in_support(feet, support, tol))
        assert 0 < got.sum() < len(feet)  # both answers occur


@pytest.mark.parametrize("seed", range(3))
def test_sm_margin_equals_the_reference(seed):
    """``sm_margin`` on random rows: Sm -inf (under three feet), NaN and ties with the
    legs' margins, tips at the PEP (margin +0.0), NaN tips, rows with no support leg
    (+inf), modes of every kind, int8 and int64 modes."""
    pep = -0.2
    rng = np.random.default_rng(seed)
    t, n = 400, 6
    tip = rng.uniform(pep, 0.2, (t, n))
    tip[rng.random((t, n)) < 0.1] = pep
    tip[rng.random((t, n)) < 0.01] = np.nan
    mode = rng.choice(np.array([-2, -1, 0, 1, 2], np.int8), (t, n))
    mode[:20] = 2  # no support leg
    contact = rng.random((t, n)) < 0.8
    disabled = rng.random((t, n)) < 0.05
    sm = rng.uniform(-0.1, 0.4, t)
    sm[rng.random(t) < 0.1] = -np.inf
    sm[rng.random(t) < 0.02] = np.nan
    sm[:5] = np.inf  # with no support leg: +inf
    tie = rng.random(t) < 0.1
    sm[tie] = tip[tie, 0] - pep  # a tie where leg 0 supports
    want = oracle.sm_margin(sm, tip, mode, contact, disabled, pep)
    for m in (mode, mode.astype(np.int64)):
        got = sm_margin(sm, tip, m, contact, disabled, pep)
        assert got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.isnan(want).any() and np.isinf(want).any() and (want == 0).any()


def test_minimum_maximum_clip_keep_numpys_signed_zeros():
    """NumPy's minimum and maximum return the second operand on a tie, and its clip with
    scalar bounds keeps x on one: the kernels' helpers do the same (the sign of a zero,
    which the simulator's bits depend on)."""
    vals = [-0.0, 0.0, -1.5, 2.0, np.inf, -np.inf]
    for a in vals:
        for b in vals:
            for ours, theirs in ((np_min, np.minimum), (np_max, np.maximum)):
                want = theirs(np.array([a] * 8), np.array([b] * 8))[0]
                got = ours(a, b)
                assert got == want and np.signbit(got) == np.signbit(want), (ours, a, b)
            for hi in (0.0, -0.0, 3.0):
                if b <= hi:
                    want = np.clip(np.array([a] * 8), b, hi)[0]
                    got = np_clip(a, b, hi)
                    assert got == want and np.signbit(got) == np.signbit(want), (a, b, hi)
