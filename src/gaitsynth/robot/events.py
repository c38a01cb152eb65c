"""Leg events: a leg taken out of the gait, lost or held as a manipulator (thesis 5.4)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from gaitsynth.errors import MAX_STEPS, STRICT, ConfigError


class LegEvent(BaseModel):
    """A leg taken out of the gait from ``step`` on: lost, or held as a manipulator."""

    model_config = STRICT

    leg: str
    kind: Literal["disable", "manipulator"] = "disable"
    step: int = Field(0, ge=0, le=MAX_STEPS)

    @classmethod
    def parse(cls, text: str, kind: str) -> LegEvent:
        """``LEG`` or ``LEG@STEP`` as given on the command line."""
        name, _, at = text.partition("@")
        if at:
            try:
                step = int(at)
            except ValueError:
                raise ConfigError(f"bad step in {text!r}: expected LEG@STEP, e.g. R1@500") from None
            if step < 0:
                raise ConfigError(f"bad step in {text!r}: step must be >= 0")
        else:
            step = 0
        return cls(leg=name, kind=kind, step=step)  # type: ignore[arg-type]
