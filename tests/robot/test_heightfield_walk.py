"""The kinematic simulator on the heightfield (``Terrain.ground``): feet meet the ground
at their world x and y, in the plane as on the thesis's tracks (docs/decisions/
heightfield-ground.md): a planar walk over a course that covers the plane, a batch of
plane courses against one run per course, a pit that is one foot's and not its
neighbour's, and the ground look-up against the heightfield's own."""

from __future__ import annotations

import math

import numpy as np

from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.paths import PathFollower, parse_path
from gaitsynth.robot.simulator import DESCEND, Simulator
from gaitsynth.robot.terrain import (
    PIT_DEPTH,
    Segment,
    Terrain,
    TerrainConfig,
    generate_rough_terrain,
    rough_plane,
)
from gaitsynth.runner import run

LOWERED = SimulatorConfig(posture="lowered")
KEYS = ("body_x", "body_y", "body_yaw", "speed", "cm", "sm", "modes", "contact", "tip",
        "tip_velocity", "blocked")  # fmt: skip


def _plane_course(seed: int) -> Terrain:
    """Rectangles of every reachable kind (no pits) under a circle of radius 1 m from the
    start: x in [0, 3], |y| <= 2.5 m."""
    kinds = {k: v for k, v in TerrainConfig().kinds.items() if k != "pit"}
    cfg = TerrainConfig(layout="plane", start_flat=0.0, rough_length=3.0, smooth_length=1.0,
                        half_width=2.5, density=4.0, kinds=kinds)  # fmt: skip
    return generate_rough_terrain(seed, cfg)


def _feet_world(tr, robot: RobotConfig) -> tuple[np.ndarray, np.ndarray]:  # noqa: ANN001
    """World x and y (T, n) of a trace's feet (no working-space moves)."""
    o = robot.foot_xy_offset()
    x, y, yaw = tr.body_x, tr.body_y, tr.body_yaw
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    bx, by = o[None, :, 0] + tr.tip[..., 0], o[None, :, 1] + tr.tip[..., 1]
    return x[:, None] + c * bx - s * by, y[:, None] + s * bx + c * by


def test_a_planar_walk_lands_its_feet_on_their_cells():
    """Tripod on circle:1.0 over rectangles in the plane: every foot in contact sits at
    ``terrain.ground.height`` of its world (x, y), on cells of many heights (bumps, holes,
    steps: not the flat ground alone)."""
    course = _plane_course(3)
    sim = Simulator(terrain=course, config=LOWERED)
    tr = run(sim, PathFollower(FixedGaitController("tripod"), parse_path("circle:1.0")),
             2500).traces[0]  # fmt: skip
    wx, wy = _feet_world(tr, sim.robot)
    on = tr.contact
    ground = course.ground.height(wx, wy)
    z = tr.tip[..., 2] + sim.robot.leg_origin_z(LOWERED.posture)
    assert on.sum() > 5000
    np.testing.assert_allclose(z[on], ground[on], rtol=0, atol=1e-9)
    heights = np.unique(np.round(ground[on], 6))
    assert heights.size >= 6 and (heights > 0).any() and (heights < 0).any(), heights
    assert abs(tr.body_yaw[-1]) > 2.0  # it turned well round the circle


def test_a_batch_of_plane_courses_is_each_course_alone_bit_for_bit():
    """``Simulator(courses=...)`` on courses that cover the plane, walking a command that
    turns and translates (step by step) and straight ahead (the compiled loop): robot b's
    trace is course b's own run's, bit for bit."""
    courses = (_plane_course(0), _plane_course(1), rough_plane(2))
    for command in (np.array([0.06, 0.03, 0.12]), None):
        def walk(sim: Simulator, batch: int, command: np.ndarray | None = command) -> list:
            return run(sim, FixedGaitController("tripod", command=command), 600,
                       batch=batch).traces  # fmt: skip

        one = [walk(Simulator(terrain=t, config=LOWERED), 1)[0] for t in courses]
        many = walk(Simulator(courses=courses, config=LOWERED), 3)
        for a, b in zip(one, many, strict=True):
            for k in KEYS:
                x, y = getattr(a, k), getattr(b, k)
                assert (x is None) == (y is None), k
                assert x is None or x.tobytes() == y.tobytes(), k
        # the courses differ, and so do the walks
        assert one[0].tip.tobytes() != one[1].tip.tobytes() != one[2].tip.tobytes()


def test_a_foot_over_a_pit_in_the_plane_does_not_touch_down():
    """A pit (-1 m) a hand wide in y under the left feet's line: a robot whose left feet
    walk into it hangs a foot at the bottom of its working space there, no foot ever in
    contact over the pit; the same robot 0.2 m to the left (its left feet beside the pit,
    the same world x) walks on."""
    r = RobotConfig()
    y_left = float(r.foot_xy_offset()[r.sides() > 0, 1][0])
    pit = Segment(kind="pit", x=0.6, length=1.0, height=PIT_DEPTH, y=y_left - 0.05, width=0.1)
    course = Terrain(name="pit in the plane", length=5.0, segments=(pit,))
    sim = Simulator(terrain=course, config=LOWERED)
    gait = FixedGaitController("tripod")
    state = sim.reset(gait.initial_tip_x(sim, 2, np.random.default_rng(0)),
                      body_y=np.array([0.0, 0.2]), body_yaw=0.0)  # fmt: skip
    gait.reset(sim, state)
    hung = np.zeros(2, dtype=np.int64)
    origin_z = r.leg_origin_z(LOWERED.posture)
    o = r.foot_xy_offset()
    for _ in range(1200):
        state = sim.step(state, gait.act(state).modes)
        wx = state.body_x[:, None] + o[None, :, 0] + state.tip[..., 0]
        wy = state.body_y[:, None] + o[None, :, 1] + state.tip[..., 1]
        over = course.ground.height(wx, wy) == PIT_DEPTH
        assert not (state.contact & over).any()
        assert np.all(state.tip[..., 2][state.contact] + origin_z == 0.0)
        hang = (state.mode == DESCEND) & ~state.contact & (state.tip[..., 2] <= r.z_bottom)
        hung += (hang & over).any(axis=1)
    assert hung[0] > 100 and hung[1] == 0, hung
    assert state.body_x[1] > pit.x + pit.length + 0.5 > state.body_x[0]


def _world(bx, by, yaw, robot: RobotConfig, tip):  # noqa: ANN001, ANN202
    """World x, y (B, n) of leg-frame tips (B, n, 2), in the kernel's order of sums
    (body + offset + tip with no yaw; libm's cos and sin)."""
    o = robot.foot_xy_offset()
    wx, wy = np.empty(tip.shape[:2]), np.empty(tip.shape[:2])
    for b in range(tip.shape[0]):
        co, so = math.cos(yaw[b]), math.sin(yaw[b])
        for i in range(tip.shape[1]):
            (ox, oy), (x, y) = o[i], tip[b, i]
            if yaw[b] == 0.0:
                wx[b, i], wy[b, i] = bx[b] + ox + x, by[b] + oy + y
            else:
                wx[b, i] = ((bx[b] + co * ox - so * oy) + co * x) - so * y
                wy[b, i] = ((by[b] + so * ox + co * oy) + so * x) + co * y
    return wx, wy


def test_the_ground_under_the_feet_is_the_heightfields():
    """``Simulator.ground_z`` (the kernel's look-up) is ``terrain.ground.height`` at the
    feet's world (x, y) less the leg origin's z, bit for bit, on tracks, in the plane, on
    a height grid and with feet exactly on cell edges (the cell beyond an edge, as
    ``searchsorted`` 'right'), yawed or not; a batch of courses gives each course's."""
    rng = np.random.default_rng(4)
    r = RobotConfig()
    tip = np.stack([rng.uniform(r.pep, r.aep, (4, r.n_legs)),
                    rng.uniform(-0.05, 0.05, (4, r.n_legs))], axis=-1)  # fmt: skip
    bx, by = rng.uniform(2.0, 9.0, 4), rng.uniform(-0.5, 0.5, 4)
    for yaw in (np.zeros(4), rng.uniform(-3.0, 3.0, 4)):
        wx, wy = _world(bx, by, yaw, r, tip)
        # robot 3: rectangles whose edges are its foot 0's world x and its foot 1's y
        edges = Terrain(length=20.0, segments=(
            Segment(kind="bump_low", x=float(wx[3, 0]), length=0.5, height=0.02),
            Segment(kind="hole_deep", x=0.0, length=19.0, height=-0.07, y=float(wy[3, 1]),
                    width=0.01),
        ))  # fmt: skip
        courses = (generate_rough_terrain(2), rough_plane(5), rough_plane(1).to_grid(0.05, 1.2),
                   edges)  # fmt: skip
        batch = Simulator(courses=courses).ground_z(tip, bx, by, yaw)
        for k, t in enumerate(courses):
            one = slice(k, k + 1)
            alone = Simulator(terrain=t).ground_z(tip[one], bx[one], by[one], yaw[one])[0]
            want = t.ground.height(wx[k], wy[k]) - r.leg_origin_z("normal")
            assert alone.tobytes() == batch[k].tobytes() == want.tobytes(), (k, alone, want)
        origin = r.leg_origin_z("normal")
        assert batch[3, 0] + origin == 0.02 and batch[3, 1] + origin == -0.07, batch[3]
