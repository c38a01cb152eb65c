"""gaitsynth: learning gait control of multi-legged robots (Karalarli 2003, GARIC)."""

__version__ = "0.1.0"
