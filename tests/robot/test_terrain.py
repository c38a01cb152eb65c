import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitsynth.errors import ConfigError, FileFormatError
from gaitsynth.robot.terrain import (
    PIT_DEPTH,
    SEGMENT_KINDS,
    Segment,
    Terrain,
    TerrainConfig,
    generate_rough_terrain,
    rough_plane,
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


# ----- the ground in the plane: Heightfield, plane layout, grids, heightfield files ----------


def _track_courses() -> list[Terrain]:
    from gaitsynth.robot.terrain import flat_terrain

    both = Terrain(length=4.0, segments=(
        Segment(kind="step_up", x=1.0, length=1.0, height=0.03),
        Segment(kind="pit", x=1.2, length=0.2, height=-1.0),
    ))  # fmt: skip
    return [flat_terrain(), both, *(generate_rough_terrain(s) for s in range(30))]


def test_the_heightfield_of_a_course_of_tracks_is_its_side_profiles_bit_for_bit():
    rng = np.random.default_rng(1)
    for t in _track_courses():
        g = t.ground
        assert g.ys.size <= 1 and all(v == 0.0 for v in g.ys)  # one y edge at most: 0
        edges = np.concatenate([t.profile("left")[0], t.profile("right")[0]])
        x = np.concatenate([rng.uniform(-2.0, t.length + 2.0, 2000), edges,
                            np.nextafter(edges, -np.inf)])  # fmt: skip
        y = rng.choice([0.0, -0.0, 1e-300, -1e-300, 0.12, -0.12, 50.0, -50.0], x.size)
        y[: x.size // 2] = rng.uniform(-2.0, 2.0, x.size // 2)
        got = g.height(x, y)
        assert np.array_equal(got, t.height(x, y >= 0))
        assert np.array_equal(got, t.height_xy(x, y))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 30), st.floats(0, 12), st.floats(-0.5, 0.5), st.booleans(),
       st.floats(0.0, 0.3))  # fmt: skip
def test_heightfield_max_height_on_tracks_is_the_tracks(seed, a, span, left, dy):
    t = generate_rough_terrain(seed)
    y0 = 0.05 if left else -0.05
    y1 = y0 + (dy if left else -dy)  # the box stays on the foot's side of y = 0
    got = t.ground.max_height(np.array([a]), np.array([y0]), np.array([a + span]), np.array([y1]))
    assert np.array_equal(got, t.max_height(np.array([a]), np.array([a + span]),
                                            np.array([left])))  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 30), st.floats(1.5, 10.5), st.floats(-1.1, 1.1), st.floats(-0.4, 0.4),
       st.floats(-0.4, 0.4))  # fmt: skip
def test_heightfield_max_height_in_the_plane_is_the_highest_cell_the_box_touches(
    seed, x, y, dx, dy
):
    from gaitsynth.robot.terrain import rough_plane

    t = rough_plane(seed)
    box = (min(x, x + dx), max(x, x + dx), min(y, y + dy), max(y, y + dy))
    got = t.ground.max_height(np.array([x]), np.array([y]), np.array([x + dx]),
                              np.array([y + dy]))[0]  # fmt: skip
    gx, gy = np.meshgrid(np.linspace(box[0], box[1], 201), np.linspace(box[2], box[3], 201))
    assert got >= t.ground.height(gx, gy).max()  # never below what sampling finds
    # the segments whose rectangle [x, x + length) x [y, y + width) meets the closed box,
    # and flat ground unless one of them holds the whole box (the layout leaves a gap)
    touched = [s for s in t.segments if s.x <= box[1] and box[0] < s.x + s.length
               and s.y <= box[3] and box[2] < s.y + s.width]  # fmt: skip
    holds = any(s.x <= box[0] and box[1] < s.x + s.length and s.y <= box[2]
                and box[3] < s.y + s.width for s in touched)  # fmt: skip
    assert got == max([s.height for s in touched] + ([] if holds else [0.0]))


def test_plane_layout_lies_in_the_half_width_keeps_its_gap_and_is_seeded():
    from gaitsynth.robot.terrain import PLANE_DENSITY, rough_plane

    for hw, gap in ((1.0, 0.05), (0.4, 0.2)):
        cfg = TerrainConfig(layout="plane", half_width=hw, gap=gap, density=PLANE_DENSITY)
        kinds = set()
        for seed in range(15):
            t = generate_rough_terrain(seed, cfg)
            assert t == generate_rough_terrain(seed, cfg)  # same seed, same course
            assert not t.on_tracks and t.segments
            assert len(t.segments) <= round(PLANE_DENSITY * cfg.rough_length * 2 * hw)
            for s in t.segments:
                assert s.y is not None and s.side == "both"
                assert -hw <= s.y and s.y + s.width <= hw + 1e-4  # rounded to 0.1 mm
                assert t.rough_start <= s.x and s.x + s.length <= t.rough_end + 1e-4
            for p, q in itertools.combinations(t.segments, 2):  # no two within the gap
                apart_x = p.x + p.length + gap <= q.x + 2e-4 or q.x + q.length + gap <= p.x + 2e-4
                apart_y = p.y + p.width + gap <= q.y + 2e-4 or q.y + q.width + gap <= p.y + 2e-4
                assert apart_x or apart_y, (seed, p, q)
            kinds |= {s.kind for s in t.segments}
        assert kinds == set(SEGMENT_KINDS)
    assert rough_plane(3) == generate_rough_terrain(
        3, TerrainConfig(layout="plane", density=PLANE_DENSITY)
    )
    assert rough_plane(3).segments != rough_plane(4).segments


def test_the_tracks_layout_is_the_course_it_was_before_the_plane():
    """Seeds 0..49 of the default (tracks) generator give the courses that the code
    before the plane layout (commit 26dde9c) gave: their digest, taken from it."""
    import hashlib

    def key(t: Terrain) -> str:
        return repr([(s.kind, s.x, s.length, s.height, s.side) for s in t.segments]
                    + [t.length, t.rough_start, t.rough_end, t.name])  # fmt: skip

    text = "".join(key(generate_rough_terrain(s)) for s in range(50))
    assert hashlib.sha256(text.encode()).hexdigest() == (
        "492f8512ec1c18056921ed159d9b38413e4fdd22ced768631755807856458940")  # fmt: skip
    assert generate_rough_terrain(5) == generate_rough_terrain(5, TerrainConfig(layout="tracks"))
    assert all(generate_rough_terrain(s).on_tracks for s in range(50))


def test_toml_round_trip_keeps_rectangles_in_the_plane(tmp_path):
    from gaitsynth.robot.terrain import rough_plane

    t = rough_plane(6)
    path = t.save(tmp_path / "plane.toml")
    text = path.read_text()
    assert text.count("[[segment]]") == len(t.segments)
    assert text.count("\ny = ") == len(t.segments) and "side =" not in text
    back = Terrain.load(path)
    assert back == t and back.ground.heights.tobytes() == t.ground.heights.tobytes()
    # a hand-written mix: one rectangle in the plane beside a track's segment
    p = tmp_path / "mix.toml"
    p.write_text('format = "gaitsynth-terrain/1"\nlength = 4.0\n\n[[segment]]\n'
                 'kind = "bump_low"\nx = 1.0\nlength = 0.5\nheight = 0.02\nside = "left"\n\n'
                 '[[segment]]\nkind = "pit"\nx = 2.0\nlength = 0.2\nheight = -1.0\n'
                 'y = -0.3\nwidth = 0.1\n')  # fmt: skip
    mix = Terrain.load(p)
    assert not mix.on_tracks
    h = mix.height_xy(np.array([1.2, 1.2, 2.1, 2.1, 2.1]), np.array([3.0, -0.1, -0.25, -0.35,
                                                                      0.1]))  # fmt: skip
    assert h.tolist() == [0.02, 0.0, -1.0, 0.0, 0.0]
    assert Terrain.load(mix.save(tmp_path / "again.toml")) == mix
    with pytest.raises(ConfigError, match="covers the plane: it has no track profile"):
        mix.profile("left")


@pytest.mark.parametrize(
    ("segment", "match"),
    [
        ({"y": 0.1}, "y and width go together"),
        ({"width": 0.1}, "y and width go together"),
        ({"y": 0.1, "width": 0.1, "side": "left"}, "leave side out"),
        ({"y": 0.1, "width": 0.0}, "width"),
        ({"y": 5000.0, "width": 0.1}, "y"),
    ],
)
def test_bad_rectangles_are_refused_by_field(tmp_path, segment, match):
    seg = {"kind": "pit", "x": 1.0, "length": 0.2, "height": -1.0, **segment}
    body = "\n".join(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"'
                     for k, v in seg.items())  # fmt: skip
    p = tmp_path / "bad.toml"
    p.write_text(f'format = "gaitsynth-terrain/1"\nlength = 4.0\n\n[[segment]]\n{body}\n')
    with pytest.raises(FileFormatError, match=match) as info:
        Terrain.load(p)
    assert "\n" not in str(info.value)


def test_a_course_sampled_on_a_grid_and_its_heightfield_file(tmp_path):
    from gaitsynth.robot.terrain import GRID_FORMAT, rough_plane

    for t, cell, hw in ((rough_plane(2), 0.05, 1.0), (generate_rough_terrain(2), 0.1, 0.35),
                        (generate_rough_terrain(9), 0.07, 0.5)):  # fmt: skip
        g = t.to_grid(cell, hw)
        ny, nx = g.grid.heights.shape
        assert nx == int(np.ceil(t.length / cell - 1e-9))
        assert ny == int(np.ceil(2 * hw / cell - 1e-9))
        assert g.grid.origin == (0.0, -hw) and g.grid.cell == cell and not g.segments
        assert (g.name, g.seed, g.length, g.rough_start, g.rough_end) == (
            t.name, t.seed, t.length, t.rough_start, t.rough_end)  # fmt: skip
        cx = cell * (np.arange(nx) + 0.5)
        cy = -hw + cell * (np.arange(ny) + 0.5)
        centres = t.ground.height(cx[None, :], cy[:, None])
        assert np.array_equal(g.grid.heights, centres)  # each cell the height at its centre
        assert np.array_equal(g.ground.height(cx[None, :], cy[:, None]), centres)
        assert not g.grid.heights.flags.writeable
        # beyond the grid the edge cells' heights
        assert np.array_equal(g.height_xy(np.full(ny, -5.0), cy), g.grid.heights[:, 0])
        assert np.array_equal(g.height_xy(cx, np.full(nx, 9.0)), g.grid.heights[-1])
        path = g.save(tmp_path / "course.npz")
        back = Terrain.load(path)
        assert back == g and back.grid.heights.tobytes() == g.grid.heights.tobytes()
        with np.load(path) as raw:
            assert str(raw["format"]) == GRID_FORMAT
            assert set(raw.files) <= {"format", "name", "heights", "cell", "origin", "length",
                                      "seed", "rough"}  # fmt: skip
    with pytest.raises(ConfigError, match="is segments: write it as .toml"):
        rough_plane(1).save(tmp_path / "x.npz")
    with pytest.raises(ConfigError, match="is a height grid: write it as .npz"):
        rough_plane(1).to_grid(0.1).save(tmp_path / "x.toml")
    with pytest.raises(ConfigError, match="grid cell must be in"):
        rough_plane(1).to_grid(0.0)
    with pytest.raises(ConfigError, match="over the 20,000,000 allowed"):
        rough_plane(1).to_grid(1e-4)
    assert not (tmp_path / "x.npz").exists() and not (tmp_path / "x.toml").exists()


@pytest.mark.parametrize(
    ("heights", "match"),
    [
        (np.array([[0.0, np.nan]]), r"1 values that are not finite \(first at row 0, column 1"),
        (np.array([[np.inf, 0.0], [0.0, -np.inf]]), "2 values that are not finite"),
        (np.zeros(4), "must be a 2-D array"),
        (np.zeros((2, 2, 2)), "must be a 2-D array"),
        (np.zeros((3, 0)), "must be a 2-D array"),
        ("flat", "should be an instance of ndarray"),
        (np.array([["a"]]), "heights must be real numbers, got <U1"),
        (np.zeros((2, 2), complex), "heights must be real numbers, got complex128"),
        (np.array([[0.0, -1.5]]), r"heights must lie in \[-1.0, 1.0\] m, got -1.5 .. 0"),
        (np.array([[0.0, 2.0]]), r"got 0 .. 2"),
        (np.broadcast_to(np.zeros(1), (5000, 4001)), "5000 x 4001 cells is over the 20,000,000"),
    ],
)
def test_grid_validation_names_the_problem(heights, match):
    from pydantic import ValidationError

    from gaitsynth.robot.terrain import Grid

    with pytest.raises(ValidationError, match=match):
        Grid(cell=0.1, origin=(0.0, 0.0), heights=heights)


def test_grid_origin_cell_and_a_course_of_both():
    from pydantic import ValidationError

    from gaitsynth.robot.terrain import Grid

    ok = np.zeros((2, 3))
    for kw, match in (({"origin": (np.nan, 0.0)}, "origin must be finite"),
                      ({"cell": 0.0}, "cell"), ({"cell": 11.0}, "cell")):  # fmt: skip
        with pytest.raises(ValidationError, match=match):
            Grid(**{"cell": 0.1, "origin": (0.0, 0.0), "heights": ok, **kw})
    g = Grid(cell=0.1, origin=(0.0, 0.0), heights=ok)
    with pytest.raises(ValidationError, match="segments or a grid, not both"):
        Terrain(length=1.0, grid=g, segments=(Segment(kind="pit", x=0.1, length=0.1,
                                                      height=-1.0),))  # fmt: skip
    src = np.zeros((2, 3))
    g2 = Grid(cell=0.1, origin=(0.0, 0.0), heights=src)
    src[0, 0] = 0.5  # the grid keeps its own copy
    assert g2.heights[0, 0] == 0.0 and g2 == g and hash(g2) == hash(g)


def test_a_grid_reads_its_heights_from_nested_lists_as_its_json_dump_gives_them() -> None:
    course = rough_plane(4).to_grid(0.05)
    again = Terrain.model_validate_json(course.model_dump_json())
    assert again == course and again.grid is not None
    assert again.grid.heights.dtype == np.float64 and not again.grid.heights.flags.writeable


def test_a_course_of_tracks_dumps_without_the_planes_fields() -> None:
    dumped = generate_rough_terrain(5).model_dump()
    assert "grid" not in dumped and all(
        "y" not in s and "width" not in s for s in dumped["segments"]
    )
    plane = rough_plane(5).model_dump()
    assert all(s["y"] is not None for s in plane["segments"])
