"""The plant: the thesis's kinematic hexapod (ch. 4). Robot and simulator configuration,
leg kinematics, stability measures, terrain, the batch-first simulator, and the interface
a controller presents to it. Nothing here knows of gaits, learning or experiments."""

from gaitsynth.robot.config import RobotConfig, SimulatorConfig, load_robot_config
from gaitsynth.robot.controller import Action, Controller
from gaitsynth.robot.simulator import HexapodState, LegEvent, Simulator
from gaitsynth.robot.terrain import Terrain, flat_terrain, generate_rough_terrain

__all__ = [
    "Action",
    "Controller",
    "HexapodState",
    "LegEvent",
    "RobotConfig",
    "Simulator",
    "SimulatorConfig",
    "Terrain",
    "flat_terrain",
    "generate_rough_terrain",
    "load_robot_config",
]
