"""An MJCF model of the robot on a terrain, from the configuration objects.

Body: a box (length x width x thickness) of ``body_mass`` on a free joint, its centre
at the coxa joints' height.  Each leg: coxa yaw, femur pitch and tibia pitch hinges
with the kinematic model's axes and signs (``gaitsynth.robot.kinematics``: q1 > 0 tip
ahead, q2 > 0 femur up, q3 in (-pi, 0) knee up), capsule links, a foot sphere whose
centre is the kinematic tip, position servos on every joint.  Ground: the terrain's
left and right height profiles as static boxes, their tops ``foot_radius`` below the
kinematic ground, so that a foot centre on the kinematic ground touches it.  Holes
deeper than reach are boxes at the pit depth.  Robot geoms collide with the ground
only (no self-collision)."""

from __future__ import annotations

import numpy as np

from gaitsynth.physics.config import PhysicsConfig
from gaitsynth.robot.config import Posture, RobotConfig
from gaitsynth.robot.kinematics import inverse_kinematics
from gaitsynth.robot.terrain import PIT_DEPTH, Terrain

GROUND_BOTTOM = PIT_DEPTH - 0.5  #: world z of the ground boxes' bottom, m
APRON = 5.0  #: flat ground before x = 0 and after the course's end, m
HALF_WIDTH = 3.0  #: lateral extent of the ground on each side, m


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


def _ground(terrain: Terrain, rf: float) -> list[str]:
    out = []
    for side, y0 in (("left", HALF_WIDTH / 2), ("right", -HALF_WIDTH / 2)):
        xs, hs = terrain.profile(side)
        edges = np.concatenate([[-APRON], xs, [terrain.length + APRON]])
        for k in range(len(edges) - 1):
            a, b = float(edges[k]), float(edges[k + 1])
            if b <= a:
                continue
            top = float(hs[k]) - rf
            cz, hz = (top + GROUND_BOTTOM) / 2, (top - GROUND_BOTTOM) / 2
            out.append(
                f'<geom name="ground_{side}_{k}" type="box" pos="{_vec((a + b) / 2, y0, cz)}" '
                f'size="{_vec((b - a) / 2, HALF_WIDTH / 2, hz)}" rgba="0.72 0.68 0.6 1" '
                'contype="1" conaffinity="1" condim="3"/>'
            )
    return out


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
    ground = "\n    ".join(_ground(terrain, rf))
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
             width="64" height="64"/>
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
