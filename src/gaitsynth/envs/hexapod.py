"""The hexapod as Gymnasium environments: one robot (``HexapodGaitEnv``,
``gaitsynth/Hexapod-v0``) and B robots in one NumPy step (``HexapodVectorEnv``).

Action: the six task shares M in [-2, 2] (the synthesizer's output, section 3.2.2),
turned into operation modes by the thesis's thresholds T(2,1), T(-2,-1); the
simulator's physical checks have the last word, as for the synthesizer.  Observation
(8 per leg, float32 in [-1, 1]): tip x scaled to the stroke ([PEP, AEP] -> [-1, 1]), tip z
scaled to the vertical range, a one-hot of the four modes (-2, -1, 2, 1), foot contact,
and the last task share / 2.  Reward: a ``task.rewards`` plug-in (speed, margin,
speed-margin, stability; -1 on a failure step).  An episode ends (terminated) when the
body passes the course's end and is truncated after ``max_steps`` steps.  Each reset
starts from random tip positions in [PEP, AEP], every leg supporting (thesis 5.1).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from pydantic import BaseModel, Field, model_validator

from gaitsynth.errors import MAX_STEPS, STRICT, ConfigError
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.simulator import HexapodState, LegEvent, Simulator
from gaitsynth.robot.terrain import Terrain, flat_terrain, generate_rough_terrain
from gaitsynth.robot.travel import command_plan, stroke_positions
from gaitsynth.task.modes import modes_from_share
from gaitsynth.task.rewards import REWARD_NAMES, make_reward
from gaitsynth.trace import Recorder

OBS_PER_LEG = 8
MODES = (-2, -1, 2, 1)
#: the commanded env's own reward: how closely the body follows the command
TRACKING = "tracking"


def course(terrain: str | int | Terrain | Path) -> Terrain:
    """A course from ``"flat"``, a rough-course seed (int), a TOML file or a Terrain."""
    if isinstance(terrain, Terrain):
        return terrain
    if isinstance(terrain, bool):
        raise ConfigError("terrain must be 'flat', a rough-course seed, a file or a Terrain")
    if isinstance(terrain, int):
        return generate_rough_terrain(terrain)
    if str(terrain) == "flat":
        return flat_terrain()
    return Terrain.load(terrain)


class HexapodEnvConfig(BaseModel):
    """Settings of both environments (keyword arguments of the env classes and of
    ``gymnasium.make``)."""

    model_config = STRICT

    reward: str = Field("speed", description="speed, margin, speed-margin or stability")
    terrain: str | int | Terrain = Field(
        "flat", description="'flat', a rough-course seed, a terrain file (TOML) or a Terrain"
    )
    events: tuple[LegEvent, ...] = Field((), description="legs lost or held as manipulators")
    posture: str = Field("normal", description="body height: normal or lowered")
    max_steps: int = Field(1000, ge=1, le=MAX_STEPS, description="episode length, steps")
    robot: RobotConfig = Field(default_factory=RobotConfig)
    swing_threshold: float = Field(0.1, ge=-2, le=2, description="T(2,1)")
    stance_threshold: float = Field(-0.1, ge=-2, le=2, description="T(-2,-1)")

    @model_validator(mode="after")
    def _check(self) -> HexapodEnvConfig:
        self._check_reward()
        if not self.stance_threshold < self.swing_threshold:
            raise ValueError("stance_threshold must be below swing_threshold")
        return self

    def _check_reward(self) -> None:
        make_reward(self.reward)  # raises on an unknown name


def env_config(
    config: HexapodEnvConfig | None,
    kwargs: dict[str, Any],
    kind: type[HexapodEnvConfig] = HexapodEnvConfig,
) -> HexapodEnvConfig:
    """``config``, or a ``kind`` built from keyword arguments; ConfigError naming the
    field."""
    from pydantic import ValidationError

    from gaitsynth.robot.config import format_validation_error

    if config is not None and kwargs:
        raise ConfigError("give either config or keyword settings, not both")
    if config is not None and type(config) is not kind:  # a subclass's fields would be lost
        raise ConfigError(f"config must be a {kind.__name__}, got {type(config).__name__}")
    try:
        return config or kind(**kwargs)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc)) from None


def observation(
    state: HexapodState, share: np.ndarray, robot: RobotConfig, tip_x: np.ndarray | None = None
) -> np.ndarray:
    """(B, 8 n) float32 in [-1, 1]: tip x over the stroke, tip z over Rz, the modes
    (-2, -1, 2, 1) one-hot, contact, and the last task shares / 2, leg by leg.  ``tip_x``
    (B, n), m: the tips' positions along their strokes in place of their leg-frame x."""
    r = robot
    tip_x = state.tip[..., 0] if tip_x is None else tip_x
    x = (tip_x - (r.aep + r.pep) / 2) / (r.stroke / 2)
    z = state.tip[..., 2] / r.z_top
    onehot = [(state.mode == m).astype(float) for m in MODES]
    feats = [x, z, *onehot, state.contact.astype(float), share / 2.0]
    obs = np.stack(feats, axis=-1).reshape(state.batch, -1)
    return np.clip(obs, -1.0, 1.0).astype(np.float32)


class _Core:
    """What both environments share: the batched simulator, the reward, observations."""

    def __init__(self, batch: int, cfg: HexapodEnvConfig) -> None:
        self.config = cfg
        self.robot = cfg.robot
        self.sim = Simulator(
            robot=self.robot,
            config=SimulatorConfig(posture=cfg.posture),  # type: ignore[arg-type]
            terrain=course(cfg.terrain),
            events=cfg.events,
        )
        self.reward_name = cfg.reward
        # the commanded env's tracking reward is its own (_CommandCore.score)
        self.reward = make_reward("speed" if cfg.reward == TRACKING else cfg.reward)
        self.max_steps = cfg.max_steps
        self.t21, self.t_21 = cfg.swing_threshold, cfg.stance_threshold
        n = self.robot.n_legs
        self.batch = batch
        self.observation_space = spaces.Box(-1.0, 1.0, (OBS_PER_LEG * n,), np.float32)
        self.action_space = spaces.Box(-2.0, 2.0, (n,), np.float32)
        self.search = np.full((batch, n), self.sim.terrain.has_pits)

    def start(
        self, rngs: list[np.random.Generator], rows: np.ndarray | None = None
    ) -> HexapodState:
        """Fresh starts for the robots ``rows`` (indices; None: all), one per stream."""
        r = self.robot
        tip_x = np.stack([g.uniform(r.pep, r.aep, r.n_legs) for g in rngs])
        return self.sim.reset(tip_x)

    def observe(self, state: HexapodState, share: np.ndarray) -> np.ndarray:
        return observation(state, share, self.robot)

    def extra_info(self) -> dict[str, Any]:
        """The vector env's info beyond speed, Cm and failure: none here."""
        return {}

    def advance(self, state: HexapodState, action: np.ndarray) -> tuple:
        share = np.clip(np.asarray(action, dtype=float).reshape(self.batch, -1), -2.0, 2.0)
        if not np.all(np.isfinite(share)):
            raise ValueError("the action (task shares) must be finite")
        modes = modes_from_share(state.mode, share, self.t21, self.t_21)
        before = state
        state = self.sim.step(state, modes, self.search, command=self.step_command())
        r, failure = self.score(before, state)
        done = state.body_x >= self.sim.terrain.length
        return state, share, r, failure, done

    def step_command(self) -> np.ndarray | None:
        """The body velocity command the simulator takes (None: the thesis's walk)."""
        return None

    def score(self, before: HexapodState, state: HexapodState) -> tuple[np.ndarray, np.ndarray]:
        """(r, failure) (B,) each of the step from ``before`` to ``state``."""
        return self.reward(state, self.robot)


class HexapodGaitEnv(gym.Env):
    """One hexapod walking straight ahead; the agent gives each leg's task share.

    Settings: a ``HexapodEnvConfig`` or its fields as keyword arguments (reward,
    terrain, events, posture, max_steps, robot, thresholds)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}
    _config_kind: type[HexapodEnvConfig] = HexapodEnvConfig
    _core_kind: type[_Core] = _Core

    def __init__(
        self,
        config: HexapodEnvConfig | None = None,
        render_mode: str | None = None,
        **settings: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.core = self._core_kind(1, env_config(config, settings, self._config_kind))
        self.observation_space = self.core.observation_space
        self.action_space = self.core.action_space
        self.render_mode = render_mode
        self._state: HexapodState | None = None
        self._steps = 0
        self._rec: Recorder | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._state = self.core.start([self.np_random])
        self._steps = 0
        share = np.zeros((1, self.core.robot.n_legs))
        if self.render_mode == "rgb_array":
            self._rec = Recorder(self._state, self.core.max_steps)
        return self.core.observe(self._state, share)[0], self._info(self._state)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        state, share, r, failure, done = self.core.advance(self._state, action)
        self._state = state
        self._steps += 1
        if self._rec is not None and self._steps <= self.core.max_steps:
            self._rec.record(state, share)
        info = {**self._info(state), "failure": bool(failure[0])}
        truncated = self._steps >= self.core.max_steps and not bool(done[0])
        return self.core.observe(state, share)[0], float(r[0]), bool(done[0]), truncated, info

    def _info(self, state: HexapodState) -> dict[str, Any]:
        return {
            "body_x": float(state.body_x[0]),
            "speed": float(state.speed[0]),
            "cm": float(state.cm[0]),
        }

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """The robot now, drawn by the replay renderer (viz.render), as RGB (H, W, 3)."""
        if self.render_mode != "rgb_array" or self._rec is None:
            return None
        from gaitsynth.viz.render.scene import Scene
        from gaitsynth.viz.render.video import VideoRenderer

        if self._rec.rows_recorded == 0:
            return np.zeros((480, 640, 3), np.uint8)
        sim = self.core.sim
        config = {
            "robot": sim.robot.model_dump(mode="json"),
            "simulator": sim.config.model_dump(mode="json"),
            "controller": "env",
        }
        tr = self._rec.trace(0, sim.robot, sim.config.dt, sim.terrain, config)
        renderer = VideoRenderer(Scene(tr), size=(640, 480))
        return renderer.draw(tr.steps - 1)


class HexapodVectorEnv(VectorEnv):
    """B hexapods in one NumPy step of the batched simulator, each reset on its own
    when its episode ends: next-step autoreset (default; the step after a done returns
    the new start, with reward 0) or same-step (the done step returns the new start;
    ``info["final_obs"]`` holds the last observation, masked by ``info["_final_obs"]``).
    Robot b of ``reset(seed=s)`` is seeded by s + b."""

    _config_kind: type[HexapodEnvConfig] = HexapodEnvConfig
    _core_kind: type[_Core] = _Core

    def __init__(
        self,
        num_envs: int = 8,
        config: HexapodEnvConfig | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **settings: Any,
    ) -> None:
        if not 1 <= num_envs <= 10**5:
            raise ConfigError(f"num_envs must be in 1..100000, got {num_envs}")
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ConfigError(f"autoreset_mode must be next-step or same-step, got {mode}")
        self.metadata = {"autoreset_mode": mode}
        cfg = env_config(config, settings, self._config_kind)
        if any(ev.step != 0 for ev in cfg.events):
            raise ConfigError(
                "the vector environment takes leg events from the start only (step 0): its "
                "robots reset on their own, and a later event would strike them all at once"
            )
        self.core = self._core_kind(num_envs, cfg)
        self.num_envs = num_envs
        self.single_observation_space = self.core.observation_space
        self.single_action_space = self.core.action_space
        self.observation_space = gym.vector.utils.batch_space(
            self.single_observation_space, num_envs
        )
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self._rngs = [np.random.default_rng(b) for b in range(num_envs)]
        self._state: HexapodState | None = None
        self._share = np.zeros((num_envs, self.core.robot.n_legs))
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._needs_reset = np.zeros(num_envs, bool)

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None:
            seeds = [seed + b for b in range(self.num_envs)] if isinstance(seed, int) else seed
            if len(seeds) != self.num_envs:
                raise ValueError(f"need {self.num_envs} seeds, got {len(seeds)}")
            self._rngs = [np.random.default_rng(s) for s in seeds]
        self._state = self.core.start(self._rngs)
        self._share[:] = 0.0
        self._steps[:] = 0
        self._needs_reset[:] = False
        return self.core.observe(self._state, self._share), {}

    def step(self, actions: np.ndarray) -> tuple:
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        state, share, r, failure, done = self.core.advance(self._state, actions)
        self._steps += 1
        truncated = (self._steps >= self.core.max_steps) & ~done
        r = np.asarray(r, dtype=float)
        # robots whose last step ended their episode start again instead (next-step mode)
        again = self._needs_reset
        if again.any():
            rows = np.flatnonzero(again)
            fresh = self.core.start([self._rngs[b] for b in rows], rows)
            state = _replace_rows(state, again, fresh)
            share = np.where(again[:, None], 0.0, share)
            r = np.where(again, 0.0, r)
            done = done & ~again
            truncated = truncated & ~again
            self._steps[again] = 0
        info: dict[str, Any] = {
            "speed": state.speed.copy(),
            "cm": state.cm.copy(),
            "failure": failure & ~again,
            **self.core.extra_info(),
        }
        obs = self.core.observe(state, share)
        ended = done | truncated
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP and ended.any():
            info["final_obs"], info["_final_obs"] = obs, ended.copy()
            rows = np.flatnonzero(ended)
            fresh = self.core.start([self._rngs[b] for b in rows], rows)
            state = _replace_rows(state, ended, fresh)
            share = np.where(ended[:, None], 0.0, share)
            self._steps[ended] = 0
            obs = self.core.observe(state, share)
            ended = np.zeros_like(ended)
        self._state, self._share = state, share
        self._needs_reset = ended
        return obs, r, done, truncated, info


def _replace_rows(state: HexapodState, rows: np.ndarray, fresh: HexapodState) -> HexapodState:
    """``state`` with its robots ``rows`` replaced by the robots of ``fresh`` (in order);
    a search under way (``search``, ``search_x``) is cleared for the replaced robots."""
    from dataclasses import fields, replace

    idx = np.flatnonzero(rows)
    out: dict[str, Any] = {}
    for f in fields(state):
        a, b = getattr(state, f.name), getattr(fresh, f.name)
        if f.name == "step" or a is None and b is None:
            continue
        if a is None:  # only the fresh robots search: none of the others does
            a = np.zeros((state.batch, *b.shape[1:]), dtype=b.dtype)
        a = a.copy()
        a[idx] = 0 if b is None else b
        out[f.name] = a
    return replace(state, **out)


# ----- the commanded environment (docs/decisions/gym-command.md) ----------------------------
Range = tuple[float, float]


class HexapodCommandEnvConfig(HexapodEnvConfig):
    """Settings of the commanded environments (``gaitsynth/HexapodCommand-v0``): those of
    ``HexapodEnvConfig`` and the body velocity command (vx, vy m/s, yaw rate rad/s, body
    frame), fixed or drawn per episode, and the tracking reward's scales."""

    reward: str = Field(
        TRACKING, description="tracking, or a thesis reward: speed, margin, speed-margin, stability"
    )
    command: tuple[float, float, float] | None = Field(
        None, description="a fixed command (vx, vy, yaw rate); None: drawn from command_range"
    )
    command_range: tuple[Range, Range, Range] = Field(
        ((0.0, 0.1), (-0.05, 0.05), (-0.1, 0.1)),
        description="(low, high) of vx m/s, vy m/s, yaw rate rad/s, drawn uniformly per episode",
    )
    tracking_sigma: float = Field(0.05, gt=0, le=1, description="planar velocity scale, m/s")
    yaw_sigma: float = Field(0.1, gt=0, le=10, description="yaw rate scale, rad/s")
    yaw_weight: float = Field(0.5, ge=0, le=10, description="the yaw rate term's weight")

    @model_validator(mode="after")
    def _check_command(self) -> HexapodCommandEnvConfig:
        if any(lo > hi for lo, hi in self.command_range):
            raise ValueError("command_range: each low must be <= its high")
        if self.command is not None:
            command_plan(self.robot, np.array(self.command), 1)  # ConfigError beyond reach
        else:  # a leg's centre speed is convex in the command: its corners bound the box
            lo, hi = np.array(self.command_range).T
            corners = np.array([[(lo, hi)[k >> j & 1][j] for j in range(3)] for k in range(8)])
            command_plan(self.robot, corners, 8)
        return self

    def _check_reward(self) -> None:
        if self.reward != TRACKING and self.reward not in REWARD_NAMES:
            names = ", ".join((TRACKING, *REWARD_NAMES))
            raise ValueError(f"unknown reward {self.reward!r} (expected {names})")


def body_velocity(before: HexapodState, after: HexapodState, dt: float) -> np.ndarray:
    """(B, 3) the body's measured planar motion over one step of ``dt`` s, in the body frame
    at the step's start: vx, vy m/s, yaw rate rad/s (a pose of None reads 0)."""
    zero = np.zeros(before.batch)
    y0 = zero if before.body_y is None else before.body_y
    yaw0 = zero if before.body_yaw is None else before.body_yaw
    y1 = zero if after.body_y is None else after.body_y
    yaw1 = zero if after.body_yaw is None else after.body_yaw
    dx, dy = after.body_x - before.body_x, y1 - y0
    c, s = np.cos(yaw0), np.sin(yaw0)
    return np.stack([(c * dx + s * dy) / dt, (c * dy - s * dx) / dt, (yaw1 - yaw0) / dt], -1)


def tracking_reward(
    velocity: np.ndarray,
    command: np.ndarray,
    sigma: float = 0.05,
    yaw_sigma: float = 0.1,
    yaw_weight: float = 0.5,
) -> np.ndarray:
    """(B,) in [0, 1]: how closely the measured body velocity (B, 3) follows the command
    (B, 3), as legged_gym rewards it: (exp(-|v_xy - c_xy|^2 / sigma^2) + w exp(-(w_z -
    c_z)^2 / yaw_sigma^2)) / (1 + w), sigma m/s, yaw_sigma rad/s."""
    e_xy = np.sum((velocity[:, :2] - command[:, :2]) ** 2, axis=1)
    e_z = (velocity[:, 2] - command[:, 2]) ** 2
    return (np.exp(-e_xy / sigma**2) + yaw_weight * np.exp(-e_z / yaw_sigma**2)) / (1 + yaw_weight)


class _CommandCore(_Core):
    """The batched core under a body velocity command per robot: the command (drawn at each
    start, or fixed) goes to the simulator and into the observation, the tracking reward
    beside the thesis's."""

    def __init__(self, batch: int, cfg: HexapodEnvConfig) -> None:
        super().__init__(batch, cfg)
        assert isinstance(cfg, HexapodCommandEnvConfig)
        r, n = self.robot, self.robot.n_legs
        self.observation_space = spaces.Box(-1.0, 1.0, (OBS_PER_LEG * n + 6,), np.float32)
        radius = float(np.max(np.hypot(*r.foot_xy_offset().T)))
        #: the command and velocity scales of the observation: rho, rho, rho / largest radius
        self.scale = np.array([r.swing_speed, r.swing_speed, r.swing_speed / radius])
        self.command = np.zeros((batch, 3))
        self.direction = np.zeros((batch, n, 2))
        self.ratio = np.ones((batch, n))
        self.velocity = np.zeros((batch, 3))
        self.tracking = np.zeros(batch)
        #: the command of the next start only (``reset(options={"command": ...})``)
        self.next_command: np.ndarray | None = None

    def check(self, command: Any) -> np.ndarray:
        """A command (3,) as floats; ConfigError unless (vx, vy, yaw rate) within reach."""
        command = np.asarray(command, dtype=float)
        if command.shape != (3,):
            raise ConfigError(f"a command (vx, vy, yaw rate) expected, got shape {command.shape}")
        command_plan(self.robot, command, 1)
        return command

    def start(
        self, rngs: list[np.random.Generator], rows: np.ndarray | None = None
    ) -> HexapodState:
        state = super().start(rngs, rows)
        cfg = self.config
        assert isinstance(cfg, HexapodCommandEnvConfig)
        k = len(rngs)
        if self.next_command is not None:
            cmd, self.next_command = np.tile(self.next_command, (k, 1)), None
        elif cfg.command is not None:
            cmd = np.tile(np.array(cfg.command), (k, 1))
        else:  # drawn after the tips, from each robot's own stream
            lo, hi = np.array(cfg.command_range).T
            cmd = np.stack([g.uniform(lo, hi) for g in rngs])
        _, u, ratio, _ = command_plan(self.robot, cmd, k)
        idx = slice(None) if rows is None else rows
        self.command[idx], self.direction[idx], self.ratio[idx] = cmd, u, ratio
        self.velocity[idx], self.tracking[idx] = 0.0, 0.0
        return state

    def step_command(self) -> np.ndarray | None:
        return self.command

    def score(self, before: HexapodState, state: HexapodState) -> tuple[np.ndarray, np.ndarray]:
        cfg = self.config
        assert isinstance(cfg, HexapodCommandEnvConfig)
        self.velocity = body_velocity(before, state, self.sim.config.dt)
        self.tracking = tracking_reward(
            self.velocity, self.command, cfg.tracking_sigma, cfg.yaw_sigma, cfg.yaw_weight
        )
        r, failure = self.reward(state, self.robot)
        return (self.tracking.copy() if cfg.reward == TRACKING else r), failure

    def observe(self, state: HexapodState, share: np.ndarray) -> np.ndarray:
        """(B, 8 n + 6): each leg's features with its tip's position along its own stroke
        (``travel.stroke_positions``) for tip x, then the command and the last step's
        measured body velocity, each over ``scale``."""
        along = stroke_positions(state.tip, self.direction, self.ratio, self.robot)
        legs = observation(state, share, self.robot, along)
        body = np.clip(np.hstack([self.command, self.velocity]) / np.tile(self.scale, 2), -1, 1)
        return np.hstack([legs, body.astype(np.float32)])

    def extra_info(self) -> dict[str, Any]:
        return {
            "command": self.command.copy(),
            "velocity": self.velocity.copy(),
            "tracking": self.tracking.copy(),
        }


class HexapodCommandEnv(HexapodGaitEnv):
    """One hexapod walking in the plane under a body velocity command (vx, vy, yaw rate),
    drawn per episode from ``command_range`` or fixed (``command``; or
    ``reset(options={"command": ...})`` for one episode). Observation: the 8 n leg
    features, each tip's x taken along its own stroke, then the command and the last
    step's measured body velocity (vx / rho, vy / rho, yaw rate / (rho / largest leg
    radius)). Reward: ``tracking`` (``tracking_reward``, default) or a thesis reward;
    ``info["tracking"]`` holds the tracking reward either way."""

    _config_kind = HexapodCommandEnvConfig
    _core_kind = _CommandCore

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        opts = dict(options or {})
        command = opts.pop("command", None)
        if opts:
            raise ConfigError(f"unknown reset options {sorted(opts)} (expected 'command')")
        core = self.core
        assert isinstance(core, _CommandCore)
        core.next_command = None if command is None else core.check(command)
        return super().reset(seed=seed)

    def _info(self, state: HexapodState) -> dict[str, Any]:
        core = self.core
        assert isinstance(core, _CommandCore)
        return {
            **super()._info(state),
            "body_y": 0.0 if state.body_y is None else float(state.body_y[0]),
            "body_yaw": 0.0 if state.body_yaw is None else float(state.body_yaw[0]),
            "command": tuple(float(v) for v in core.command[0]),
            "velocity": tuple(float(v) for v in core.velocity[0]),
            "tracking": float(core.tracking[0]),
        }


class HexapodCommandVectorEnv(HexapodVectorEnv):
    """B commanded hexapods (``HexapodCommandEnv``) in one NumPy step, each drawing its
    command from its own stream at each of its starts; ``info`` adds ``command``,
    ``velocity`` and ``tracking`` (B, ...)."""

    _config_kind = HexapodCommandEnvConfig
    _core_kind = _CommandCore
