"""The gaits walked on physics (MuJoCo, the ``physics`` extra): an MJCF model built from
the robot configuration and a terrain, and a loop that tracks the kinematic plan's
joint angles with position servos while the controller sees MuJoCo's foot contacts."""

import os

# MuJoCo picks its GL backend when it is first imported; without a display, the
# offscreen EGL one (``render --engine mujoco``). A user's own MUJOCO_GL wins.
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

from gaitsynth.physics.config import PhysicsConfig  # noqa: E402

__all__ = ["PhysicsConfig"]
