"""The gait synthesizer on the robot: modes from task shares, rewards, determinism,
checkpoints, and training through the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gaitsynth.cli import main
from gaitsynth.errors import FileFormatError
from gaitsynth.gaits import FixedGaitController
from gaitsynth.gaits.patterns import TRIPOD
from gaitsynth.robot.simulator import Simulator
from gaitsynth.runner import run
from gaitsynth.synth.checkpoint import load_checkpoint, save_checkpoint
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import train
from gaitsynth.task.modes import modes_from_share
from gaitsynth.task.rewards import (
    MarginReward,
    SpeedMarginReward,
    SpeedReward,
    StabilityReward,
    waiting_at_aep,
)


def test_modes_from_task_shares_section_3_2_2():
    mode = np.array([[-2, -2, -1, 2, 2, 1]])
    share = np.array([[-0.5, 0.0, -0.2, 0.5, 0.05, 0.2]])
    np.testing.assert_array_equal(modes_from_share(mode, share, 0.1, -0.1), [[-2, -1, -2, 2, 1, 2]])


def test_rewards_and_the_aep_exception():
    sim = Simulator()
    state = sim.reset(TRIPOD.initial_tip_x(sim.robot)[None])
    r, fail = SpeedReward()(state, sim.robot)
    assert r[0] == -1 and fail[0]  # standing still
    moving = run(sim, GaitSynthesizer(sim.robot, SynthesizerConfig(), [0], start=TRIPOD), 30)
    tr = moving.traces[0]
    assert np.nanmax(tr.extras["reward"]) == pytest.approx(1.0)  # tripod speed = rho
    st = moving.final
    rm, _ = MarginReward()(st, sim.robot)
    rs, _ = SpeedMarginReward(bound=10.0)(st, sim.robot)
    assert rs[0] == -1  # Cm is always below a 10 m bound
    assert -1 <= rm[0] <= 1
    # stability: min(Sm, kinematic margins of the support legs) / Sd, by hand
    rb, _ = StabilityReward()(st, sim.robot)
    support = np.isin(st.mode, (-2, -1)) & st.contact
    by_hand = min(st.sm[0], (st.tip[0, :, 0] - sim.robot.pep)[support[0]].min())
    assert rb[0] == pytest.approx(max(by_hand, 0.0) / sim.robot.stroke)
    assert not waiting_at_aep(state, sim.robot)[0]


def _synth(seeds, **kw):
    sim = Simulator()
    return sim, GaitSynthesizer(sim.robot, SynthesizerConfig(**kw), seeds)


def test_same_seed_same_training_bit_for_bit():
    a = train(_synth([3, 4])[1], sessions=2, steps=150)
    b = train(_synth([3, 4])[1], sessions=2, steps=150)
    for ra, rb in zip(a, b, strict=True):
        for sa, sb in zip(ra, rb, strict=True):
            assert sa.trace.modes.tobytes() == sb.trace.modes.tobytes()
            assert sa.trace.task_share.tobytes() == sb.trace.task_share.tobytes()
            assert sa.trace.body_x.tobytes() == sb.trace.body_x.tobytes()


def test_learning_changes_parameters_only_when_on():
    sim, s_on = _synth([0, 1])
    before = s_on.garic.state_dict()
    train(s_on, sessions=1, steps=200)
    after = s_on.garic.state_dict()
    assert any(not np.array_equal(before[k], after[k]) for k in before)
    sim, s_off = _synth([0, 1])
    s_off.learn = False
    before = s_off.garic.state_dict()
    train(s_off, sessions=1, steps=200)
    assert all(np.array_equal(before[k], s_off.garic.state_dict()[k]) for k in before)


def test_checkpoint_round_trip_gives_the_same_actions(tmp_path):
    sim, synth = _synth([5, 6, 7])
    train(synth, sessions=1, steps=200)
    path = save_checkpoint(synth, tmp_path / "m.npz")
    loaded = load_checkpoint(path)
    # the original continues (learning, exploring) exactly as the loaded copy does
    a = run(sim, synth, 200, batch=3).traces
    b = run(sim, loaded, 200, batch=3).traces
    for ta, tb in zip(a, b, strict=True):
        assert ta.modes.tobytes() == tb.modes.tobytes()
        assert ta.task_share.tobytes() == tb.task_share.tobytes()
    # one member of a batch, loaded alone, walks as it did inside the batch
    member = load_checkpoint(path, member=1, learn=False, explore=False)
    whole = load_checkpoint(path, learn=False, explore=False)
    alone = run(sim, member, 150).traces[0]
    inside = run(sim, whole, 150, batch=3).traces[1]
    assert alone.modes.tobytes() == inside.modes.tobytes()
    np.testing.assert_allclose(alone.task_share, inside.task_share, rtol=0, atol=1e-12)


def test_bad_checkpoints_give_one_line_errors(tmp_path):
    sim, synth = _synth([0])
    path = save_checkpoint(synth, tmp_path / "m.npz")
    cut = tmp_path / "cut.npz"
    cut.write_bytes(path.read_bytes()[:300])
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, x=np.zeros(2))
    trace_file = run(sim, synth, 5).traces[0].save(tmp_path / "trace.npz")
    for bad, match in (
        (cut, "not a readable"),
        (foreign, "not a gaitsynth checkpoint"),
        (trace_file, "not a gaitsynth checkpoint"),
        (tmp_path / "none.npz", "no such file"),
    ):
        with pytest.raises(FileFormatError, match=match) as info:
            load_checkpoint(bad)
        assert "\n" not in str(info.value)
    assert (
        main(["run", "--controller", "synth", "--model", str(cut), "--out", str(tmp_path / "x")])
        == 2
    )


def test_train_and_run_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "t"
    assert (
        main(
            [
                "train",
                "--seeds",
                "2",
                "--sessions",
                "2",
                "--steps",
                "300",
                "--seed",
                "7",
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [s["seed"] for s in res["seeds"]] == [7, 8]
    assert all(len(s["sessions"]) == 2 for s in res["seeds"])
    assert {"gait", "mean_speed", "mean_cm"} <= set(res["seeds"][0]["sessions"][0])
    assert (out / "model.npz").exists() and (out / "seed8" / "session1.npz").exists()
    assert (
        main(
            [
                "run",
                "--controller",
                "synth",
                "--model",
                str(out / "model.npz"),
                "--member",
                "1",
                "--no-learn",
                "--steps",
                "200",
                "--out",
                str(tmp_path / "r"),
                "--no-plots",
                "--json",
            ]
        )
        == 0
    )
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert s["steps"] == 200
    assert main(["train", "--reward", "fast", "--out", str(tmp_path / "u")]) == 2
    assert "unknown reward 'fast'" in capsys.readouterr().err
    assert main(["run", "--controller", "synth", "--out", str(tmp_path / "u")]) == 2


def test_short_tripod_strokes_lift_a_stance_group_when_the_other_lands_short_of_the_pep():
    """The decision behind the shorter strokes (docs/decisions/short-tripod-strokes.md):
    with the legs drifted forward, group A stands at x = 0 (label C) while group B lands
    at the AEP.  The full-stroke rules keep A supporting (it is not at its PEP), so
    nothing swings and the body cannot move; the stroke-2/4 rules say A lifts now."""
    from dataclasses import replace

    sim = Simulator()
    robot = sim.robot
    a = np.zeros(6, bool)
    a[TRIPOD.group_indices(robot)[0]] = True
    state = sim.reset(np.where(a, 0.0, robot.aep)[None])
    state = replace(state, mode=np.where(a, -2, 1).astype(np.int8)[None])
    modes = {}
    for strokes in ((4,), (4, 3, 2, 1)):
        cfg = SynthesizerConfig(tripod_strokes=strokes)
        synth = GaitSynthesizer(robot, cfg, [0], learn=False, explore=False)
        synth.reset(sim, state)
        act = synth.act(state)
        modes[strokes] = act.modes[0]
        assert np.all(act.modes[0][~a] == 1)  # B keeps landing either way
    assert np.all(modes[(4,)][a] == -2)
    assert np.all(modes[(4, 3, 2, 1)][a] == -1)


def test_bad_tripod_strokes_are_refused():
    for bad in ((), (4, 4), (0, 4), (5,)):
        with pytest.raises(ValueError, match="tripod_strokes"):
            SynthesizerConfig(tripod_strokes=bad)


def test_checkpoint_from_before_the_stroke_setting_loads_with_full_strokes(tmp_path):
    """Checkpoints written before ``tripod_strokes`` existed had the 64-rule base."""
    from gaitsynth.fileio import read_npz, save_npz

    sim = Simulator()
    synth = GaitSynthesizer(sim.robot, SynthesizerConfig(tripod_strokes=(4,)), [0])
    run(sim, synth, 50)
    raw = read_npz(save_checkpoint(synth, tmp_path / "new.npz"), "checkpoint")
    meta = json.loads(str(raw["meta"]))
    del meta["synthesizer"]["tripod_strokes"]
    old = save_npz(tmp_path / "old.npz", {**raw, "meta": np.array(json.dumps(meta))})
    loaded = load_checkpoint(old)
    assert loaded.config.tripod_strokes == (4,)
    assert loaded.rule_base.rules.n_rules == 64
    np.testing.assert_array_equal(loaded.garic.asn.params, synth.garic.asn.params)
    # and a checkpoint of the default (86-rule) base is not mistaken for one
    default = save_checkpoint(
        GaitSynthesizer(sim.robot, SynthesizerConfig(), [0]), tmp_path / "d.npz"
    )
    assert load_checkpoint(default).rule_base.rules.n_rules == 86


def test_skipping_starts_draws_what_that_many_sessions_would():
    """skip_starts(n) leaves every robot's next start where n sessions would leave it."""
    sim = Simulator()
    a = GaitSynthesizer(sim.robot, SynthesizerConfig(), [0, 7])
    b = GaitSynthesizer(sim.robot, SynthesizerConfig(), [0, 7])
    train(a, 3, 2)
    b.skip_starts(3)
    rng = np.random.default_rng(0)
    np.testing.assert_array_equal(a.initial_tip_x(sim, 2, rng), b.initial_tip_x(sim, 2, rng))


def test_copies_explore_as_their_robot_from_its_next_starts(tmp_path):
    """copies(k) of an exploring synthesizer: copy e walks as its robot walks alone after
    skip_starts(e), the GMM's noise from the robot's own stream (trained: advanced), so a
    batch of copies is the robot's walks from k starts; the original is not touched."""
    sim = Simulator()
    synth = GaitSynthesizer(sim.robot, SynthesizerConfig(), [3, 5])
    train(synth, 1, 30)  # the exploration streams advance in training
    synth.learn = False
    path = save_checkpoint(synth, tmp_path / "s.npz")
    before = [g.bit_generator.state for g in synth.garic.rngs]
    walked = run(sim, synth.copies(3), 150, batch=6, record=False).final.body_x
    assert [g.bit_generator.state for g in synth.garic.rngs] == before
    for b in range(2):
        for e in range(3):
            one = load_checkpoint(path, learn=False, member=b)  # robot b alone
            one.skip_starts(e)
            assert walked[3 * b + e] == run(sim, one, 150, record=False).final.body_x[0]
    assert len(set(walked.tolist())) == 6  # the starts (and so the walks) differ


def _tripod_with(sim: Simulator, *extra) -> tuple:
    """The fixed tripod's last states after 300 steps of three robots without and with
    the ``extra`` arguments of ``Simulator.step``, asserted equal bit for bit."""
    tripod, twin = FixedGaitController("tripod"), FixedGaitController("tripod")
    a = b = sim.reset(tripod.initial_tip_x(sim, 3, np.random.default_rng(2)))
    tripod.reset(sim, a)
    twin.reset(sim, b)
    for _ in range(300):
        a = sim.step(a, tripod.act(a).modes)
        b = sim.step(b, twin.act(b).modes, None, *extra)
    for name in ("tip", "mode", "contact", "body_x", "cm", "speed"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes()
    return a, b, tripod


def test_a_travel_reserve_keeps_the_body_from_travelling_below_it():
    """Simulator.step's reserve: zeros give the thesis's law bit for bit; a robot with a
    0.1 m reserve moves only in steps that start with Cm above it, keeps a higher mean
    Cm than without, and its batch-mate without a reserve walks as it does alone."""
    sim = Simulator()
    a, _, tripod = _tripod_with(sim, np.zeros(3))
    cfg = SynthesizerConfig(lift="priority")
    pair = GaitSynthesizer(sim.robot, cfg, [3, 4], learn=False, explore=False)
    pair.travel_reserve = np.array([0.1, 0.0])
    held, free = run(sim, pair, 800, batch=2).traces
    alone = run(sim, GaitSynthesizer(sim.robot, cfg, [4], learn=False, explore=False), 800)
    assert free.modes.tobytes() == alone.traces[0].modes.tobytes()
    moving = held.speed > 0
    assert moving.sum() > 400 and np.all(held.cm[moving] > 0.1)
    assert held.cm[300:].mean() > alone.traces[0].cm[300:].mean() + 0.03
    with pytest.raises(ValueError, match="shape"):
        sim.step(a, tripod.act(a).modes, None, np.zeros(2))
    with pytest.raises(ValueError, match=">= 0"):
        sim.step(a, tripod.act(a).modes, None, np.array([0.0, -0.1, 0.0]))


def test_a_gait_stroke_keeps_the_legs_in_its_window():
    """Simulator.step's gait stroke: the full stroke Sd gives the thesis's law bit for
    bit; a synthesizer on a 0.2 m stroke, once every leg has swung, swings no tip past
    AEP' = 0.1 m, moves the body only while its support legs are ahead of PEP' = -0.1 m
    (the state's Cm stays the margin to the PEP), earns a higher stability reward than
    on the full stroke, and leaves a batch-mate on Sd walking as it does alone."""
    sim = Simulator()
    a, b, tripod = _tripod_with(sim, None, np.full(3, sim.robot.stroke))
    assert a.swing_end is None and np.array_equal(b.swing_end, np.full(3, 0.2))
    cfg = SynthesizerConfig(lift="priority", reward="stability")
    pair = GaitSynthesizer(sim.robot, cfg, [3, 4], learn=False, explore=False)
    full = GaitSynthesizer(sim.robot, cfg, [4], learn=False, explore=False)
    assert full.act(sim.reset(np.zeros((1, 6)))).stroke is None  # Sd: the thesis's law
    pair.stroke = np.array([0.2, 0.4])
    short, free = run(sim, pair, 800, batch=2).traces
    alone = run(sim, full, 800).traces[0]
    assert free.modes.tobytes() == alone.modes.tobytes()
    x = short.tip[..., 0]
    swung = np.all(np.cumsum(short.modes == 2, axis=0) > 0, axis=1).argmax()
    assert 0 < swung < 200 and np.all(x[swung:][short.modes[swung:] == 2] <= 0.1 + 1e-9)
    support = (short.modes == -2) | (short.modes == -1)
    ahead = np.where(support[:-1] & short.contact[:-1], x[:-1], np.inf).min(axis=1) > -0.1 - 1e-9
    moving = short.speed[1:] > 0
    assert moving.sum() > 400 and np.all(ahead[moving[: len(ahead)]])
    assert short.cm.max() > 0.1  # Cm measured to the PEP, beyond PEP' - the stroke's window
    assert short.extras["reward"][300:].mean() > alone.extras["reward"][300:].mean()
    for bad in (np.zeros(3), np.full(3, 0.5), np.full(2, 0.2), np.full(3, np.nan)):
        with pytest.raises(ValueError, match="gait stroke"):
            sim.step(a, tripod.act(a).modes, None, None, bad)


def test_a_leg_descending_at_the_end_of_its_gait_stroke_is_waiting():
    """waiting_at_aep: a swing leg descending at 0.1 m waits if its swing ended there (a
    0.1 m AEP', the state's swing_end), not on the full stroke (its AEP is 0.2 m)."""
    from dataclasses import replace

    sim = Simulator()
    state = sim.reset(np.full((2, 6), 0.1))
    mode = state.mode.copy()
    mode[:, 0] = 1
    vel = state.tip_velocity.copy()
    vel[:, 0, 2] = -0.1
    down = replace(state, mode=mode, tip_velocity=vel)
    assert not waiting_at_aep(down, sim.robot).any()
    ended = replace(down, swing_end=np.array([0.1, 0.15]))
    np.testing.assert_array_equal(waiting_at_aep(ended, sim.robot), [True, False])


def test_a_robot_on_a_gait_stroke_stands_up_in_it():
    """initial_tip_x: the full stroke draws in [PEP, AEP]; a 0.2 m stroke scales the same
    draws into [-0.1, 0.1] m; batch-mates keep their own."""
    sim = Simulator()
    a = GaitSynthesizer(sim.robot, SynthesizerConfig(), [7, 8])
    b = GaitSynthesizer(sim.robot, SynthesizerConfig(), [7, 8])
    b.stroke = np.array([0.2, 0.4])
    xa = a.initial_tip_x(sim, 2, np.random.default_rng(0))
    xb = b.initial_tip_x(sim, 2, np.random.default_rng(0))
    np.testing.assert_allclose(xb[0], xa[0] / 2, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(xb[1], xa[1])
    assert np.abs(xb[0]).max() <= 0.1 and np.abs(xa[0]).max() > 0.1


def test_the_rule_base_reads_tip_positions_on_the_gait_stroke():
    """stroke_x stretches each robot's window [PEP', AEP'] onto [PEP, AEP]: the full
    stroke leaves x as it is, a 0.2 m stroke doubles x about the middle, clipped."""
    _, synth = _synth([0, 1])
    x = np.array([[-0.2, -0.1, 0.0, 0.05, 0.1, 0.2]] * 2)
    assert synth.stroke_x(x) is x
    synth.stroke = np.array([0.4, 0.2])
    got = synth.stroke_x(x)
    np.testing.assert_array_equal(got[0], x[0])
    np.testing.assert_allclose(got[1], [-0.2, -0.2, 0.0, 0.1, 0.2, 0.2], rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    ("field", "saved", "old", "bad"),
    [
        # written before the reserve: the thesis's law, zero
        ("travel_reserve", [0.06, 0.0], [0.0, 0.0], ([0.1, -0.1], [0.1])),
        # written before the gait stroke: the full stroke Sd
        ("stroke", [0.2, 0.4], [0.4, 0.4], ([0.2, 0.0], [0.5, 0.4], [0.2])),
    ],
)
def test_checkpoints_keep_what_the_improved_learner_picks(tmp_path, field, saved, old, bad):
    """Checkpoints keep each robot's travel reserve and gait stroke (all robots, or one
    member); old checkpoints without them load with the thesis's value; bad values are
    a one-line FileFormatError naming the field."""
    _, synth = _synth([5, 6])
    setattr(synth, field, np.array(saved))
    path = save_checkpoint(synth, tmp_path / "m.npz")
    np.testing.assert_array_equal(getattr(load_checkpoint(path), field), saved)
    np.testing.assert_array_equal(getattr(load_checkpoint(path, member=0), field), saved[:1])
    raw = dict(np.load(path))
    del raw[field]
    np.savez(tmp_path / "old.npz", **raw)
    np.testing.assert_array_equal(getattr(load_checkpoint(tmp_path / "old.npz"), field), old)
    for values in bad:
        raw[field] = np.array(values)
        np.savez(tmp_path / "bad.npz", **raw)
        with pytest.raises(FileFormatError, match=field):
            load_checkpoint(tmp_path / "bad.npz")


def _same_traces(a, b) -> bool:
    """Every array of two traces' equal bit for bit, their terrains equal."""
    import dataclasses

    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            if x.tobytes() != y.tobytes() or x.dtype != y.dtype:
                return False
        elif isinstance(x, dict):  # the extras (arrays) and the run's configuration
            if x.keys() != y.keys() or any(
                x[k].tobytes() != y[k].tobytes() if isinstance(x[k], np.ndarray) else x[k] != y[k]
                for k in x
            ):
                return False
        elif x != y:
            return False
    return True


def test_walks_over_several_courses_in_one_batch_equal_a_walk_per_course():
    """``Simulator(courses=...)`` walks robot b on course b, and ``tiled`` copies a
    trained synthesizer (learning and exploring as it walks) once per course: the
    traces equal a run per course of a deep copy, bit for bit, fixed gaits (the hole
    search on) and synthesizers alike; a batch of another size is refused."""
    import copy

    from gaitsynth.errors import ConfigError
    from gaitsynth.robot.config import RobotConfig, SimulatorConfig
    from gaitsynth.robot.terrain import generate_rough_terrain

    low = SimulatorConfig(posture="lowered")
    terrains = [generate_rough_terrain(k) for k in (0, 2, 4)]
    one = [run(Simulator(terrain=t, config=low), FixedGaitController("tripod"), 400).traces[0]
           for t in terrains]  # fmt: skip
    many = run(Simulator(courses=tuple(terrains), config=low), FixedGaitController("tripod"),
               400, batch=3).traces  # fmt: skip
    assert all(_same_traces(a, b) for a, b in zip(one, many, strict=True))
    assert [t.terrain for t in many] == terrains
    synth = GaitSynthesizer(RobotConfig(), SynthesizerConfig(), [3, 4])
    train(synth, 1, 100)
    sims = [Simulator(terrain=t, config=low) for t in terrains]
    one = [tr for s in sims for tr in run(s, copy.deepcopy(synth), 300, batch=2).traces]
    both = Simulator(courses=tuple(t for t in terrains for _ in range(2)), config=low)
    many = run(both, synth.tiled(3), 300, batch=6).traces
    assert all(_same_traces(a, b) for a, b in zip(one, many, strict=True))
    assert not _same_traces(one[0], one[2])  # the courses differ, and so do the walks
    with pytest.raises(ConfigError, match="3 courses need as many robots, got 2"):
        run(Simulator(courses=tuple(terrains)), FixedGaitController("tripod"), 10, batch=2)


def test_merged_synthesizers_learn_as_each_batch_alone():
    """``GaitSynthesizer.merged``: robots of other rewards, thresholds and exploration
    scales, learning and exploring, in one batch, each in its own part's state (here
    after a session of its own): a session gives every robot what its part's own batch
    gives, bit for bit. Parts of another lift rule, start or pooled learning are
    refused."""
    from gaitsynth.garic import GaricConfig
    from gaitsynth.robot.config import RobotConfig

    robot = RobotConfig()

    def part(seeds, **kw):
        garic = GaricConfig(alpha=kw.pop("alpha", 0.15))
        synth = GaitSynthesizer(robot, SynthesizerConfig(garic=garic, **kw), seeds)
        train(synth, 1, 60)
        return synth

    kinds = (
        {},
        {"reward": "margin", "swing_threshold": 0.5},
        {"alpha": 0.5, "reward": "stability"},
    )
    alone = [part([1, 2], **kw) for kw in kinds]
    together = GaitSynthesizer.merged([part([1, 2], **kw) for kw in kinds])
    assert list(together.reward_name) == ["speed"] * 2 + ["margin"] * 2 + ["stability"] * 2
    assert list(together.alpha) == [0.15] * 4 + [0.5] * 2
    mine = [r for synth in alone for r in train(synth, 1, 150)]
    ours = train(together, 1, 150)
    assert all(_same_traces(a[0].trace, b[0].trace) for a, b in zip(mine, ours, strict=True))
    assert not _same_traces(mine[0][0].trace, mine[2][0].trace)  # the settings differ
    other_lift = GaitSynthesizer(robot, SynthesizerConfig(lift="priority"), [1])
    with pytest.raises(ValueError, match="share the robot and their config"):
        GaitSynthesizer.merged([alone[0], other_lift])
    tripod = GaitSynthesizer(robot, SynthesizerConfig(), [1], start=TRIPOD)
    with pytest.raises(ValueError, match="share the start"):
        GaitSynthesizer.merged([alone[0], tripod])
    pooled = SynthesizerConfig(garic=GaricConfig(shared=True))
    with pytest.raises(ValueError, match="pool"):
        GaitSynthesizer.merged([GaitSynthesizer(robot, pooled, [1])] * 2)
    with pytest.raises(ValueError, match="these robots' settings differ"):
        save_checkpoint(together, "/nonexistent/model.npz")


def test_rewards_follow_names_changed_in_place():
    """Each robot's reward by its own name, the names' groups kept between steps: a name
    changed in place (the same array) is seen at the next call, each robot's reward is
    the one it names, and all robots back on the config's reward take it unmasked."""
    from gaitsynth.robot.config import RobotConfig
    from gaitsynth.task.rewards import make_reward

    robot = RobotConfig()
    synth = GaitSynthesizer(robot, SynthesizerConfig(), [1, 2, 3])
    sim = Simulator()
    state = sim.reset(synth.initial_tip_x(sim, 3, np.random.default_rng(0)))
    for _ in range(40):
        state = sim.step(state, synth.act(state).modes)
    speed, _ = make_reward("speed")(state, robot)
    margin, _ = make_reward("margin")(state, robot)
    assert not np.array_equal(speed, margin)  # the names matter in this state
    np.testing.assert_array_equal(synth.rewards(state)[0], speed)
    synth.reward_name[1] = "speed-margin"  # in place: room for the longest name
    assert synth.reward_name[1] == "speed-margin"
    synth.reward_name[1] = "margin"  # in place: the same array object
    np.testing.assert_array_equal(synth.rewards(state)[0], [speed[0], margin[1], speed[2]])
    synth.reward_name[:] = ["stability", "speed-margin", "margin"]  # each its own, failures too
    own = [make_reward(n)(state, robot) for n in synth.reward_name]
    r, failure = synth.rewards(state)
    np.testing.assert_array_equal(r, [own[k][0][k] for k in range(3)])
    np.testing.assert_array_equal(failure, [own[k][1][k] for k in range(3)])
    synth.reward_name[:] = "margin"
    np.testing.assert_array_equal(synth.rewards(state)[0], margin)
    synth.reward_name[:] = "speed"
    np.testing.assert_array_equal(synth.rewards(state)[0], speed)


MODES = np.array([-2, -1, 1, 2, 0], np.int8)


@pytest.mark.parametrize("kind", ["scalar", "robot", "row"])
def test_modes_from_task_shares_on_the_thresholds_equal_the_reference(kind):
    """``modes_from_share`` against the NumPy reference (``tests/oracles/synthesizer.py``):
    shares on the thresholds, every mode, thresholds scalar and one per robot ((B, 1) and
    (B,)); a threshold per leg is refused."""
    from oracles import synthesizer as oracle

    rng = np.random.default_rng(3)
    b, n = 40, 6
    mode = rng.choice(MODES, (b, n))
    share = rng.normal(0, 0.2, (b, n))
    on = rng.random((b, n)) < 0.3
    share[on] = rng.choice([0.1, -0.1, 0.2, -0.2], int(on.sum()))  # on the thresholds
    up, down = rng.choice([0.1, 0.2], (b, 1)), -rng.choice([0.1, 0.2], (b, 1))
    t21, t_21 = {"scalar": (0.1, -0.1), "robot": (up, down), "row": (up[:, 0], down[:, 0])}[kind]
    got = modes_from_share(mode, share, t21, t_21)
    want = oracle.modes_from_share(mode, share, up if kind != "scalar" else 0.1,
                                   down if kind != "scalar" else -0.1)  # fmt: skip
    assert got.dtype == np.int8 and np.array_equal(got, want)
    assert set(np.unique(got)) == {-2, -1, 0, 1, 2}
    with pytest.raises(ValueError, match="one per robot"):
        modes_from_share(mode, share, np.full(n, 0.1), np.full(n, -0.1))


def test_gem_inputs_of_a_walked_state_equal_the_reference():
    """``evaluation_inputs`` against the NumPy reference (``tests/oracles/synthesizer.py``)
    on a state walked with random modes (docs/decisions/gem-input.md)."""
    from gaitsynth.synth.inputs import evaluation_inputs
    from oracles import synthesizer as oracle

    sim = Simulator()
    robot = sim.robot
    rng = np.random.default_rng(5)
    state = sim.reset(rng.uniform(robot.pep, robot.aep, (7, robot.n_legs)))
    for _ in range(30):
        state = sim.step(state, rng.choice(np.array([-2, -1, 1, 2]), (7, robot.n_legs)))
    got = evaluation_inputs(state, robot)
    np.testing.assert_allclose(got, oracle.evaluation_inputs(state, robot), rtol=1e-12, atol=0)
    assert got.shape == (7, 8 * robot.n_legs + 1) and np.all(got[:, -1] == 1.0)


def test_counts_are_where_the_recommended_and_applied_modes_differ():
    """The joint lift's applied modes and the outputs whose perturbation changed a mode
    (``GaitSynthesizer.act``'s counts, ``counted_of``): two ``modes_from_share`` and where
    they differ on the legs in the gait."""
    from gaitsynth.task.modes import counted_of

    rng = np.random.default_rng(4)
    b, n = 30, 6
    mode = rng.choice(MODES, (b, n))
    rec, mod = rng.normal(0, 0.2, (b, n)), rng.normal(0, 0.2, (b, n))
    t21, t_21 = rng.choice([0.1, 0.2], b), -rng.choice([0.1, 0.2], b)
    disabled = rng.random((b, n)) < 0.2
    applied = modes_from_share(mode, mod, t21, t_21)
    mask = (modes_from_share(mode, rec, t21, t_21) != applied) & ~disabled
    got_applied, got_mask = counted_of(mode, rec.T.copy().T, mod, t21, t_21, disabled)
    assert np.array_equal(got_applied, applied) and np.array_equal(got_mask, mask)
    assert mask.any() and not mask.all()


def test_memberships_and_gem_inputs_in_one_call():
    """``observed``: the label memberships (phase gated and not) and the GEM's inputs of
    a walked state, lost legs too, as ``leg_memberships_both`` and ``evaluation_inputs``
    give them."""
    from dataclasses import replace

    from gaitsynth.synth.inputs import evaluation_inputs, observed
    from gaitsynth.synth.rules import label_arrays, leg_memberships_both, position_labels

    rng = np.random.default_rng(6)
    sim = Simulator()
    robot = sim.robot
    state = sim.reset(rng.uniform(robot.pep, robot.aep, (5, robot.n_legs)))
    for _ in range(25):
        state = sim.step(state, rng.choice(np.array([-2, -1, 1, 2]), (5, robot.n_legs)))
    state = replace(state, disabled=rng.random((5, robot.n_legs)) < 0.2)
    labels = position_labels(robot)
    x = state.tip[..., 0]
    want = (*leg_memberships_both(labels, x, state.mode, state.disabled),
            evaluation_inputs(state, robot))  # fmt: skip
    got = observed(label_arrays(labels), x, state, robot)
    assert all(np.array_equal(a, b) for a, b in zip(want, got, strict=True))
    assert (want[0] != want[1]).any()  # the phase gate mattered


def test_action_made_is_the_dataclass_and_needs_every_field():
    from gaitsynth.robot.controller import Action

    m = np.zeros((1, 6), np.int8)
    fields = dict(modes=m, task_share=None, extras={"r": np.ones(1)}, search=None,
                  travel_reserve=None, stroke=None, command=None, push=None,
                  relocate=None)  # fmt: skip
    assert Action.made(**fields) == Action(**fields)
    with pytest.raises(TypeError, match="every field"):
        Action.made(modes=m)
