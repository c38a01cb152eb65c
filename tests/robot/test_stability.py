import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial import ConvexHull, QhullError

from gaitsynth.robot.stability import (
    cog_in_support,
    critical_margin,
    margin_exceeds,
    support_geometry,
)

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
    front = np.array([0.3, 0.05])
    tip_x = np.array([[0.1, -0.1, 0.2], [0.2, 0.2, 0.2]])
    stance = np.array([[True, True, False], [True, False, True]])
    cm = critical_margin(front, tip_x, stance, pep=-0.2)
    np.testing.assert_allclose(cm, [0.1, 0.05])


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


def test_hull_edges_skip_only_the_pairs_own_feet():
    """``_hull_edges`` tests each ordered pair's line against the other feet only: the
    pair's own feet give a cross product of exactly 0 (never outside), so the edges equal
    those of the test over every foot, also with repeated and collinear feet."""
    from gaitsynth.robot.stability import _hull_edges, _pairs

    rng = np.random.default_rng(4)
    p = rng.uniform(-0.5, 0.5, (400, 6, 2))
    p[:50, 3] = p[:50, 1]  # a repeated foot
    p[50:100, :, 1] = 0.2 * p[50:100, :, 0] + 0.1  # all six on one line
    p[100:150] = np.round(p[100:150], 1)  # a coarse grid: many collinear triples
    support = rng.random((400, 6)) < 0.7
    *_, edge, _, _ = _hull_edges(p, support)
    i, j = _pairs(6)
    px, py = p[..., 0], p[..., 1]
    dx, dy = px[:, j] - px[:, i], py[:, j] - py[:, i]
    length = np.hypot(dx, dy)
    cross = dx[..., None] * (py[:, None, :] - py[:, i, None]) - dy[..., None] * (
        px[:, None, :] - px[:, i, None]
    )
    ok = (cross >= -1e-9 * np.maximum(length, 1e-12)[..., None]) | ~support[:, None, :]
    full = support[:, i] & support[:, j] & (length > 1e-12) & ok.all(axis=2)
    assert np.array_equal(edge, full)
    assert edge[:50].any() and edge[150:].any()  # the data has edges to compare


def _both_paths(monkeypatch, fn):
    """fn() with the NumPy code and with the compiled one (numba), in that order."""
    import gaitsynth.robot.stability as stab

    monkeypatch.setattr(stab, "USE_JIT", False)
    a = fn()
    monkeypatch.setattr(stab, "USE_JIT", True)
    return a, fn()


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _degenerate_feet(rng: np.random.Generator, batch: int, n: int = 6) -> tuple:
    p = rng.uniform(-0.5, 0.5, (batch, n, 2))
    q = batch // 8
    p[:q, n - 1] = p[:q, 0]  # a repeated foot
    p[q : 2 * q, :, 1] = 0.2 * p[q : 2 * q, :, 0] + 0.1  # all on one line
    p[2 * q : 3 * q] = np.round(p[2 * q : 3 * q], 1)  # collinear triples, the CoG on edges
    p[3 * q : 4 * q] += np.array([0.6, 0.0])  # the CoG outside
    p[4 * q : 5 * q, :, 0] = np.where(p[4 * q : 5 * q, :, 0] > 0, 0.0, -0.0)  # zeros of both signs
    return p, rng.random((batch, n)) < 0.7


@pytest.mark.skipif(__import__("importlib").util.find_spec("numba") is None,
                    reason="numba (the fast extra) not installed")  # fmt: skip
@pytest.mark.parametrize("batch", [1, 2, 17, 400])
def test_compiled_margins_equal_the_numpy_code_bit_for_bit(monkeypatch, batch):
    """support_geometry and margin_exceeds compiled (stability_jit) give the NumPy code's
    bits: every margin and the foot count, on degenerate polygons and a CoG outside too."""
    rng = np.random.default_rng(batch)
    for n in (3, 4, 6):
        feet, support = _degenerate_feet(rng, batch, n)
        cog = rng.uniform(-0.05, 0.05, (batch, 2))
        need = rng.choice([1e-9, 0.02, 0.1], batch)
        a, b = _both_paths(monkeypatch, lambda: support_geometry(feet, support, cog))  # noqa: B023
        for f in ("stability_margin", "front_margin", "rear_margin", "n_feet"):
            assert _same_bits(getattr(a, f), getattr(b, f)), (n, f)
        a, b = _both_paths(monkeypatch, lambda: margin_exceeds(feet, support, need))  # noqa: B023
        assert _same_bits(a, b), n
        a, b = _both_paths(monkeypatch, lambda: margin_exceeds(feet, support, 0.05))  # noqa: B023
        assert _same_bits(a, b), n


@pytest.mark.skipif(__import__("importlib").util.find_spec("numba") is None,
                    reason="numba (the fast extra) not installed")  # fmt: skip
@settings(max_examples=300, deadline=None)
@given(feet_st, mask_st)
def test_compiled_margins_equal_the_numpy_code_on_any_feet(feet, mask):
    import gaitsynth.robot.stability as stab

    saved = stab.USE_JIT
    try:
        stab.USE_JIT = False
        a = support_geometry(feet[None], mask[None])
        stab.USE_JIT = True
        b = support_geometry(feet[None], mask[None])
    finally:
        stab.USE_JIT = saved
    for f in ("stability_margin", "front_margin", "rear_margin", "n_feet"):
        assert _same_bits(getattr(a, f), getattr(b, f)), f
