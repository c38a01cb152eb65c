"""Noisy foot switches and the debounce the robot reads them through."""

from __future__ import annotations

import numpy as np
import pytest

from gaitsynth.physics.sensing import DEBOUNCE_STEPS, ContactNoise, debounced


def _passed(raw: list[list[bool]], steps: int) -> list[list[bool]]:
    out, state = [], None
    for r in raw:
        got, state = debounced(np.array(r), state, steps)
        out.append(got.tolist())
    return out


def test_a_debounce_passes_a_change_once_it_holds_and_drops_a_blip():
    f, t = False, True
    raw = [[f, t], [t, t], [f, f], [f, t], [t, t], [t, f], [t, f], [f, f], [t, t]]
    # leg 0: the first reading passes as it is; one-step blips (steps 1, 4, 7, 8) do
    # not pass, a change held two steps (4-5) passes at its second step
    # leg 1: starts True; the change to False at step 2 is a blip, at 5-6 it holds
    assert [r[0] for r in _passed(raw, 2)] == [f, f, f, f, f, t, t, t, t]
    assert [r[1] for r in _passed(raw, 2)] == [t, t, t, t, t, t, f, f, f]
    assert _passed(raw, 1) == raw  # one step: every reading as it comes
    assert [r[0] for r in _passed(raw, 3)] == [f, f, f, f, f, f, t, t, t]


def test_debounced_noisy_switches_read_wrong_far_less_often():
    noise = ContactNoise(error=0.05, seed=3)
    assert noise.debounce == DEBOUNCE_STEPS == 2
    rng = noise.stream()
    truth = np.zeros((20_000, 6), dtype=bool)
    truth[5_000:12_000] = True  # one touchdown, one lift-off of every leg
    wrong_raw = wrong = 0
    state = None
    for row in truth:
        raw = noise.read(row, rng)
        got, state = debounced(raw, state, noise.debounce)
        wrong_raw += int((raw != row).sum())
        wrong += int((got != row).sum())
    assert wrong_raw / truth.size == pytest.approx(0.05, abs=0.005)
    # a false change needs two wrong readings in a row (0.25 % of the steps) and lasts
    # until two right ones (about two steps): about 0.5 %, a tenth of the raw share
    assert wrong / truth.size < 0.01


def test_a_debounce_of_less_than_one_step_is_refused():
    with pytest.raises(ValueError, match="debounce"):
        ContactNoise(error=0.05, debounce=0)
