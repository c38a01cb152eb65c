"""The gait synthesizer as a controller (thesis section 3.2): GSM + GEM + GMM on the robot.

Every step: the reinforcement of the last step and the legs' states come in; the GEM evaluates
the state and forms r_hat; with learning on, the GEM and the GSM's consequent labels learn;
the GSM recommends a task share M per leg from the rule base; the GMM perturbs it, sigma =
alpha exp(-r_hat); thresholds turn M into modes (stance: -2 if M < T(-2,-1) else -1; swing: 2
if M > T(2,1) else 1); the simulator's physical checks have the last word. Only perturbations
that changed a leg's mode teach the GSM (section 3.2.4's minimum deviation).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

import numpy as np
from pydantic import BaseModel, Field, model_serializer, model_validator

from gaitsynth.errors import STRICT
from gaitsynth.gaits.patterns import GaitPattern
from gaitsynth.garic.agent import Garic, GaricConfig
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.controller import Action, every_leg
from gaitsynth.robot.events import LegEvent, legs_out
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.robot.stability import margin_exceeds, others, pairs
from gaitsynth.robot.travel import (
    command_plan,
    from_stroke,
    onto_stroke,
    stroke_positions,
    stroke_window,
)
from gaitsynth.synth import session
from gaitsynth.synth.inputs import N_EVAL_PER_LEG, observed
from gaitsynth.synth.legs_lost import rules_without
from gaitsynth.synth.lifting import (
    GUARD,
    guarded_lifts,
    priority_lift,
    release_held,
    stall_response,
)
from gaitsynth.synth.rules import (
    TRIPOD_STROKES,
    GaitRuleBase,
    build_rule_base,
    check_tripod_strokes,
    label_arrays,
    leg_memberships_both,
)
from gaitsynth.task.modes import counted_of, modes_from_share
from gaitsynth.task.rewards import CM_BOUND, REWARD_NAMES, RewardsByName, make_reward

LegSwitch = Literal["lost", "out", "off"]
#: the default ``SynthesizerConfig.leg_switch``: off, the robot's own rule base throughout
#: (after R1 is lost the six-legged base walks faster than the switch to the five legs'
#: in this model: docs/decisions/leg-loss-switch.md)
LEG_SWITCH: LegSwitch = "off"
#: the event kinds each ``leg_switch`` follows
_SWITCH_KINDS: dict[str, tuple[str, ...]] = {
    "lost": ("disable",),
    "out": ("disable", "manipulator"),
    "off": (),
}
#: the default ``SynthesizerConfig.switch_guard``: after a switch the working-space moves
#: and the lifts are guarded (``move_working_spaces``, ``lifting.guarded_lifts``;
#: docs/decisions/switch-lift-guard.md)
SWITCH_GUARD = True
#: the default ``SynthesizerConfig.stance_shift``: a stalled gait's body moves on its
#: stance legs (docs/decisions/stance-shift.md)
STANCE_SHIFT = True


class SynthesizerConfig(BaseModel):
    """Settings of the gait synthesizer (thesis defaults: alpha 0.15, T21 0.1, T-2-1 -0.1)."""

    model_config = STRICT

    garic: GaricConfig = Field(default_factory=GaricConfig)
    swing_threshold: float = Field(
        0.1, ge=-2, le=2, description="T(2,1): a swing leg stays 2 if M > it"
    )
    stance_threshold: float = Field(
        -0.1, ge=-2, le=2, description="T(-2,-1): a stance leg stays -2 if M < it"
    )
    reward: str = Field("speed", description="speed, margin, speed-margin or stability")
    cm_bound: float = Field(
        CM_BOUND, gt=0, le=10, description="Cm bound of the speed-margin reward, m"
    )
    search_holes: bool = Field(
        True, description="a foot that finds no ground is lifted, moved back Sd/4, lowered"
    )
    tripod_strokes: tuple[int, ...] = Field(
        TRIPOD_STROKES, description="tripod strokes in the rule base, quarters of Sd (1..4)"
    )
    lift: Literal["joint", "priority"] = Field(
        "joint",
        description="which swing candidates lift: all together if the mode -2 legs alone are "
        "stable (joint, the thesis) or one at a time in task-share order (priority, "
        "gaitsynth.synth.lifting)",
    )
    lift_margin: float = Field(
        0.0, ge=0, le=10, description="priority lift: the margin Sm the legs left must keep, m"
    )
    leg_switch: LegSwitch = Field(
        LEG_SWITCH,
        description="which legs out of the gait switch the rule base to the one generated "
        "for the legs left, their working spaces re-spread (thesis 6.2): lost (a leg lost "
        "for good), out (lost or held as a manipulator; back when it returns) or off (the "
        "robot's own rule base throughout, the lost legs matching every label)",
    )
    switch_guard: bool = Field(
        SWITCH_GUARD,
        description="after a switch to the rule base of the legs left: a stance leg that "
        "could not lift keeps its working space where it is, a lift that would leave the "
        "rearmost stance leg unable to lift waits, and legs that all stand lift rearmost "
        "first (gaitsynth.synth.lifting.guarded_lifts)",
    )

    stance_shift: bool = Field(
        STANCE_SHIFT,
        description="priority lift: when no leg swings and none can lift (the gait has "
        "stalled), the body moves forward on its stance legs, within Cm, until a leg can "
        "(gaitsynth.synth.lifting.stalled; docs/decisions/stance-shift.md)",
    )

    @model_validator(mode="after")
    def _check(self) -> SynthesizerConfig:
        make_reward(self.reward, self.cm_bound)  # raises on an unknown name
        check_tripod_strokes(self.tripod_strokes)
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):  # noqa: ANN001, ANN202
        """The settings as written, ``leg_switch`` only where it is not its default: the
        files of the settings that came before it read (and hash) as they did."""
        out = handler(self)
        if isinstance(out, dict) and self.leg_switch == LEG_SWITCH:
            out.pop("leg_switch", None)
        if isinstance(out, dict) and self.switch_guard == SWITCH_GUARD:
            out.pop("switch_guard", None)
        if isinstance(out, dict) and self.stance_shift == STANCE_SHIFT:
            out.pop("stance_shift", None)
        return out


#: the dtype of ``reward_name``: room for every name (a narrower one truncates a name
#: written into it in place, "speed" -> "margin" giving "margi")
_NAMES_DTYPE = f"<U{max(map(len, REWARD_NAMES))}"


class GaitSynthesizer:
    """A batch of gait synthesizers, robot b seeded by ``seeds[b]`` (learning state kept
    across runs: each ``run`` is one training session)."""

    name = "synth"

    def __init__(
        self,
        robot: RobotConfig,
        config: SynthesizerConfig,
        seeds: list[int],
        rule_base: GaitRuleBase | None = None,
        learn: bool = True,
        explore: bool = True,
        start: GaitPattern | None = None,
    ) -> None:
        self.robot = robot
        self.start = start
        self.config = config
        self.seeds = list(seeds)
        self.held = np.zeros((len(self.seeds), robot.n_legs), np.bool_)
        self.rule_base = rule_base or build_rule_base(robot, tripod_strokes=config.tripod_strokes)
        #: the rule base in use: ``rule_base``, or the one of the legs left in the gait
        #: (``follow_legs``, ``SynthesizerConfig.leg_switch``)
        self.gait_rules = self.rule_base
        #: the legs out of the gait ``gait_rules`` was chosen for
        self.legs_out: frozenset[str] = frozenset()
        self._events: tuple[LegEvent, ...] = ()
        self._sim: Simulator | None = None  # the simulator of the run (``reset``)
        #: (n,) m: where the working spaces are on their way to (``follow_legs``; None:
        #: where they are)
        self._target_shift: np.ndarray | None = None
        self._moved = np.zeros(robot.n_legs)  #: the shift ``foot_offset`` includes
        self.reward = make_reward(config.reward, config.cm_bound)
        n_eval = N_EVAL_PER_LEG * robot.n_legs + 1
        self.garic = Garic(self.rule_base.rules, n_eval, config.garic, self.seeds)
        #: each robot's generator of random starts (``initial_tip_x``), kept by checkpoints
        self.start_rngs = [
            np.random.default_rng(np.random.SeedSequence(s).spawn(3)[2]) for s in self.seeds
        ]
        self.foot_offset = robot.foot_xy_offset()
        self.learn, self.explore = learn, explore
        #: False: the critic is not evaluated (r_hat, value NaN), in sessions that neither
        #: learn nor explore and whose extras no one reads (``rollout_reward``)
        self.critic = True
        #: (B,) m: the critical margin each robot's body keeps while it travels
        #: (``Simulator.step``); zero is the thesis's law; learnt by the improved learner
        #: (``search_training.reserve_search``)
        self.travel_reserve = np.zeros(len(self.seeds))
        #: (B,) m: each robot's gait stroke Sd' <= Sd, centred in the working range: its
        #: legs step between PEP' and AEP' (``Simulator.step``), and its rule base reads
        #: their positions on that stroke; Sd is the thesis's; learnt by the improved
        #: learner (``search_training.stroke_search``)
        self.stroke = np.full(len(self.seeds), robot.stroke)
        #: (B,) T(2,1) and T(-2,-1) of each robot (section 3.2.2): the config's for every
        #: robot, unless a caller batches robots of several settings in one synthesizer
        #: (``gaitsynth.experiments.learners.prepare``)
        self.swing_threshold = np.full(len(self.seeds), config.swing_threshold)
        self.stance_threshold = np.full(len(self.seeds), config.stance_threshold)
        #: (B,) the reward each robot learns from (a name of ``REWARD_NAMES``): the
        #: config's for every robot, unless a caller batches robots of several settings
        self.reward_name = np.full(len(self.seeds), config.reward, dtype=_NAMES_DTYPE)
        self.rewards_by_name = RewardsByName(config.reward, config.cm_bound)
        self.last: dict[str, np.ndarray] = {}
        #: the body velocity command, (3,) or (B, 3): vx, vy m/s, yaw rate rad/s, body frame
        #: (None: straight ahead, the thesis's walk); a path follower sets it every step.
        #: The rule base then reads each tip's position along its leg's own stroke
        #: (``travel.stroke_positions``)
        self.command: np.ndarray | None = None

    #: many steps in one compiled loop where it covers them (``runner.run``: the same bits;
    #: the rule base first follows the legs, ``follow_legs``)
    compiled_steps = session.compiled_steps
    #: the per-robot settings (B,) that ``copies``, ``robots`` and ``tiled`` carry
    PER_ROBOT = (
        "travel_reserve", "stroke", "swing_threshold", "stance_threshold", "reward_name",
        "alpha",
    )  # fmt: skip

    def __getstate__(self) -> dict:
        """The synthesizer as copies and pickles keep it: without the run's simulator
        (a link that ``reset`` makes, not learnt state)."""
        state = self.__dict__.copy()
        state["_sim"] = None
        return state

    @property
    def alpha(self) -> np.ndarray:
        """(B,) each robot's exploration scale (``Garic.alpha``)."""
        return self.garic.alpha

    @alpha.setter
    def alpha(self, value: np.ndarray) -> None:
        self.garic.alpha = np.asarray(value, dtype=float)

    def rewards(self, state: HexapodState) -> tuple[np.ndarray, np.ndarray]:
        """Each robot's reward and failure flag (B,) from its own ``reward_name``: every
        reward the batch uses taken over the batch, each robot's picked (a reward is
        robot by robot, so a robot gets the same bits as in a batch of its own)."""
        return self.rewards_by_name(self.reward_name, state, self.robot, self.reward)

    def robots(self, rows: np.ndarray, seeds: list[int]) -> GaitSynthesizer:
        """A synthesizer of robots ``rows`` of this one (repeats allowed), seeded by
        ``seeds`` (one per row): their learnt labels and per-robot settings, learning and
        exploration off (the rollouts of ``gaitsynth.synth.search_training``)."""
        rows = np.asarray(rows, dtype=np.int64)
        if len(seeds) != rows.size:
            raise ValueError(f"{rows.size} rows need as many seeds, got {len(seeds)}")
        out = GaitSynthesizer(self.robot, self.config, seeds, self.rule_base)
        out.garic.asn.params[:] = self.garic.asn.params[rows]
        for name in self.PER_ROBOT:
            setattr(out, name, getattr(self, name)[rows].copy())
        out.learn, out.explore = False, False
        return out

    def initial_tip_x(self, sim: Simulator, batch: int, rng: np.random.Generator) -> np.ndarray:
        """Random tip positions in [PEP, AEP], each robot from its own seed (thesis 5.1),
        or the phase positions of ``start`` (a pattern) when given.  A robot on a gait
        stroke stands up in its window [PEP', AEP']: the same draws, scaled about the
        middle (legs ahead of AEP' could never swing, nor the body move)."""
        if batch != len(self.seeds):
            raise ValueError(f"this synthesizer has {len(self.seeds)} robots, not {batch}")
        r = sim.robot
        if self.start is not None:
            return np.tile(self.start.initial_tip_x(r), (batch, 1))
        x = np.stack([g.uniform(r.pep, r.aep, r.n_legs) for g in self.start_rngs])
        return onto_stroke(r, x, self.stroke) if self.shortened() else x

    def skip_starts(self, sessions: int) -> None:
        """Draw and discard every robot's next ``sessions`` random starts (what that many
        sessions would draw), so that the next session starts where it would after them."""
        if self.start is None:
            r = self.robot
            for g in self.start_rngs:
                for _ in range(sessions):
                    g.uniform(r.pep, r.aep, r.n_legs)

    def copies(self, k: int) -> GaitSynthesizer:
        """A synthesizer of k copies of each robot (robot-major), their learnt parameters,
        reserve, stroke and exploration stream's state; copy e starts from its robot's
        e-th next start. This one's streams are not touched."""
        seeds = [s for s in self.seeds for _ in range(k)]
        out = GaitSynthesizer(self.robot, self.config, seeds, self.rule_base, start=self.start)
        out.garic.load_state_dict(
            {name: np.repeat(v, k, axis=0) for name, v in self.garic.state_dict().items()}
        )
        for name in self.PER_ROBOT:
            setattr(out, name, np.repeat(getattr(self, name), k))
        r = self.robot
        for i, (g, e) in enumerate(zip(out.start_rngs, out.garic.rngs, strict=True)):
            e.bit_generator.state = self.garic.rngs[i // k].bit_generator.state
            g.bit_generator.state = self.start_rngs[i // k].bit_generator.state
            for _ in range(i % k):  # the draws skip_starts makes
                g.uniform(r.pep, r.aep, r.n_legs)
        out.learn, out.explore = self.learn, self.explore
        return out

    def tiled(self, k: int) -> GaitSynthesizer:
        """k copies of the whole batch, copy-major (robot b of copy c at c B + b): what k
        deep copies would walk (on k courses, say), as one batch (``merged``)."""
        if k < 1:
            raise ValueError(f"k must be >= 1, got {k}")
        return GaitSynthesizer.merged([self] * k)

    def config_of(self, b: int) -> SynthesizerConfig:
        """Robot b's settings as a config: ``config`` with its own reward, thresholds and
        exploration scale (what a merged batch's robots differ in)."""
        cfg = self.config
        own = {
            "reward": str(self.reward_name[b]),
            "swing_threshold": float(self.swing_threshold[b]),
            "stance_threshold": float(self.stance_threshold[b]),
        }
        if all(getattr(cfg, k) == v for k, v in own.items()) and self.alpha[b] == cfg.garic.alpha:
            return cfg
        garic = cfg.garic.model_copy(update={"alpha": float(self.alpha[b])})
        return cfg.model_copy(update={**own, "garic": garic})

    @staticmethod
    def batch_key(config: SynthesizerConfig) -> str:
        """What robots of one batch must share: the config but for what is per robot
        (reward, thresholds, exploration scale)."""
        garic = config.garic.model_copy(update={"alpha": 0.0})
        update = {"swing_threshold": 0.0, "stance_threshold": 0.0, "reward": "", "garic": garic}
        return config.model_copy(update=update).model_dump_json()

    @classmethod
    def merge_problem(cls, parts: list[GaitSynthesizer]) -> str | None:
        """Why ``parts`` cannot be ``merged`` (None: they can)."""
        if not parts:
            return "merging needs at least one synthesizer"
        first = parts[0]
        key = cls.batch_key(first.config)
        for p in parts[1:]:
            if p.robot != first.robot or cls.batch_key(p.config) != key:
                return ("merged synthesizers must share the robot and their config but for "
                        "reward, thresholds and alpha")  # fmt: skip
            if p.start != first.start or (p.learn, p.explore) != (first.learn, first.explore):
                return "merged synthesizers must share the start and learning switches"
            if p.rule_base is not first.rule_base and not np.array_equal(
                p.rule_base.rules.antecedents, first.rule_base.rules.antecedents
            ):
                return "merged synthesizers must share the rule base"
        if first.config.garic.shared and len(parts) > 1:
            return "robots that pool their parameters (shared) cannot be merged"
        return None

    @classmethod
    def merged(cls, parts: list[GaitSynthesizer]) -> GaitSynthesizer:
        """One batch of the robots of ``parts`` in order, each in its part's state as a run
        starts it: learnt parameters, per-robot settings (its part's reward, thresholds
        and exploration scale among them), the exploration and start generators' states.
        Parts must share the robot, rule base, ``batch_key``, start and learning switches;
        robots learn alone (``GaricConfig.shared`` pools over the batch: refused). A
        robot walks as in its part's own batch, bit for bit (batches of two or more)."""
        problem = cls.merge_problem(parts)
        if problem:
            raise ValueError(problem)
        first = parts[0]
        seeds = [s for p in parts for s in p.seeds]
        out = cls(first.robot, first.config, seeds, first.rule_base, start=first.start)
        states = [p.garic.state_dict() for p in parts]
        out.garic.load_state_dict({n: np.concatenate([d[n] for d in states]) for n in states[0]})
        for name in cls.PER_ROBOT:
            setattr(out, name, np.concatenate([getattr(p, name) for p in parts]))
        for new, old in (
            (out.garic.rngs, [g for p in parts for g in p.garic.rngs]),
            (out.start_rngs, [g for p in parts for g in p.start_rngs]),
        ):
            for g, o in zip(new, old, strict=True):
                g.bit_generator.state = o.bit_generator.state
        out.learn, out.explore = first.learn, first.explore
        return out

    def reset(self, sim: Simulator, state: HexapodState) -> None:
        self.garic.begin()
        self._sim, self._events = sim, tuple(sim.events)
        self._target_shift = None
        #: (B, n) bool: feet of a stalled gait that stepped back and keep supporting
        #: until the leg they made room for swings (``lifting.hold_after_steps``)
        self.held = np.zeros((len(self.seeds), self.robot.n_legs), np.bool_)
        if np.any(self._moved):
            self._moved = np.zeros(self.robot.n_legs)
            self.foot_offset = self.robot.foot_xy_offset()
        self.use_rules(self.rule_base, frozenset())
        self.follow_legs(state)

    def use_rules(self, rules: GaitRuleBase, out: frozenset[str]) -> None:
        """Select by ``rules`` (over all legs), chosen for the legs ``out`` out of the
        gait; the learnt labels, the critic and GARIC's memory carry over."""
        if rules is not self.gait_rules:
            self.garic.use_rules(rules.rules)
            self.gait_rules = rules
        self.legs_out = out

    def follow_legs(self, state: HexapodState) -> None:
        """Before the step of ``state``: if the run's events of steps <= its step leave
        other legs out of the gait (those ``SynthesizerConfig.leg_switch`` follows) than
        ``gait_rules`` was chosen for, switch to the rule base of the legs left
        (``legs_lost.rules_without``; the robot's own with none out, or where the method
        gives none); then move the working spaces towards where that rule base was built
        for (``move_working_spaces``)."""
        kinds = _SWITCH_KINDS[self.config.leg_switch]
        if not kinds or not self._events:
            return
        if self._sim is not None:  # the priority lift's feet: in the frames of this step
            moved = self._sim.workspace_shift
            if not np.array_equal(moved, self._moved):
                self._moved = moved
                self.foot_offset = self.robot.foot_xy_offset()
                self.foot_offset[:, 0] += moved
        out = legs_out(self._events, state.step, kinds)
        if out != self.legs_out:
            found = rules_without(self.robot, out, self.config.tripod_strokes) if out else None
            n = self.robot.n_legs
            rules, shift = found if found is not None else (self.rule_base, np.zeros(n))
            self.use_rules(rules, out)
            if self._sim is not None and self._sim.robot == self.robot:
                self._target_shift = np.array(shift, dtype=float)
        self.move_working_spaces(state)

    @property
    def respreading(self) -> bool:
        """Whether the working spaces are still on their way to where the last switch's
        rule base was built for (each step may move them: compiled loops leave such
        steps to ``act``)."""
        return self._target_shift is not None

    @property
    def guarding(self) -> bool:
        """Whether this step's lifts are guarded (``lifting.guarded_lifts``): some legs are
        out of the gait under a switched rule base and ``switch_guard`` is on (compiled
        loops leave such steps to ``act``)."""
        return bool(self.legs_out) and self.gait_rules is not self.rule_base and (
            self.config.switch_guard)  # fmt: skip

    def move_working_spaces(self, state: HexapodState) -> None:
        """Ask the simulator to move the working spaces towards the target of the last
        switch (``Simulator.respread``), as far as every robot's legs let them this step:
        a leg's frame moves forward no further than its stance feet are ahead of its PEP
        (a foot never falls behind its working space; one at its PEP waits for its
        swing), back no further than its tips are behind its AEP; with ``switch_guard``
        a stance leg that could not lift now (the others alone would not hold the CoG)
        does not move forward at all (brought to its PEP it would stop the body with no
        leg able to free it: docs/decisions/switch-lift-guard.md). Robots of a batch
        share the simulator's working spaces, so the slowest leg of the batch sets the
        pace."""
        sim, target = self._sim, self._target_shift
        if target is None or sim is None or sim.respread_pending:
            return
        cur = sim.workspace_shift
        r = self.robot
        x, on = state.tip[..., 0], ~state.disabled
        stance = on & ((state.mode == -2) | (state.mode == -1))
        ahead = x - r.pep
        if self.config.switch_guard:
            ahead = np.where(stance & ~self.could_lift(state), 0.0, ahead)
        fwd = np.where(stance, ahead, np.inf).min(axis=0)
        back = np.where(on, r.aep - x, np.inf).min(axis=0)
        delta = target - cur
        move = np.where(delta > 0, np.minimum(delta, np.maximum(fwd, 0.0)),
                        np.maximum(delta, -np.maximum(back, 0.0)))  # fmt: skip
        new = np.where(np.abs(target - (cur + move)) < 1e-12, target, cur + move)
        if np.array_equal(new, target):
            self._target_shift = None
        if not np.array_equal(new, cur):
            sim.respread(new)

    def could_lift(self, state: HexapodState) -> np.ndarray:
        """(B, n): whether each leg's lift would leave the other stance legs in contact
        holding the CoG (static stability, the simulator's guard) where the feet are."""
        feet = self.foot_offset[None] + state.tip[..., :2]
        sup = ~state.disabled & state.contact & ((state.mode == -2) | (state.mode == -1))
        out = np.zeros(sup.shape, dtype=bool)
        for j in range(sup.shape[1]):
            rest = sup.copy()
            rest[:, j] = False
            out[:, j] = margin_exceeds(feet, rest, GUARD)
        return out

    def shortened(self) -> bool:
        """Whether some robot steps on a gait stroke shorter than Sd."""
        s, sd = self.stroke, self.robot.stroke
        return any(x != sd for x in s.tolist()) if s.size < 32 else bool(np.any(s != sd))

    def stroke_x(self, tip_x: np.ndarray) -> np.ndarray:
        """Tip x (B, n) as the rule base reads it: each robot's gait stroke [PEP', AEP']
        stretched onto [PEP, AEP] (clipped there); the tip x itself on the full stroke."""
        return from_stroke(self.robot, tip_x, self.stroke) if self.shortened() else tip_x

    def modes(
        self, state: HexapodState, share: np.ndarray, aep: np.ndarray | float | None = None
    ) -> np.ndarray:
        """The modes that task shares ``share`` (B, n) ask of the legs (thresholds, then the
        lift order of ``SynthesizerConfig.lift``); ``aep``: where each robot's swings end
        (m, scalar or (B, 1); default: from its gait stroke)."""
        cfg = self.config
        wish = modes_from_share(state.mode, share, self.swing_threshold, self.stance_threshold)
        if cfg.lift == "joint":
            return wish
        feet = self.foot_offset[None] + state.tip[..., :2]
        if aep is None:
            aep = stroke_window(self.robot, self.stroke)[1] if self.shortened() else self.robot.aep
        held = self.held if self.held.shape == wish.shape and self.held.any() else None
        return priority_lift(wish, share, state.mode, state.contact, state.tip[..., 0], feet,
                             aep, cfg.lift_margin, held)  # fmt: skip

    def stall_response(
        self, state: HexapodState, modes: np.ndarray
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """``Action.push`` and ``Action.relocate`` for the desired ``modes`` (B, n) from
        ``state`` (``lifting.stall_response``, the compiled loop's kernel; ``held``
        updated): None where no robot's gait stalled or no foot steps back."""
        b, n = modes.shape
        c, robot = np.ascontiguousarray, self.robot
        push, back = np.empty(b), np.empty((b, n))
        off = c(self.foot_offset, dtype=float)
        stepping = stall_response(
            c(modes, dtype=np.int8), c(state.mode, dtype=np.int8), c(state.contact, dtype=bool),
            c(state.disabled, dtype=bool), c(state.tip, dtype=float), c(off[:, 0]), c(off[:, 1]),
            c(state.speed, dtype=float), self.held, float(robot.pep),
            float(robot.aep - robot.pep), float(self.config.lift_margin) + GUARD,
            float(robot.swing_speed), *pairs(n), others(n), push, back,
        )  # fmt: skip
        stall = push > 0.0
        return (stall if _any(stall) else None), (back if stepping else None)

    def act(self, state: HexapodState) -> Action:
        cfg, robot = self.config, self.robot
        self.follow_legs(state)
        if self.held.shape != state.mode.shape:
            self.held = np.zeros(state.mode.shape, np.bool_)
        elif self.held.any():
            release_held(self.held, state.mode, state.disabled)
        r, failure = self.rewards(state)
        short = self.shortened()  # once a step: the stroke's window for every use below
        aep = stroke_window(robot, self.stroke)[1] if short else robot.aep
        tip_x, seen = state.tip[..., 0], state
        if self.command is not None:  # each tip along its own leg's stroke, GSM and GEM
            seen = along_strokes(state, robot, self.command)
            tip_x = seen.tip[..., 0]
        x = from_stroke(robot, tip_x, self.stroke) if short else tip_x
        if self.critic:  # the memberships and the GEM's inputs in one kernel
            mu, mu_pos, x_eval = observed(label_arrays(self.gait_rules.labels), x, seen, robot)
        else:
            mu, mu_pos = leg_memberships_both(self.gait_rules.labels, x, state.mode, state.disabled)
            x_eval = None

        applied: dict[str, np.ndarray] = {}  # the shares counts saw applied, their modes

        def counts(rec: np.ndarray, mod: np.ndarray) -> np.ndarray:
            applied["shares"] = mod
            if cfg.lift == "joint":  # both shares' modes and where they differ, one kernel
                applied["modes"], mask = counted_of(
                    state.mode, rec, mod, self.swing_threshold, self.stance_threshold,
                    state.disabled)  # fmt: skip
                return mask
            applied["modes"] = self.modes(state, mod, aep)
            return (self.modes(state, rec, aep) != applied["modes"]) & ~state.disabled

        step = self.garic.step(mu, x_eval, r, failure,
                               counts if self.learn else None,  # only learning reads them
                               learn=self.learn, explore=self.explore, mu_gate=mu_pos,
                               critic=self.critic)  # fmt: skip
        # the applied shares' modes: counts' if it saw these very shares (the same state
        # and arrays, so the same modes), else worked out here
        reuse = applied.get("shares") is step.modified
        modes = applied["modes"] if reuse else self.modes(state, step.modified, aep)
        if self.guarding:
            feet = self.foot_offset[None] + state.tip[..., :2]
            aep_b = aep if np.ndim(aep) == 0 else np.asarray(aep).reshape(-1)
            modes = guarded_lifts(modes, state.mode, state.contact, state.disabled,
                                  state.tip[..., 0], feet, aep_b).astype(modes.dtype)  # fmt: skip
        self.last = {"reward": r, "r_hat": step.r_hat, "value": step.value, "sigma": step.sigma}
        push, relocate = None, None
        if cfg.lift == "priority" and cfg.stance_shift:
            push, relocate = self.stall_response(state, modes)
        search = every_leg(modes.shape) if cfg.search_holes else None
        reserve = self.travel_reserve if _any(self.travel_reserve) else None
        return Action.made(modes=modes, task_share=step.modified, extras=dict(self.last),
                           search=search, travel_reserve=reserve,
                           stroke=self.stroke if short else None,
                           command=self.command, push=push, relocate=relocate)  # fmt: skip


def along_strokes(state: HexapodState, robot: RobotConfig, command: np.ndarray) -> HexapodState:
    """``state`` as the synthesizer reads it under a body velocity command: each tip's x
    and x velocity along its own leg's stroke, scaled onto [PEP, AEP]
    (``travel.stroke_positions``), what the rule base and the GEM were made for."""
    _, u, ratio, _ = command_plan(robot, command, state.batch)
    tip, vel = state.tip.copy(), state.tip_velocity.copy()
    tip[..., 0] = stroke_positions(state.tip, u, ratio, robot)
    vel[..., 0] = (state.tip_velocity[..., 0] * u[..., 0]
                   + state.tip_velocity[..., 1] * u[..., 1]) / ratio  # fmt: skip
    return replace(state, tip=tip, tip_velocity=vel)


def _any(a: np.ndarray) -> bool:
    """``a.any()``, for a few robots without NumPy's reduction (2 us a step at B = 1)."""
    return any(a.tolist()) if a.size < 32 else bool(a.any())
