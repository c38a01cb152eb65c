"""World-frame geometry of a trace, frame by frame, for the replays.

Everything in metres, world frame: x along the course, y to the left, z up.  The body
is a box (the robot's length and width, ``BODY_THICKNESS`` high, centred at the coxa
joints' height), each leg three octagonal tubes of radius ``LEG_RADIUS`` (coxa, femur,
tibia), all given as quads for the renderers to fill and shade.  The ground is the
terrain's own height function (``Terrain.ground``: on a course of tracks the left
track's height for y >= 0, the right track's for y < 0, as in the MuJoCo model; a
course in the plane or a height grid cell by cell) over everything the trace's body
and legs cover, plus ``GROUND_MARGIN``: past the goal line too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitsynth.errors import FileFormatError
from gaitsynth.robot.kinematics import joint_positions
from gaitsynth.robot.terrain import Heightfield
from gaitsynth.trace import Trace

STANCE_COLOR = "#1f4fd8"  # blue: supporting legs (the thesis's rendering)
SWING_COLOR = "#e040a0"  # pink: swinging legs
OFF_COLOR = "#8a8a8a"  # grey: legs out of the gait
BODY_COLOR = "#505058"
SUPPORT_COLOR = "#20a040"
COG_COLOR = "#e08000"
GROUND_COLOR = "#c8b89a"
GOAL_COLOR = "#c01010"
PIT_DRAW_DEPTH = 0.3  # m: holes deeper than this are drawn cut off
BODY_THICKNESS = 0.08  # m: the drawn body box's height (the MuJoCo model's default)
LEG_RADIUS = 0.02  # m: the drawn links' radius (the MuJoCo model's default)
TUBE_SIDES = 8  # a link's cross-section: a regular octagon of circumradius LEG_RADIUS
GROUND_MARGIN = 0.3  # m: ground drawn beyond what the body and legs cover along x
GROUND_SIDE = 1.0  # m: and to each side (the picture's width)
GROUND_BAND = 0.5  # m: the ground's light and dark bands along x (to see it move)
GROUND_TILE = 0.25  # m: the ground's faces are at most this wide across the course
GROUND_MAX_CELLS = 40_000  # a ground in the plane drawn in at most about this many cells
LIGHT = np.array([0.3, -0.5, 1.0]) / np.linalg.norm([0.3, -0.5, 1.0])  # towards the light

# the body box's corners (+-x, +-y, +-z half extents) and its six faces, outward
_BOX_CORNERS = np.array(
    [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float
)
_BOX_FACES = np.array(
    [[0, 2, 6, 4], [1, 5, 7, 3], [0, 4, 5, 1], [2, 3, 7, 6], [0, 1, 3, 2], [4, 6, 7, 5]]
)  # bottom, top, right (-y), left (+y), back (-x), front (+x)


def _tube_faces(n_links: int, sides: int = TUBE_SIDES) -> np.ndarray:
    """Quads (F, 4) of ``n_links`` closed tubes whose vertices are laid out link by link,
    ring 0 (``sides`` points) then ring 1, counter-clockwise about the link's axis."""
    i = np.arange(sides)
    j = (i + 1) % sides
    side = np.stack([i, j, sides + j, sides + i], axis=1)  # outward normals
    fan = np.array([[0, k, k + 1, k + 2] for k in range(1, sides - 2, 2)])
    if sides % 2:  # an odd polygon ends with a triangle (a repeated vertex)
        fan = np.vstack([fan, [0, sides - 2, sides - 1, sides - 1]])
    far = sides + fan  # ring 1's cap faces along the axis
    near = np.array([0, *range(sides - 1, 0, -1)])[fan]  # ring 0's faces against it
    one = np.vstack([side, far, near])
    return np.concatenate([one + 2 * sides * k for k in range(n_links)])


_LEG_FACES = _tube_faces(3)


@dataclass(frozen=True)
class Solid:
    """A closed solid: vertices (V, 3) m and quads (F, 4) of vertex indices, wound
    counter-clockwise seen from outside."""

    vertices: np.ndarray
    faces: np.ndarray

    def polygons(self) -> np.ndarray:
        """The faces as corner coordinates (F, 4, 3), m."""
        return self.vertices[self.faces]

    def triangles(self) -> np.ndarray:
        """The faces split into triangles (2F, 3) of vertex indices."""
        f = self.faces
        return np.concatenate([f[:, [0, 1, 2]], f[:, [0, 2, 3]]])


@dataclass(frozen=True)
class Frame:
    """One step's geometry: legs (n, 4, 3) coxa/femur/knee/tip, leg class per leg
    ("stance", "swing", "off"), body outline (5, 3) (the box's top edge), the body box
    and the legs as solids, support polygon (k, 3) closed (empty with fewer than 3
    feet), CoG (3,) and its projection (3,) onto the support's mean height, time (s)
    and step index."""

    step: int
    t: float
    legs: np.ndarray
    leg_class: tuple[str, ...]
    body: np.ndarray
    body_solid: Solid
    leg_solids: tuple[Solid, ...]
    support: np.ndarray
    cog: np.ndarray
    cog_body: np.ndarray


class Scene:
    """The geometry of a whole trace; ``frame(k)`` is step k."""

    def __init__(self, trace: Trace) -> None:
        if not np.all(np.isfinite(trace.joint)):
            raise FileFormatError("trace: joint angles are missing or not finite")
        self.trace = trace
        self.robot = trace.robot
        self.posture = trace.simulator.posture
        r = self.robot
        self.body_height = r.height(self.posture)
        z = trace.extras.get("body_z")  # a physics trace's body height, per step
        self._body_z = (
            np.full(trace.steps, self.body_height)
            if z is None or not np.all(np.isfinite(z))
            else np.asarray(z, dtype=float)
        )
        off = r.foot_xy_offset()
        self._offset = np.concatenate(
            [off, np.full((r.n_legs, 1), r.leg_origin_z(self.posture))], axis=1
        )  # (n, 3) leg-frame origins in the body frame at the posture's height
        pts = joint_positions(r, trace.joint)  # (T, n, 4, 3) leg frames
        #: (T,) the body's world y and heading (0 for a straight walk)
        self.body_y = np.zeros(trace.steps) if trace.body_y is None else trace.body_y
        self.body_yaw = np.zeros(trace.steps) if trace.body_yaw is None else trace.body_yaw
        shift = np.stack([trace.body_x, self.body_y, self._body_z - self.body_height], axis=1)
        body = pts + self._offset[None, :, None, :]
        if trace.body_yaw is not None:  # a planar walk: the body frame turned by its yaw
            body = _turned(body, self.body_yaw[:, None, None])
        self._world = body + shift[:, None, None, :]

    @property
    def steps(self) -> int:
        return self.trace.steps

    def frame(self, k: int) -> Frame:
        tr = self.trace
        bx, bz = float(tr.body_x[k]), float(self._body_z[k])
        by, yaw = float(self.body_y[k]), float(self.body_yaw[k])
        legs = self._world[k]
        mode = tr.modes[k]
        cls = tuple(
            "off" if tr.disabled[k, i] else ("swing" if mode[i] in (1, 2) else "stance")
            for i in range(len(mode))
        )
        r = self.robot
        half = np.array([r.body_length / 2, r.body_width / 2, BODY_THICKNESS / 2])
        corners = _BOX_CORNERS * half
        if yaw != 0.0:
            corners = _turned(corners, np.float64(yaw))
        box = Solid(corners + np.array([bx, by, bz]), _BOX_FACES)
        top = box.vertices[[7, 3, 1, 5, 7]]  # front-left, back-left, back-right, front-right
        feet = legs[:, -1, :]
        sup = np.array([c == "stance" for c in cls]) & tr.contact[k]
        support = _hull(feet[sup]) if sup.sum() >= 3 else np.zeros((0, 3))
        ground_c = float(np.mean(feet[sup, 2])) if sup.any() else self.ground_height(bx, 0.0)
        return Frame(
            step=k,
            t=float(tr.t[k]),
            legs=legs,
            leg_class=cls,
            body=top,
            body_solid=box,
            leg_solids=tuple(Solid(v, _LEG_FACES) for v in _tubes(legs, LEG_RADIUS)),
            support=support,
            cog=np.array([bx, by, ground_c]),
            cog_body=np.array([bx, by, bz]),
        )

    # ----- ground ---------------------------------------------------------------------
    def ground_height(self, x: float, y: float) -> float:
        """The terrain's height (m) at world (x, y) (``Terrain.ground``: on a course of
        tracks the left track's for y >= 0)."""
        return float(self.trace.terrain.ground.height(np.array([x]), np.array([y]))[0])

    def ground_extent(self) -> tuple[float, float, float, float]:
        """x0, x1, y0, y1 (m): what the body and every joint of every leg cover over the
        whole trace, plus GROUND_MARGIN along x and GROUND_SIDE across, y symmetric."""
        w = self._world
        r = self.robot
        bx = self.trace.body_x
        x0 = min(float(w[..., 0].min()), float(bx.min()) - r.body_length / 2)
        x1 = max(float(w[..., 0].max()), float(bx.max()) + r.body_length / 2)
        y = max(float(np.abs(w[..., 1]).max()), r.body_width / 2) + GROUND_SIDE
        return x0 - GROUND_MARGIN, x1 + GROUND_MARGIN, -y, y

    def ground_strips(self, x0: float, x1: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per side (left, right): the ground's outline over [x0, x1] as x breakpoints (m)
        and heights (m), each piece's start and end (``terrain_profile``'s layout), split
        at the terrain's edges and at every GROUND_BAND; heights from ``Terrain.height``,
        clipped at -PIT_DRAW_DEPTH (a course of tracks only: see ``ground``)."""
        terrain = self.trace.terrain
        band = GROUND_BAND * np.arange(np.ceil(x0 / GROUND_BAND), np.floor(x1 / GROUND_BAND) + 1)
        out = []
        for left in (True, False):
            side = "left" if left else "right"
            edges = [e for s in terrain.segments if s.side in (side, "both")
                     for e in (s.x, s.x + s.length)]  # fmt: skip
            xs = np.unique(np.concatenate([[x0, x1], edges, band]))
            xs = xs[(xs >= x0) & (xs <= x1)]
            mids = (xs[:-1] + xs[1:]) / 2
            hs = terrain.height(mids, np.full(mids.shape, left))
            out.append((np.repeat(xs, 2)[1:-1], np.maximum(np.repeat(hs, 2), -PIT_DRAW_DEPTH)))
        return out

    def ground(
        self, x0: float, x1: float, y_half: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The ground over [x0, x1] x [-y_half, y_half] (default: the extent's) as quads
        (Q, 4, 3) m, wound counter-clockwise seen from the open side, and a shade per quad
        (Q,) in (0, 1.2]: each side's floor pieces, the walls across a side where its
        height changes, and the walls along y = 0 where the two sides differ.  Floors
        darken with depth and alternate by GROUND_BAND; walls are shaded by the light.
        A course that is not ``on_tracks`` (segments in the plane, a height grid): the
        cells of its ``Terrain.ground`` instead (``plane_ground``)."""
        yh = self.ground_extent()[3] if y_half is None else y_half
        if not self.trace.terrain.on_tracks:
            return plane_ground(self.trace.terrain.ground, x0, x1, yh)
        quads: list[list[tuple[float, float, float]]] = []
        shade: list[float] = []
        strips = self.ground_strips(x0, x1)
        n_tiles = max(1, int(np.ceil(yh / GROUND_TILE)))
        tiles = np.linspace(0.0, yh, n_tiles + 1)
        for (gx, gz), ys in zip(strips, (tiles, -tiles[::-1]), strict=True):
            # tiles across each side: small faces keep a painter's depth order right
            for ya, yb in zip(ys[:-1], ys[1:], strict=True):
                for a, b, z in zip(gx[:-1:2], gx[1::2], gz[::2], strict=True):
                    quads.append([(a, ya, z), (b, ya, z), (b, yb, z), (a, yb, z)])
                    band = 0.93 if int(np.floor((a + b) / 2 / GROUND_BAND)) % 2 else 1.0
                    shade.append(float(np.clip(1.0 + 1.5 * z, 0.45, 1.15)) * band)
                for k in range(1, len(gx) - 1, 2):
                    za, zb = gz[k - 1], gz[k + 1]
                    if za != zb:  # faces the lower side: +x where the ground steps down
                        x = gx[k]
                        lo, hi = min(za, zb), max(za, zb)
                        q = [(x, ya, lo), (x, yb, lo), (x, yb, hi), (x, ya, hi)]
                        quads.append(q if za > zb else q[::-1])
                        shade.append(_lit(np.array([1.0 if za > zb else -1.0, 0, 0])))
        # walls along the centre line where the left and right heights differ
        (lx, lz), (rx, rz) = strips
        xs = np.unique(np.concatenate([lx, rx]))
        mids = (xs[:-1] + xs[1:]) / 2
        hl = _piece_heights(lx, lz, mids)
        hr = _piece_heights(rx, rz, mids)
        for a, b, zl, zr in zip(xs[:-1], xs[1:], hl, hr, strict=True):
            if zl != zr and b > a:
                lo, hi = min(zl, zr), max(zl, zr)
                q = [(a, 0.0, lo), (b, 0.0, lo), (b, 0.0, hi), (a, 0.0, hi)]  # faces -y
                quads.append(q if zl > zr else q[::-1])
                shade.append(_lit(np.array([0, -1.0 if zl > zr else 1.0, 0])))
        return np.array(quads, dtype=float).reshape(-1, 4, 3), np.array(shade)

    def ground_quads(self, x0: float, x1: float) -> np.ndarray:
        """The ground's quads (Q, 4, 3) over [x0, x1] (see ``ground``)."""
        return self.ground(x0, x1)[0]

    def track_y(self) -> tuple[float, float]:
        """Lateral world y (m) of the left and right foot tracks."""
        off = self.robot.foot_xy_offset()
        sides = self.robot.sides()
        return float(off[sides > 0, 1].mean()), float(off[sides < 0, 1].mean())

    def x_range(self, start: int, stop: int) -> tuple[float, float]:
        xs = self.trace.body_x[start:stop]
        reach = self.robot.body_length / 2 + self.robot.stroke
        return float(xs.min() - reach), float(xs.max() + reach)


def plane_ground(
    ground: Heightfield, x0: float, x1: float, y_half: float
) -> tuple[np.ndarray, np.ndarray]:
    """A heightfield over [x0, x1] x [-y_half, y_half] as ``Scene.ground``'s quads (Q, 4,
    3) m and shades (Q,): a floor per cell of its edges, split at every GROUND_BAND along
    x and GROUND_TILE across (heights clipped at -PIT_DRAW_DEPTH), and a wall wherever
    two neighbouring cells differ, facing the lower one.  A view of more than
    GROUND_MAX_CELLS cells keeps every k-th edge (the heights at the kept cells'
    middles: a sample of a fine grid)."""
    band = GROUND_BAND * np.arange(np.ceil(x0 / GROUND_BAND), np.floor(x1 / GROUND_BAND) + 1)
    tiles = GROUND_TILE * np.arange(np.ceil(-y_half / GROUND_TILE),
                                    np.floor(y_half / GROUND_TILE) + 1)  # fmt: skip
    xs = np.unique(np.concatenate([[x0, x1], ground.xs, band]))
    ys = np.unique(np.concatenate([[-y_half, y_half], ground.ys, tiles]))
    xs = xs[(xs >= x0) & (xs <= x1)]
    ys = ys[(ys >= -y_half) & (ys <= y_half)]
    k = int(np.ceil(np.sqrt((xs.size - 1) * (ys.size - 1) / GROUND_MAX_CELLS)))
    if k > 1:
        xs = np.unique(np.concatenate([xs[::k], xs[-1:]]))
        ys = np.unique(np.concatenate([ys[::k], ys[-1:]]))
    mx, my = (xs[:-1] + xs[1:]) / 2, (ys[:-1] + ys[1:]) / 2
    h = np.maximum(ground.height(mx[None, :], my[:, None]), -PIT_DRAW_DEPTH)  # (ny, nx)
    xa, ya = np.meshgrid(xs[:-1], ys[:-1])  # each cell's low corner
    xb, yb = np.meshgrid(xs[1:], ys[1:])  # and its high one
    floors = np.stack([np.stack([xa, ya, h], -1), np.stack([xb, ya, h], -1),
                       np.stack([xb, yb, h], -1), np.stack([xa, yb, h], -1)], -2)  # fmt: skip
    stripe = np.where(np.floor(mx / GROUND_BAND).astype(int) % 2 == 1, 0.93, 1.0)
    quads = [floors.reshape(-1, 4, 3)]
    shades = [(np.clip(1.0 + 1.5 * h, 0.45, 1.15) * stripe[None, :]).reshape(-1)]
    # walls across x: between cells i - 1 and i of a row, at xs[i]
    j, i = np.nonzero(h[:, :-1] != h[:, 1:])
    za, zb = h[j, i], h[j, i + 1]
    x, lo, hi = xs[i + 1], np.minimum(za, zb), np.maximum(za, zb)
    ya, yb = ys[j], ys[j + 1]
    q = np.stack([np.stack([x, ya, lo], -1), np.stack([x, yb, lo], -1),
                  np.stack([x, yb, hi], -1), np.stack([x, ya, hi], -1)], -2)  # faces +x
    down = za > zb  # the ground steps down along +x: the wall faces +x
    quads.append(np.where(down[:, None, None], q, q[:, ::-1]))
    shades.append(np.where(down, _lit(np.array([1.0, 0, 0])), _lit(np.array([-1.0, 0, 0]))))
    # walls across y: between rows j - 1 and j of a column, at ys[j]
    j, i = np.nonzero(h[:-1, :] != h[1:, :])
    zr, zl = h[j, i], h[j + 1, i]  # the lower y's cell, the higher y's
    y, lo, hi = ys[j + 1], np.minimum(zr, zl), np.maximum(zr, zl)
    xa, xb = xs[i], xs[i + 1]
    q = np.stack([np.stack([xa, y, lo], -1), np.stack([xb, y, lo], -1),
                  np.stack([xb, y, hi], -1), np.stack([xa, y, hi], -1)], -2)  # faces -y
    down = zl > zr  # the ground steps down along -y: the wall faces -y
    quads.append(np.where(down[:, None, None], q, q[:, ::-1]))
    shades.append(np.where(down, _lit(np.array([0, -1.0, 0])), _lit(np.array([0, 1.0, 0]))))
    return np.concatenate(quads).astype(float), np.concatenate(shades).astype(float)


def _turned(p: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Points (..., 3) turned about the vertical by ``yaw`` (rad, broadcast to p[..., 0])."""
    c, s = np.cos(yaw), np.sin(yaw)
    out = p.copy()
    out[..., 0] = c * p[..., 0] - s * p[..., 1]
    out[..., 1] = s * p[..., 0] + c * p[..., 1]
    return out


def _piece_heights(gx: np.ndarray, gz: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Heights of a profile (``ground_strips`` layout) at points x inside its range."""
    starts = gx[::2]
    i = np.clip(np.searchsorted(starts, x, side="right") - 1, 0, len(starts) - 1)
    return gz[::2][i]


def _lit(normal: np.ndarray) -> float:
    """Lambert shade (0.6..1.0) of a face with this outward unit normal."""
    return 0.6 + 0.4 * max(float(normal @ LIGHT), 0.0)


def face_normals(polygons: np.ndarray) -> np.ndarray:
    """Unit normals (F, 3) of faces (F, 4, 3) wound counter-clockwise seen from outside,
    from the diagonals' cross product (zero for a degenerate face)."""
    n = np.cross(polygons[:, 2] - polygons[:, 0], polygons[:, 3] - polygons[:, 1])
    norm = np.linalg.norm(n, axis=1)
    return n / np.where(norm > 0, norm, 1.0)[:, None]


def shade(normals: np.ndarray) -> np.ndarray:
    """Lambert shade (F,) in 0.6..1.0 of faces with these outward unit normals (F, 3)."""
    return 0.6 + 0.4 * np.clip(normals @ LIGHT, 0.0, None)


def _tubes(legs: np.ndarray, radius: float, sides: int = TUBE_SIDES) -> np.ndarray:
    """Vertices (n, 3 * 2 * sides, 3) of each leg's three links as tubes: per link a
    ring of ``sides`` points at each end, counter-clockwise about the link's axis."""
    p0, p1 = legs[:, :-1], legs[:, 1:]  # (n, 3, 3) link ends
    d = p1 - p0
    length = np.linalg.norm(d, axis=-1, keepdims=True)
    d = np.where(length > 1e-12, d / np.where(length > 1e-12, length, 1.0), [0.0, 0.0, 1.0])
    ref = np.where(np.abs(d[..., 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    u = np.cross(d, ref)
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    v = np.cross(d, u)  # (u, v, d) right-handed
    a = 2 * np.pi * np.arange(sides) / sides
    ring = radius * (np.cos(a)[:, None, None, None] * u + np.sin(a)[:, None, None, None] * v)
    ring = np.moveaxis(ring, 0, 2)  # (n, 3, sides, 3)
    ends = np.stack([p0[:, :, None, :] + ring, p1[:, :, None, :] + ring], axis=2)
    return ends.reshape(legs.shape[0], -1, 3)  # link, end, ring point


def _hull(points: np.ndarray) -> np.ndarray:
    """Closed convex hull (k + 1, 3) of points in the horizontal plane (monotone chain)."""
    p = points[np.lexsort((points[:, 1], points[:, 0]))]

    def half(seq: np.ndarray) -> list[np.ndarray]:
        h: list[np.ndarray] = []
        for q in seq:
            while len(h) >= 2 and _cross2(h[-2], h[-1], q) <= 0:
                h.pop()
            h.append(q)
        return h

    lower, upper = half(p), half(p[::-1])
    hull = np.array(lower[:-1] + upper[:-1])
    return np.vstack([hull, hull[:1]]) if len(hull) else np.zeros((0, 3))


def _cross2(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def frame_indices(steps: int, start: int, stop: int | None, stride: int) -> np.ndarray:
    """Steps to draw; ValueError (one line) on a bad range."""
    stop = steps if stop is None else stop
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    if not 0 <= start < stop <= steps:
        raise ValueError(f"frame range [{start}, {stop}) is not within the trace's 0..{steps}")
    return np.arange(start, stop, stride)
