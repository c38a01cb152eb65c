"""Validated configuration of the robot and of the kinematic simulator.

One pydantic model per concern, immutable, every default written down (and
argued in ``docs/decisions/``).  Lengths are metres, speeds metres per second,
times seconds.

The thesis (Karalarli 2003, ch. 4) gives no dimensions.  The defaults make its
plots' numbers come out: stroke Sd = 0.4 m (tips within +-0.2 m), Cm up to
about 0.35 m, and working spaces of neighbouring legs that do not overlap.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, Field, ValidationError, field_validator, model_validator

from gaitsynth.errors import STRICT, ConfigError, FileFormatError
from gaitsynth.fileio import read_text

#: Leg names in the order used by every per-leg array of the package.
LEG_NAMES: tuple[str, ...] = ("R1", "R2", "R3", "L1", "L2", "L3")

Posture = Literal["normal", "lowered"]


#: the largest length (m) or speed (m/s) a robot setting may take
MAX_SIZE = 10.0
#: leg counts ``RobotConfig.with_legs`` builds (docs/decisions/leg-placement.md)
MIN_LEGS, MAX_LEGS = 4, 8
#: distance between neighbouring mounts on a side of the default robot, m
LEG_PITCH = 0.45
#: how far the body reaches beyond the first and the last mount, m (drawing, MJCF torso)
BODY_OVERHANG = 0.1


class LegMount(BaseModel):
    """Where a leg's coxa joint sits in the body frame CB (x forward, y left, z up)."""

    model_config = STRICT

    name: str = Field(min_length=1, description="leg label, e.g. R1 (right front)")
    x: float = Field(
        ge=-MAX_SIZE, le=MAX_SIZE, description="coxa joint position along the body axis, m"
    )
    y: float = Field(
        ge=-MAX_SIZE, le=MAX_SIZE, description="coxa joint lateral position, m; < 0 right, > 0 left"
    )

    @field_validator("y")
    @classmethod
    def _not_on_axis(cls, v: float) -> float:
        if v == 0.0:
            raise ValueError("a leg mount cannot lie on the body axis (y = 0)")
        return v

    @property
    def side(self) -> int:
        """+1 for a left leg, -1 for a right leg."""
        return 1 if self.y > 0 else -1


def _default_mounts() -> tuple[LegMount, ...]:
    xs = {"1": 0.45, "2": 0.0, "3": -0.45}
    return tuple(
        LegMount(name=n, x=xs[n[1]], y=(0.15 if n[0] == "L" else -0.15)) for n in LEG_NAMES
    )


def leg_mounts(n: int, pitch: float = LEG_PITCH, half_width: float = 0.15) -> tuple[LegMount, ...]:
    """Mounts of an n-legged robot (n in 4..8): ceil(n/2) legs on the right (R1 in
    front) and floor(n/2) on the left (L1 in front), on each side ``pitch`` m apart and
    centred on x = 0 (the CoG), at y = -+``half_width`` m.  Six legs give the default
    hexapod's mounts exactly (docs/decisions/leg-placement.md)."""
    if isinstance(n, bool) or not isinstance(n, int) or not MIN_LEGS <= n <= MAX_LEGS:
        raise ConfigError(f"a robot built by leg count has {MIN_LEGS} to {MAX_LEGS} legs, got {n}")
    out = []
    for side, count, y in (("R", (n + 1) // 2, -half_width), ("L", n // 2, half_width)):
        for j in range(count):
            x = round(((count - 1) / 2 - j) * pitch, 12) + 0.0  # clean decimals, no -0.0
            out.append(LegMount(name=f"{side}{j + 1}", x=x, y=y))
    return tuple(out)


def side_rows(robot: RobotConfig) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The right and the left legs' names, each side front to back (mount x falling)."""
    rows = []
    for side in (-1, 1):
        legs = [leg for leg in robot.legs if leg.side == side]
        rows.append(tuple(leg.name for leg in sorted(legs, key=lambda m: -m.x)))
    return rows[0], rows[1]


def wave_groups(robot: RobotConfig, n_groups: int, offset: int) -> list[list[str]]:
    """The leg groups of a G-group wave gait (groups may be empty): on each side a
    metachronal wave runs hind to front, the j-th leg from a side's rear swinging in
    group j mod G, the left wave ``offset`` groups behind the right."""
    right, left = side_rows(robot)
    groups: list[list[str]] = [[] for _ in range(n_groups)]
    for row, lag in ((right, 0), (left, offset)):
        for j, leg in enumerate(reversed(row)):
            groups[(j + lag) % n_groups].append(leg)
    return groups


class RobotConfig(BaseModel):
    """Geometry, working spaces and speeds of a kinematic multi-legged robot.

    Each leg has three links (coxa yaw, femur pitch, tibia pitch).  Its working
    space, in its leg frame (origin at the working-space centre, axes parallel to
    the body's), is tip x in [-Sd/2, +Sd/2] (PEP, AEP) and z in [-Rz/2, +Rz/2];
    the coxa joint sits ``foot_spread`` inwards and ``hip_height`` above that
    centre.  Two postures set the body height above flat ground.
    """

    model_config = STRICT

    legs: tuple[LegMount, ...] = Field(default_factory=_default_mounts)
    coxa: float = Field(0.06, gt=0, le=MAX_SIZE, description="coxa link length, m")
    femur: float = Field(0.20, gt=0, le=MAX_SIZE, description="femur link length, m")
    tibia: float = Field(0.28, gt=0, le=MAX_SIZE, description="tibia link length, m")
    foot_spread: float = Field(
        0.30,
        gt=0,
        le=MAX_SIZE,
        description="horizontal distance coxa joint -> working-space centre, m",
    )
    hip_height: float = Field(
        0.15,
        gt=0,
        le=MAX_SIZE,
        description="height of the coxa joint above the working-space centre, m",
    )
    stroke: float = Field(0.40, gt=0, le=MAX_SIZE, description="stroke distance Sd = AEP - PEP, m")
    lift_range: float = Field(0.20, gt=0, le=MAX_SIZE, description="vertical working range Rz, m")
    body_height: float = Field(
        0.20,
        gt=0,
        le=MAX_SIZE,
        description="coxa joint height above flat ground, normal posture, m",
    )
    body_height_lowered: float = Field(
        0.15,
        gt=0,
        le=MAX_SIZE,
        description="coxa joint height above flat ground, lowered posture, m",
    )
    body_length: float = Field(1.1, gt=0, le=MAX_SIZE, description="body length (drawing only), m")
    body_width: float = Field(0.3, gt=0, le=MAX_SIZE, description="body width (drawing only), m")
    swing_speed: float = Field(0.2, gt=0, le=MAX_SIZE, description="rho: tip x speed in swing, m/s")
    vertical_speed: float = Field(
        0.2, gt=0, le=MAX_SIZE, description="rho_z: tip z speed in swing, m/s"
    )

    @model_validator(mode="after")
    def _check(self) -> RobotConfig:
        names = [leg.name for leg in self.legs]
        if len(self.legs) < 3:
            raise ValueError(f"a robot needs at least 3 legs, got {len(self.legs)}")
        if len(set(names)) != len(names):
            raise ValueError(f"leg names must be unique, got {names}")
        # Working spaces of neighbouring legs (same side) must not overlap.
        half = self.stroke / 2
        for side in (-1, 1):
            same = sorted((leg for leg in self.legs if leg.side == side), key=lambda m: m.x)
            for a, b in zip(same, same[1:], strict=False):
                if b.x - half < a.x + half:
                    raise ValueError(
                        f"working spaces of legs {a.name} and {b.name} overlap: mounts "
                        f"{b.x - a.x:.3f} m apart but the stroke is {self.stroke:.3f} m"
                    )
        for posture, height in (
            ("normal", self.body_height),
            ("lowered", self.body_height_lowered),
        ):
            g = self.hip_height - height
            if not (-self.lift_range / 2 <= g < self.lift_range / 2):
                raise ValueError(
                    f"flat ground at leg-frame z = {g:.3f} m in the {posture} posture is "
                    f"outside the working space [-Rz/2, +Rz/2) = "
                    f"[{-self.lift_range / 2:.3f}, {self.lift_range / 2:.3f})"
                )
        self._check_reach()
        return self

    def _check_reach(self) -> None:
        """Every point of the working space reachable, with the knee branch unique."""
        h = self.stroke / 2
        r_min = self.foot_spread - self.coxa
        r_max = math.hypot(h, self.foot_spread) - self.coxa
        if r_min <= 0:
            raise ValueError("foot_spread must exceed the coxa length")
        zs = (-self.hip_height - self.lift_range / 2, -self.hip_height + self.lift_range / 2)
        z_abs_max = max(abs(z) for z in zs)
        z_abs_min = 0.0 if zs[0] <= 0 <= zs[1] else min(abs(z) for z in zs)
        d_min = math.hypot(r_min, z_abs_min)
        d_max = math.hypot(r_max, z_abs_max)
        if d_max >= self.femur + self.tibia:
            raise ValueError(
                f"working space not reachable: needs {d_max:.4f} m from the femur joint, "
                f"femur + tibia = {self.femur + self.tibia:.4f} m"
            )
        if d_min <= abs(self.femur - self.tibia):
            raise ValueError(
                f"working space not reachable: comes within {d_min:.4f} m of the femur joint, "
                f"|femur - tibia| = {abs(self.femur - self.tibia):.4f} m"
            )

    @classmethod
    def with_legs(cls, n: int, **settings: object) -> RobotConfig:
        """A robot of n legs (4..8) placed by ``leg_mounts``, its body ``BODY_OVERHANG``
        beyond the first and the last mount; the other ``settings`` as given (else the
        defaults). ConfigError on a bad count or setting."""
        legs = leg_mounts(n)
        length = max(m.x for m in legs) - min(m.x for m in legs) + 2 * BODY_OVERHANG
        try:
            return cls.model_validate({"legs": legs, "body_length": length, **settings})
        except ValidationError as exc:
            raise ConfigError(f"robot of {n} legs: {format_validation_error(exc)}") from None

    # ----- derived quantities -------------------------------------------------------------
    @property
    def n_legs(self) -> int:
        return len(self.legs)

    @property
    def leg_names(self) -> tuple[str, ...]:
        return tuple(leg.name for leg in self.legs)

    @property
    def aep(self) -> float:
        """Anterior extreme position, leg-frame x, m."""
        return self.stroke / 2

    @property
    def pep(self) -> float:
        """Posterior extreme position, leg-frame x, m."""
        return -self.stroke / 2

    @property
    def z_top(self) -> float:
        return self.lift_range / 2

    @property
    def z_bottom(self) -> float:
        return -self.lift_range / 2

    @property
    def cm_max(self) -> float:
        """Cm_max = Sd (thesis section 5.2)."""
        return self.stroke

    def mount_xy(self) -> np.ndarray:
        """(n, 2) coxa joint positions in the body frame, m."""
        return np.array([[leg.x, leg.y] for leg in self.legs], dtype=float)

    def sides(self) -> np.ndarray:
        """(n,) +1 for left legs, -1 for right legs."""
        return np.array([leg.side for leg in self.legs], dtype=np.int8)

    def foot_xy_offset(self) -> np.ndarray:
        """(n, 2) body-frame position of each leg frame's origin (working-space centre), m."""
        m = self.mount_xy()
        return m + np.stack([np.zeros(self.n_legs), self.sides() * self.foot_spread], axis=1)

    def height(self, posture: Posture) -> float:
        """Coxa joint height above flat ground for a posture, m."""
        return self.body_height if posture == "normal" else self.body_height_lowered

    def leg_origin_z(self, posture: Posture) -> float:
        """World z of the leg frames' origin (working-space centre) for a posture, m."""
        return self.height(posture) - self.hip_height

    def leg_index(self, name: str) -> int:
        """Index of a leg by name; ConfigError naming the choices otherwise."""
        try:
            return self.leg_names.index(name)
        except ValueError:
            raise ConfigError(
                f"unknown leg name {name!r} (expected one of {', '.join(self.leg_names)})"
            ) from None


class SimulatorConfig(BaseModel):
    """Settings of the kinematic simulator (thesis ch. 4)."""

    model_config = STRICT

    dt: float = Field(0.05, gt=0, le=1.0, description="time step, s")
    posture: Posture = Field("normal", description="body height: normal or lowered")
    stability_threshold: float = Field(
        0.0,
        ge=0,
        le=MAX_SIZE,
        description="a -1 leg lifts only if the mode -2 legs alone give Sm > this, m",
    )
    elevator_reflex: bool = Field(
        True,
        description="a descending tip blocked by higher ground (a hole's far wall, a "
        "bump) rises over it instead of pressing on",
    )


def format_validation_error(err: ValidationError) -> str:
    """One line from a pydantic error: the first problem, with where it is."""
    first = err.errors()[0]
    loc = ".".join(str(p) for p in first.get("loc", ()))
    msg = first.get("msg", str(err)).removeprefix("Value error, ")
    return f"{loc}: {msg}" if loc else msg


def load_robot_config(path: str | Path) -> RobotConfig:
    """Read a RobotConfig from a JSON file; ConfigError/FileFormatError on bad input."""
    p = Path(path)
    text = read_text(p, "robot configuration")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"robot configuration {p}: not valid JSON ({exc})") from None
    try:
        return RobotConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"robot configuration {p}: {format_validation_error(exc)}") from None
