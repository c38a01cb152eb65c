"""Pictures of courses in the plane: terrain_plot's height map (tracks keep their two
profiles), tip_xz's ground along the feet's line, and the replay scene's ground cell by
cell on plane and grid courses."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from matplotlib.image import AxesImage

from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import (
    Segment,
    Terrain,
    TerrainConfig,
    generate_rough_terrain,
    rough_plane,
)
from gaitsynth.runner import run
from gaitsynth.trace import Trace
from gaitsynth.viz.plots import (
    figure_bytes,
    map_extent,
    map_samples,
    terrain_plot,
    terrain_profile,
    tip_xz_plot,
)
from gaitsynth.viz.render.scene import PIT_DRAW_DEPTH, Scene, face_normals

#: a plane course whose segments lie under the first metre of a walk
NEAR = TerrainConfig(layout="plane", start_flat=0.0, rough_length=2.0, smooth_length=1.0,
                     density=8.0, half_width=0.6)  # fmt: skip


def _images(fig) -> list[AxesImage]:
    return [a for ax in fig.axes for a in ax.get_images()]


def test_a_course_of_tracks_keeps_its_two_profiles():
    fig = terrain_plot(generate_rough_terrain(4))
    assert not _images(fig)
    assert [ax.get_title() for ax in fig.axes] == ["left track", "right track"]


@pytest.mark.parametrize("course", [rough_plane(3), rough_plane(3).to_grid(0.05),
                                    generate_rough_terrain(1).to_grid(0.1, 0.4)])  # fmt: skip
def test_a_course_off_the_tracks_is_a_height_map_of_its_ground(course: Terrain):
    fig = terrain_plot(course, depth=0.15)
    (img,) = _images(fig)
    assert img.get_gid() == "terrain:map"
    x0, x1, y0, y1 = map_extent(course)
    assert tuple(img.get_extent()) == (x0, x1, y0, y1)
    cx, cy, h = map_samples(course)
    shown = np.asarray(img.get_array())
    assert np.array_equal(shown, course.ground.height(cx[None, :], cy[:, None]))
    if course.grid is not None:  # one sample per cell: the grid itself, bit for bit
        assert np.array_equal(shown, course.grid.heights)
    # pits (below -depth) in the under colour, black; bumps and holes in the colour range
    assert img.norm.vmin == -0.15 and img.norm.vmax == 0.15
    assert tuple(img.cmap.get_under()) == (0.0, 0.0, 0.0, 1.0)
    assert (shown < -0.15).any() and (np.abs(shown) < 0.15).any()
    # the rough section shaded
    spans = [(p.get_x(), p.get_x() + p.get_width()) for p in img.axes.patches]
    assert (course.rough_start, course.rough_end) in spans
    assert figure_bytes(fig)[:8] == b"\x89PNG\r\n\x1a\n"


def test_every_plane_segment_lies_inside_the_map_at_its_height():
    course = rough_plane(5)
    x0, x1, y0, y1 = map_extent(course)
    cx, cy, h = map_samples(course)
    for s in course.segments:
        assert x0 <= s.x and s.x + s.length <= x1 and y0 <= s.y and s.y + s.width <= y1
        i = (cx >= s.x) & (cx < s.x + s.length)
        j = (cy >= s.y) & (cy < s.y + s.width)
        assert i.any() and j.any()  # every segment is seen
        assert np.all(h[np.ix_(j, i)] == s.height)


def test_profile_along_a_line_of_a_plane_course():
    course = rough_plane(2)
    with pytest.raises(ValueError, match="give its world y"):
        terrain_profile(course, True, 0.0, 5.0)
    for y in (-0.31, 0.0, 0.2):
        gx, gz = terrain_profile(course, True, 0.0, course.length, y=y)
        assert gx[0] == 0.0 and gx[-1] == course.length
        mids = (gx[::2] + gx[1::2]) / 2
        assert np.array_equal(gz[::2], course.ground.height(mids, np.full(mids.shape, y)))
        assert np.array_equal(gz[::2], gz[1::2])
        # every change of height along the line is a breakpoint
        xs = np.linspace(0.0, course.length, 20001)
        dense = course.ground.height(xs, np.full(xs.shape, y))
        changes = xs[1:][dense[1:] != dense[:-1]]
        assert all(np.any((gx[1:-1:2] <= c) & (c - gx[1:-1:2] < 1e-3 + 1e-12)) for c in changes)
    # a course of tracks: y is not used
    t = generate_rough_terrain(2)
    a = terrain_profile(t, False, 0.0, t.length)
    b = terrain_profile(t, False, 0.0, t.length, y=5.0)
    assert all(np.array_equal(p, q) for p, q in zip(a, b, strict=True))


@pytest.fixture(scope="module")
def walk() -> Trace:
    """A short tripod walk (flat ground): the scene and plots are shown other courses."""
    return run(Simulator(), FixedGaitController("tripod"), 120).traces[0]


def test_tip_xz_on_a_plane_course_draws_the_ground_under_each_sides_feet(walk):
    course = generate_rough_terrain(7, NEAR)
    fig = tip_xz_plot(replace(walk, terrain=course))
    robot = walk.robot
    off, sides = robot.foot_xy_offset(), robot.sides()
    for side, feet in (("left", sides > 0), ("right", sides <= 0)):
        (edge,) = [ln for ax in fig.axes for ln in ax.get_lines()
                   if ln.get_gid() == f"ground_edge:{side}"]  # fmt: skip
        gx, gz = edge.get_xdata(), edge.get_ydata()
        y = float(off[feet, 1].mean())
        mids = (gx[::2] + gx[1::2]) / 2
        assert np.array_equal(gz[::2], course.ground.height(mids, np.full(mids.shape, y)))


# ----- the replay scene's ground --------------------------------------------------------


def test_scene_ground_height_is_the_terrains_ground_everywhere(walk):
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-1, 20, 300), np.repeat([2.5, 3.0], 3)])
    y = np.concatenate([rng.uniform(-1.5, 1.5, 300), [0.0, -0.0, -1e-12] * 2])
    for course in (generate_rough_terrain(0), generate_rough_terrain(7, NEAR),
                   rough_plane(1).to_grid(0.05)):  # fmt: skip
        scene = Scene(replace(walk, terrain=course))
        got = np.array([scene.ground_height(a, b) for a, b in zip(x, y, strict=True)])
        assert np.array_equal(got, course.ground.height(x, y))
        if course.on_tracks:  # the left track's for y >= 0, as before
            assert np.array_equal(got, course.height(x, y >= 0))


def _floors_and_walls(quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    flat = np.ptp(quads[:, :, 2], axis=1) == 0
    return quads[flat], quads[~flat]


@pytest.mark.parametrize(
    "make",
    [
        lambda: generate_rough_terrain(7, NEAR),
        lambda: generate_rough_terrain(7, NEAR).to_grid(0.02, 0.7),
        lambda: generate_rough_terrain(2, NEAR).to_grid(0.05, 0.4),  # narrower than the view
    ],
)
def test_scene_ground_in_the_plane_tiles_the_view_at_the_grounds_heights(walk, make):
    course = make()
    scene = Scene(replace(walk, terrain=course))
    x0, x1, _, yh = scene.ground_extent()
    quads, shade = scene.ground(x0, x1)
    assert quads.shape[1:] == (4, 3) and shade.shape == (len(quads),)
    assert np.all((shade > 0) & (shade <= 1.2))
    floors, walls = _floors_and_walls(quads)
    # floors: axis-aligned rectangles facing up that tile [x0, x1] x [-yh, yh]
    lo, hi = floors[:, :, :2].min(axis=1), floors[:, :, :2].max(axis=1)
    area = np.prod(hi - lo, axis=1)
    assert np.isclose(area.sum(), (x1 - x0) * 2 * yh, rtol=1e-9)
    assert lo[:, 0].min() == x0 and hi[:, 0].max() == x1
    assert lo[:, 1].min() == -yh and hi[:, 1].max() == yh
    assert np.allclose(face_normals(floors), [0, 0, 1])
    mid = floors.mean(axis=1)
    want = np.maximum(course.ground.height(mid[:, 0], mid[:, 1]), -PIT_DRAW_DEPTH)
    assert np.array_equal(mid[:, 2], want)
    assert (mid[:, 2] != 0).any()  # the walk's ground has segments in view
    # walls: vertical, each facing the lower of the two cells it stands between
    n = face_normals(walls)
    assert len(walls) and np.allclose(n[:, 2], 0) and np.allclose(np.abs(n).sum(axis=1), 1)
    c = walls.mean(axis=1)
    h_front = course.ground.height(c[:, 0] + 1e-6 * n[:, 0], c[:, 1] + 1e-6 * n[:, 1])
    h_back = course.ground.height(c[:, 0] - 1e-6 * n[:, 0], c[:, 1] - 1e-6 * n[:, 1])
    assert np.all(np.maximum(h_front, -PIT_DRAW_DEPTH) < np.maximum(h_back, -PIT_DRAW_DEPTH))
    assert np.allclose(walls[:, :, 2].min(axis=1), np.maximum(h_front, -PIT_DRAW_DEPTH))
    assert np.allclose(walls[:, :, 2].max(axis=1), np.maximum(h_back, -PIT_DRAW_DEPTH))


def test_a_fine_grid_is_drawn_in_a_bounded_number_of_cells(walk):
    from gaitsynth.viz.render.scene import GROUND_MAX_CELLS

    course = generate_rough_terrain(7, NEAR).to_grid(0.002, 1.0)  # 1.5 million cells
    scene = Scene(replace(walk, terrain=course))
    x0, x1, _, yh = scene.ground_extent()
    floors, _ = _floors_and_walls(scene.ground(x0, x1)[0])
    assert len(floors) <= 1.1 * GROUND_MAX_CELLS
    area = np.prod(floors[:, :, :2].max(axis=1) - floors[:, :, :2].min(axis=1), axis=1)
    assert np.isclose(area.sum(), (x1 - x0) * 2 * yh, rtol=1e-9)


def test_the_video_draws_a_walk_on_a_plane_course(walk):
    from gaitsynth.viz.render.video import VideoRenderer

    scene = Scene(replace(walk, terrain=generate_rough_terrain(7, NEAR)))
    renderer = VideoRenderer(scene, size=(160, 120))
    img = renderer.draw(60)
    assert img.shape[:2] == (120, 160)
    assert len(renderer.ground.get_paths()) > 100  # the ground drawn cell by cell


def test_segments_in_the_plane_and_on_a_track_mix(walk):
    """A course with one rectangle in the plane beside a track's segment: not on
    tracks, drawn cell by cell; the track segment covers its whole half-plane."""
    course = Terrain(length=3.0, segments=(
        Segment(kind="bump_low", x=0.2, length=0.3, height=0.02, side="left"),
        Segment(kind="pit", x=0.6, length=0.1, height=-1.0, y=-0.4, width=0.2),
    ))  # fmt: skip
    assert not course.on_tracks
    scene = Scene(replace(walk, terrain=course))
    assert scene.ground_height(0.3, 5.0) == 0.02 and scene.ground_height(0.3, -0.1) == 0.0
    assert scene.ground_height(0.65, -0.3) == -1.0 and scene.ground_height(0.65, -0.1) == 0.0
    floors, _ = _floors_and_walls(scene.ground(0.0, 1.0)[0])
    assert floors[:, :, 2].min() == -PIT_DRAW_DEPTH and floors[:, :, 2].max() == 0.02
    (img,) = _images(terrain_plot(course))
    assert (np.asarray(img.get_array()) == -1.0).any()


def test_the_replay_page_carries_a_plane_courses_ground(walk, tmp_path):
    import json
    import re

    from gaitsynth.viz.render.web import render_html

    course = generate_rough_terrain(7, NEAR)
    trace = replace(walk, terrain=course)
    page = render_html(trace, tmp_path / "replay.html", stride=20).read_text()
    quads, _ = Scene(trace).ground(*Scene(trace).ground_extent()[:2])
    (blob,) = re.findall(r'Plotly\.newPlot\(\s*"[^"]+",\s*(\[.*?\]),\s*\{', page, re.S)[:1]
    ground = next(t for t in json.loads(blob) if t.get("name") == "ground")
    assert ground["type"] == "mesh3d" and len(ground["i"]) == 2 * len(quads)
