"""gaitsynth: learning gait control of multi-legged robots (Karalarli 2003, GARIC).

The names a user starts with; everything else lives in its package (see
``docs/architecture.md``)::

    from gaitsynth import FixedGaitController, Simulator, run, summarise

    result = run(Simulator(), FixedGaitController("tripod"), 2000)
    print(summarise(result.traces[0])["gait"]["name"])
"""

from importlib.util import find_spec as _find_spec

from gaitsynth.analysis import summarise
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot import LegEvent, RobotConfig, Simulator, SimulatorConfig, Terrain
from gaitsynth.runner import run
from gaitsynth.synth import GaitSynthesizer, SynthesizerConfig, load_checkpoint, train
from gaitsynth.trace import Trace

__version__ = "0.1.0"

if _find_spec("gymnasium") is not None:  # the gym extra: register the environments
    import gaitsynth.envs  # noqa: F401

__all__ = [
    "FixedGaitController",
    "GaitSynthesizer",
    "LegEvent",
    "RobotConfig",
    "Simulator",
    "SimulatorConfig",
    "SynthesizerConfig",
    "Terrain",
    "Trace",
    "__version__",
    "load_checkpoint",
    "run",
    "summarise",
    "train",
]
