"""The kinematic multi-legged robot, batch-first (thesis ch. 4 and section 3.2.1).

State of B robots at once: tip positions in leg frames (B, n, 3), operation modes
(B, n), foot contact (B, n), body x (B,).  Operation modes:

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
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from gaitsynth.errors import ConfigError
from gaitsynth.robot import stability
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.robot.courses import Courses
from gaitsynth.robot.events import LegEvent
from gaitsynth.robot.stability import critical_margin, margin_exceeds, support_geometry
from gaitsynth.robot.terrain import Terrain, flat_terrain
from gaitsynth.robot.travel import check_reserve, check_stroke, stroke_window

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
        self._ground: Terrain | Courses = Courses(self.courses) if self.courses else self.terrain
        for ev in self.events:
            r.leg_index(ev.leg)  # ConfigError on an unknown name
        self._left = r.sides() > 0  # (n,)
        self._offset = r.foot_xy_offset()  # (n, 2) body-frame xy of leg-frame origins
        self._origin_z = r.leg_origin_z(self.config.posture)
        n = r.n_legs
        self._rest = np.zeros((n, 3))
        self._rest[:, 2] = r.z_top
        self._manip = self._rest.copy()
        self._manip[:, 0] = r.aep

    # ----- terrain in leg frames ------------------------------------------------------------
    def world_x(self, tip_x: np.ndarray, body_x: np.ndarray) -> np.ndarray:
        """World x (B, n) of leg-frame tip x (B, n)."""
        return body_x[:, None] + self._offset[None, :, 0] + tip_x

    def ground_z(self, tip_x: np.ndarray, body_x: np.ndarray) -> np.ndarray:
        """Ground height under each tip in leg-frame z (B, n), m."""
        wx = self.world_x(tip_x, body_x)
        left = np.broadcast_to(self._left, wx.shape)
        return self._ground.height(wx, left) - self._origin_z

    def terrain_of(self, b: int) -> Terrain:
        """The terrain robot ``b`` walks on."""
        return self.courses[b] if self.courses else self.terrain

    def feet_xy(self, tip: np.ndarray) -> np.ndarray:
        """Horizontal body-frame foot positions (B, n, 2) of leg-frame tips."""
        return self._offset[None] + tip[..., :2]

    # ----- reset ------------------------------------------------------------------------------
    def reset(self, tip_x: np.ndarray, body_x: np.ndarray | float = 0.0) -> HexapodState:
        """All legs in mode -2 with their tips on the ground at leg-frame x ``tip_x`` (B, n).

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
        bx = np.broadcast_to(np.asarray(body_x, dtype=float), (b,)).copy()
        g = self.ground_z(tip_x, bx)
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
            disabled[:, i] = True
            mode[:, i] = OFF
            contact[:, i] = False
        return replace(state, disabled=disabled, mode=mode, contact=contact)

    def _off_targets(self) -> np.ndarray:
        """(n, 3) pose a leg out of the gait moves to: rest, or the manipulator pose."""
        target = self._rest.copy()
        for ev in self.events:
            if ev.kind == "manipulator":
                target[self.robot.leg_index(ev.leg)] = self._manip[0]
        return target

    # ----- mode switches ------------------------------------------------------------------
    def switch_modes(
        self, state: HexapodState, desired: np.ndarray, aep: np.ndarray | float | None = None
    ) -> np.ndarray:
        """Operation modes in force this step: the controller's wish, then physical checks.

        A stance leg (-2/-1) becomes -2 if ``desired`` is -2, else -1; a swing leg (2/1)
        becomes 2 if ``desired`` is 2, else 1.  Then: 2 -> 1 at the AEP, 1 -> -2 on
        contact, 1 -> 2 while a descending tip is blocked by higher ground (the elevator
        reflex, if on), and every -1 leg -> 2 if the mode -2 legs alone keep static
        stability.  ``aep``: where swings end (m, scalar or (B, 1); default the AEP).
        """
        r = self.robot
        aep = r.aep if aep is None else aep
        desired = np.asarray(desired)
        mode = state.mode
        stance = (mode == SUPPORT) | (mode == CANDIDATE)
        swing = (mode == RECOVER) | (mode == DESCEND)
        new = np.where(stance, np.where(desired == SUPPORT, SUPPORT, CANDIDATE), mode)
        new = np.where(swing, np.where(desired == RECOVER, RECOVER, DESCEND), new)
        new = np.where((new == RECOVER) & (state.tip[..., 0] >= aep - _EPS), DESCEND, new)
        new = np.where((new == DESCEND) & state.contact, SUPPORT, new)
        if self.config.elevator_reflex:
            # a descending tip that ran into higher ground last step rises over it
            new = np.where((new == DESCEND) & state.blocked & ~state.contact, RECOVER, new)
        new = np.where(state.disabled, OFF, new).astype(np.int8)
        cand = new == CANDIDATE
        rows = np.nonzero(cand.any(axis=1))[0]
        if rows.size:
            # a CoG on the boundary (to rounding) is not stable: keep a 1 nm guard; the
            # check runs on the robots with candidates only (row by row: the same bits)
            lift = np.zeros(cand.shape[0], bool)
            lift[rows] = margin_exceeds(
                self.feet_xy(state.tip[rows]),
                (new[rows] == SUPPORT) & state.contact[rows],
                self.config.stability_threshold + 1e-9,
            )
            new = np.where(cand & lift[:, None], RECOVER, new).astype(np.int8)
        return new

    # ----- one step -------------------------------------------------------------------------
    def step(
        self,
        state: HexapodState,
        desired: np.ndarray,
        search: np.ndarray | None = None,
        reserve: np.ndarray | None = None,
        stroke: np.ndarray | None = None,
    ) -> HexapodState:
        """Advance all robots one time step under the controller's desired modes (B, n).

        ``search`` (B, n) bool, optional: the legs whose controller asks for a search
        when their foot finds no ground (see ``_search``).  ``reserve`` (B,) m, optional:
        the travel reserve, the critical margin the body keeps while it travels: it
        advances at most Cm - reserve in a step and waits while Cm <= reserve (None:
        zero, the thesis's law).  ``stroke`` (B,) m, optional: the gait stroke Sd' <= Sd,
        centred in the working range (``travel.stroke_window``): swings end at its AEP'
        and the body travels only while the support legs are ahead of its PEP' (None: Sd,
        the thesis's law); the state's ``cm`` stays the critical margin to the PEP."""
        if reserve is not None:
            reserve = check_reserve(reserve, state.body_x.shape[0])
        r = self.robot
        aep: np.ndarray | float = r.aep
        pep: np.ndarray | float = r.pep
        if stroke is not None:
            pep, aep = stroke_window(r, check_stroke(stroke, state.body_x.shape[0], r.stroke))
        state = self._apply_events(state)
        if stability.USE_JIT:  # the same bits, compiled (robot.simulator_jit), searches too
            step_compiled = stability.kernels("gaitsynth.robot.simulator_jit").step_compiled

            return step_compiled(self, state, desired, search, aep, pep, reserve,
                                 stroke is not None)  # fmt: skip
        dt = self.config.dt
        rho, rho_z = r.swing_speed, r.vertical_speed
        phase, search_to = self._search(state, search)  # (None, None): no search under way
        active = phase is not None
        searching = phase > 0 if active else np.zeros(state.mode.shape, bool)
        mode = self.switch_modes(state, desired, aep)
        if active:
            mode = np.where(searching, DESCEND, mode).astype(np.int8)
        tip = state.tip
        x, z = tip[..., 0], tip[..., 2]
        bx = state.body_x
        support = ((mode == SUPPORT) | (mode == CANDIDATE)) & state.contact
        swing = ((mode == RECOVER) | (mode == DESCEND)) & ~searching
        n_st = support.sum(axis=1)

        # eq. 4.1: swing tips advance at rho until the AEP (last step cut at the AEP)
        vx = np.where(swing, np.clip((aep - x) / dt, 0.0, rho), 0.0)
        # eq. 4.2 (p_z corrected): mode 2 rises, mode 1 descends until contact
        z_new = np.where(mode == RECOVER, np.minimum(z + rho_z * dt, r.z_top), z)
        # a searching tip rises (1), moves back to its target (2), lowers (3)
        lowering = (mode == DESCEND) & ~state.contact
        vx_search: np.ndarray | float = 0.0
        if active:
            lowering &= ~searching | (phase == 3)
            z_new = np.where(phase == 1, np.minimum(z + rho_z * dt, r.z_top), z_new)
            vx_search = np.where(phase == 2, -np.clip((x - search_to) / dt, 0.0, rho), 0.0)
        z_new = np.where(lowering, np.maximum(z - rho_z * dt, r.z_bottom), z_new)
        geo = support_geometry(self.feet_xy(tip), support)
        cm_support = critical_margin(geo.front_margin, x, support, r.pep)
        # the travel limit: Cm, or with a gait stroke the margins to its PEP'
        lim_support = (
            cm_support if stroke is None else critical_margin(geo.front_margin, x, support, pep)
        )

        def body_speed(moving: np.ndarray, cm: np.ndarray) -> np.ndarray:
            total = np.where(moving, vx, 0.0).sum(axis=1)
            v = np.where(n_st > 0, total / np.maximum(n_st, 1), 0.0)  # eq. 3.39: v_B = -nu
            if reserve is not None:
                cm = cm - reserve
            return np.where(cm > _EPS, np.minimum(v, np.maximum(cm, 0.0) / dt), 0.0)

        # pass 1: would any swinging tip run into higher ground?  A tip in the air moves
        # (vx + v_B) dt in the world, so even one resting at the AEP is carried forward.
        v1 = body_speed(swing, lim_support)
        wx = self.world_x(x, bx)
        left = np.broadcast_to(self._left, wx.shape)
        air = swing | (searching & (phase != 2)) if active else swing
        moves = air & ((vx > 0) | (v1[:, None] > 0))
        blocked = np.zeros_like(swing)
        if moves.any():
            ahead = wx + (vx + v1[:, None]) * dt
            z_check = np.where(mode == RECOVER, z_new, z) + self._origin_z
            hmax = self._ground.max_height(
                np.where(moves, wx, 0.0), np.where(moves, ahead, 0.0), left
            )
            blocked = moves & (hmax > z_check + _EPS)
        # pass 2: blocked tips stay put in the world and limit the travel like stance legs
        if blocked.any():
            cm = critical_margin(cm_support, x, blocked, r.pep)
            lim = cm if stroke is None else critical_margin(lim_support, x, blocked, pep)
            v_b = body_speed(swing & ~blocked, lim)
        else:
            cm = cm_support
            v_b = v1
        dx_body = v_b * dt
        held = support | blocked
        vx_eff = np.where(held, -v_b[:, None], np.where(swing, vx, vx_search))
        x_new = np.clip(x + vx_eff * dt, r.pep, r.aep)
        new_bx = bx + dx_body

        # touchdown of descending tips
        g_new = self.ground_z(x_new, new_bx)
        touch = lowering & (z_new <= g_new + _EPS) & (g_new >= r.z_bottom - _EPS)
        z_new = np.where(touch, g_new, z_new)
        contact = np.where(support | touch | ((mode == DESCEND) & state.contact), True, False)

        # legs out of the gait move to their pose (z first, then x), no contact
        off = mode == OFF
        if off.any():
            target = self._off_targets()[None]
            z_off = np.where(off, np.minimum(z + rho_z * dt, target[..., 2]), z_new)
            dz_done = z_off >= target[..., 2] - _EPS
            step_x = np.clip(target[..., 0] - x, -rho * dt, rho * dt)
            x_off = np.where(off & dz_done, x + step_x, x_new)
            x_new = np.where(off, x_off, x_new)
            z_new = np.where(off, z_off, z_new)
            contact = contact & ~off
            vx_eff = np.where(off, (x_new - x) / dt, vx_eff)

        if active:  # search phases advance: risen -> move back -> lower; touchdown ends it
            phase = np.where((phase == 1) & (z_new >= r.z_top - _EPS), 2, phase)
            phase = np.where((phase == 2) & (x_new <= search_to + _EPS), 3, phase)
            done = touch | off | (phase == 3) & (z_new <= r.z_bottom + _EPS)
            phase = np.where(done, 0, phase)
            if not phase.any():
                phase = search_to = None
        new_tip = np.stack([x_new, tip[..., 1], z_new], axis=-1)
        vel = np.stack([vx_eff, np.zeros_like(vx_eff), (z_new - z) / dt], axis=-1)
        nxt = HexapodState(
            tip=new_tip,
            mode=mode,
            contact=contact,
            body_x=new_bx,
            disabled=state.disabled,
            blocked=blocked,
            tip_velocity=vel,
            speed=v_b,
            cm=np.maximum(cm, 0.0),
            sm=geo.stability_margin,
            step=state.step + 1,
            search=None if phase is None else phase.astype(np.int8),
            search_x=search_to,
            swing_end=None if stroke is None else aep[:, 0],
        )
        return nxt

    def _search(
        self, state: HexapodState, request: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray] | tuple[None, None]:
        """Search phases (B, n) and targets for this step, (None, None) if there is none.

        A foot whose controller asks for it and that hangs at the bottom of its working
        space without contact (over a hole deeper than reach) is lifted, moved back by
        Sd/4 (not behind the PEP) and lowered there; if that finds no ground either, the
        next request starts again."""
        r = self.robot
        x, z = state.tip[..., 0], state.tip[..., 2]
        start = None
        if request is not None:
            hang = (state.mode == DESCEND) & ~state.contact & (z <= r.z_bottom + _EPS)
            start = np.asarray(request, bool) & hang & (x > r.pep + _EPS)
        if state.search is None and (start is None or not start.any()):
            return None, None
        shape = state.mode.shape
        phase = np.zeros(shape, np.int8) if state.search is None else state.search.copy()
        target = np.zeros(shape) if state.search_x is None else state.search_x.copy()
        phase = np.where(state.disabled, 0, phase).astype(np.int8)  # a lost leg stops searching
        if start is not None:
            start &= phase == 0
            phase = np.where(start, 1, phase).astype(np.int8)
            target = np.where(start, np.maximum(r.pep, x - r.stroke / 4), target)
        return phase, target
