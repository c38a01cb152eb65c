"""The MuJoCo ground from ``Terrain.ground``: boxes for rectilinear courses (a course of
tracks keeps the boxes it always had, to the character), an hfield for height grids
whose surface is the grid's height at every cell centre, and what each settles a foot
and a standing robot at."""

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from gaitsynth.errors import ConfigError  # noqa: E402
from gaitsynth.physics.config import PhysicsConfig  # noqa: E402
from gaitsynth.physics.mjcf import (  # noqa: E402
    MAX_HFIELD_VERTICES,
    build_mjcf,
    hfield_subdivision,
)
from gaitsynth.robot.config import RobotConfig  # noqa: E402
from gaitsynth.robot.kinematics import inverse_kinematics  # noqa: E402
from gaitsynth.robot.terrain import (  # noqa: E402
    Grid,
    Segment,
    Terrain,
    TerrainConfig,
    flat_terrain,
    generate_rough_terrain,
    rough_plane,
)
from oracles.mjcf_ground import track_boxes  # noqa: E402

RF = PhysicsConfig().foot_radius


def _rect(kind: str, x: float, length: float, y: float, width: float, h: float) -> Segment:
    return Segment(kind=kind, x=x, length=length, y=y, width=width, height=h)


#: segments on a 5 cm grid (so that ``to_grid(0.05)`` is the same ground): a step under
#: the left feet of a robot at x = 3, a bump, a hole and a high bump under feet, a pit
ALIGNED = Terrain(name="aligned", length=20.0, segments=(
    _rect("step_up", 2.0, 2.0, 0.0, 0.8, 0.03),
    _rect("bump_low", 3.35, 0.2, -0.55, 0.2, 0.02),
    _rect("hole_shallow", 2.45, 0.2, -0.55, 0.2, -0.03),
    _rect("pit", 3.15, 0.15, -0.2, 0.15, -1.0),
    _rect("bump_high", 2.9, 0.2, 0.35, 0.2, 0.06),
))  # fmt: skip


def _ground_geoms(xml: str) -> list[str]:
    lines = (line.strip() for line in xml.splitlines())
    return [line for line in lines if line.startswith('<geom name="ground')]


def _model(terrain: Terrain, extra: str = "") -> tuple:
    m = mujoco.MjModel.from_xml_string(
        build_mjcf(RobotConfig(), terrain).replace("</worldbody>", extra + "</worldbody>")
    )
    d = mujoco.MjData(m)
    d.qpos[:3] = (-1000.0, 0.0, 1.0)  # the robot far off the ground
    mujoco.mj_forward(m, d)
    return m, d


def _surface(m, d, x: np.ndarray, y: np.ndarray) -> np.ndarray:  # noqa: ANN001
    """The MuJoCo ground's top (m) under each (x, y): a ray cast down onto static geoms."""
    geom = np.zeros(1, np.int32)
    out = np.empty(len(x))
    for k, (a, b) in enumerate(zip(x, y, strict=True)):
        out[k] = 5.0 - mujoco.mj_ray(m, d, np.array([a, b, 5.0]), np.array([0.0, 0.0, -1.0]),
                                     None, 1, m.body("torso").id, geom)  # fmt: skip
        assert geom[0] >= 0 and m.geom_bodyid[geom[0]] == 0, (a, b)
    return out


def _cell_centres(grid: Grid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ny, nx = grid.heights.shape
    gx, gy = np.meshgrid(grid.origin[0] + grid.cell * (np.arange(nx) + 0.5),
                         grid.origin[1] + grid.cell * (np.arange(ny) + 0.5))  # fmt: skip
    return gx.ravel(), gy.ravel(), grid.heights.ravel()


@pytest.mark.parametrize("posture", ["normal", "lowered"])
def test_a_course_of_tracks_keeps_the_boxes_it_had(posture):
    """Every geom of the ground, in order, as the track-profile builder wrote it."""
    courses = [flat_terrain(), flat_terrain(7.5)] + [generate_rough_terrain(k) for k in range(25)]
    courses += [generate_rough_terrain(k, TerrainConfig(density=d))
                for k in (3, 9) for d in (0.4, 2.5)]  # fmt: skip
    for t in courses:
        got = _ground_geoms(build_mjcf(RobotConfig(), t, posture))
        assert got == track_boxes(t, RF), t.name


def test_a_course_in_the_plane_is_boxes_whose_tops_are_its_ground():
    """Data-driven: random points over the ground's extent; the top under each is the
    ground's height there less a foot radius (points off any edge by 0.1 mm)."""
    for seed in (3, 11):
        t = rough_plane(seed)
        m, d = _model(t)
        assert m.nhfield == 0
        rng = np.random.default_rng(seed)
        x, y = rng.uniform(-4.9, t.length + 4.9, 3000), rng.uniform(-2.9, 2.9, 3000)
        near = np.zeros(x.size, bool)
        for edges, v in ((t.ground.xs, x), (t.ground.ys, y)):
            if edges.size:
                near |= np.abs(v[:, None] - edges[None]).min(axis=1) < 1e-4
        x, y = x[~near], y[~near]
        want = t.height_xy(x, y) - RF
        assert np.abs(_surface(m, d, x, y) - want).max() < 1e-9
        assert np.unique(want).size > 5


@pytest.mark.parametrize("cell", [0.02, 0.05, 0.1])
def test_the_hfield_is_the_grids_height_at_every_cell_centre(cell):
    grid_course = rough_plane(3).to_grid(cell)
    m, d = _model(grid_course)
    assert m.nhfield == 1
    x, y, h = _cell_centres(grid_course.grid)
    pick = np.random.default_rng(0).choice(x.size, 1500, replace=False)
    pick = np.union1d(pick, np.flatnonzero(h == -1.0))  # every pit cell
    err = np.abs(_surface(m, d, x[pick], y[pick]) - (h[pick] - RF))
    assert err.max() < 1e-6  # the hfield's data are float32
    assert (h[pick] == -1.0).sum() > 5


def test_a_cell_is_flat_but_for_half_a_vertex_spacing_at_its_sides():
    """Across the 3 cm step at x = 2 (5 cm cells): the cell's own height from s / 2 off
    the edge (s the vertex spacing), a ramp between."""
    t = ALIGNED.to_grid(0.05)
    s = 0.05 / hfield_subdivision(t.grid, RF)
    assert s <= RF / 2 + 1e-12
    m, d = _model(t)
    off = np.array([-0.024, -0.01, -s / 2 - 1e-4, s / 2 + 1e-4, 0.01, 0.024])
    z = _surface(m, d, 2.0 + off, np.full(off.size, 0.2))
    assert np.abs(z - (np.where(off > 0, 0.03, 0.0) - RF)).max() < 1e-6
    mid = _surface(m, d, np.array([2.0 - s / 4, 2.0, 2.0 + s / 4]), np.full(3, 0.2))
    assert np.allclose(mid + RF, [0.0075, 0.015, 0.0225], atol=1e-6)  # linear in between


def test_the_grid_is_padded_with_its_edge_heights():
    """Beyond the grid, out to the apron: the edge cells' heights (here a grid whose
    edges are not flat), where the robot starts and ends."""
    rng = np.random.default_rng(1)
    heights = rng.choice([-0.03, 0.0, 0.02, 0.05], size=(8, 30))
    t = Terrain(name="edges", length=3.0, grid=Grid(cell=0.1, origin=(0.0, -0.4), heights=heights))
    m, d = _model(t)
    x = np.concatenate([np.full(8, -2.0), np.full(8, 6.5), 0.05 + 0.1 * np.arange(30),
                        0.05 + 0.1 * np.arange(30)])  # fmt: skip
    y = np.concatenate([-0.35 + 0.1 * np.arange(8), -0.35 + 0.1 * np.arange(8), np.full(30, -2.5),
                        np.full(30, 2.5)])  # fmt: skip
    assert np.abs(_surface(m, d, x, y) - (t.height_xy(x, y) - RF)).max() < 1e-6
    assert np.array_equal(t.height_xy(x[:8], y[:8]), heights[:, 0])


@pytest.mark.parametrize("heights", [np.zeros((4, 6)), np.full((1, 1), 0.04)])
def test_a_level_grid_is_level_ground(heights):
    """Every vertex at one height (MuJoCo's data all 0): the ground at that height, in
    the grid and around it; 2 cm cells are 2 x 2 vertices each."""
    t = Terrain(length=1.0, grid=Grid(cell=0.02, origin=(0.1, -0.3), heights=heights))
    m, d = _model(t)
    assert (m.hfield_nrow[0], m.hfield_ncol[0]) == (2 * heights.shape[0], 2 * heights.shape[1])
    x, y = np.array([0.11, 0.115, -3.0, 4.0, 0.11]), np.array([-0.29, 2.5, 0.0, -2.0, -2.5])
    assert np.abs(_surface(m, d, x, y) - (heights.flat[0] - RF)).max() < 1e-9


def _spheres(points: list[tuple[float, float, float]]) -> str:
    return "".join(f'<body pos="{x} {y} {z}"><freejoint/><geom type="sphere" size="{RF}" '
                   'mass="0.5" contype="2" conaffinity="1" condim="3"/></body>'
                   for x, y, z in points)  # fmt: skip


def _settle_spheres(t: Terrain, xy: list[tuple[float, float]]) -> np.ndarray:
    pts = [(x, y, float(t.height_xy(np.array(x), np.array(y))) + 0.01) for x, y in xy]
    m, d = _model(t, _spheres(pts))
    mujoco.mj_step(m, d, nstep=500)  # 1 s
    return d.qpos[-7 * len(pts) :].reshape(len(pts), 7)[:, :3]


def test_a_foot_settles_on_a_grid_cell_where_it_settles_on_the_boxes():
    """A foot sphere dropped on cell centres (flat, bump, high bump on a step, hole, the
    step, a pit's 3 x 3 cells) comes to rest at the same height on the hfield as on the
    box ground of the same course, at its ground height less MuJoCo's contact
    penetration."""
    xy = [(1.025, 0.025), (3.025, 0.425), (2.525, 0.625), (3.425, -0.425), (2.525, -0.475),
          (3.175, -0.075), (3.225, -0.125), (3.275, -0.175), (5.025, -0.775)]  # fmt: skip
    h = ALIGNED.height_xy(*np.array(xy).T)
    boxes = _settle_spheres(ALIGNED, xy)
    grid = _settle_spheres(ALIGNED.to_grid(0.05), xy)
    assert np.abs(grid[:, 2] - boxes[:, 2]).max() < 1e-6
    assert np.abs(grid[:, :2] - boxes[:, :2]).max() < 1e-6
    assert np.abs(boxes[:, 2] - h).max() < 1e-3  # soft contacts sink a little
    assert (h == -1.0).sum() == 3


def _stand(t: Terrain, seconds: float = 4.0) -> np.ndarray:
    """Body pose (x, y, z, quaternion) of the robot set down over x = 3 with level legs
    at the normal posture's tips, servos holding, after ``seconds``."""
    r = RobotConfig()
    m, d = _model(t)
    tip = np.zeros((1, r.n_legs, 3))
    tip[..., 2] = -0.05
    q = inverse_kinematics(r, tip, r.sides().astype(float))[0]
    qadr = [m.joint(f"{n}_q{j}").qposadr[0] for n in r.leg_names for j in (1, 2, 3)]
    d.qpos[:7] = (3.0, 0.0, r.height("normal") + 0.07, 1.0, 0.0, 0.0, 0.0)
    d.qpos[qadr] = q.ravel()
    d.ctrl[:] = q.ravel()
    mujoco.mj_step(m, d, nstep=round(seconds / m.opt.timestep))
    return d.qpos[:7].copy()


def _tilt_deg(quat: np.ndarray) -> float:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, quat)
    return float(np.degrees(np.arccos(np.clip(mat[8], -1.0, 1.0))))


@pytest.mark.parametrize("cell", [0.05, 0.025])
def test_a_standing_robot_settles_on_a_grid_as_on_the_boxes(cell):
    """Feet on a step, a bump, a high bump and a hole: the body settles tilted, at the
    same height and tilt on the hfield as on the boxes."""
    boxes, grid = _stand(ALIGNED), _stand(ALIGNED.to_grid(cell))
    assert _tilt_deg(boxes[3:]) > 2.0  # the ground under the feet is uneven
    assert abs(grid[2] - boxes[2]) < 2e-4
    assert abs(_tilt_deg(grid[3:]) - _tilt_deg(boxes[3:])) < 0.05
    assert np.abs(grid[:2] - boxes[:2]).max() < 3e-3


def test_a_grid_too_large_for_the_hfield_is_refused_in_one_line():
    cells = MAX_HFIELD_VERTICES // 4 + 1
    t = Terrain(length=10.0, grid=Grid(cell=0.01, origin=(0.0, -1.0),
                                       heights=np.zeros((1, cells))))  # fmt: skip
    with pytest.raises(ConfigError, match="too large for MuJoCo") as exc:
        build_mjcf(RobotConfig(), t)
    assert "\n" not in str(exc.value)
    # just under it: 2 x 2 vertices a cell, whatever the cell size asks for
    fits = Grid(cell=0.5, origin=(0.0, 0.0), heights=np.zeros((1, MAX_HFIELD_VERTICES // 4)))
    assert hfield_subdivision(fits, RF) == 2
    assert hfield_subdivision(Grid(cell=0.1, origin=(0.0, 0.0), heights=np.zeros((3, 3))), RF) == 10


def test_to_grid_samples_each_cell_at_its_centre():
    for t in (rough_plane(3), generate_rough_terrain(5)):
        for cell in (0.013, 0.05):
            g = t.to_grid(cell).grid
            x, y, h = _cell_centres(g)
            assert np.array_equal(h, t.height_xy(x, y))
