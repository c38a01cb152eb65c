"""Leg events: a leg taken out of the gait, lost or held as a manipulator (thesis 5.4),
and a manipulator given back to the gait."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Literal

from pydantic import BaseModel, Field

from gaitsynth.errors import MAX_STEPS, STRICT, ConfigError

#: what an event does to its leg from its step on: ``disable`` loses it for good,
#: ``manipulator`` holds it out of the gait as a manipulator, ``return`` gives a
#: manipulator back to the gait (docs/decisions/leg-loss-switch.md)
EventKind = Literal["disable", "manipulator", "return"]


class LegEvent(BaseModel):
    """A leg taken out of the gait from ``step`` on (lost, or held as a manipulator), or
    a manipulator given back to it (``return``)."""

    model_config = STRICT

    leg: str
    kind: EventKind = "disable"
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


def check_events(events: Iterable[LegEvent]) -> None:
    """ConfigError unless every ``return`` gives back a leg held as a manipulator at an
    earlier step (not given back since, and not lost)."""
    held: dict[str, int] = {}
    lost: set[str] = set()
    for ev in sorted(events, key=lambda e: (e.step, e.kind != "return")):
        if ev.kind == "return":
            if ev.leg in lost:
                raise ConfigError(f"return of {ev.leg} at step {ev.step}: the leg is lost")
            if ev.leg not in held:
                raise ConfigError(
                    f"return of {ev.leg} at step {ev.step}: the leg is not held as a "
                    "manipulator at an earlier step"
                )
            del held[ev.leg]
        elif ev.kind == "manipulator":
            held[ev.leg] = ev.step
        else:
            lost.add(ev.leg)


def legs_out(events: Iterable[LegEvent], step: int, kinds: tuple[str, ...]) -> frozenset[str]:
    """The legs out of the gait after the events of steps <= ``step``, counting those
    taken out by an event of ``kinds`` (``disable``, ``manipulator``) only."""
    out: dict[str, str] = {}
    for ev in sorted(events, key=lambda e: e.step):
        if ev.step > step:
            break
        if ev.kind == "return":
            out.pop(ev.leg, None)
        else:
            out[ev.leg] = ev.kind
    return frozenset(leg for leg, kind in out.items() if kind in kinds)
