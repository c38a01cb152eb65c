"""The synthesizer's compiled loop (``synth.session.walk``) gives the step by step
loop's bits (``GaitSynthesizer.act`` and ``Simulator.step``): the states, GARIC's
networks, memory and generators, the synthesizer's last signals, on flat and rough
ground, with holes searched, courses, a lost leg, a travel reserve, gait strokes, the
learners' traces, several rewards and per-robot settings in one batch; and it steps
aside where it does not cover a run (which the step by step loop then walks)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gaitsynth.gaits import FixedGaitController
from gaitsynth.garic.agent import GaricConfig, preset
from gaitsynth.robot import compiled_walk
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.events import LegEvent
from gaitsynth.robot.simulator import Simulator
from gaitsynth.robot.terrain import TerrainConfig, generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.synth import session
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig

ROBOT = RobotConfig()
FIXED_LOOP = FixedGaitController.compiled_steps
STATE_FIELDS = ("tip", "mode", "contact", "body_x", "disabled", "blocked", "tip_velocity",
                "speed", "cm", "sm", "search", "search_x", "swing_end")  # fmt: skip


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _count_loop(monkeypatch, cls: type, loop, fast: bool) -> list[int]:
    """``cls.compiled_steps`` made ``loop`` noting the steps it takes (``fast``), or
    none (the step by step loop); the list it notes them in."""
    taken: list[int] = []

    def counting(ctrl, sim, state, n, recorder=None):
        out = loop(ctrl, sim, state, n, recorder)
        taken.append(out[1])
        return out

    monkeypatch.setattr(cls, "compiled_steps", counting if fast else None)
    return taken


def _walk(monkeypatch, fast: bool, make, sessions: int, steps: int, record: bool):
    """Each session's result of the synthesizer ``make()`` returns (with its simulator),
    run step by step or with the compiled loop; and the steps that loop took."""
    taken = _count_loop(monkeypatch, GaitSynthesizer, session.compiled_steps, fast)
    sim, ctrl = make()
    results = [run(sim, ctrl, steps, batch=len(ctrl.seeds), record=record)
               for _ in range(sessions)]  # fmt: skip
    return results, ctrl, sum(taken)


def _same_traces(a, b) -> bool:
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            if not _same(x, y):
                return False
        elif isinstance(x, dict) and f.name == "extras":
            if list(x) != list(y) or not all(_same(x[k], y[k]) for k in x):
                return False
        elif x != y:
            return False
    return True


def _assert_same_walks(
    monkeypatch, make, sessions: int = 2, steps: int = 300, record: bool = False
) -> int:
    (fa, ca, n_fast), (fb, cb, _) = (_walk(monkeypatch, f, make, sessions, steps, record)
                                     for f in (True, False))  # fmt: skip
    for ra, rb in zip(fa, fb, strict=True):
        sa, sb = ra.final, rb.final
        assert sa.step == sb.step
        for f in STATE_FIELDS:
            assert _same(getattr(sa, f), getattr(sb, f)), f
        assert len(ra.traces) == len(rb.traces) == (len(ca.seeds) if record else 0)
        assert all(_same_traces(x, y) for x, y in zip(ra.traces, rb.traces, strict=True))
    da, db = ca.garic.state_dict(), cb.garic.state_dict()
    assert all(_same(da[k], db[k]) for k in da)
    assert ca.last.keys() == cb.last.keys()
    assert all(_same(ca.last[k], cb.last[k]) for k in ca.last)
    ma, mb = ca.garic.memory, cb.garic.memory
    for f in ("x", "y", "v", "recommended", "modified", "sigma", "counts", "run_len", "v_ref"):
        assert _same(getattr(ma, f), getattr(mb, f)), f
    assert _same(ma.selection.grad, mb.selection.grad)
    assert _same(ma.selection.w, mb.selection.w)
    states = [(g.bit_generator.state, h.bit_generator.state)
              for g, h in zip(ca.garic.rngs, cb.garic.rngs, strict=True)]  # fmt: skip
    assert all(x == y for x, y in states)
    return n_fast


def _synth(batch: int, sim: Simulator, **cfg) -> tuple[Simulator, GaitSynthesizer]:
    return sim, GaitSynthesizer(ROBOT, SynthesizerConfig(**cfg), list(range(batch)))


ROUGH = TerrainConfig()


@pytest.mark.parametrize("batch", [1, 3, 32, 130])
def test_compiled_loop_equals_steps_on_flat_ground(monkeypatch, batch):
    taken = _assert_same_walks(monkeypatch, lambda: _synth(batch, Simulator()))
    assert taken == 2 * 300  # every step, each session's first (a start state) too


@pytest.mark.parametrize("batch", [1, 5, 40])
def test_compiled_loop_records_the_traces_steps_record(monkeypatch, batch):
    """Recorded sessions (``gaitsynth train``'s): every trace the same, byte for byte
    (states, task shares, reward, r_hat, value and sigma), on rough ground with a leg
    lost midway."""
    sim = Simulator(
        terrain=generate_rough_terrain(1, ROUGH), events=(LegEvent(leg="L3", step=150),)
    )
    taken = _assert_same_walks(monkeypatch, lambda: _synth(batch, sim), 2, 400, record=True)
    assert taken == 2 * (400 - 1)  # all but the lost leg's step


def test_recorder_rows_refuse_an_overrun():
    from gaitsynth.trace import Recorder

    rec = Recorder(Simulator().reset(np.zeros((2, ROBOT.n_legs))), 10)
    k, arrays = rec.rows(4, ("reward",))
    assert k == 0 and len(arrays) == len(Recorder.ROWS) + 1 and arrays[-1].shape == (10, 2)
    assert np.isnan(arrays[-1]).all()
    assert rec.rows(6, ())[0] == 4
    with pytest.raises(ValueError, match="overrun"):
        rec.rows(1, ())


@pytest.mark.parametrize("reward", ["speed", "margin", "speed-margin", "stability"])
def test_compiled_loop_equals_steps_on_rough_courses_with_holes(monkeypatch, reward):
    courses = tuple(generate_rough_terrain(s, ROUGH) for s in range(4))
    taken = _assert_same_walks(
        monkeypatch, lambda: _synth(4, Simulator(courses=courses), reward=reward), steps=600
    )
    assert taken == 2 * 600


def test_compiled_loop_searches_holes_deeper_than_a_leg(monkeypatch):
    """One rough course whose walk starts searches (the loop carries their phases and
    targets from step to step), searched and not."""
    sim = Simulator(terrain=generate_rough_terrain(0, ROUGH))
    _, ctrl = _synth(2, sim)
    state = sim.reset(ctrl.initial_tip_x(sim, 2, np.random.default_rng(0)))
    ctrl.reset(sim, state)
    searching = blocked = 0
    for _ in range(800):  # what these walks meet, step by step
        a = ctrl.act(state)
        state = sim.step(state, a.modes, a.search, a.travel_reserve, a.stroke)
        searching += state.search is not None
        blocked += bool(state.blocked.any())
    assert searching > 50 and blocked > 0
    for holes in (True, False):
        _assert_same_walks(monkeypatch, lambda h=holes: _synth(2, sim, search_holes=h), 1, 800)


def test_compiled_loop_stops_before_a_lost_leg(monkeypatch):
    events = (LegEvent(leg="R1", step=120), LegEvent(leg="L2", kind="manipulator", step=200))
    taken = _assert_same_walks(monkeypatch, lambda: _synth(2, Simulator(events=events)), 1, 300)
    assert taken == 300 - 2  # the two event steps taken step by step


@pytest.mark.parametrize("margin", [0.0, 0.02])
def test_compiled_loop_with_the_priority_lift(monkeypatch, margin):
    make = lambda: _synth(3, Simulator(), lift="priority", lift_margin=margin)  # noqa: E731
    assert _assert_same_walks(monkeypatch, make, 2, 400, record=True) == 2 * 400


def test_two_refusals_in_a_row_end_the_compiled_stretches(monkeypatch):
    """Legs lost at two steps in a row: the loop refuses both, ``runner.run`` asks it no
    more and steps to the end (the same walk; the loop took only the steps before)."""
    events = (LegEvent(leg="R1", step=100), LegEvent(leg="L1", step=101))
    taken = _assert_same_walks(monkeypatch, lambda: _synth(2, Simulator(events=events)), 1, 300)
    assert taken == 100


def test_compiled_loop_with_settings_per_robot(monkeypatch):
    """Rewards, thresholds, exploration scales and travel reserves that differ by robot,
    and GARIC's other judgement of failure runs."""

    def make():
        sim, ctrl = _synth(4, Simulator(), garic=GaricConfig(failure_runs="hold"))
        ctrl.reward_name[:] = ["speed", "margin", "speed-margin", "speed"]
        ctrl.swing_threshold[:] = [0.1, 0.0, 0.2, 0.1]
        ctrl.stance_threshold[:] = [-0.1, -0.3, 0.0, -0.1]
        ctrl.alpha = np.array([0.15, 0.3, 0.05, 0.0])
        ctrl.travel_reserve[:] = [0.0, 0.02, 0.05, 0.0]
        return sim, ctrl

    assert _assert_same_walks(monkeypatch, make) == 2 * 300


@pytest.mark.parametrize("how", ["traces", "shared", "stroke"])
def test_compiled_loop_covers_every_learner(monkeypatch, how):
    """The traces preset's learner, a shared one, and robots learning on gait strokes of
    their own with travel reserves: every step in the loop, the same walks."""

    def make():
        garic = {"traces": dict(preset("traces")), "shared": {"shared": True}}.get(how, {})
        sim, ctrl = _synth(3, Simulator(), garic=GaricConfig(**garic))
        if how == "stroke":
            ctrl.stroke[:] = [ROBOT.stroke, 0.8 * ROBOT.stroke, 0.6 * ROBOT.stroke]
            ctrl.travel_reserve[:] = [0.0, 0.02, 0.04]
        return sim, ctrl

    assert _assert_same_walks(monkeypatch, make, 2, 200, record=True) == 2 * 200


@pytest.mark.parametrize("how", ["subclass", "plug-in"])
def test_compiled_loop_steps_aside_where_it_does_not_cover(monkeypatch, how):
    """What the loop leaves to the step by step code (a subclass's own act, a caller's
    own reward): it takes no step, and the walks are the same."""

    class Mine(GaitSynthesizer):
        pass

    def make():
        if how == "subclass":
            return Simulator(), Mine(ROBOT, SynthesizerConfig(), [0, 1])
        sim, ctrl = _synth(2, Simulator())
        ctrl.reward = lambda state, robot: (state.speed * 2.0, state.speed <= 0)
        return sim, ctrl

    assert _assert_same_walks(monkeypatch, make, 1, 120) == 0


def test_steps_before_event():
    sim = Simulator(events=(LegEvent(leg="R1", step=50), LegEvent(leg="L1", step=10)))
    assert compiled_walk.steps_before_event(sim, 0) == 10
    assert compiled_walk.steps_before_event(sim, 10) == 0
    assert compiled_walk.steps_before_event(sim, 11) == 39
    assert compiled_walk.steps_before_event(sim, 51) is None


def _fixed_walks(monkeypatch, fast: bool, pattern: str, sim: Simulator, steps: int, **kw):
    taken = _count_loop(monkeypatch, FixedGaitController, FIXED_LOOP, fast)
    ctrl = FixedGaitController(pattern, **kw)
    out = [run(sim, ctrl, steps, batch=2, record=rec) for rec in (False, True)]
    return out, (ctrl._group.tolist(), ctrl._phase.tolist()), sum(taken)


@pytest.mark.parametrize("pattern", ["tripod", "tetrapod", "wave"])
@pytest.mark.parametrize("ground", ["flat", "rough", "searched", "lost leg"])
def test_compiled_fixed_gaits_equal_steps(monkeypatch, pattern, ground):
    """``FixedGaitController.compiled_steps`` (``fixed_jit.walk``): the final states, the
    group clock and the recorded traces of the step by step loop, byte for byte."""
    terrain = generate_rough_terrain(5, ROUGH)  # holes the tripod and tetrapod search
    sim = {
        "flat": Simulator(),
        "rough": Simulator(terrain=terrain),
        "searched": Simulator(terrain=terrain),
        "lost leg": Simulator(events=(LegEvent(leg="R2", step=90),)),
    }[ground]
    kw = {"search_holes": ground == "searched"}
    steps = 1500 if ground == "searched" else 400
    if ground == "searched" and pattern != "wave":  # searches under way, step by step
        ctrl = FixedGaitController(pattern, **kw)
        state = sim.reset(ctrl.initial_tip_x(sim, 2, None))
        ctrl.reset(sim, state)
        searching = 0
        for _ in range(steps):
            a = ctrl.act(state)
            state = sim.step(state, a.modes, a.search)
            searching += state.search is not None
        assert searching > 50
    (fast, clock_a, n_fast), (slow, clock_b, _) = (
        _fixed_walks(monkeypatch, f, pattern, sim, steps, **kw) for f in (True, False)
    )
    assert clock_a == clock_b
    for ra, rb in zip(fast, slow, strict=True):
        assert all(_same(getattr(ra.final, f), getattr(rb.final, f)) for f in STATE_FIELDS)
        assert ra.final.step == rb.final.step == steps
        assert all(_same_traces(x, y) for x, y in zip(ra.traces, rb.traces, strict=True))
    # every step in the loop, but the lost leg's step
    assert n_fast == 2 * (steps - (1 if ground == "lost leg" else 0))


def _evaluating(
    batch: int, sim: Simulator, stroke: bool, critic: bool = True, explore: bool = False, **cfg
):
    """A synthesizer of trained-looking labels (perturbed), learning and exploration
    off, optionally on gait strokes with travel reserves (the improved learner's)."""
    _, ctrl = _synth(batch, sim, **cfg)
    rng = np.random.default_rng(7)
    ctrl.garic.asn.params[:] += rng.normal(0.0, 0.05, ctrl.garic.asn.params.shape)
    if stroke:
        ctrl.stroke[:] = np.linspace(0.55, 1.0, batch) * ROBOT.stroke
        ctrl.travel_reserve[:] = np.linspace(0.0, 0.04, batch)
    ctrl.learn, ctrl.explore = False, explore
    ctrl.critic = critic
    return sim, ctrl


@pytest.mark.parametrize("batch", [1, 7, 40])
@pytest.mark.parametrize(("stroke", "lift"), [(False, "joint"), (True, "joint"),
                                              (True, "priority")])  # fmt: skip
def test_compiled_evaluation_equals_steps(monkeypatch, batch, stroke, lift):
    """Recorded evaluating sessions (the critic on: r_hat and the value recorded) on
    rough courses with searched holes, a lost leg midway, strokes and reserves per robot
    (the improved learner's) and several rewards, the stability reward's too."""
    courses = tuple(generate_rough_terrain(s, ROUGH) for s in range(batch))
    sim = Simulator(courses=courses, events=(LegEvent(leg="R3", step=200),))

    def make():
        sim_, ctrl = _evaluating(batch, sim, stroke, lift=lift, lift_margin=0.01)
        ctrl.reward_name[:] = np.resize(["speed", "stability", "speed-margin", "margin"], batch)
        return sim_, ctrl

    taken = _assert_same_walks(monkeypatch, make, 2, 500, record=True)
    assert taken == 2 * (500 - 1)  # all but the lost leg's step


@pytest.mark.parametrize("batch", [1, 40])
@pytest.mark.parametrize("garic", [{}, {"exploration": "constant", "failure_growth": 0.0}])
def test_compiled_evaluation_with_exploration_equals_steps(monkeypatch, batch, garic):
    """Learning off, the GMM exploring (fig5_1's walks): sigma from r_hat (or alpha
    itself), widened by runs of failures, and every robot's draws, on strokes with the
    priority lift, alpha per robot."""
    sim = Simulator(terrain=generate_rough_terrain(4, ROUGH))

    def make():
        sim_, ctrl = _evaluating(batch, sim, True, explore=True, lift="priority",
                                 garic=GaricConfig(**garic))  # fmt: skip
        ctrl.alpha = np.linspace(0.05, 0.3, batch)
        return sim_, ctrl

    assert _assert_same_walks(monkeypatch, make, 2, 400, record=True) == 2 * 400


@pytest.mark.parametrize("stroke", [False, True])
@pytest.mark.parametrize("lift", ["joint", "priority"])
def test_compiled_rollouts_equal_steps(monkeypatch, stroke, lift):
    """``search_training.rollout_reward`` (the critic off, the rewards summed after a
    warm-up) in compiled stretches: the same sums and generators' states, and a lost leg
    between two stretches."""
    from gaitsynth.synth.search_training import rollout_reward

    sims = [Simulator(), Simulator(events=(LegEvent(leg="L1", step=150),))]
    real = session.evaluating_steps
    for sim in sims:
        got = []
        for fast in (True, False):
            if not fast:
                monkeypatch.setattr(session, "evaluating_steps", lambda c, s, st, *a: (st, 0))
            _, ctrl = _evaluating(12, sim, stroke, lift=lift)
            got.append([rollout_reward(ctrl, sim, 400, 100) for _ in range(2)])
            assert ctrl.critic  # restored
            monkeypatch.setattr(session, "evaluating_steps", real)
        assert all(_same(a, b) for a, b in zip(*got, strict=True))
        assert np.isfinite(got[0][0]).all() and np.ptp(got[0][0]) > 0
