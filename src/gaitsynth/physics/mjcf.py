"""An MJCF model of the robot on a terrain, from the configuration objects.

Body: a box (length x width x thickness) of ``body_mass`` on a free joint, its centre
at the coxa joints' height.  Each leg: coxa yaw, femur pitch and tibia pitch hinges
with the kinematic model's axes and signs (``gaitsynth.robot.kinematics``: q1 > 0 tip
ahead, q2 > 0 femur up, q3 in (-pi, 0) knee up), capsule links, a foot sphere whose
centre is the kinematic tip, position servos on every joint.  Ground
(``Terrain.ground``), its surface ``foot_radius`` below the kinematic ground, so that
a foot centre on the kinematic ground touches it: a rectilinear course (segments, on
tracks or in the plane) as static boxes, one per run of equal heights along x in
each row between the ground's y edges (a course of tracks: the left track's profile,
then the right's); a height grid as a MuJoCo hfield, its cells' heights at their
centres and steps ramped over at most half a foot radius, boxes around it at the
grid's edge heights (docs/decisions/mujoco-heightfield.md).  Holes deeper than reach
are ground at the pit depth.  Robot geoms collide with the ground only (no
self-collision)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.robot.config import Posture, RobotConfig
from gaitsynth.robot.kinematics import inverse_kinematics
from gaitsynth.robot.terrain import PIT_DEPTH, Grid, Terrain

GROUND_BOTTOM = PIT_DEPTH - 0.5  #: world z of the ground boxes' bottom, m
#: ground before x = 0 and after the course's end (and beyond its outermost x edges), m
APRON = 5.0
#: lateral extent of the ground on each side of y = 0 (and beyond its outermost y edges), m
HALF_WIDTH = 3.0


def joint_ranges(robot: RobotConfig, margin_deg: float) -> np.ndarray:
    """(3, 2) joint ranges (rad): the IK extent over the working space (x in [PEP, AEP],
    z in [-Rz/2, Rz/2]), widened by ``margin_deg`` each way; the same for every leg."""
    x, z = np.meshgrid(np.linspace(robot.pep, robot.aep, 41),
                       np.linspace(robot.z_bottom, robot.z_top, 41))  # fmt: skip
    tip = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=-1)[:, None, :]
    q = inverse_kinematics(robot, tip, np.ones(1))[:, 0]
    m = np.radians(margin_deg)
    return np.stack([q.min(axis=0) - m, q.max(axis=0) + m], axis=1)


def _f(v: float) -> str:
    return f"{v:.6g}"


def _vec(*v: float) -> str:
    return " ".join(_f(x) for x in v)


def _vec_exact(*v: float) -> str:
    """Numbers to the bit (the ground in the plane and grids: edges anywhere, far out)."""
    return " ".join(repr(float(x)) for x in v)


_GROUND_STYLE = 'rgba="0.72 0.68 0.6 1" contype="1" conaffinity="1" condim="3"'
#: the most vertices a height grid's MuJoCo hfield may have (4 bytes each in the model,
#: about 10 characters each in the MJCF text)
MAX_HFIELD_VERTICES = 2**24


def _runs(edges: np.ndarray, values: np.ndarray, lo: float,
          hi: float) -> list[tuple[float, float, float]]:  # fmt: skip
    """The runs of equal values (start, end, value), m, along [lo, hi] of the piecewise
    constant f(t) = values[count(edges <= t)] (``edges`` sorted), in order of t."""
    cuts = np.concatenate([[lo], edges[(edges > lo) & (edges < hi)], [hi]])
    vals = values[np.searchsorted(edges, cuts[:-1], side="right")]
    out, start = [], 0
    for k in range(1, vals.size + 1):
        if k == vals.size or vals[k] != vals[start]:
            out.append((float(cuts[start]), float(cuts[k]), float(vals[start])))
            start = k
    return out


def _box(name: str, x: tuple[float, float], y: tuple[float, float], top: float,
         vec: Callable[..., str] = _vec_exact) -> str:  # fmt: skip
    """A static ground box over x and y (m) from ``GROUND_BOTTOM`` up to ``top`` (m)."""
    (a, b), (c, d) = x, y
    cz, hz = (top + GROUND_BOTTOM) / 2, (top - GROUND_BOTTOM) / 2
    return (f'<geom name="{name}" type="box" pos="{vec((a + b) / 2, (c + d) / 2, cz)}" '
            f'size="{vec((b - a) / 2, (d - c) / 2, hz)}" {_GROUND_STYLE}/>')  # fmt: skip


def _extent(terrain: Terrain, x: tuple[float, float],
            y: tuple[float, float]) -> tuple[float, float, float, float]:  # fmt: skip
    """The ground's extent (x0, x1, y0, y1), m: ``APRON`` beyond the course (x in [0,
    length]) and beyond the outermost x edges ``x``, ``HALF_WIDTH`` beyond the centre
    line and beyond the outermost y edges ``y``."""
    return (min(-APRON, x[0] - APRON), max(terrain.length + APRON, x[1] + APRON),
            min(-HALF_WIDTH, y[0] - HALF_WIDTH), max(HALF_WIDTH, y[1] + HALF_WIDTH))  # fmt: skip


def _span(edges: np.ndarray) -> tuple[float, float]:
    """The outermost of sorted ``edges`` (m); none: (0, 0)."""
    return (float(edges[0]), float(edges[-1])) if edges.size else (0.0, 0.0)


def _boxes(terrain: Terrain, rf: float) -> list[str]:
    """A rectilinear ground (``Terrain.ground``) as boxes, tops ``rf`` below it: the
    rows between its y edges and the centre line y = 0, the highest y first; in each
    row one box per run of equal heights along x. A course of tracks: the left track's
    boxes, then the right's, each box one piece of the track's profile, its numbers to
    6 digits as they always were (every MuJoCo figure keeps its bits)."""
    g = terrain.ground
    xs, ys = g.xs, g.ys
    x0, x1, y0, y1 = _extent(terrain, _span(xs), _span(ys))
    cuts = np.unique(np.concatenate([[y0, 0.0, y1], ys[(ys > y0) & (ys < y1)]]))
    tracks = ys.size == 0 or (ys.size == 1 and ys[0] == 0.0)
    out = []
    for j in range(cuts.size - 2, -1, -1):
        a, b = float(cuts[j]), float(cuts[j + 1])
        row = g.heights[int(np.searchsorted(ys, a, side="right"))]
        label = ("right", "left")[j] if tracks else f"row{j}"
        for k, (xa, xb, h) in enumerate(_runs(xs, row, x0, x1)):
            out.append(_box(f"ground_{label}_{k}", (xa, xb), (a, b), h - rf,
                            _vec if tracks else _vec_exact))  # fmt: skip
    return out


def hfield_subdivision(grid: Grid, rf: float) -> int:
    """Vertices per cell side of a height grid's hfield: enough that a step between
    two cells ramps over at most half a foot radius (``rf``, m), at least 2, at most
    what ``MAX_HFIELD_VERTICES`` allows; ConfigError if even 2 is over it."""
    cells = grid.heights.size
    fit = int(np.sqrt(MAX_HFIELD_VERTICES / cells))
    if fit < 2:
        ny, nx = grid.heights.shape
        raise ConfigError(
            f"a height grid of {ny} x {nx} cells is too large for MuJoCo here: its hfield "
            f"needs {4 * cells:,} vertices (2 x 2 a cell), over {MAX_HFIELD_VERTICES:,}; "
            "take a larger cell or a smaller course"
        )
    return min(max(2, int(np.ceil(grid.cell / (rf / 2) - 1e-9))), fit)


def _numbers(v: np.ndarray) -> str:
    """Space-separated numbers, float32 round-trip precise (each distinct value
    formatted once)."""
    vals, inv = np.unique(v, return_inverse=True)
    return " ".join(np.array([f"{x:.9g}" for x in vals])[inv.ravel()].tolist())


def _hfield(terrain: Terrain, rf: float) -> tuple[str, list[str]]:
    """A height grid as a MuJoCo hfield asset and its geom, and boxes around it at the
    grid's edge heights out to ``_extent``; surfaces ``rf`` below the ground.

    Each cell of side c holds m x m vertices (``hfield_subdivision``) at spacing
    s = c / m, the first s / 2 inside the grid's edge, all at the cell's height: a
    cell is flat but for s / 2 at its sides and a step between two cells ramps over s
    (MuJoCo interpolates between vertices), centred on their common edge. The hfield
    spans the vertices; the boxes begin where it ends."""
    grid = terrain.grid
    assert grid is not None
    h = grid.heights
    ny, nx = h.shape
    c, (gx, gy) = grid.cell, grid.origin
    m = hfield_subdivision(grid, rf)
    s = c / m
    elev = np.repeat(np.repeat(h, m, axis=0), m, axis=1)
    lo, hi = float(h.min()), float(h.max())
    # MuJoCo reads the rows from the highest y down and scales them to [0, size_z]
    data = _numbers(elev[::-1] - lo)
    hx0, hx1 = gx + s / 2, gx + nx * c - s / 2
    hy0, hy1 = gy + s / 2, gy + ny * c - s / 2
    size = _vec_exact((hx1 - hx0) / 2, (hy1 - hy0) / 2, hi - lo if hi > lo else 1.0,
                lo - rf - GROUND_BOTTOM)  # fmt: skip
    asset = (f'<hfield name="ground" nrow="{m * ny}" ncol="{m * nx}" size="{size}" '
             f'elevation="{data}"/>')  # fmt: skip
    pos = _vec_exact(gx + nx * c / 2, gy + ny * c / 2, lo - rf)
    geoms = [f'<geom name="ground_grid" type="hfield" hfield="ground" pos="{pos}" '
             f"{_GROUND_STYLE}/>"]  # fmt: skip
    x0, x1, y0, y1 = _extent(terrain, (gx, gx + nx * c), (gy, gy + ny * c))
    xs, ys = grid.edges()
    strips = (("west", (x0, hx0), None, h[:, 0]), ("east", (hx1, x1), None, h[:, -1]),
              ("south", None, (y0, hy0), h[0]), ("north", None, (hy1, y1), h[-1]))  # fmt: skip
    for name, xr, yr, edge in strips:
        if xr is not None and xr[1] > xr[0]:
            geoms += [_box(f"ground_{name}_{k}", xr, (a, b), v - rf)
                      for k, (a, b, v) in enumerate(_runs(ys, edge, y0, y1))]  # fmt: skip
        elif yr is not None and yr[1] > yr[0]:
            geoms += [_box(f"ground_{name}_{k}", (a, b), yr, v - rf)
                      for k, (a, b, v) in enumerate(_runs(xs, edge, hx0, hx1))]  # fmt: skip
    return asset, geoms


def _ground(terrain: Terrain, rf: float) -> tuple[list[str], list[str]]:
    """The ground's MJCF: assets and world geoms."""
    if terrain.grid is not None:
        asset, geoms = _hfield(terrain, rf)
        return [asset], geoms
    return [], _boxes(terrain, rf)


def build_mjcf(
    robot: RobotConfig,
    terrain: Terrain,
    posture: Posture = "normal",
    physics: PhysicsConfig | None = None,
    actuators: str = "position",
) -> str:
    """MJCF text of ``robot`` standing on ``terrain`` in ``posture``. Names: body
    ``torso``; per leg L: joints/actuators ``L_q1``, ``L_q2``, ``L_q3``, the foot geom
    ``L_foot`` and its site ``L_tip``. ``actuators``: "position" servos (kp, kv) or
    "motor" (torque, N m, for the computed-torque law)."""
    if actuators not in ("position", "motor"):
        raise ValueError(f"actuators must be position or motor, got {actuators!r}")
    p = physics or PhysicsConfig()
    rng = joint_ranges(robot, p.joint_margin_deg)
    h = robot.height(posture)
    bl, bw, bt = robot.body_length, robot.body_width, p.body_thickness
    r, rf = p.link_radius, p.foot_radius
    legs = []
    for leg in robot.legs:
        s = leg.side
        n = leg.name
        ranges = [f'range="{_f(rng[j, 0])} {_f(rng[j, 1])}"' for j in range(3)]
        rob = 'contype="2" conaffinity="1" condim="3"'
        legs.append(f"""
      <body name="{n}_coxa" pos="{_vec(leg.x, leg.y, 0)}">
        <joint name="{n}_q1" type="hinge" axis="0 0 {-s}" {ranges[0]}/>
        <geom type="capsule" fromto="0 0 0 0 {_f(s * robot.coxa)} 0" size="{_f(r)}"
              mass="{_f(p.coxa_mass)}" rgba="0.3 0.3 0.35 1" {rob}/>
        <body name="{n}_femur" pos="0 {_f(s * robot.coxa)} 0">
          <joint name="{n}_q2" type="hinge" axis="{s} 0 0" {ranges[1]}/>
          <geom type="capsule" fromto="0 0 0 0 {_f(s * robot.femur)} 0" size="{_f(r)}"
                mass="{_f(p.femur_mass)}" rgba="0.35 0.45 0.6 1" {rob}/>
          <body name="{n}_tibia" pos="0 {_f(s * robot.femur)} 0">
            <joint name="{n}_q3" type="hinge" axis="{s} 0 0" {ranges[2]}/>
            <geom type="capsule" fromto="0 0 0 0 {_f(s * (robot.tibia - rf))} 0"
                  size="{_f(r * 0.8)}" mass="{_f(p.tibia_mass)}" rgba="0.4 0.55 0.7 1" {rob}/>
            <geom name="{n}_foot" type="sphere" pos="0 {_f(s * robot.tibia)} 0"
                  size="{_f(rf)}" mass="0.001" friction="{_f(p.friction)} 0.01 0.001"
                  rgba="0.15 0.15 0.15 1" {rob}/>
            <site name="{n}_tip" pos="0 {_f(s * robot.tibia)} 0" size="{_f(rf * 0.5)}"/>
          </body>
        </body>
      </body>""")
    act = []
    for leg in robot.legs:
        for j in (1, 2, 3):
            jr = rng[j - 1]
            lim = f"{_f(-p.max_torque)} {_f(p.max_torque)}"
            if actuators == "motor":
                act.append(f'<motor name="{leg.name}_q{j}" joint="{leg.name}_q{j}" '
                           f'ctrlrange="{lim}" forcerange="{lim}"/>')  # fmt: skip
                continue
            act.append(
                f'<position name="{leg.name}_q{j}" joint="{leg.name}_q{j}" kp="{_f(p.kp)}" '
                f'kv="{_f(p.kv)}" ctrlrange="{_f(jr[0])} {_f(jr[1])}" forcerange="{lim}"/>'
            )
    sensors = [f'<touch name="{leg.name}_touch" site="{leg.name}_tip"/>' for leg in robot.legs]
    assets, geoms = _ground(terrain, rf)
    ground = "\n    ".join(geoms)
    hfield = "".join("\n    " + a for a in assets)
    return f"""<mujoco model="gaitsynth-hexapod">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_f(p.timestep)}" integrator="implicitfast" cone="elliptic"/>
  <default>
    <joint damping="{_f(p.joint_damping)}" armature="0.01"/>
  </default>
  <visual>
    <global offwidth="960" offheight="540"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
    <rgba haze="0.75 0.82 0.9 1"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.82 0.9" rgb2="0.95 0.97 1"
             width="64" height="64"/>{hfield}
  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    {ground}
    <body name="torso" pos="0 0 {_f(h)}">
      <freejoint name="root"/>
      <geom name="torso" type="box" size="{_vec(bl / 2, bw / 2, bt / 2)}"
            mass="{_f(p.body_mass)}" rgba="0.8 0.45 0.2 1" contype="2" conaffinity="1"/>
      <site name="cog" pos="0 0 0" size="0.01"/>{"".join(legs)}
    </body>
  </worldbody>
  <actuator>
    {chr(10).join("    " + a for a in act).strip()}
  </actuator>
  <sensor>
    {chr(10).join("    " + a for a in sensors).strip()}
    <framepos name="cog_pos" objtype="site" objname="cog"/>
    <framequat name="torso_quat" objtype="body" objname="torso"/>
  </sensor>
</mujoco>
"""
