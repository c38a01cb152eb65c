"""The commanded Gymnasium environment (gaitsynth/HexapodCommand-v0;
docs/decisions/gym-command.md): the env checker, the command in the observation, the
tracking reward ranking a walk that follows the command above a straight one, the
straight command as the thesis's env to the bit, seeding bit for bit and bad input."""

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import gaitsynth  # noqa: E402, F401  (registers the environments)
from gaitsynth.envs import (  # noqa: E402
    COMMAND_ENV_ID,
    HexapodCommandEnv,
    HexapodCommandEnvConfig,
    HexapodCommandVectorEnv,
    HexapodGaitEnv,
)
from gaitsynth.envs.hexapod import body_velocity, tracking_reward  # noqa: E402
from gaitsynth.errors import ConfigError  # noqa: E402
from gaitsynth.gaits import FixedGaitController  # noqa: E402
from gaitsynth.robot.config import RobotConfig  # noqa: E402
from gaitsynth.robot.simulator import Simulator  # noqa: E402

RHO = RobotConfig().swing_speed
TRIPOD = np.array([-2.0, 2.0, -2.0, 2.0, -2.0, 2.0], np.float32)  # R1 R2 R3 L1 L2 L3
SIDEWAYS, TURNING = (0.0, 0.05, 0.0), (0.05, 0.0, 0.1)


def _swap(t: int) -> np.ndarray:
    """The alternating tripods, swapped every 20 steps (the README's walk)."""
    return TRIPOD * (1 if t // 20 % 2 else -1)


def _rollout(env, seed: int, actions, options=None) -> tuple:
    obs, info = env.reset(seed=seed, options=options)
    out_obs, out_r, infos = [obs], [], [info]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out_obs.append(obs)
        out_r.append(r)
        infos.append(info)
    return np.array(out_obs), np.array(out_r), infos


def test_the_command_env_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the [-2, 2] task-share range is the thesis's
        check_env(HexapodCommandEnv(max_steps=50), skip_render_check=True)
        check_env(gym.make(COMMAND_ENV_ID, max_steps=50).unwrapped, skip_render_check=True)


def test_the_observation_holds_the_drawn_or_fixed_command():
    env = gym.make(COMMAND_ENV_ID, max_steps=50)
    assert env.observation_space.shape == (54,)
    seen = []
    for seed in range(6):
        obs, info = env.reset(seed=seed)
        cmd = np.array(info["command"])
        lo, hi = np.array(env.unwrapped.core.config.command_range).T
        assert np.all((cmd >= lo) & (cmd <= hi))
        scale = env.unwrapped.core.scale
        assert np.allclose(obs[48:51], cmd / scale, atol=1e-7)  # float32 of the command
        assert not np.any(obs[51:])  # no step measured yet
        seen.append(cmd)
    assert len({tuple(c) for c in seen}) == 6  # drawn per episode
    fixed = gym.make(COMMAND_ENV_ID, command=SIDEWAYS, max_steps=50)
    obs, info = fixed.reset(seed=0)
    assert info["command"] == SIDEWAYS and obs[49] == np.float32(0.05 / RHO)
    obs, _ = fixed.reset(seed=0, options={"command": (0.0, 0.0, 0.1)})
    assert fixed.unwrapped.core.command.tolist() == [[0.0, 0.0, 0.1]] and obs[50] > 0
    measured = np.array([fixed.step(_swap(t))[0][51:] for t in range(40)])
    assert measured[:, 2].max() > 0 and np.abs(measured[:, 0]).max() < 1e-6  # the turn


@pytest.mark.parametrize(
    "command", [SIDEWAYS, (0.0, -0.05, 0.0), TURNING, (0.05, 0.0, -0.1), (0.0, 0.0, 0.15)]
)
def test_tracking_ranks_the_commanded_walk_above_the_straight_one(command):
    """The tripod with ``.command`` set earns a higher mean tracking reward against a
    sideways or turning command than the tripod walking straight ahead."""
    cmd = np.array([command])
    means = []
    for ctrl_cmd in (np.array(command), None):
        sim = Simulator()
        ctrl = FixedGaitController("tripod", command=ctrl_cmd)
        state = sim.reset(ctrl.initial_tip_x(sim, 1, np.random.default_rng(0)))
        ctrl.reset(sim, state)
        r = []
        for _ in range(400):
            act = ctrl.act(state)
            nxt = sim.step(state, act.modes, act.search, command=act.command)
            r.append(tracking_reward(body_velocity(state, nxt, sim.config.dt), cmd)[0])
            state = nxt
        means.append(np.mean(r))
    assert means[0] > means[1] + 0.2, means


@pytest.mark.parametrize("command", [SIDEWAYS, TURNING])
def test_in_the_env_walking_earns_more_tracking_than_standing(command):
    env = HexapodCommandEnv(command=command, max_steps=400)
    walk = _rollout(env, 0, [_swap(t) for t in range(300)])[1]
    stand = _rollout(env, 0, [np.full(6, -2.0, np.float32)] * 300)[1]
    assert walk.mean() > stand.mean() + 0.2 and np.all((walk >= 0) & (walk <= 1))


def test_the_straight_command_with_a_thesis_reward_is_the_thesis_env_to_the_bit():
    acts = np.random.default_rng(1).uniform(-2, 2, (200, 6)).astype(np.float32)
    plain = _rollout(HexapodGaitEnv(max_steps=500), 3, acts)
    cmd = _rollout(HexapodCommandEnv(command=(RHO, 0.0, 0.0), reward="speed", max_steps=500),
                   3, acts)  # fmt: skip
    assert plain[0].tobytes() == cmd[0][:, :48].tobytes()
    assert plain[1].tobytes() == cmd[1].tobytes()
    assert [i["body_x"] for i in plain[2]] == [i["body_x"] for i in cmd[2]]


def test_same_seed_same_bits_and_the_vector_env_equals_single_envs():
    acts = np.random.default_rng(2).uniform(-2, 2, (120, 3, 6)).astype(np.float32)
    a = _rollout(HexapodCommandEnv(max_steps=500), 5, acts[:, 0])
    b = _rollout(HexapodCommandEnv(max_steps=500), 5, acts[:, 0])
    c = _rollout(HexapodCommandEnv(max_steps=500), 6, acts[:, 0])
    assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()
    assert a[2][0]["command"] != c[2][0]["command"]
    venv = HexapodCommandVectorEnv(num_envs=3, max_steps=500)
    obs, _ = venv.reset(seed=5)
    v_obs, v_r = [obs], []
    for act in acts:
        obs, r, *_ = venv.step(act)
        v_obs.append(obs)
        v_r.append(r)
    v_obs, v_r = np.array(v_obs), np.array(v_r)
    for k in range(3):
        s_obs, s_r, _ = _rollout(HexapodCommandEnv(max_steps=500), 5 + k, acts[:, k])
        assert v_obs[:, k].tobytes() == s_obs.tobytes() and v_r[:, k].tobytes() == s_r.tobytes()


def test_the_vector_env_draws_a_new_command_at_each_start():
    venv = HexapodCommandVectorEnv(num_envs=2, max_steps=5)
    _, _ = venv.reset(seed=0)
    first = venv.core.command.copy()
    for _ in range(6):
        obs, r, term, trunc, info = venv.step(venv.action_space.sample())
    assert not np.array_equal(info["command"], first) and np.all(r == 0)
    assert np.allclose(obs[:, 48:51], info["command"] / venv.core.scale, atol=1e-7)


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"command": (0.3, 0.0, 0.0)}, "beyond reach"),
        ({"command_range": ((0.0, 0.1), (0.0, 0.0), (0.0, 0.5))}, "beyond reach"),
        ({"command_range": ((0.1, 0.0), (0.0, 0.0), (0.0, 0.0))}, "low must be <="),
        ({"command": (float("nan"), 0.0, 0.0)}, "command"),
        ({"reward": "fast"}, "unknown reward"),
        ({"tracking_sigma": 0.0}, "tracking_sigma"),
    ],
)
def test_bad_command_settings_are_one_line_errors(settings, match):
    with pytest.raises(ConfigError, match=match) as err:
        HexapodCommandEnv(**settings)
    assert "\n" not in str(err.value)


def test_bad_reset_options_are_refused_and_the_thesis_env_has_no_tracking():
    env = HexapodCommandEnv()
    with pytest.raises(ConfigError, match="beyond reach"):
        env.reset(seed=0, options={"command": (0.0, 0.0, 1.0)})
    with pytest.raises(ConfigError, match="unknown reset options"):
        env.reset(seed=0, options={"speed": 1})
    with pytest.raises(ConfigError, match="unknown reward"):
        HexapodGaitEnv(reward="tracking")
    with pytest.raises(ConfigError, match="command"):
        HexapodGaitEnv(command=SIDEWAYS)
    with pytest.raises(ConfigError, match="HexapodEnvConfig"):
        HexapodGaitEnv(config=HexapodCommandEnvConfig())
