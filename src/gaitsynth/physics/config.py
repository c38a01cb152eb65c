"""Physical parameters of the MuJoCo model (docs/decisions/, "Physics", argues each).

The thesis (section 3.1) derives the dynamics without numbers; these make a robot of
the kinematic model's size (body 1.1 x 0.3 m, legs 0.06 + 0.20 + 0.28 m) that its
position servos carry with small tracking errors."""

from __future__ import annotations

from pydantic import BaseModel, Field, model_validator

from gaitsynth.errors import STRICT


class PhysicsConfig(BaseModel):
    """Masses (kg), friction, servo gains and the physics time step (s)."""

    model_config = STRICT

    body_mass: float = Field(8.0, gt=0, le=1000, description="body (trunk) mass, kg")
    body_thickness: float = Field(0.08, gt=0, le=1, description="body box height, m")
    coxa_mass: float = Field(0.10, gt=0, le=100, description="coxa link mass, kg")
    femur_mass: float = Field(0.30, gt=0, le=100, description="femur link mass, kg")
    tibia_mass: float = Field(0.20, gt=0, le=100, description="tibia link mass (with foot), kg")
    link_radius: float = Field(0.02, gt=0, le=0.5, description="capsule radius of the links, m")
    foot_radius: float = Field(0.02, gt=0, le=0.5, description="foot sphere radius, m")
    friction: float = Field(1.0, gt=0, le=10, description="sliding friction foot-ground (mu)")
    kp: float = Field(600.0, gt=0, le=1e6, description="position servo stiffness, N m / rad")
    kv: float = Field(12.0, ge=0, le=1e5, description="position servo damping, N m s / rad")
    max_torque: float = Field(60.0, gt=0, le=1e5, description="servo torque limit, N m")
    feedforward: bool = Field(
        True,
        description="the position servos add the stance legs' static joint torques (the "
        "feet that touch carrying the weight without internal forces, section 3.1, from the "
        "measured pose) to their command, so that they hold the body at its planned height",
    )  # fmt: skip
    servo_ramp: bool = Field(
        True,
        description="over a control step the servos' command moves linearly from the last "
        "target to the new one, with the damping's velocity feedforward (a servo fed at the "
        "physics rate); else it jumps to the new target at the step's start",
    )  # fmt: skip
    joint_damping: float = Field(0.5, ge=0, le=1e4, description="passive joint damping")
    contact_tolerance: float = Field(
        0.005, ge=0, le=0.1,
        description="a foot that comes within this of the ground touches it (a foot "
        "switch's travel), m",
    )  # fmt: skip
    contact_release: float = Field(
        0.015, ge=0, le=0.1,
        description="a touching foot lets go only beyond this (the switch's hysteresis), m",
    )  # fmt: skip
    timestep: float = Field(0.002, gt=0, le=0.05, description="MuJoCo time step, s")
    joint_margin_deg: float = Field(
        15.0, ge=0, le=90, description="joint ranges: the working space's IK extent +- this, deg"
    )
    settle_s: float = Field(0.5, ge=0, le=10, description="time held in the start pose, s")
    plane_hold: bool = Field(
        True,
        description="each control step the body's measured yaw places every leg not in "
        "stance at the world x where the plan reads its ground, and the stance feet, "
        "standing still in the world, move the body back towards y = 0, yaw = 0 "
        "(``hold_gain``, at most ``hold_max_y`` and ``hold_max_yaw_deg`` a step; "
        "physics.posing, docs/decisions/heading-hold.md); else the plan's leg-frame tips "
        "go to the servos as they are",
    )  # fmt: skip
    hold_gain: float = Field(
        0.1, ge=0, le=1,
        description="share of the measured y and yaw error the stance feet take back each "
        "control step (0: feet placed by the measured pose, nothing held), 1/step",
    )  # fmt: skip
    hold_max_y: float = Field(
        0.002, ge=0, le=0.05, description="most lateral correction per control step, m"
    )
    hold_max_yaw_deg: float = Field(
        0.25, ge=0, le=10, description="most heading correction per control step, deg"
    )
    hold_reach: float = Field(
        0.05, ge=0, le=0.5,
        description="most a stance foot's command lies from where its physical foot is "
        "(horizontal), m: a body that cannot follow does not wind the commands up",
    )  # fmt: skip

    follow_band: float = Field(
        0.0, ge=0, le=0.2,
        description="the plan's tips follow the physical feet: each step a stance or "
        "landing leg's planned tip x is held within this of its physical foot's, in the "
        "leg frame (physics.feet.follow_feet), m; 0: the plan's own tips (the default: "
        "at 0.02 m it changed no rough walk's outcome)",
    )  # fmt: skip
    press_at_feet: bool = Field(
        True,
        description="a stance foot's target is the ground under the physical foot (its "
        "measured tip, at the body's measured x), not under the plan's tip "
        "(physics.walk.stance_targets); off: the plan's tip",
    )  # fmt: skip
    release_steps: int = Field(
        10, ge=0, le=1000,
        description="a leg held in a stance mode without contact for this many steps in "
        "a row descends again (Simulator.release): it lowers to the ground or searches; "
        "0: it stays in stance",
    )  # fmt: skip
    level_gain: float = Field(
        0.0, ge=0, le=5,
        description="body levelling: each step a correction plane gains this times the "
        "body's error plane (measured height, roll and pitch against a level body at the "
        "posture's height; physics.feet.level_update), and the stance feet's targets move "
        "by it (physics.feet.level_offsets); 0: off (it costs the flat tripod)",
    )  # fmt: skip
    level_limit: float = Field(
        0.02, ge=0, le=0.2, description="body levelling: the largest target move, m"
    )
    lift_margin: float = Field(
        0.0, ge=0, le=0.2,
        description="the plan's lift check on physics: a swing candidate lifts only if "
        "the stance legs left keep the stability margin Sm above this (the walk's plan "
        "takes SimulatorConfig.stability_threshold raised to it), m; the legs' masses "
        "put the measured centre of mass 1-2 cm off the body's (docs/decisions/"
        "physics-lift-margin.md); 0: the plan's own threshold",
    )  # fmt: skip
    catch: bool = Field(
        True,
        description="support reflex: while the measured centre of mass (the links' masses "
        "in) is not over the polygon of the loaded stance feet by ``catch_margin`` and the "
        "body tilts more than ``catch_tilt_deg``, no "
        "stance leg lifts and every rising leg descends where it is, to land and carry "
        "the body (physics.feet.catch); off: the plan's lifts and swings go on",
    )  # fmt: skip
    catch_margin: float = Field(
        0.0, ge=-0.5, le=0.5, description="support reflex: the least measured margin, m"
    )
    catch_tilt_deg: float = Field(
        3.0, ge=0, le=30,
        description="support reflex: it acts only while the body tilts more than this, "
        "deg (the flat tripod rocks to 1.6-1.9 deg on two loaded feet of its stance group)",
    )  # fmt: skip
    end_on_fall: bool = Field(
        True,
        description="a fall (tilt past 30 deg or the body on the ground) ends the walk "
        "there: no plan walks on (PhysicsRun.steps counts the steps walked)",
    )  # fmt: skip

    @model_validator(mode="after")
    def _check(self) -> PhysicsConfig:
        if self.contact_release < self.contact_tolerance:
            raise ValueError("contact_release must be at least contact_tolerance")
        return self
