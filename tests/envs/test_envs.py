"""The Gymnasium environments: the env checker, registration, seeding bit for bit, the
vector env against single envs, autoreset, rendering and bad input."""

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import gaitsynth  # noqa: E402, F401  (registers gaitsynth/Hexapod-v0)
from gaitsynth.envs import ENV_ID, HexapodGaitEnv, HexapodVectorEnv  # noqa: E402
from gaitsynth.errors import ConfigError  # noqa: E402
from gaitsynth.robot.simulator import LegEvent  # noqa: E402


def _actions(seed: int, steps: int, batch: int = 1) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-2, 2, (steps, batch, 6)).astype(np.float32)


def test_the_env_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the [-2, 2] task-share range is the thesis's
        check_env(HexapodGaitEnv(max_steps=50), skip_render_check=True)


def test_make_finds_the_registered_id_and_the_module_form():
    for name in (ENV_ID, "gaitsynth:" + ENV_ID):
        env = gym.make(name, reward="margin", max_steps=20)
        obs, _ = env.reset(seed=0)
        assert obs.shape == (48,) and env.observation_space.contains(obs)
        assert env.unwrapped.core.reward_name == "margin"


def _rollout(env: HexapodGaitEnv, seed: int, actions: np.ndarray) -> tuple:
    obs, _ = env.reset(seed=seed)
    out_obs, out_r = [obs], []
    for a in actions:
        obs, r, term, trunc, info = env.step(a[0])
        out_obs.append(obs)
        out_r.append(r)
    return np.array(out_obs), np.array(out_r)


def test_same_seed_same_episode_bit_for_bit_and_a_walk_earns_reward():
    acts = _actions(1, 200)
    a = _rollout(HexapodGaitEnv(max_steps=500), 3, acts)
    b = _rollout(HexapodGaitEnv(max_steps=500), 3, acts)
    c = _rollout(HexapodGaitEnv(max_steps=500), 4, acts)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])
    assert np.all((a[1] >= -1) & (a[1] <= 1.0 + 1e-9))


def test_the_vector_env_equals_single_envs_robot_by_robot():
    steps, batch = 120, 4
    acts = _actions(2, steps, batch)
    venv = HexapodVectorEnv(num_envs=batch, max_steps=1000)
    obs, _ = venv.reset(seed=10)
    v_obs, v_r = [obs], []
    for a in acts:
        obs, r, term, trunc, _ = venv.step(a)
        v_obs.append(obs)
        v_r.append(r)
    v_obs, v_r = np.array(v_obs), np.array(v_r)
    for b in range(batch):
        s_obs, s_r = _rollout(HexapodGaitEnv(max_steps=1000), 10 + b, acts[:, b : b + 1])
        assert np.array_equal(v_obs[:, b], s_obs) and np.array_equal(v_r[:, b], s_r)


def test_the_vector_env_resets_each_robot_the_step_after_its_episode_ends():
    venv = HexapodVectorEnv(num_envs=3, max_steps=5)
    obs0, _ = venv.reset(seed=0)
    for _ in range(5):
        obs, r, term, trunc, _ = venv.step(venv.action_space.sample())
    assert trunc.all() and not term.any()
    obs, r, term, trunc, _ = venv.step(venv.action_space.sample())
    assert np.all(r == 0) and not trunc.any()
    assert not np.array_equal(obs, obs0)  # new starts, drawn from the robots' streams
    assert venv.observation_space.contains(obs)


def test_rgb_array_rendering_draws_the_robot():
    env = HexapodGaitEnv(max_steps=20, render_mode="rgb_array")
    env.reset(seed=0)
    for a in _actions(0, 5)[:, 0]:
        env.step(a)
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (480, 640, 3) and img.std() > 0


def test_bad_settings_and_actions_are_refused():
    with pytest.raises(ConfigError, match="unknown reward"):
        HexapodGaitEnv(reward="fast")
    with pytest.raises(ConfigError, match="max_steps"):
        HexapodGaitEnv(max_steps=0)
    with pytest.raises(ConfigError, match="step 0"):
        HexapodVectorEnv(num_envs=2, events=[LegEvent(leg="R1", step=10)])
    env = HexapodGaitEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(6, np.nan, np.float32))


def test_the_readme_gymnasium_example_runs(capsys):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    section = text[text.index("### Use it from Gymnasium") :]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
    first, second = capsys.readouterr().out.strip().splitlines()
    assert float(first.split(" m,")[0]) > 0.5  # the alternating tripods walk
    assert second == "(64, 48) (64,)"


def test_same_step_autoreset_returns_the_new_start_and_the_final_observation():
    nxt = HexapodVectorEnv(num_envs=2, max_steps=4)
    same = HexapodVectorEnv(num_envs=2, max_steps=4, autoreset_mode="SameStep")
    acts = _actions(5, 6, 2)
    nxt.reset(seed=1)
    same.reset(seed=1)
    for k in range(4):
        o1, r1, _, t1, _ = nxt.step(acts[k])
        o2, r2, _, t2, info = same.step(acts[k])
        assert np.array_equal(r1, r2) and np.array_equal(t1, t2)
    assert t2.all() and info["_final_obs"].all() and np.array_equal(info["final_obs"], o1)
    o1, _, _, _, _ = nxt.step(acts[4])  # next-step: now the new start
    assert np.array_equal(o1, o2)
