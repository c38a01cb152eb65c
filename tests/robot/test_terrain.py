import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitsynth.errors import FileFormatError
from gaitsynth.robot.terrain import (
    PIT_DEPTH,
    SEGMENT_KINDS,
    Segment,
    Terrain,
    TerrainConfig,
    generate_rough_terrain,
)


def test_same_seed_same_course_and_different_seeds_differ():
    a, b, c = generate_rough_terrain(5), generate_rough_terrain(5), generate_rough_terrain(6)
    assert a == b
    assert a.segments != c.segments


def test_generated_course_layout():
    cfg = TerrainConfig()
    kinds = set()
    for seed in range(40):
        t = generate_rough_terrain(seed, cfg)
        assert t.rough_start == cfg.start_flat
        assert t.rough_end == cfg.start_flat + cfg.rough_length
        assert t.length == t.rough_end + cfg.smooth_length
        for s in t.segments:
            assert t.rough_start <= s.x and s.x + s.length <= t.rough_end
        for side in ("left", "right"):
            segs = sorted((s for s in t.segments if s.side in (side, "both")), key=lambda s: s.x)
            for p, q in zip(segs, segs[1:], strict=False):
                assert p.x + p.length + cfg.gap <= q.x + 1e-9  # no overlap on a track
        kinds |= {s.kind for s in t.segments}
        assert all(s.height == PIT_DEPTH for s in t.segments if s.kind == "pit")
    assert kinds == set(SEGMENT_KINDS)  # all seven kinds occur


def test_heights_follow_the_segments_and_differ_left_and_right():
    t = Terrain(
        length=5.0,
        segments=(
            Segment(kind="bump_low", x=1.0, length=0.5, height=0.02, side="left"),
            Segment(kind="pit", x=2.0, length=0.2, height=-1.0, side="right"),
            Segment(kind="step_up", x=3.0, length=1.0, height=0.03, side="both"),
            Segment(kind="hole_shallow", x=3.4, length=0.1, height=-0.02, side="both"),  # overrides
        ),
    )
    x = np.array([0.5, 1.0, 1.49, 1.5, 2.1, 3.2, 3.45, 3.6, 4.0])
    left = t.height(x, np.ones_like(x, bool))
    right = t.height(x, np.zeros_like(x, bool))
    np.testing.assert_array_equal(left, [0, 0.02, 0.02, 0, 0, 0.03, -0.02, 0.03, 0])
    np.testing.assert_array_equal(right, [0, 0, 0, 0, -1.0, 0.03, -0.02, 0.03, 0])


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 50), st.floats(0, 12), st.floats(-0.5, 0.5), st.booleans())
def test_max_height_agrees_with_dense_sampling(seed, a, span, left):
    t = generate_rough_terrain(seed)
    b = a + span
    xs = np.linspace(min(a, b), max(a, b), 4001)
    dense = t.height(xs, np.full(xs.shape, left)).max()
    got = t.max_height(np.array([a]), np.array([b]), np.array([left]))[0]
    # sampling can only miss a segment narrower than its grid; never exceed the truth
    assert got >= dense
    edges = [s for s in t.segments if s.side in ("both", "left" if left else "right")]
    inside = [s.height for s in edges if s.x <= max(a, b) and s.x + s.length > min(a, b)]
    base = [0.0] if not any(s.x <= min(a, b) and s.x + s.length > max(a, b) for s in edges) else []
    assert got == pytest.approx(max(inside + base))


def test_save_and_load_round_trip(tmp_path):
    t = generate_rough_terrain(11)
    path = t.save(tmp_path / "course.toml")
    assert Terrain.load(path) == t
    assert "[[segment]]" in path.read_text()


def test_hand_written_file(tmp_path):
    p = tmp_path / "hand.toml"
    p.write_text(
        'format = "gaitsynth-terrain/1"\nlength = 6.0\n\n[[segment]]\nkind = "pit"\n'
        'x = 2.0\nlength = 0.2\nheight = -1.0\nside = "left"\n'
    )
    t = Terrain.load(p)
    assert t.height(np.array([2.1]), np.array([True]))[0] == -1.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("not toml [[[", "not valid TOML"),
        ('format = "other/2"\n', "format must be"),
        ('format = "gaitsynth-terrain/1"\nlength = -3\n', "length"),
        (
            'format = "gaitsynth-terrain/1"\n[[segment]]\nkind = "volcano"\nx = 1\nlength = 1\n'
            "height = 0\n",
            "kind",
        ),
        (
            'format = "gaitsynth-terrain/1"\n[[segment]]\nkind = "pit"\nx = 1\nheight = 0\n',
            "length",
        ),
        ('format = "gaitsynth-terrain/1"\nwidth = 3\n', "width"),
    ],
)
def test_malformed_files_give_one_line_errors(tmp_path, text, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(FileFormatError, match=match) as info:
        Terrain.load(p)
    assert "\n" not in str(info.value)


def test_missing_file():
    with pytest.raises(FileFormatError, match="no such file"):
        Terrain.load("/nonexistent/terrain.toml")


def test_courses_look_each_robot_up_on_its_own_course_bit_for_bit():
    """``Courses``: robot b's heights and highest ground are course b's own heightfield's,
    at random (x, y) and exactly on cell edges, on tracks, in the plane and on a grid;
    its padded tables (the kernel's) give the same cells; a batch of another size is an
    error."""
    from gaitsynth.robot.courses import Courses
    from gaitsynth.robot.terrain import flat_terrain, rough_plane

    terrains = (generate_rough_terrain(0), flat_terrain(), rough_plane(5),
                rough_plane(2).to_grid(0.1, 1.0))  # fmt: skip
    courses = Courses(terrains)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-1.0, 19.0, (4, 6)), rng.uniform(-1.2, 1.2, (4, 6))
    for k in (0, 2, 3):  # on edges
        x[k, :3] = terrains[k].ground.xs[:3]
        y[k, 3:] = terrains[k].ground.ys[:3]
    x1, y1 = x + rng.uniform(-0.5, 0.5, x.shape), y + rng.uniform(-0.3, 0.3, x.shape)
    h, hmax = courses.height(x, y), courses.max_height(x, y, x1, y1)
    xs, ys, hs = courses.tables
    for k, t in enumerate(terrains):
        assert np.array_equal(h[k], t.ground.height(x[k], y[k]))
        assert np.array_equal(hmax[k], t.ground.max_height(x[k], y[k], x1[k], y1[k]))
        cell = hs[k, np.searchsorted(ys[k], y[k], "right"), np.searchsorted(xs[k], x[k], "right")]
        assert np.array_equal(cell, h[k])
        dense = t.ground.height(np.linspace(x[k], x1[k], 400), np.linspace(y[k], y1[k], 400))
        assert np.all(hmax[k] >= dense.max(axis=0))  # the box holds the straight path
    with pytest.raises(ValueError, match="4 courses, but a batch of 2"):
        courses.height(x[:2], y[:2])
    with pytest.raises(ValueError, match="at least one"):
        Courses(())
