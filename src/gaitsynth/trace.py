"""Traces: a run recorded to one compressed ``.npz`` (the thesis's simvars.bsd, made
for other programs to read).

Arrays (T steps, n legs, leg order in ``legs``), row k describing step k:

==================  ============  =====================================================
key                 shape         meaning
==================  ============  =====================================================
legs                (n,) str      leg names, the order of every per-leg axis
dt                  ()            time step, s
t                   (T,)          time at the end of each step, s
body_x              (T,)          body (CoG) world x at the end of the step, m
speed               (T,)          body speed v_B during the step, m/s
cm                  (T,)          critical margin that limited the step (>= 0), m
sm                  (T,)          signed stability margin of the step's support, m
modes               (T, n) int8   operation modes in force during the step (0: out)
contact             (T, n) bool   ground contact at the end of the step
tip                 (T, n, 3)     tip positions in leg frames at the end of the step, m
tip_velocity        (T, n, 3)     tip velocities relative to the body, m/s
joint               (T, n, 3)     joint angles (coxa yaw, femur, tibia pitch), rad
disabled            (T, n) bool   leg out of the gait (lost or manipulator)
blocked             (T, n) bool   swinging tip held by an obstacle
task_share          (T, n)        controller's task share M (NaN for fixed gaits)
tip_initial         (n, 3)        tip positions before the first step, m
mode_initial        (n,) int8     modes before the first step
body_x_initial      ()            body x before the first step, m
extra_<name>        (T,)          controller signals, e.g. extra_reward, extra_r_hat (optional)
body_y              (T,)          body world y at the end of the step, m (optional: planar)
body_yaw            (T,)          body heading from world +x at the end of the step, rad
                                  (optional: planar; absent, both are 0)
path                (P, 2)        the commanded path's polyline in the world, m (optional)
terrain             () str        the terrain as JSON
config              () str        robot, simulator, controller, events, seeds as JSON
format              () str        "gaitsynth-trace/1"
==================  ============  =====================================================
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth.errors import ConfigError, FileFormatError
from gaitsynth.fileio import read_npz, save_npz
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.kinematics import inverse_kinematics
from gaitsynth.robot.simulator import HexapodState, LegEvent
from gaitsynth.robot.terrain import Terrain

FORMAT = "gaitsynth-trace/1"


@dataclass(frozen=True)
class Trace:
    """One robot's run.  ``config`` holds robot, simulator, controller, events, seeds."""

    legs: tuple[str, ...]
    dt: float
    t: np.ndarray
    body_x: np.ndarray
    speed: np.ndarray
    cm: np.ndarray
    sm: np.ndarray
    modes: np.ndarray
    contact: np.ndarray
    tip: np.ndarray
    tip_velocity: np.ndarray
    joint: np.ndarray
    disabled: np.ndarray
    blocked: np.ndarray
    task_share: np.ndarray
    tip_initial: np.ndarray
    mode_initial: np.ndarray
    body_x_initial: float
    terrain: Terrain
    config: dict[str, Any]
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    #: (T,) body world y (m) and heading (rad) of a planar walk (None: 0, straight ahead)
    body_y: np.ndarray | None = None
    body_yaw: np.ndarray | None = None
    #: (P, 2) the commanded path's polyline in the world, m (None: no path)
    path: np.ndarray | None = None

    #: the optional arrays, saved only when given
    OPTIONAL = ("body_y", "body_yaw", "path")

    @property
    def steps(self) -> int:
        return int(self.t.shape[0])

    @property
    def robot(self) -> RobotConfig:
        return RobotConfig.model_validate(self.config["robot"])

    @property
    def simulator(self) -> SimulatorConfig:
        return SimulatorConfig.model_validate(self.config["simulator"])

    @property
    def events(self) -> tuple[LegEvent, ...]:
        return tuple(LegEvent.model_validate(e) for e in self.config.get("events", ()))

    def save(self, path: str | Path) -> Path:
        """Write the trace as one compressed .npz, atomically."""
        arrays: dict[str, np.ndarray] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "terrain":
                arrays["terrain"] = np.array(v.model_dump_json())
            elif f.name == "config":
                arrays["config"] = np.array(json.dumps(v))
            elif f.name == "legs":
                arrays["legs"] = np.array(list(v))
            elif f.name == "extras":
                arrays.update({f"extra_{k}": np.asarray(a) for k, a in v.items()})
            elif f.name in self.OPTIONAL:
                if v is not None:
                    arrays[f.name] = np.asarray(v)
            else:
                arrays[f.name] = np.asarray(v)
        arrays["format"] = np.array(FORMAT)
        return save_npz(path, arrays)

    @classmethod
    def load(cls, path: str | Path) -> Trace:
        """Read a trace; FileFormatError (one line) if missing, truncated or foreign."""
        p = Path(path)
        raw = read_npz(p, "trace")
        fmt = str(raw.get("format", ""))
        if fmt != FORMAT:
            raise FileFormatError(f"trace {p}: format must be {FORMAT!r}, got {fmt!r}")
        names = [f.name for f in fields(cls) if f.name != "extras" and f.name not in cls.OPTIONAL]
        missing = [k for k in names if k not in raw]
        if missing:
            raise FileFormatError(f"trace {p}: missing arrays {', '.join(missing)}")
        kw: dict[str, Any] = {}
        try:
            for k in names:
                v = raw[k]
                if k == "terrain":
                    kw[k] = Terrain.model_validate_json(str(v))
                elif k == "config":
                    kw[k] = json.loads(str(v))
                elif k == "legs":
                    kw[k] = tuple(str(s) for s in v)
                elif k in ("dt", "body_x_initial"):
                    kw[k] = float(v)
                else:
                    kw[k] = v
        except ValueError as exc:
            raise FileFormatError(f"trace {p}: bad content ({exc})") from None
        kw["extras"] = {
            k.removeprefix("extra_"): v for k, v in raw.items() if k.startswith("extra_")
        }
        for k in cls.OPTIONAL:
            if k in raw:
                kw[k] = np.asarray(raw[k], dtype=float)
        tr = cls(**kw)
        tr.check_shapes(str(p))
        tr.check_finite(str(p))
        return tr

    def check_finite(self, source: str) -> None:
        """Every state number finite; task shares and extras finite or NaN (not given);
        Sm finite or -inf (fewer than three feet: no support polygon)."""
        for f in fields(self):
            v = getattr(self, f.name)
            arrays = v.items() if f.name == "extras" else [(f.name, v)]
            for k, a in arrays:
                if not isinstance(a, np.ndarray) or a.dtype.kind != "f":
                    continue
                if f.name in ("task_share", "extras"):
                    bad = np.isinf(a)
                elif f.name == "sm":
                    bad = np.isnan(a) | (a == np.inf)
                else:
                    bad = ~np.isfinite(a)
                if bad.any():
                    raise FileFormatError(f"trace {source}: array {k} has non-finite values")

    def check_shapes(self, source: str) -> None:
        t, n = self.steps, len(self.legs)
        expect = {
            "body_x": (t,),
            "speed": (t,),
            "cm": (t,),
            "sm": (t,),
            "modes": (t, n),
            "contact": (t, n),
            "tip": (t, n, 3),
            "tip_velocity": (t, n, 3),
            "joint": (t, n, 3),
            "disabled": (t, n),
            "blocked": (t, n),
            "task_share": (t, n),
            "tip_initial": (n, 3),
            "mode_initial": (n,),
        }
        expect.update({f"extra_{k}": (t,) for k in self.extras})
        expect.update({k: (t,) for k in ("body_y", "body_yaw") if getattr(self, k) is not None})
        if self.path is not None and (self.path.ndim != 2 or self.path.shape[1] != 2):
            raise FileFormatError(f"trace {source}: array path has shape {self.path.shape}, "
                                  "expected (P, 2)")  # fmt: skip
        for k, shape in expect.items():
            got = np.shape(self.extras[k[6:]] if k.startswith("extra_") else getattr(self, k))
            if got != shape:
                raise FileFormatError(
                    f"trace {source}: array {k} has shape {got}, expected {shape}"
                )


class Recorder:
    """Collects the states of a batch run; ``trace(b)`` gives robot b's Trace."""

    def __init__(self, initial: HexapodState, steps: int) -> None:
        b, n = initial.mode.shape
        self.rows_recorded = 0  #: rows written so far (steps recorded)
        self._initial = initial
        self.body_x = np.empty((steps, b))
        self.speed = np.empty((steps, b))
        self.cm = np.empty((steps, b))
        self.sm = np.empty((steps, b))
        self.modes = np.empty((steps, b, n), dtype=np.int8)
        self.contact = np.empty((steps, b, n), dtype=bool)
        self.tip = np.empty((steps, b, n, 3))
        self.tip_velocity = np.empty((steps, b, n, 3))
        self.disabled = np.empty((steps, b, n), dtype=bool)
        self.blocked = np.empty((steps, b, n), dtype=bool)
        self.task_share = np.full((steps, b, n), np.nan)
        self.extras: dict[str, np.ndarray] = {}
        self._steps = steps
        #: (steps, B) body y and yaw, made when a state first has a pose (rows before: 0)
        self.body_y: np.ndarray | None = None
        self.body_yaw: np.ndarray | None = None

    @staticmethod
    def check_memory(steps: int, batch: int, n_legs: int) -> None:
        """ConfigError if recording would take more than half of this machine's memory."""
        need = steps * batch * (4 * 8 + n_legs * (1 + 1 + 1 + 1 + 3 * 8 * 3 + 8) + 4 * 8)
        try:
            have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
            return
        if need > have / 2:
            raise ConfigError(
                f"recording {steps} steps x {batch} robots needs about {need / 2**30:.1f} GiB, "
                f"more than half of this machine's {have / 2**30:.1f} GiB; record fewer steps "
                "or robots"
            )

    def record(
        self,
        state: HexapodState,
        task_share: np.ndarray | None = None,
        extras: dict[str, np.ndarray] | None = None,
    ) -> None:
        k = self.rows_recorded
        for name, value in (extras or {}).items():
            if name not in self.extras:
                self.extras[name] = np.full((self._steps, state.batch), np.nan)
            self.extras[name][k] = value
        self.body_x[k] = state.body_x
        if state.body_y is not None or state.body_yaw is not None:
            if self.body_y is None or self.body_yaw is None:
                self.body_y = np.zeros((self._steps, state.batch))
                self.body_yaw = np.zeros((self._steps, state.batch))
            if state.body_y is not None:
                self.body_y[k] = state.body_y
            if state.body_yaw is not None:
                self.body_yaw[k] = state.body_yaw
        self.speed[k] = state.speed
        self.cm[k] = state.cm
        self.sm[k] = state.sm
        self.modes[k] = state.mode
        self.contact[k] = state.contact
        self.tip[k] = state.tip
        self.tip_velocity[k] = state.tip_velocity
        self.disabled[k] = state.disabled
        self.blocked[k] = state.blocked
        if task_share is not None:
            self.task_share[k] = task_share
        self.rows_recorded += 1

    #: the arrays ``rows`` hands out, in its order (then the extras by name)
    ROWS = ("body_x", "speed", "cm", "sm", "modes", "contact", "tip", "tip_velocity", "disabled",
            "blocked", "task_share")  # fmt: skip

    def rows(self, n: int, extras: tuple[str, ...]) -> tuple[int, tuple[np.ndarray, ...]]:
        """The next ``n`` rows for a writer that fills them itself, as ``record`` would
        (a compiled loop: ``synth.session``): their first row and the arrays ``ROWS``,
        then the extras ``extras`` (made as ``record`` makes them where new)."""
        k = self.rows_recorded
        if k + n > self._steps:
            raise ValueError(f"{n} rows from row {k} overrun the recorder's {self._steps}")
        for name in extras:
            if name not in self.extras:
                self.extras[name] = np.full((self._steps, self.body_x.shape[1]), np.nan)
        self.rows_recorded += n
        return k, tuple(getattr(self, a) for a in self.ROWS) + tuple(self.extras[e] for e in extras)

    def trace(
        self, b: int, robot: RobotConfig, dt: float, terrain: Terrain, config: dict[str, Any]
    ) -> Trace:
        k = self.rows_recorded
        tip = self.tip[:k, b].copy()
        return Trace(
            legs=robot.leg_names,
            dt=dt,
            t=(np.arange(k) + 1) * dt,
            body_x=self.body_x[:k, b].copy(),
            speed=self.speed[:k, b].copy(),
            cm=self.cm[:k, b].copy(),
            sm=self.sm[:k, b].copy(),
            modes=self.modes[:k, b].copy(),
            contact=self.contact[:k, b].copy(),
            tip=tip,
            tip_velocity=self.tip_velocity[:k, b].copy(),
            joint=inverse_kinematics(robot, tip, check=False),
            disabled=self.disabled[:k, b].copy(),
            blocked=self.blocked[:k, b].copy(),
            task_share=self.task_share[:k, b].copy(),
            tip_initial=self._initial.tip[b].copy(),
            mode_initial=self._initial.mode[b].copy(),
            body_x_initial=float(self._initial.body_x[b]),
            terrain=terrain,
            config=config,
            extras={name: a[:k, b].copy() for name, a in self.extras.items()},
            body_y=None if self.body_y is None else self.body_y[:k, b].copy(),
            body_yaw=None if self.body_yaw is None else self.body_yaw[:k, b].copy(),
        )
