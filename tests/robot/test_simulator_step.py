"""The simulator's compiled step (``Simulator.step``, ``step_jit``): the walks that reach
its branches, its search requests, one compiled specialization for every caller, and
the package run without compiling (NUMBA_DISABLE_JIT=1)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gaitsynth
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot import compiled_walk, simulator
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.events import LegEvent
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run

ROBOT = RobotConfig()
ROUGH = tuple(generate_rough_terrain(k) for k in (0, 3, 5))
LOWERED = SimulatorConfig(posture="lowered")


def _bits(s: HexapodState) -> bytes:
    return b"".join(
        np.ascontiguousarray(v).tobytes() if isinstance(v, np.ndarray) else repr(v).encode()
        for _, v in sorted(vars(s).items())
    )


def test_walks_reach_the_branches():
    """The tripod on rough courses with every leg searching meets searches, blocked
    swings and stopped bodies."""
    sim = Simulator(courses=ROUGH, config=LOWERED)
    state = sim.reset(np.zeros((3, ROBOT.n_legs)))
    tripod = FixedGaitController("tripod")
    tripod.reset(sim, state)
    seen = {"search": 0, "blocked": 0, "stopped": 0}
    for _ in range(2500):
        state = sim.step(state, tripod.act(state).modes, np.ones((3, ROBOT.n_legs), bool))
        seen["search"] += state.search is not None
        seen["blocked"] += int(state.blocked.any())
        seen["stopped"] += int((state.speed == 0).any())
    assert all(v > 0 for v in seen.values()), seen


def test_search_requests_broadcast_as_numpy_does():
    """A search request of one row (n,) asks it of every robot; a request of another
    shape is refused."""
    sim = Simulator(courses=ROUGH, config=LOWERED)
    got = {}
    for how in ("row", "full"):
        state = sim.reset(np.zeros((3, ROBOT.n_legs)))
        tripod = FixedGaitController("tripod")
        tripod.reset(sim, state)
        row = np.array([True, False, True, True, False, True])
        req = row if how == "row" else np.broadcast_to(row, (3, ROBOT.n_legs)).copy()
        bits, searched = [], 0
        for _ in range(1500):
            state = sim.step(state, tripod.act(state).modes, req)
            bits.append(_bits(state))
            searched += state.search is not None
        got[how] = bits
        assert searched > 0
    with pytest.raises(ValueError):
        sim.step(state, tripod.act(state).modes, np.ones((2, ROBOT.n_legs), bool))
    assert got["row"] == got["full"]


def test_a_search_that_finds_ground_stands_on_it():
    """A searching foot that touches down while it lowers (phase 3) leaves the step in
    support (mode -2), so a lift asked of it next goes through the candidate's stability
    check, not straight back into the air (docs/decisions/ground-search.md)."""
    sim = Simulator(courses=ROUGH, config=LOWERED)
    state = sim.reset(np.zeros((3, ROBOT.n_legs)))
    tripod = FixedGaitController("tripod")
    tripod.reset(sim, state)
    found, lowering = 0, 0
    for _ in range(2500):
        before = state.search
        state = sim.step(state, tripod.act(state).modes, np.ones((3, ROBOT.n_legs), bool))
        if before is None:
            continue
        low = before == 3
        lowering += int(low.sum())
        landed = low & state.contact & (state.search == 0 if state.search is not None else True)
        found += int(landed.sum())
        assert (state.mode[landed] == simulator.SUPPORT).all()
        # a foot still lowering is in mode 1, neither supporting nor swinging
        still = low & ~state.contact
        assert (state.mode[still] == simulator.DESCEND).all()
    assert found > 0 and lowering > found, (found, lowering)


def test_a_lowering_foot_that_reads_ground_ends_its_search():
    """A search lowering its foot (phase 3) that reads contact at the step's start, as
    MuJoCo's feet give it to the plan before the plan's own ground is reached, has
    found ground: the search ends and the foot stands (mode -2) where it is; without
    that reading it lowers on. (Before, the search never ended: its touchdown was the
    plan's alone, and a foot that already touched never lowered.)"""
    from dataclasses import replace

    sim = Simulator(courses=ROUGH, config=LOWERED)
    state = sim.reset(np.zeros((3, ROBOT.n_legs)))
    tripod = FixedGaitController("tripod")
    tripod.reset(sim, state)
    req = np.ones((3, ROBOT.n_legs), bool)
    checked = 0
    for _ in range(2500):
        desired = tripod.act(state).modes
        if state.search is not None and (state.search == 3).any():
            low = state.search == 3
            touching = replace(state, contact=state.contact | low)
            stay = np.where(low, simulator.SUPPORT, desired)  # asked to stay down
            stood = sim.step(touching, stay, req)
            assert (stood.mode[low] == simulator.SUPPORT).all()
            # asked to lift, it is a support foot that the lift check judges
            asked = sim.step(touching, np.where(low, simulator.RECOVER, desired), req)
            assert np.isin(asked.mode[low], (simulator.CANDIDATE, simulator.RECOVER)).all()
            assert (stood.search[low] == 0).all() if stood.search is not None else True
            assert np.array_equal(stood.tip[low][:, 2], state.tip[low][:, 2])
            on = sim.step(state, desired, req)
            still = low & ~on.contact
            assert (on.tip[still][:, 2] < state.tip[still][:, 2]).all()
            checked += int(low.sum())
        state = sim.step(state, desired, req)
    assert checked > 0


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT", "0") != "0", reason="not compiled")
def test_one_specialization_serves_every_caller():
    """``step_jit`` is compiled once for the step by step code (with and without search
    requests, travel reserves, gait strokes, courses, read-only requests) and the fixed
    gaits' loop alike, and ``sim_step`` once (none where a cached loop holds it)."""
    rng = np.random.default_rng(1)
    for sim in (Simulator(), Simulator(courses=ROUGH[:2], config=LOWERED),
                Simulator(events=(LegEvent(leg="R1", step=5),))):  # fmt: skip
        b = len(sim.courses) or 2
        state = sim.reset(rng.uniform(ROBOT.pep, ROBOT.aep, (b, ROBOT.n_legs)))
        request = np.ones((b, ROBOT.n_legs), bool)
        request.flags.writeable = False
        desired = np.full((b, ROBOT.n_legs), -2, np.int64)
        desired.flags.writeable = False
        for kw in ({}, {"search": request}, {"reserve": np.full(b, 0.01)},
                   {"stroke": np.full(b, 0.8 * ROBOT.stroke)}):  # fmt: skip
            state = sim.step(state, desired, **kw)
        run(sim, FixedGaitController("tripod", search_holes=True), 30, batch=b)
    assert len(simulator.step_jit.signatures) == 1, simulator.step_jit.signatures
    assert len(compiled_walk.sim_step.signatures) <= 1, compiled_walk.sim_step.signatures


def test_a_walk_runs_without_compiling(tmp_path):
    """``gaitsynth run`` under NUMBA_DISABLE_JIT=1 (the kernels as plain Python): a short
    tripod walk, the distance of the compiled one."""
    src = str(Path(gaitsynth.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
    out = {}
    for flag in ("1", "0"):
        cmd = [sys.executable, "-m", "gaitsynth", "run", "--controller", "tripod", "--steps",
               "50", "--no-plots", "--json", "--out", str(tmp_path / flag)]  # fmt: skip
        done = subprocess.run(cmd, env={**env, "NUMBA_DISABLE_JIT": flag}, capture_output=True,
                              text=True, timeout=300, check=False)  # fmt: skip
        assert done.returncode == 0, done.stderr[-2000:]
        out[flag] = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["1"]["steps"] == 50
    assert abs(out["1"]["distance"] - out["0"]["distance"]) < 1e-9
    assert out["1"]["distance"] > 0.3
