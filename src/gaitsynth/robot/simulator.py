"""The kinematic multi-legged robot, batch-first (thesis ch. 4 and section 3.2.1).

State of B robots at once: tip positions in leg frames (B, n, 3), operation modes
(B, n), foot contact (B, n), the body's pose in the plane: x, y and yaw (B,) each.
A body velocity command (vx, vy, yaw rate) per robot gives the direction of the body's
travel and each leg's stroke (``travel.command_plan``); without one the body walks
along +x, the thesis's straight walk, to the bit.  Operation modes:

* ``-2`` support: carries the body;
* ``-1`` swing candidate: lifts (becomes 2) if the mode -2 legs alone keep static
  stability, otherwise keeps supporting;
* ``2`` full recovery: lift and swing forward; becomes 1 at the AEP;
* ``1`` descend: lower the tip until it touches ground, then becomes -2;
* ``0`` (ours) out of the gait: a lost leg, or a leg held as a manipulator.

Each step: events (legs lost or taken as manipulators) -> the controller's desired
modes -> physical switches (1 -> -2 on contact, 2 -> 1 at the AEP, -1 -> 2 if the
mode -2 legs alone are stable) -> the velocity law (eqs. 4.1, 4.2, 3.39) with the
body's travel limited by the critical margin (less a travel reserve the controller may
ask for, ours: 0 is the thesis's law) -> motion and contact.

A swinging tip whose path forward is blocked by higher ground is held where it is
in the world (temporarily out of the gait, thesis section 4.4) and keeps rising.

The step after its events is one compiled kernel (``step_jit``, numba, compiled on first
use and cached beside this file) that goes robot by robot. Its minima, maxima and clips
keep NumPy's tie rules (``stability.np_min``, ``np_max``, ``np_clip``: the sign of a
zero), its sums add the legs one after the other from +0, and the ground's height under
a foot is its heightfield's cell at the numbers of x and y edges <= the foot's world x and
y (``searchsorted`` 'right', ``Terrain.ground``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numba
import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.courses import Courses
from gaitsynth.robot.events import LegEvent, check_events
from gaitsynth.robot.stability import (
    exceeds_row,
    geometry_dir_row,
    geometry_row,
    np_clip,
    np_max,
    np_min,
    others,
    pairs,
)
from gaitsynth.robot.terrain import Terrain, flat_terrain
from gaitsynth.robot.travel import (
    check_reserve,
    check_stroke,
    command_plan,
    lateral_half,
    stroke_window,
)

SUPPORT = -2
CANDIDATE = -1
DESCEND = 1
RECOVER = 2
OFF = 0
_EPS = 1e-12


@dataclass(frozen=True)
class HexapodState:
    """State of B robots; every array has the batch axis first. Lengths in m."""

    tip: np.ndarray  #: (B, n, 3) tip positions in leg frames
    mode: np.ndarray  #: (B, n) int8 operation modes (-2, -1, 1, 2; 0 out of the gait)
    contact: np.ndarray  #: (B, n) bool ground contact sensor
    body_x: np.ndarray  #: (B,) body (CoG) position along the course, world x
    disabled: np.ndarray  #: (B, n) bool leg out of the gait (lost or manipulator)
    blocked: np.ndarray  #: (B, n) bool swinging tip held by an obstacle this step
    tip_velocity: np.ndarray  #: (B, n, 3) tip velocity relative to the body, m/s
    speed: np.ndarray  #: (B,) body speed v_B of the last step, m/s
    cm: np.ndarray  #: (B,) critical margin that limited the last step (>= 0), m
    sm: np.ndarray  #: (B,) signed stability margin of the last step's support, m
    step: int = 0
    #: (B, n) int8 search phase of a foot that found no ground: 0 none, 1 rising,
    #: 2 moving back, 3 lowering (None: no search under way)
    search: np.ndarray | None = None
    search_x: np.ndarray | None = None  #: (B, n) leg-frame x the search lowers the tip at
    #: (B,) leg-frame x where the last step's swings ended, a gait stroke's AEP' (None:
    #: the robot's AEP)
    swing_end: np.ndarray | None = None
    #: (B,) body (CoG) world y, m, and yaw (heading from world +x, counter-clockwise),
    #: rad, in the plane (None: 0, the straight walk's)
    body_y: np.ndarray | None = None
    body_yaw: np.ndarray | None = None

    @property
    def batch(self) -> int:
        return self.tip.shape[0]


@dataclass
class Simulator:
    """Kinematic simulator of B identical robots on one terrain, or with ``courses``
    (B terrains) robot b on course b (``terrain`` then unused)."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    config: SimulatorConfig = field(default_factory=SimulatorConfig)
    terrain: Terrain = field(default_factory=flat_terrain)
    events: tuple[LegEvent, ...] = ()
    courses: tuple[Terrain, ...] = ()

    def __post_init__(self) -> None:
        r = self.robot
        self.events = tuple(self.events)
        self.courses = tuple(self.courses)
        for ev in self.events:
            r.leg_index(ev.leg)  # ConfigError on an unknown name
        check_events(self.events)
        self._base_offset = r.foot_xy_offset()  # (n, 2) the robot's leg-frame origins
        self._offset = self._base_offset.copy()  # (n, 2) body-frame xy of leg-frame origins
        #: (n,) m each leg's working space moved forward (``respread``), and a move asked
        #: for the next step (None: none)
        self._shift = np.zeros(r.n_legs)
        self._pending_shift: np.ndarray | None = None
        self._respreads: list[tuple[int, tuple[float, ...]]] = []
        self._origin_z = r.leg_origin_z(self.config.posture)
        n = r.n_legs
        self._rest = np.zeros((n, 3))
        self._rest[:, 2] = r.z_top
        self._manip = self._rest.copy()
        self._manip[:, 0] = r.aep
        self._kernel_tables: tuple | None = None  # ``tables()``, worked out on first use
        self._kernel_constants: dict[tuple[int, int], tuple[np.ndarray, ...]] = {}

    # ----- terrain in leg frames ------------------------------------------------------------
    def world_x(self, tip_x: np.ndarray, body_x: np.ndarray) -> np.ndarray:
        """World x (B, n) of leg-frame tip x (B, n)."""
        return body_x[:, None] + self._offset[None, :, 0] + tip_x

    def ground_z(
        self,
        tip: np.ndarray,
        body_x: np.ndarray,
        body_y: np.ndarray | None = None,
        body_yaw: np.ndarray | None = None,
    ) -> np.ndarray:
        """Ground height under each tip in leg-frame z (B, n), m: the heightfield at the
        world (x, y) of leg-frame tips ``tip`` (B, n, 2 or 3; or their x (B, n), y 0), the
        body at ``body_x``, ``body_y`` (m) heading ``body_yaw`` (rad) (B,) each (None:
        0), as ``step_jit`` looks a foot up."""
        tip = np.asarray(tip, dtype=float)
        tip_x, tip_y = (tip, np.zeros_like(tip)) if tip.ndim == 2 else (tip[..., 0], tip[..., 1])
        b = tip.shape[0]
        out = np.empty(tip.shape[:2])
        zeros = np.zeros(b)
        off_x, off_y, origin_z, _, xs, ys, hs, per_robot = self.tables()[:8]
        ground_jit(np.ascontiguousarray(tip_x), np.ascontiguousarray(tip_y),
                   _row(body_x, b), zeros if body_y is None else _row(body_y, b),
                   zeros if body_yaw is None else _row(body_yaw, b), off_x, off_y, origin_z,
                   xs, ys, hs, per_robot, out)  # fmt: skip
        return out

    def terrain_of(self, b: int) -> Terrain:
        """The terrain robot ``b`` walks on."""
        return self.courses[b] if self.courses else self.terrain

    def feet_xy(self, tip: np.ndarray) -> np.ndarray:
        """Horizontal body-frame foot positions (B, n, 2) of leg-frame tips."""
        return self._offset[None] + tip[..., :2]

    # ----- reset ------------------------------------------------------------------------------
    def reset(
        self,
        tip_x: np.ndarray,
        body_x: np.ndarray | float = 0.0,
        body_y: np.ndarray | float | None = None,
        body_yaw: np.ndarray | float | None = None,
    ) -> HexapodState:
        """All legs in mode -2 with their tips on the ground at leg-frame x ``tip_x`` (B, n),
        the body at ``body_x`` (and ``body_y``, m, heading ``body_yaw``, rad, if given).

        A tip over ground it cannot reach starts in mode 1 (descending), off the ground.
        """
        r = self.robot
        tip_x = np.atleast_2d(np.asarray(tip_x, dtype=float))
        b, n = tip_x.shape
        if n != r.n_legs:
            raise ConfigError(f"initial tip positions need {r.n_legs} legs, got {n}")
        if np.any(tip_x < r.pep - 1e-12) or np.any(tip_x > r.aep + 1e-12):
            raise ConfigError("initial tip x must lie within [PEP, AEP]")
        if self.courses and b != len(self.courses):
            raise ConfigError(f"{len(self.courses)} courses need as many robots, got {b}")
        tip_x = np.clip(tip_x, r.pep, r.aep)
        if self._pending_shift is not None or np.any(self._shift):
            self._set_shift(np.zeros(n))  # a new start: every working space at home
        self._pending_shift = None
        self._respreads = []
        bx = np.broadcast_to(np.asarray(body_x, dtype=float), (b,)).copy()
        by = None if body_y is None else _row(body_y, b)
        yaw = None if body_yaw is None else _row(body_yaw, b)
        g = self.ground_z(tip_x, bx, by, yaw)
        reach = (g >= r.z_bottom - _EPS) & (g <= r.z_top)
        z = np.where(reach, np.clip(g, r.z_bottom, r.z_top), r.z_bottom)
        tip = np.stack([tip_x, np.zeros_like(tip_x), z], axis=-1)
        mode = np.where(reach, SUPPORT, DESCEND).astype(np.int8)
        zeros = np.zeros((b, n), dtype=bool)
        state = HexapodState(
            tip=tip,
            mode=mode,
            contact=reach.copy(),
            body_x=bx,
            disabled=zeros.copy(),
            blocked=zeros.copy(),
            tip_velocity=np.zeros((b, n, 3)),
            speed=np.zeros(b),
            cm=np.zeros(b),
            sm=np.zeros(b),
            step=0,
            body_y=by,
            body_yaw=yaw,
        )
        return self._apply_events(state)

    def _apply_events(self, state: HexapodState) -> HexapodState:
        hits = [ev for ev in self.events if ev.step == state.step]
        if not hits:
            return state
        disabled = state.disabled.copy()
        mode = state.mode.copy()
        contact = state.contact.copy()
        for ev in hits:
            i = self.robot.leg_index(ev.leg)
            back = ev.kind == "return"  # a manipulator given back descends from its pose
            disabled[:, i] = not back
            mode[:, i] = DESCEND if back else OFF
            contact[:, i] = False
        return replace(state, disabled=disabled, mode=mode, contact=contact)

    # ----- working spaces moved (a rule base for the legs left, thesis 6.2) ----------------
    @property
    def workspace_shift(self) -> np.ndarray:
        """(n,) m: how far each leg's working space is moved forward along the body axis
        from the robot's (``respread``; zeros unless a controller asked)."""
        return self._shift.copy()

    @property
    def respread_log(self) -> list[tuple[int, tuple[float, ...]]]:
        """(step, shift (n,) m) of every working-space move since the last ``reset``, in
        order: the shift in force from that step on (a trace's ``respreads``)."""
        return list(self._respreads)

    @property
    def respread_pending(self) -> bool:
        """Whether a ``respread`` waits for the next step (compiled loops leave it to
        ``step``)."""
        return self._pending_shift is not None

    def respread(self, shift: np.ndarray) -> None:
        """Move each leg's working space forward by ``shift`` (n,) m (from the robot's
        place) at the start of the next ``step``, after its events: the leg-frame tips
        are re-expressed in the moved frames (feet stay where they are in the world; a
        stance foot then behind its PEP stops the body until it steps). A controller
        asks for it when legs leave or rejoin the gait (``GaitSynthesizer``, the rule
        base of the legs left); ``reset`` puts every working space back."""
        shift = np.asarray(shift, dtype=float)
        if shift.shape != (self.robot.n_legs,) or not np.all(np.isfinite(shift)):
            raise ConfigError(f"a working-space shift needs {self.robot.n_legs} finite values")
        if not np.array_equal(shift, self._shift) or self._pending_shift is not None:
            self._pending_shift = shift.copy()

    def _set_shift(self, shift: np.ndarray) -> None:
        self._shift = shift.copy()
        self._offset = self._base_offset.copy()
        self._offset[:, 0] += shift
        self._kernel_tables = None  # the legs' offsets changed

    def _take_respread(self, state: HexapodState) -> HexapodState:
        """``state`` in the leg frames of the asked ``respread`` (the simulator moved)."""
        new = self._pending_shift
        if new is None:
            return state
        self._pending_shift = None
        delta = new - self._shift
        self._set_shift(new)
        self._respreads.append((state.step, tuple(float(x) for x in new)))
        if not np.any(delta):
            return state
        tip = state.tip.copy()
        tip[:, :, 0] -= delta
        search_x = None if state.search_x is None else state.search_x - delta
        return replace(state, tip=tip, search_x=search_x)

    def _off_targets(self) -> np.ndarray:
        """(n, 3) pose a leg out of the gait moves to: rest, or the manipulator pose."""
        target = self._rest.copy()
        for ev in self.events:
            if ev.kind == "manipulator":
                target[self.robot.leg_index(ev.leg)] = self._manip[0]
        return target

    def release(self, state: HexapodState, legs: np.ndarray) -> HexapodState:
        """``state`` with the ``legs`` (B, n) bool that are in a stance mode (-2/-1) made
        descending (mode 1) without contact, as ``reset`` starts a leg over ground it
        cannot reach: the next steps lower the tip to the ground under it, or to the
        bottom of the working space, where a requested search starts. For a leg that
        the plan holds in stance while its foot has no ground (``physics.walk``)."""
        legs = np.broadcast_to(np.asarray(legs, dtype=bool), state.mode.shape)
        hit = legs & ((state.mode == SUPPORT) | (state.mode == CANDIDATE)) & ~state.disabled
        if not hit.any():
            return state
        mode = np.where(hit, DESCEND, state.mode).astype(np.int8)
        return replace(state, mode=mode, contact=state.contact & ~hit)

    # ----- one step -------------------------------------------------------------------------
    def step(
        self,
        state: HexapodState,
        desired: np.ndarray,
        search: np.ndarray | None = None,
        reserve: np.ndarray | None = None,
        stroke: np.ndarray | None = None,
        command: np.ndarray | None = None,
        push: np.ndarray | None = None,
        relocate: np.ndarray | None = None,
    ) -> HexapodState:
        """Advance all robots one time step under the controller's desired modes (B, n).

        Each step: the legs lost or taken as manipulators at this step leave the gait;
        the mode switches (a stance leg -2/-1 becomes -2 if ``desired`` is -2, else -1; a
        swing leg 2/1 becomes 2 if ``desired`` is 2, else 1; then 2 -> 1 at the AEP,
        1 -> -2 on contact, 1 -> 2 while a descending tip is blocked by higher ground (the
        elevator reflex, if on), and every -1 leg -> 2 if the mode -2 legs alone keep the
        stability margin above the threshold, with a 1 nm guard); the velocity law; the
        motion and contact.

        ``search`` (B, n) bool, optional (a row (n,) asks it of every robot): the legs
        whose controller asks for a search when their foot finds no ground: a foot that
        hangs at the bottom of its working space without contact (over a hole deeper than
        reach) is lifted, moved back by Sd/4 (not behind the PEP) and lowered there; if
        that finds no ground either, the next request starts again.  ``reserve`` (B,) m,
        optional: the travel reserve, the critical margin the body keeps while it
        travels: it advances at most Cm - reserve in a step and waits while Cm <= reserve
        (None: zero, the thesis's law).  ``stroke`` (B,) m, optional: the gait stroke
        Sd' <= Sd, centred in the working range (``travel.stroke_window``): swings end at
        its AEP' and the body travels only while the support legs are ahead of its PEP'
        (None: Sd, the thesis's law); the state's ``cm`` stays the critical margin to the
        PEP. ``command`` (B, 3), optional (a row (3,) for all): the body velocity command
        (vx, vy m/s, yaw rate rad/s, body frame): the body travels along it at the velocity
        law's speed, at most the command's, each leg stepping along the direction its
        foot travels (``travel.command_plan``; ConfigError beyond reach); None: along +x,
        the thesis's walk. The body's pose stays in the state (``body_y``, ``body_yaw``),
        support feet held in the world. ``push`` (B,) bool, optional: the robots whose
        gait stalled (no leg swings, none can lift: ``synth.lifting.stalled``) and whose
        body moves on its stance legs this step, at the speed one swing at rho gives it,
        within Cm (a stance shift; docs/decisions/stance-shift.md; None: the thesis's law,
        the body moves only with swings). ``relocate`` (B, n) float, optional: leg-frame
        x (m) a stance foot steps back to (NaN: none): it rises, moves back and lowers as
        a ground search does (a stalled gait's way out when no shift helps; only behind
        the foot and not behind the PEP)."""
        b = state.body_x.shape[0]
        c = np.ascontiguousarray
        r = self.robot
        no_request, zeros_i8, zeros_f, zero_row, aep_row, pep_row = self._constants(b, r.n_legs)
        zeros_b, straight = zero_row, self._straight(b)
        planar_off = command is None and state.body_y is None and state.body_yaw is None
        if reserve is not None:
            reserve = check_reserve(reserve, b)
        swing_end = None
        if stroke is not None:  # one AEP' and PEP' per robot
            pep, aep = stroke_window(r, check_stroke(stroke, b, r.stroke))
            swing_end = aep[:, 0]
            aep_row, pep_row = c(aep[:, 0]), c(pep[:, 0])
        state = self._apply_events(state)
        if self._pending_shift is not None:
            state = self._take_respread(state)
        n = state.mode.shape[1]
        if planar_off:
            body_y, body_yaw, plan = zeros_b, zeros_b, straight
        else:
            body_y = zeros_b if state.body_y is None else c(state.body_y, dtype=float)
            body_yaw = zeros_b if state.body_yaw is None else c(state.body_yaw, dtype=float)
            plan = straight if command is None else command_plan(r, command, b)
        if search is not None:  # (B, n) bool, as NumPy broadcasts it
            search = np.asarray(search, dtype=bool)
            if search.shape != (b, n):
                search = np.broadcast_to(search, (b, n))
        floats, rows = np.empty((2, b, n, 3)), np.empty((6, b))
        modes, flags = np.empty((2, b, n), np.int8), np.empty((2, b, n), np.bool_)
        if relocate is not None:
            relocate = np.asarray(relocate, dtype=float)
            if relocate.shape != (b, n):
                raise ConfigError(f"relocate must have shape ({b}, {n}), got {relocate.shape}")
        active = search is not None or state.search is not None or relocate is not None
        targets = np.empty((b, n)) if active else zeros_f  # zeros_f: neither read nor written
        step_jit(
            c(state.tip, dtype=float), c(state.mode, dtype=np.int8), c(state.contact),
            c(state.body_x, dtype=float), c(state.disabled), c(state.blocked),
            writable(c(np.asarray(desired), dtype=np.int64)),
            no_request if search is None else writable(c(search)),
            zeros_i8 if state.search is None else c(state.search, dtype=np.int8),
            zeros_f if state.search_x is None else c(state.search_x, dtype=float), active,
            self._no_relocation(b, n) if relocate is None else writable(c(relocate)),
            aep_row, pep_row, zero_row if reserve is None else writable(c(reserve)),
            zero_row if push is None else self._push_row(push, b),
            writable(body_y), writable(body_yaw), *plan,
            *self.tables(), floats, rows, modes, flags, targets,
        )  # fmt: skip
        ph = modes[1]
        searching = active and (any(ph.ravel().tolist()) if ph.size < 64 else bool(ph.any()))
        # a HexapodState made as its __init__ makes it, every field set, without the frozen
        # dataclass's __setattr__ per field
        nxt = object.__new__(HexapodState)
        nxt.__dict__.update(
            tip=floats[0],
            mode=modes[0],
            contact=flags[0],
            body_x=rows[0],
            disabled=state.disabled,
            blocked=flags[1],
            tip_velocity=floats[1],
            speed=rows[1],
            cm=rows[2],
            sm=rows[3],
            step=state.step + 1,
            search=ph if searching else None,
            search_x=targets if searching else None,
            swing_end=swing_end,
            body_y=None if planar_off else rows[4],
            body_yaw=None if planar_off else rows[5],
        )
        return nxt

    # ----- the kernel's inputs --------------------------------------------------------------
    def tables(self) -> tuple:
        """The simulator's constants as ``step_jit`` reads them (its arguments from
        ``off_x`` to ``y_half``), worked out once: the legs' offsets and out-of-gait poses,
        the ground's heightfield tables (``Courses.tables``: one per robot
        with courses, else one for all; read only), the robot's and the configuration's
        numbers and the support polygon's pairs. The compiled loops
        (``robot.compiled_walk``) pass them on."""
        if self._kernel_tables is not None:
            return self._kernel_tables
        c = np.ascontiguousarray
        legs = (c(self._offset[:, 0]), c(self._offset[:, 1]), float(self._origin_z),
                c(self._off_targets()))  # fmt: skip
        ground = Courses(self.courses or (self.terrain,)).tables
        ground_t = (*(read_only(c(a)) for a in ground), bool(self.courses))
        r, cfg, n = self.robot, self.config, self.robot.n_legs
        numbers = (r.pep, r.aep, r.z_top, r.z_bottom, r.swing_speed, r.vertical_speed, cfg.dt,
                   cfg.stability_threshold + 1e-9, cfg.elevator_reflex, r.stroke / 4)  # fmt: skip
        self._kernel_tables = (*legs, *ground_t, *numbers, *pairs(n), others(n),
                               float(lateral_half(r)))  # fmt: skip
        return self._kernel_tables

    def _no_relocation(self, b: int, n: int) -> np.ndarray:
        """(b, n) NaN: no foot steps back (``step``'s ``relocate``), made once, read only."""
        key = (b, n, "relocate")
        hit = self._kernel_constants.get(key)
        if hit is None:
            hit = np.full((b, n), np.nan)
            self._kernel_constants[key] = hit
        return hit

    def _push_row(self, push: np.ndarray, b: int) -> np.ndarray:
        """The stance shift's speed (B,) m/s of ``push`` (B,) bool: rho where it is set."""
        p = np.asarray(push, dtype=bool)
        if p.shape != (b,):
            raise ConfigError(f"push must have shape ({b},), got {p.shape}")
        return np.where(p, float(self.robot.swing_speed), 0.0)

    def _straight(self, b: int) -> tuple[np.ndarray, ...]:
        """The thesis's straight walk as ``step_jit`` takes a command's plan, for B = b
        (``travel.command_plan`` of None), made once; read, never written."""
        key = (b, -1)
        hit = self._kernel_constants.get(key)
        if hit is None:
            hit = command_plan(self.robot, None, b)
            self._kernel_constants[key] = hit
        return hit

    def _constants(self, b: int, n: int) -> tuple[np.ndarray, ...]:
        """``step_jit``'s inputs that are the same every step for B = b robots of n legs
        (it reads them, never writes them): no search requests, phases or targets
        (zeros), a row of zeros (no reserve), and the robot's AEP and PEP per robot (no
        gait stroke)."""
        hit = self._kernel_constants.get((b, n))
        if hit is None:
            r = self.robot
            hit = (np.zeros((b, n), np.bool_), np.zeros((b, n), np.int8), np.zeros((b, n)),
                   np.zeros(b), np.full(b, float(r.aep)), np.full(b, float(r.pep)))  # fmt: skip
            self._kernel_constants[(b, n)] = hit
        return hit


def _row(v: np.ndarray | float, b: int) -> np.ndarray:
    """``v`` as a (b,) array of floats of its own."""
    return np.broadcast_to(np.asarray(v, dtype=float), (b,)).copy()


def read_only(a: np.ndarray) -> np.ndarray:
    """``a`` as a read-only view. numba compiles one specialization per read-only flag
    of an argument: the simulator's tables reach the kernel read-only, from ``step`` and
    from the compiled loops alike (they share ``Simulator.tables``)."""
    if not a.flags.writeable:
        return a
    v = a.view()
    v.flags.writeable = False
    return v


def writable(a: np.ndarray) -> np.ndarray:
    """``a``, or a writable copy of it: the per-step inputs (desired modes, search
    requests, travel reserves) reach the kernel writable, as the compiled loops make
    theirs, so both share one specialization."""
    return a if a.flags.writeable else a.copy()


# ----- the kernel ----------------------------------------------------------------------------
@numba.njit(cache=True)
def _count(xs, row, x):  # noqa: ANN001, ANN202
    """The number of edges xs[row] (sorted, +inf padded) <= x (``searchsorted`` 'right')."""
    lo, hi = 0, xs.shape[1]
    while lo < hi:
        mid = (lo + hi) // 2
        if xs[row, mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(cache=True)
def _ground(gx, gy, gh, row, x, y):  # noqa: ANN001, ANN202
    """Ground height (m) at world (x, y) on heightfield ``row`` of the tables (x edges
    ``gx``, y edges ``gy``, heights ``gh``: ``courses.heightfield_tables``), as
    ``Heightfield.height`` gives it."""
    return gh[row, _count(gy, row, y), _count(gx, row, x)]


@numba.njit(cache=True)
def _highest(gx, gy, gh, row, x0, y0, x1, y1):  # noqa: ANN001, ANN202, PLR0913
    """Highest ground (m) over every cell of the box spanned by world (x0, y0) and
    (x1, y1) on heightfield ``row`` (``Heightfield.max_height``): a swinging foot's
    path over the step lies in it."""
    ia, ib = _count(gx, row, np_min(x0, x1)), _count(gx, row, np_max(x0, x1))
    ja, jb = _count(gy, row, np_min(y0, y1)), _count(gy, row, np_max(y0, y1))
    best = gh[row, ja, ia]
    for j in range(ja, jb + 1):
        for k in range(ia, ib + 1):
            best = np_max(best, gh[row, j, k])
    return best


@numba.njit(cache=True)
def _world(level, bx, by, co, so, ox, oy, x, y):  # noqa: ANN001, ANN202, PLR0913
    """World (x, y) of a foot at leg-frame (x, y) of the leg whose frame sits at
    body-frame (ox, oy), the body at (bx, by) heading (co, so) = (cos, sin) of its yaw;
    ``level`` (yaw 0): the straight walk's sums, body + offset + tip."""
    if level:
        return bx + ox + x, by + oy + y
    wx = ((bx + co * ox - so * oy) + co * x) - so * y
    return wx, ((by + so * ox + co * oy) + so * x) + co * y


@numba.njit(cache=True)
def ground_jit(tip_x, tip_y, body_x, body_y, yaw, off_x, off_y, origin_z, gx, gy, gh,  # noqa: ANN001, ANN201, PLR0913
               per_robot, out):  # fmt: skip
    """``Simulator.ground_z`` into ``out`` (B, n): the ground (leg-frame z, m) under the
    leg-frame tips (B, n) each, the body at (x, y) heading ``yaw`` (B,) each, looked up
    as ``step_jit`` does (level where the yaw is 0)."""
    for b in range(tip_x.shape[0]):
        row = b if per_robot else 0
        level = yaw[b] == 0.0
        co, so = (1.0, 0.0) if level else (math.cos(yaw[b]), math.sin(yaw[b]))
        for i in range(tip_x.shape[1]):
            wx, wy = _world(level, body_x[b], body_y[b], co, so, off_x[i], off_y[i],
                            tip_x[b, i], tip_y[b, i])  # fmt: skip
            out[b, i] = _ground(gx, gy, gh, row, wx, wy) - origin_z


@numba.njit(cache=True)
def _kinematic(kr, ks, limited):  # noqa: ANN001, ANN202
    """The smallest kinematic margins of the ``limited`` legs, each leg's margin to the
    working space's edge ``kr`` and to its stroke's PEP' ``ks`` (body travel, m; x - PEP
    straight ahead) (+inf where no leg is limited; folded from the first leg, ties as
    NumPy's ``min``); the critical margin is the front margin's minimum with them
    (docs/decisions/critical-margin.md)."""
    km, km_s = np.inf, np.inf
    for i in range(kr.size):
        a, c = (kr[i], ks[i]) if limited[i] else (np.inf, np.inf)
        km = a if i == 0 else np_min(km, a)
        km_s = c if i == 0 else np_min(km_s, c)
    return km, km_s


@numba.njit(cache=True)
def _speed(vx, moving, rate, support, cm, reserve, dt, cap, push):  # noqa: ANN001, ANN202, PLR0913
    """The body's speed: eq. 3.39's sum over the moving legs' swing speeds over the sum
    of the support feet's rates (their speed per unit body speed: 1 each straight ahead,
    so the number of support legs), at most ``cap`` (to 1e-9 of it: a tripod's law
    speed rho / 1 is rho to the last bits), limited by cm less the travel
    reserve (0: cm itself, to the bit); and the scale (<= 1) the cap puts on the swings
    (1 below it: the swings slow with the body, their travel kept the stance's). ``push``
    (m/s, 0: none): a stalled gait's stance shift, the swing speed the sum takes while
    no moving leg advances (``Simulator.step``'s ``push``)."""
    total, rates = 0.0, 0.0
    for i in range(vx.size):
        total += vx[i] if moving[i] else 0.0
        rates += rate[i] if support[i] else 0.0
    if push > 0.0 and total == 0.0:
        total = push
    v = total / rates if rates > 0 else 0.0
    scale = 1.0
    if v > cap * (1.0 + 1e-9):  # (a cap met to the last bits does not bind)
        scale = cap / v if cap > 0 else 1.0  # (standing, cap 0: the swings end as ever)
        v = cap
    cm = cm - reserve
    return (np_min(v, np_max(cm, 0.0) / dt) if cm > _EPS else 0.0), scale


@numba.njit(cache=True)
def _edge_margin(x, y, wx, wy, lo, hi, half):  # noqa: ANN001, ANN202
    """How far (m) a point (x, y) may move along the unit direction (wx, wy) before it
    leaves the rectangle [lo, hi] x [-half, half] (x - lo along -x, to the bit; +inf
    where the direction is zero)."""
    m = np.inf
    if wx < 0.0:
        m = (x - lo) / -wx
    elif wx > 0.0:
        m = (hi - x) / wx
    if wy < 0.0:
        m = np_min(m, (y + half) / -wy)
    elif wy > 0.0:
        m = np_min(m, (half - y) / wy)
    return m


# fmt: off
@numba.njit(cache=True)
def step_jit(  # noqa: ANN201, PLR0913, PLR0912, PLR0915, C901
    tip, mode0, contact0, body_x, disabled, blocked0, desired,  # noqa: ANN001
    request, search0, search_x0, active, relocate,  # noqa: ANN001 - searches; relocations
    aep, pep, reserve, push,  # noqa: ANN001 - (B,) each
    body_y, yaw, twist, sdir, sratio, cap,  # noqa: ANN001 - the pose and the command's plan
    off_x, off_y, origin_z, off_target,  # noqa: ANN001 - the robot's legs
    gx, gy, gh, per_robot,  # noqa: ANN001 - the ground's heightfield tables
    robot_pep, robot_aep, z_top, z_bottom, rho, rho_z, dt, threshold, elevator,  # noqa: ANN001
    quarter, pi, pj, others, y_half,  # noqa: ANN001
    floats, rows, modes, flags, targets,  # noqa: ANN001 - the outputs, filled
):
    # fmt: on
    """One step of every robot, as ``Simulator.step`` describes it, after its events:
    the search requests, the state's phases ``search0`` and targets ``search_x0`` (B, n)
    each are read only if ``active`` (some request or search under way); ``aep``, ``pep``
    where swings end and the travel stops (B,) (the robot's, or a gait stroke's AEP' and
    PEP'), ``reserve`` the travel reserve (B,) (zeros: none), ``push`` the stance
    shift's speed (B,) m/s (zeros: none; ``_speed``); the body's y and yaw (B,)
    and the command's plan (``travel.command_plan``): the unit twist (B, 3), each leg's
    swing direction (B, n, 2) and stroke ratio (B, n) (its AEP and PEP scaled by it along
    that direction), the speed cap (B,); ``gx``, ``gy``, ``gh`` the ground's heightfield
    tables (``Courses.tables``; row b with ``per_robot``, else row 0), each foot looked up
    at its world (x, y). Written into the caller's arrays (numba boxes
    each returned array at about a microsecond): ``floats`` (2, B, n, 3) the new tip and
    tip velocity, ``rows`` (6, B) body x, speed, Cm (>= 0), Sm, body y and yaw,
    ``modes`` (2, B, n) int8 the mode and search phase, ``flags`` (2, B, n) bool contact
    and blocked, ``targets`` (B, n) the searches' targets of this step (neither read nor
    written unless ``active``).

    Straight ahead (twist (1, 0, 0), directions (1, 0), ratios 1, yaw 0) every number is
    the straight walk's to the bit: cos 0 = 1, sin 0 = 0, x * 1 = x, x - 0 = x, and the
    sums keep their order (docs/decisions/planar-pose.md)."""
    nb, n = mode0.shape
    tip_out, vel = floats[0], floats[1]
    bx_out, speed, cm_out, sm_out = rows[0], rows[1], rows[2], rows[3]
    by_out, yaw_out = rows[4], rows[5]
    mode_out, phase_out = modes[0], modes[1]
    contact, blocked = flags[0], flags[1]
    blocked[:] = False
    # scratch rows, one allocation per dtype: the support polygon's pairs, then the legs
    pair_f, leg_f = np.empty((6, pi.size)), np.empty((10, n))
    leg_b, leg_i8 = np.empty((8, n), dtype=np.bool_), np.empty((2, n), dtype=np.int8)
    e_x, e_y, e_dx, e_dy, e_len, e_s = (pair_f[0], pair_f[1], pair_f[2], pair_f[3], pair_f[4],
                                        pair_f[5])  # fmt: skip
    px, py, vx, z_new = leg_f[0], leg_f[1], leg_f[2], leg_f[3]
    sig, lam, vlam, rate, kr, ks = leg_f[4], leg_f[5], leg_f[6], leg_f[7], leg_f[8], leg_f[9]
    sup, support, swing, searching = leg_b[0], leg_b[1], leg_b[2], leg_b[3]
    lowering, moving, backing, landed = leg_b[4], leg_b[5], leg_b[6], leg_b[7]
    mode, ph0 = leg_i8[0], leg_i8[1]
    for b in range(nb):
        row = b if per_robot else 0
        ex, ey, ew = twist[b, 0], twist[b, 1], twist[b, 2]
        # along +x (the twist (1, 0, 0)): the foot rates are 1 and the margins x - PEP,
        # the planar terms' own values, without their square roots and divisions
        plain = ex == 1.0 and ey == 0.0 and ew == 0.0
        co, so = (1.0, 0.0) if yaw[b] == 0.0 else (math.cos(yaw[b]), math.sin(yaw[b]))
        level = plain and yaw[b] == 0.0  # the straight walk: world x = body x + body-frame x
        # ----- each tip on its leg's stroke: sigma along the swing direction, lambda
        # to its left (x and 0 straight ahead)
        for i in range(n):
            ux, uy = sdir[b, i, 0], sdir[b, i, 1]
            x, y = tip[b, i, 0], tip[b, i, 1]
            sig[i] = x * ux + y * uy
            lam[i] = y * ux - x * uy
        # ----- the search phases: a lost leg stops searching; a
        # requested foot hanging at the bottom without contact (ahead of the PEP) starts
        ph0[:] = 0
        backing[:] = False  # a foot that starts to step back this step
        landed[:] = False  # a lowering foot that reads ground: its search found it
        for i in range(n if active else 0):
            ph, to = (0 if disabled[b, i] else search0[b, i]), search_x0[b, i]
            x, z = tip[b, i, 0], tip[b, i, 2]
            hang = mode0[b, i] == DESCEND and not contact0[b, i] and z <= z_bottom + _EPS
            if request[b, i] and hang and x > robot_pep + _EPS and ph == 0:
                ph, to = 1, np_max(robot_pep, x - quarter)
            held = (mode0[b, i] == SUPPORT or mode0[b, i] == CANDIDATE) and contact0[b, i]
            back = relocate[b, i]
            if ph == 0 and held and not disabled[b, i] and back == back and back < x - _EPS:
                ph, to = 1, np_max(robot_pep, back)  # a stalled gait's step back
                backing[i] = True
            # a lowering foot that reads ground has found it: it stands there. (Only a
            # contact read from a world, MuJoCo's feet, comes so; the kernel's own
            # contact ends a search at its touchdown.)
            if ph == 3 and contact0[b, i]:
                ph, landed[i] = 0, True
            ph0[i], targets[b, i] = ph, to
        # ----- the mode switches
        any_cand = False
        for i in range(n):
            m, d = (SUPPORT if landed[i] else mode0[b, i]), desired[b, i]
            new = m
            if m == SUPPORT or m == CANDIDATE:
                new = SUPPORT if d == SUPPORT else CANDIDATE
            if m == RECOVER or m == DESCEND:
                new = RECOVER if d == RECOVER else DESCEND
            if new == RECOVER and sig[i] >= aep[b] * sratio[b, i] - _EPS:
                new = DESCEND
            if new == DESCEND and contact0[b, i]:
                new = SUPPORT
            if elevator and new == DESCEND and blocked0[b, i] and not contact0[b, i]:
                new = RECOVER
            if disabled[b, i]:
                new = OFF
            mode[i] = new
            any_cand |= new == CANDIDATE
            px[i], py[i] = off_x[i] + tip[b, i, 0], off_y[i] + tip[b, i, 1]
        if any_cand:
            for i in range(n):
                sup[i] = mode[i] == SUPPORT and contact0[b, i]
            if exceeds_row(px, py, sup, threshold, pi, pj, others):
                for i in range(n):
                    if mode[i] == CANDIDATE:
                        mode[i] = RECOVER
        # ----- the motion
        n_st = np.int64(0)
        for i in range(n):
            ph = ph0[i]
            searching[i] = ph > 0
            if searching[i]:
                mode[i] = DESCEND
            m = mode[i]
            support[i] = (m == SUPPORT or m == CANDIDATE) and contact0[b, i]
            swing[i] = (m == RECOVER or m == DESCEND) and not searching[i]
            n_st += support[i]
            z = tip[b, i, 2]
            a_i = aep[b] * sratio[b, i]
            vx[i] = np_clip((a_i - sig[i]) / dt, 0.0, rho) if swing[i] else 0.0
            vlam[i] = np_clip(-lam[i] / dt, -rho, rho) if swing[i] else 0.0
            z_new[i] = np_min(z + rho_z * dt, z_top) if m == RECOVER else z
            lowering[i] = m == DESCEND and not contact0[b, i]
            lowering[i] = lowering[i] and (not searching[i] or ph == 3)
            if ph == 1:
                z_new[i] = np_min(z + rho_z * dt, z_top)
            if lowering[i]:
                z_new[i] = np_max(z - rho_z * dt, z_bottom)
            # a foot held in the world moves relative to the body at -(v + w x r) per
            # unit body speed: its rate, its margins to the working space's edge and to
            # its stroke's PEP' along that path (x - PEP straight ahead)
            if plain:  # (1 and x - PEP: what the lines below give, to the bit)
                rate[i] = 1.0
                kr[i] = tip[b, i, 0] - robot_pep
                ks[i] = sig[i] - pep[b] * sratio[b, i]
                continue
            fx, fy = -(ex - ew * py[i]), -(ey + ew * px[i])
            rate[i] = math.hypot(fx, fy)
            if rate[i] > 0:
                kr[i] = _edge_margin(tip[b, i, 0], tip[b, i, 1], fx / rate[i], fy / rate[i],
                                     robot_pep, robot_aep, y_half) / rate[i]  # fmt: skip
            else:
                kr[i] = np.inf
            back = -(fx * sdir[b, i, 0] + fy * sdir[b, i, 1])  # along -u, per unit
            ks[i] = (sig[i] - pep[b] * sratio[b, i]) / back if back > 0 else np.inf
        if plain:  # along +x
            sm, front, _, _ = geometry_row(
                px, py, support, pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s
            )
        else:  # along the travel, in units of body travel
            hv = math.hypot(ex, ey)
            sm, front, _, _ = geometry_dir_row(
                px, py, support, pi, pj, others, e_x, e_y, e_dx, e_dy, e_len, e_s,
                ex / hv if hv > 0 else 0.0, ey / hv if hv > 0 else 0.0,
            )  # fmt: skip
            if hv > 0:
                front = front / hv
        km, km_s = _kinematic(kr, ks, support)
        cm_support = np_min(front, km)
        lim_support = np_min(front, np_min(km, km_s))  # km_s is km on the full stroke
        v1, scale = _speed(vx, swing, rate, support, lim_support, reserve[b], dt, cap[b],
                           push[b])  # fmt: skip
        any_blocked = False
        for i in range(n):
            x, y = tip[b, i, 0], tip[b, i, 1]
            air = swing[i] or (searching[i] and ph0[i] != 2)
            if air and (vx[i] > 0 or v1 > 0):
                wx, wy = _world(level, body_x[b], body_y[b], co, so, off_x[i], off_y[i], x, y)
                if level:  # (the lines below' values, in the straight walk's sums)
                    ahead, ahead_y = wx + (vx[i] + v1) * dt, wy + vlam[i] * dt
                else:
                    # the foot's world speed: its own swing plus the body's motion
                    ux, uy = sdir[b, i, 0], sdir[b, i, 1]
                    tvx, tvy = vx[i] * ux - vlam[i] * uy, vx[i] * uy + vlam[i] * ux
                    bvx, bvy = v1 * (ex - ew * py[i]), v1 * (ey + ew * px[i])
                    ahead = wx + (co * (tvx + bvx) - so * (tvy + bvy)) * dt
                    ahead_y = wy + (so * (tvx + bvx) + co * (tvy + bvy)) * dt
                z_check = (z_new[i] if mode[i] == RECOVER else tip[b, i, 2]) + origin_z
                best = _highest(gx, gy, gh, row, wx, wy, ahead, ahead_y)
                blocked[b, i] = best > z_check + _EPS
                any_blocked |= blocked[b, i]
        if any_blocked:
            kb, kb_s = _kinematic(kr, ks, blocked[b])
            for i in range(n):
                moving[i] = swing[i] and not blocked[b, i]
            cm = np_min(cm_support, kb)
            lim = np_min(lim_support, np_min(kb, kb_s))
            v_b, scale = _speed(vx, moving, rate, support, lim, reserve[b], dt, cap[b], push[b])
        else:
            cm, v_b = cm_support, v1
        # ----- the body's motion: it moves v_b dt along the unit twist's direction at
        # the step's start (where the front margin was taken, so the CoG stays in the
        # polygon up to it), then turns about the CoG by v_b dt omega (which moves the
        # CoG no nearer any edge of the feet held in the world)
        vdt = v_b * dt
        dth = vdt * ew
        dx, dy = vdt * ex, vdt * ey
        cr, sr = 1.0, 0.0
        if dth != 0.0:
            cr, sr = math.cos(dth), math.sin(dth)
        new_bx = body_x[b] + (co * dx - so * dy)
        new_by = body_y[b] + (so * dx + co * dy)
        new_yaw = yaw[b] + dth
        cn, sn = (co, so) if dth == 0.0 else (np.cos(new_yaw), np.sin(new_yaw))
        for i in range(n):
            x, y, z, ph = tip[b, i, 0], tip[b, i, 1], tip[b, i, 2], ph0[i]
            v_eff, vy_eff = 0.0, 0.0
            x_new, y_new = x + v_eff * dt, y
            if support[i] or blocked[b, i]:  # held in the world
                qx, qy = x - dx, y - dy
                if dth != 0.0:  # the body turned by dth under it
                    rx, ry = off_x[i] + qx, off_y[i] + qy
                    qx = (cr * rx + sr * ry) - off_x[i]
                    qy = (cr * ry - sr * rx) - off_y[i]
                x_new, y_new = qx, qy
                if not plain:  # (straight ahead: -v_b and 0, their values)
                    v_eff = -(v_b * (ex - ew * py[i]))
                    vy_eff = 0.0 - v_b * (ey + ew * px[i])
                else:
                    v_eff = -v_b
            elif swing[i]:  # along the stroke to its AEP, the lateral offset to 0
                ux, uy = sdir[b, i, 0], sdir[b, i, 1]
                if scale != 1.0:  # the body at the command's speed: the swing slows with it
                    vx[i], vlam[i] = vx[i] * scale, vlam[i] * scale
                s_new, l_new = sig[i] + vx[i] * dt, lam[i] + vlam[i] * dt
                x_new, y_new = s_new * ux - l_new * uy, s_new * uy + l_new * ux
                v_eff, vy_eff = vx[i] * ux - vlam[i] * uy, vx[i] * uy + vlam[i] * ux
            elif ph == 2:
                v_eff = -np_clip((x - targets[b, i]) / dt, 0.0, rho)
                x_new = x + v_eff * dt
            x_new = np_clip(x_new, robot_pep, robot_aep)
            y_new = np_clip(y_new, -y_half, y_half)
            wx_new, wy_new = _world(level, new_bx, new_by, cn, sn, off_x[i], off_y[i], x_new,
                                    y_new)  # fmt: skip
            g_new = _ground(gx, gy, gh, row, wx_new, wy_new) - origin_z
            touch = lowering[i] and z_new[i] <= g_new + _EPS and g_new >= z_bottom - _EPS
            zn = g_new if touch else z_new[i]
            c = support[i] or touch or (mode[i] == DESCEND and contact0[b, i] and not backing[i])
            off = mode[i] == OFF
            if off:  # a leg out of the gait moves to its pose (z first, then x)
                tx, tz = off_target[i, 0], off_target[i, 2]
                zn = np_min(z + rho_z * dt, tz)
                if zn >= tz - _EPS:
                    x_new = x + np_clip(tx - x, -rho * dt, rho * dt)
                c = False
                v_eff, vy_eff = (x_new - x) / dt, 0.0
            # search phases: risen -> move back -> lower; touchdown ends it
            if ph == 1 and zn >= z_top - _EPS:
                ph = 2
            if ph == 2 and x_new <= targets[b, i] + _EPS:
                ph = 3
            if touch or off or (ph == 3 and zn <= z_bottom + _EPS):
                ph = 0
            phase_out[b, i] = ph
            tip_out[b, i, 0], tip_out[b, i, 1], tip_out[b, i, 2] = x_new, y_new, zn
            vel[b, i, 0], vel[b, i, 1], vel[b, i, 2] = v_eff, vy_eff, (zn - z) / dt
            # a search that found ground stands on it: the foot is a support foot, so a
            # later lift goes through the candidate's stability check rather than
            # straight back into the air (docs/decisions/ground-search.md)
            mode_out[b, i] = SUPPORT if touch and ph0[i] == 3 else mode[i]
            contact[b, i] = c
        bx_out[b], speed[b], cm_out[b], sm_out[b] = new_bx, v_b, np_max(cm, 0.0), sm
        by_out[b], yaw_out[b] = new_by, new_yaw
