"""Invariants of the kinematic simulator under arbitrary controllers (hypothesis)."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.stability import cog_in_support, support_geometry
from gaitsynth.robot.terrain import flat_terrain, generate_rough_terrain

MODES = np.array([-2, -1, 1, 2], dtype=np.int8)


def _rollout(seed: int, terrain_seed: int | None, events, lift_bias: float, steps: int = 250):
    rng = np.random.default_rng(seed)
    terrain = flat_terrain() if terrain_seed is None else generate_rough_terrain(terrain_seed)
    posture = "normal" if terrain_seed is None else "lowered"
    sim = Simulator(config=SimulatorConfig(posture=posture), terrain=terrain, events=events)
    r = sim.robot
    b = 4
    # start the robots just before the rough part so their feet meet it
    state = sim.reset(rng.uniform(r.pep, r.aep, (b, 6)), body_x=rng.uniform(0, 3, b))
    states = [state]
    for _ in range(steps):
        p = np.array([1 - lift_bias, lift_bias / 2, lift_bias / 4, lift_bias / 4])
        desired = MODES[rng.choice(4, size=(b, 6), p=p / p.sum())]
        search = rng.random((b, 6)) < 0.5  # some legs search when their foot finds no ground
        state = sim.step(state, desired, search)
        states.append(state)
    return sim, states


event_st = st.lists(
    st.builds(
        LegEvent,
        leg=st.sampled_from(["R1", "R2", "R3", "L1", "L2", "L3"]),
        kind=st.sampled_from(["disable", "manipulator"]),
        step=st.integers(0, 200),
    ),
    max_size=2,
).map(tuple)


@settings(max_examples=25, deadline=None)
# found by hypothesis: a leg lost while its foot searched for ground must leave the gait
@example(0, 1, (LegEvent(leg="R1", kind="disable", step=1),), 0.5)
@given(
    st.integers(0, 10_000),
    st.one_of(st.none(), st.integers(0, 30)),
    event_st,
    st.floats(0.05, 0.9),
)
def test_invariants_hold_under_random_controllers(seed, terrain_seed, events, lift_bias):
    sim, states = _rollout(seed, terrain_seed, events, lift_bias)
    r = sim.robot
    for prev, cur in zip(states, states[1:], strict=False):
        tip = cur.tip
        # 1. no tip ever leaves its working space
        assert np.all(tip[..., 0] >= r.pep) and np.all(tip[..., 0] <= r.aep)
        assert np.all(tip[..., 2] >= r.z_bottom) and np.all(tip[..., 2] <= r.z_top)
        assert np.all(tip[..., 1] == 0.0)
        assert set(np.unique(cur.mode)) <= {-2, -1, 0, 1, 2}
        assert np.all((cur.mode == 0) == cur.disabled)
        # 2. the body never moves while Cm <= 0, and never further than Cm
        support = np.isin(cur.mode, (-2, -1)) & prev.contact & ~cur.disabled
        geo = support_geometry(sim.feet_xy(prev.tip), support)
        limited = support | cur.blocked
        km = np.where(limited, prev.tip[..., 0] - r.pep, np.inf).min(axis=1)
        cm = np.minimum(geo.front_margin, km)
        dx = cur.body_x - prev.body_x
        assert np.all(dx >= 0)
        assert np.all(dx[cm <= 0] == 0)
        assert np.all(dx <= np.maximum(cm, 0) + 1e-12)
        # 3. supporting feet do not slip: world position fixed
        w_prev = sim.world_x(prev.tip[..., 0], prev.body_x)
        w_cur = sim.world_x(tip[..., 0], cur.body_x)
        np.testing.assert_allclose(w_cur[support], w_prev[support], atol=1e-12)
        np.testing.assert_array_equal(tip[..., 2][support], prev.tip[..., 2][support])
        # 4. no tip in the gait below reachable ground
        g = sim.ground_z(tip[..., 0], cur.body_x)
        in_gait = ~cur.disabled
        assert np.all(tip[..., 2][in_gait] >= np.minimum(g, r.z_bottom)[in_gait] - 1e-12)
        below = in_gait & (g >= r.z_bottom) & (tip[..., 2] < g - 1e-12)
        assert not below.any()
        # 5. a stance leg lifts only if the mode -2 legs alone keep the CoG inside
        lifted = np.isin(prev.mode, (-2, -1)) & (cur.mode == 2) & ~cur.disabled
        rows = lifted.any(axis=1)
        if rows.any():
            sup2 = (cur.mode == -2) & prev.contact
            ok = cog_in_support(sim.feet_xy(prev.tip), sup2)
            assert np.all(ok[rows])


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.05, 0.9))
def test_the_legs_mean_tip_x_never_falls_on_flat_ground(seed, lift_bias):
    """Eq. 3.39: the stance tips give back what the swing tips take, less when Cm stops
    the body, so the sum of the tips' x can rise but never fall (what sets the stroke a
    robot can reach; fig5_2's report relies on it)."""
    _, states = _rollout(seed, None, (), lift_bias)
    sums = np.array([s.tip[..., 0].sum(axis=1) for s in states])  # (T + 1, B)
    assert np.all(np.diff(sums, axis=0) >= -1e-12)


def test_the_legs_mean_tip_x_rises_where_cm_stops_the_body():
    """The property above is not empty: on a walking controller the sum does rise (Cm
    stops the body while swing tips advance). Not under every random controller: one that
    asks nearly every leg to lift (lift_bias 0.89, seed 90) never passes the lift check,
    and no tip moves at all in 250 steps."""
    for lift_bias, rises in ((0.5, True), (0.890625, False)):
        _, states = _rollout(90, None, (), lift_bias)
        sums = np.array([s.tip[..., 0].sum(axis=1) for s in states])
        assert np.any(np.diff(sums, axis=0) > 1e-6) == rises


def test_same_inputs_same_states_bit_for_bit():
    _, a = _rollout(3, 4, (), 0.4)
    _, b = _rollout(3, 4, (), 0.4)
    for s, t in zip(a, b, strict=True):
        assert s.tip.tobytes() == t.tip.tobytes()
        assert s.body_x.tobytes() == t.body_x.tobytes()
        assert s.mode.tobytes() == t.mode.tobytes()


def test_elevator_reflex_lifts_a_descending_tip_blocked_by_higher_ground():
    """A descending tip that ran into a wall (the far side of a hole, a bump) rises over
    it; without the reflex it keeps pressing down against the wall."""
    from dataclasses import replace

    for reflex, expect in ((True, 2), (False, 1)):
        sim = Simulator(config=SimulatorConfig(elevator_reflex=reflex))
        state = sim.reset(np.full((1, 6), 0.1))
        mode = np.array([[1, 1, -2, -2, -2, -2]], dtype=np.int8)
        contact = np.array([[False, False, True, True, True, True]])
        blocked = np.array([[True, False, False, False, False, False]])
        state = replace(state, mode=mode, contact=contact, blocked=blocked)
        new = sim.step(state, np.array([[1, 1, -2, -2, -2, -2]])).mode
        assert new[0, 0] == expect  # the blocked one
        assert new[0, 1] == 1  # an unblocked descending tip goes on descending
