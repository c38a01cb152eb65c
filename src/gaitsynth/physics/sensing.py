"""Sensor faults of a physics walk: foot switches that read wrong (default off), and the
debounce that a robot with such switches filters their readings through."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from pydantic import BaseModel, Field

from gaitsynth.errors import MAX_SEED, STRICT

#: control steps a noisy foot switch's reading must hold before it passes on
#: (``ContactNoise.debounce``; docs/decisions/contact-debounce.md)
DEBOUNCE_STEPS = 2


class ContactNoise(BaseModel):
    """Foot-switch readings flipped at random: each leg's reading each control step is
    wrong with probability ``error``, from a stream seeded by ``seed`` alone; the robot
    passes them on through a ``debounce`` of that many steps (``debounced``). The plan
    and the controller read what passes; MuJoCo's contact physics stays true."""

    model_config = STRICT

    error: float = Field(0.0, ge=0, le=1, description="share of readings that are wrong")
    seed: int = Field(0, ge=0, le=MAX_SEED, description="seed of the readings' errors")
    debounce: int = Field(
        DEBOUNCE_STEPS, ge=1, le=100,
        description="a reading's change passes on once it has held this many control "
        "steps in a row (the switches' debounce); 1: every reading as it comes",
    )  # fmt: skip

    def stream(self) -> np.random.Generator:
        """A fresh error stream (one per walk)."""
        return np.random.default_rng([self.seed, 2])

    def read(self, contact: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The readings (n,) of true contacts (n,): each flipped with probability
        ``error``. A draw per leg every step, so the stream does not depend on the
        contacts themselves."""
        flip = rng.random(contact.shape) < self.error
        return contact ^ flip


class Debounce(NamedTuple):
    """A debounce's state: what it passes on (bool), the last raw reading, and for how
    many steps in a row that raw reading has held (arrays of one shape)."""

    passed: np.ndarray
    last: np.ndarray
    held: np.ndarray


def debounced(raw: np.ndarray, state: Debounce | None, steps: int) -> tuple[np.ndarray, Debounce]:
    """The readings passed on this step and the debounce's next state: a leg's passed
    reading changes only once its raw reading has been the new value ``steps`` steps in
    a row (the first reading passes as it is). With readings wrong at random with
    probability e, a false change then needs ``steps`` wrong readings in a row (e**steps;
    5 % -> 0.25 % at 2), and a true one passes ``steps - 1`` steps late; ``steps`` 1
    passes every reading as it comes."""
    raw = np.asarray(raw, dtype=bool)
    if state is None:
        return raw.copy(), Debounce(raw.copy(), raw.copy(), np.ones(raw.shape, dtype=np.int64))
    held = np.where(raw == state.last, state.held + 1, 1)
    passed = np.where(held >= steps, raw, state.passed)
    return passed.copy(), Debounce(passed, raw.copy(), held)
