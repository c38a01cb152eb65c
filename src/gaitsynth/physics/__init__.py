"""The gaits walked on physics (MuJoCo, the ``physics`` extra): an MJCF model built from
the robot configuration and a terrain, and a loop that tracks the kinematic plan's
joint angles with position servos while the controller sees MuJoCo's foot contacts."""

# No MUJOCO_GL here: the MuJoCo replay chooses it for its own child process
# (gaitsynth.viz.render.replays), so importing the package changes no environment.
from gaitsynth.physics.config import PhysicsConfig

__all__ = ["PhysicsConfig"]
