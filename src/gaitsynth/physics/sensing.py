"""Sensor faults of a physics walk: foot switches that read wrong (default off)."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, Field

from gaitsynth.errors import MAX_SEED, STRICT


class ContactNoise(BaseModel):
    """Foot-switch readings flipped at random: each leg's reading each control step is
    wrong with probability ``error``, from a stream seeded by ``seed`` alone. The plan
    and the controller read the flipped contacts; MuJoCo's contact physics stays true."""

    model_config = STRICT

    error: float = Field(0.0, ge=0, le=1, description="share of readings that are wrong")
    seed: int = Field(0, ge=0, le=MAX_SEED, description="seed of the readings' errors")

    def stream(self) -> np.random.Generator:
        """A fresh error stream (one per walk)."""
        return np.random.default_rng([self.seed, 2])

    def read(self, contact: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The readings (n,) of true contacts (n,): each flipped with probability
        ``error``. A draw per leg every step, so the stream does not depend on the
        contacts themselves."""
        flip = rng.random(contact.shape) < self.error
        return contact ^ flip
