"""The compiled simulator step and priority lift (the ``fast`` extra, numba) give the
NumPy code's bits: every field of every state, step after step, in walks that reach
every branch of the step (searches over holes, lost legs and manipulators, gait strokes,
travel reserves, courses, the elevator reflex off, a stability threshold), and the lift
order on random legs."""

from __future__ import annotations

import hashlib
from importlib.util import find_spec

import numpy as np
import pytest

import gaitsynth.robot.stability as stab
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.events import LegEvent
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.robot.terrain import Segment, Terrain, generate_rough_terrain
from gaitsynth.synth.lifting import priority_lift

pytestmark = pytest.mark.skipif(find_spec("numba") is None, reason="numba (fast extra) absent")

ROBOT = RobotConfig()


def _state_bits(s: HexapodState) -> str:
    h = hashlib.sha256()
    for name, v in sorted(vars(s).items()):
        h.update(name.encode())
        if isinstance(v, np.ndarray):
            h.update(str((v.dtype, v.shape)).encode())
            h.update(np.ascontiguousarray(v).tobytes())
        else:
            h.update(repr(v).encode())
    return h.hexdigest()


def _walk(monkeypatch, on: bool, make_sim, batch: int, steps: int, seed: int, how: str) -> list:
    """The bits of every state of a walk: desired modes at random (every switch), or the
    fixed tripod's; per-robot gait strokes and travel reserves when ``how`` says so."""
    monkeypatch.setattr(stab, "USE_JIT", on)
    sim = make_sim()
    rng = np.random.default_rng(seed)
    state = sim.reset(rng.uniform(ROBOT.pep, ROBOT.aep, (batch, ROBOT.n_legs)))
    tripod = FixedGaitController("tripod")
    tripod.reset(sim, state)
    stroke = rng.uniform(0.4, 1.0, batch) * ROBOT.stroke if "stroke" in how else None
    reserve = rng.choice([0.0, 0.01, 0.03], batch) if "reserve" in how else None
    out = [_state_bits(state)]
    for _ in range(steps):
        if "random" in how:
            desired = rng.choice(np.array([-2, -1, 1, 2], np.int8), (batch, ROBOT.n_legs))
        else:
            desired = tripod.act(state).modes
        search = rng.random((batch, ROBOT.n_legs)) < 0.7 if "search" in how else None
        state = sim.step(state, desired, search, reserve, stroke)
        out.append(_state_bits(state))
    return out


ROUGH = tuple(generate_rough_terrain(k) for k in (0, 3, 5))
LOWERED = SimulatorConfig(posture="lowered")
#: walls thinner than a swinging tip's travel in one step: only the highest ground over
#: the whole span it sweeps blocks it
WALLS = Terrain(
    name="walls",
    segments=tuple(
        Segment(kind="bump_high", x=0.2 + 0.05 * k, length=0.002, height=0.02 + 0.01 * (k % 4))
        for k in range(60)
    ),
)
SIMS = {
    "flat": lambda: Simulator(),
    "rough-courses": lambda: Simulator(courses=ROUGH, config=LOWERED),
    "rough-one": lambda: Simulator(terrain=ROUGH[1], config=LOWERED),
    "events": lambda: Simulator(
        events=(LegEvent(leg="R1", step=40), LegEvent(leg="L2", kind="manipulator", step=90))
    ),
    "walls": lambda: Simulator(terrain=WALLS),
    "strict": lambda: Simulator(
        terrain=ROUGH[0],
        config=SimulatorConfig(elevator_reflex=False, stability_threshold=0.02),
    ),
}


@pytest.mark.parametrize(
    ("sim", "how"),
    [
        ("flat", "random"),
        ("flat", "tripod stroke reserve"),
        ("rough-courses", "tripod search"),
        ("rough-courses", "random search stroke"),
        ("rough-one", "tripod search reserve"),
        ("events", "tripod"),
        ("events", "random search"),
        ("strict", "tripod search"),
        ("walls", "tripod"),
        ("walls", "random stroke"),
    ],
)
def test_compiled_step_equals_numpy(monkeypatch, sim, how):
    batch = 3
    steps = 2500 if "tripod" in how and sim.startswith("rough") else 400
    got = [_walk(monkeypatch, on, SIMS[sim], batch, steps, 7, how) for on in (False, True)]
    first = next((k for k, (a, b) in enumerate(zip(*got, strict=True)) if a != b), None)
    assert first is None, f"states differ from step {first}"


def test_compiled_walks_reach_the_branches(monkeypatch):
    """The walks above meet what they are meant to: searches, blocked swings, legs out
    of the gait, stopped bodies (so that the equality is not of untouched code)."""
    monkeypatch.setattr(stab, "USE_JIT", True)
    sim = SIMS["rough-courses"]()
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


@pytest.mark.parametrize("seed", range(4))
def test_compiled_priority_lift_equals_numpy(monkeypatch, seed):
    rng = np.random.default_rng(seed)
    for trial in range(60):
        b, n = int(rng.integers(1, 30)), ROBOT.n_legs
        mode = rng.choice(
            np.array([-2, -1, 1, 2, 0], np.int8), (b, n), p=[0.4, 0.3, 0.1, 0.15, 0.05]
        )
        stance = (mode == -2) | (mode == -1)
        wish = np.where(stance, rng.choice(np.array([-2, -1], np.int8), (b, n)), mode)
        share = rng.normal(size=(b, n))
        share[rng.random((b, n)) < 0.2] = 0.3  # ties: the legs' order decides
        contact = rng.random((b, n)) < 0.85
        tip_x = rng.uniform(ROBOT.pep, ROBOT.aep, (b, n))
        tip_x[rng.random((b, n)) < 0.1] = ROBOT.aep
        feet = rng.normal(scale=0.3, size=(b, n, 2))
        aep = ROBOT.aep if trial % 2 else rng.uniform(0.5, 1.0, (b, 1)) * ROBOT.aep
        margin = 0.02 * (trial % 3) if trial % 4 else rng.uniform(0, 0.05, b)
        got = []
        for on in (False, True):
            monkeypatch.setattr(stab, "USE_JIT", on)
            got.append(priority_lift(wish, share, mode, contact, tip_x, feet, aep, margin))
        assert got[0].dtype == got[1].dtype == np.int8
        assert np.array_equal(got[0], got[1]), trial


def test_compiled_minimum_maximum_clip_keep_numpys_signed_zeros():
    """NumPy's minimum and maximum return the second operand on a tie, and its clip with
    scalar bounds keeps x on one: the kernel's helpers do the same (the sign of a zero)."""
    from gaitsynth.robot.stability_jit import np_clip as _clip
    from gaitsynth.robot.stability_jit import np_max as _max
    from gaitsynth.robot.stability_jit import np_min as _min

    vals = [-0.0, 0.0, -1.5, 2.0, np.inf, -np.inf]
    for a in vals:
        for b in vals:
            for ours, theirs in ((_min, np.minimum), (_max, np.maximum)):
                want = theirs(np.array([a] * 8), np.array([b] * 8))[0]
                got = ours(a, b)
                assert got == want and np.signbit(got) == np.signbit(want), (ours, a, b)
            for hi in (0.0, -0.0, 3.0):
                if b <= hi:
                    want = np.clip(np.array([a] * 8), b, hi)[0]
                    got = _clip(a, b, hi)
                    assert got == want and np.signbit(got) == np.signbit(want), (a, b, hi)


def test_search_requests_broadcast_as_numpy_does(monkeypatch):
    """A search request of one row (n,) asks it of every robot, on both paths; a request
    of another shape is refused (the compiled step reads (B, n) requests only)."""
    sim = SIMS["rough-courses"]()
    got = {}
    for on in (False, True):
        monkeypatch.setattr(stab, "USE_JIT", on)
        for how in ("row", "full"):
            state = sim.reset(np.zeros((3, ROBOT.n_legs)))
            tripod = FixedGaitController("tripod")
            tripod.reset(sim, state)
            row = np.array([True, False, True, True, False, True])
            req = row if how == "row" else np.broadcast_to(row, (3, ROBOT.n_legs)).copy()
            bits, searched = [], 0
            for _ in range(1500):
                state = sim.step(state, tripod.act(state).modes, req)
                bits.append(_state_bits(state))
                searched += state.search is not None
            got[on, how] = bits
            assert searched > 0
        with pytest.raises(ValueError):
            sim.step(state, tripod.act(state).modes, np.ones((2, ROBOT.n_legs), bool))
    assert got[False, "row"] == got[False, "full"] == got[True, "row"] == got[True, "full"]


@pytest.mark.parametrize("seed", range(3))
def test_compiled_sm_margin_equals_numpy(monkeypatch, seed):
    """``sm_margin`` compiled and NumPy's on random rows: Sm -inf (under three feet),
    NaN and ties with the legs' margins, tips at the PEP (margin +0.0), NaN tips, rows
    with no support leg (+inf), modes of every kind and int8 / int64 modes; the bits."""
    from gaitsynth.robot.stability import sm_margin

    rng = np.random.default_rng(seed)
    t, n = 400, ROBOT.n_legs
    tip = rng.uniform(ROBOT.pep, ROBOT.aep, (t, n))
    tip[rng.random((t, n)) < 0.1] = ROBOT.pep
    tip[rng.random((t, n)) < 0.01] = np.nan
    mode = rng.choice(np.array([-2, -1, 0, 1, 2], np.int8), (t, n))
    mode[:20] = 2  # no support leg
    contact = rng.random((t, n)) < 0.8
    disabled = rng.random((t, n)) < 0.05
    sm = rng.uniform(-0.1, 0.4, t)
    sm[rng.random(t) < 0.1] = -np.inf
    sm[rng.random(t) < 0.02] = np.nan
    sm[:5] = np.inf  # with no support leg: +inf
    tie = rng.random(t) < 0.1
    sm[tie] = tip[tie, 0] - ROBOT.pep  # a tie where leg 0 supports
    got = []
    for on in (False, True):
        monkeypatch.setattr(stab, "USE_JIT", on)
        for m in (mode, mode.astype(np.int64)):
            got.append(sm_margin(sm, tip, m, contact, disabled, ROBOT.pep))
    assert all(g.dtype == np.float64 for g in got)
    assert len({g.tobytes() for g in got}) == 1
    assert np.isnan(got[0]).any() and np.isinf(got[0]).any() and (got[0] == 0).any()
