"""Run controllers on the simulator, optionally recording traces."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from gaitsynth.errors import ConfigError
from gaitsynth.robot.controller import Controller
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.trace import Recorder, Trace

#: steps a compiled stretch takes between two updates of a progress bar
_CHUNK = 1000


@dataclass(frozen=True)
class RunResult:
    """The final state of the batch, and one trace per robot when recorded."""

    final: HexapodState
    traces: tuple[Trace, ...]


def run_config(
    sim: Simulator,
    controller: Controller,
    seed: int,
    steps: int,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The configuration a trace of this run keeps (robot, simulator, controller, events,
    seed, steps, and ``extra``; and the working spaces' moves, ``respreads``, where the
    controller asked for some: ``Simulator.respread_log``)."""
    out = {
        "robot": sim.robot.model_dump(mode="json"),
        "simulator": sim.config.model_dump(mode="json"),
        "controller": controller.name,
        "events": [e.model_dump(mode="json") for e in sim.events],
        "seed": seed,
        "steps": steps,
        **(extra or {}),
    }
    log = getattr(sim, "respread_log", None)
    if log:
        out["respreads"] = [{"step": k, "shift": list(x)} for k, x in log]
    return out


def run(
    sim: Simulator,
    controller: Controller,
    steps: int,
    *,
    batch: int = 1,
    seed: int = 0,
    record: bool = True,
    progress: bool = False,
    extra_config: dict[str, Any] | None = None,
) -> RunResult:
    """Run ``batch`` robots for ``steps`` steps from the controller's initial positions.

    Deterministic: the same arguments give the same traces, bit for bit.
    """
    if steps < 0:
        raise ConfigError(f"steps must be >= 0, got {steps}")
    if batch < 1:
        raise ConfigError(f"batch must be >= 1, got {batch}")
    if record:
        Recorder.check_memory(steps, batch, sim.robot.n_legs)
    rng = np.random.default_rng(seed)
    state = sim.reset(controller.initial_tip_x(sim, batch, rng))
    controller.reset(sim, state)
    rec = Recorder(state, steps) if record else None
    # a controller may take many steps at once in compiled code, recording them itself
    # (``GaitSynthesizer.compiled_steps``: the same bits), else 0 and it steps; a loop
    # refuses a start state or an event's step alone, so two refusals in a row mean it
    # does not cover this run, and it is asked no more (its checks cost ~10 us a step)
    fast = getattr(controller, "compiled_steps", None)
    bar = tqdm(total=steps, desc=controller.name, unit="step", leave=False) if progress else None
    done, refused = 0, 0
    while done < steps:
        k = 0
        if fast is not None:
            state, k = fast(sim, state, min(steps - done, _CHUNK if progress else steps), rec)
            refused = 0 if k else refused + 1
            fast = None if refused >= 2 else fast
        if k == 0:
            action = controller.act(state)
            state = sim.step(state, action.modes, action.search, action.travel_reserve,
                             action.stroke, action.command, action.push,
                             action.relocate)  # fmt: skip
            if rec is not None:
                rec.record(state, action.task_share, action.extras)
            k = 1
        done += k
        if bar is not None:
            bar.update(k)
    if bar is not None:
        bar.close()
    traces: tuple[Trace, ...] = ()
    if rec is not None:
        config = run_config(sim, controller, seed, steps, extra_config)
        traces = tuple(
            rec.trace(b, sim.robot, sim.config.dt, sim.terrain_of(b), config) for b in range(batch)
        )
    return RunResult(final=state, traces=traces)
