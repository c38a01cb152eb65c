"""A gait synthesizer's steps on the simulator in one compiled loop (:func:`walk`).

``runner.run`` asks ``GaitSynthesizer.compiled_steps`` (:func:`compiled_steps`) for a
run's next steps, recorded or not, and ``search_training.rollout_reward`` asks
:func:`evaluating_steps`; the loop runs them and leaves what the step by step code
leaves: the simulator's state, GARIC's networks, traces and memory, and the
synthesizer's ``last`` signals. Each step is ``GaitSynthesizer.act`` (the rewards, the
memberships and the GEM's inputs, ``learning_step.step``, the lift) and
``Simulator.step``, the same kernels on the same operands as the step by step code.
Not covered (:func:`covered`): subclasses of the synthesizer, of GARIC or of the
simulator, rewards other than the built-in ones, a step with an event (a leg lost):
the loop stops before it and the step by step code takes it, and the steps while the
working spaces move after a switch of rule bases (``GaitSynthesizer.respreading``), and
those whose lifts are guarded after one (``GaitSynthesizer.guarding``).
The critic's sigmoid is NumPy's tanh, called back from the loop (``garic.aen.tanh``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numba
import numpy as np

from gaitsynth.garic.agent import Garic
from gaitsynth.garic.asn import forward_pass
from gaitsynth.garic.learning_step import Settings, extras, no_memory
from gaitsynth.garic.learning_step import step as garic_step
from gaitsynth.robot import compiled_walk as walk_state
from gaitsynth.robot.compiled_walk import (
    full_stroke,
    put_row,
    put_rows,
    record_state,
    sim_step,
    straight_plan,
)
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.robot.stability import np_clip, sm_margin_jit
from gaitsynth.robot.travel import check_reserve, check_stroke, stroke_window
from gaitsynth.synth.inputs import memberships_and_inputs
from gaitsynth.synth.lifting import GUARD, priority_lift_jit, release_held, stall_response
from gaitsynth.synth.rules import label_arrays, memberships_both
from gaitsynth.task.modes import counted, modes_from_share
from gaitsynth.task.rewards import KINDS, mixed_rewards

#: the synthesizer's signals a recorded step keeps (``GaitSynthesizer.last``'s, in order)
SIGNALS = ("reward", "r_hat", "value", "sigma")


def reward_kinds(ctrl: Any) -> tuple[np.ndarray, float] | None:
    """Each robot's ``task.rewards.mixed_rewards`` kind (B,) and the speed-margin bound, as
    ``GaitSynthesizer.rewards`` would pass them; None unless every robot learns from a
    built-in reward (``task.rewards.mixed_rewards``'s)."""
    rewards, b = ctrl.rewards_by_name, len(ctrl.seeds)
    groups = rewards.groups(ctrl.reward_name)
    if len(groups) == 1 and groups[0][0] == rewards.default_name:
        kinds = np.full(b, KINDS.get(type(ctrl.reward), -1), dtype=np.int8)
        bound = float(getattr(ctrl.reward, "bound", 0.0))
    else:
        found = rewards.kinds(groups, ctrl.reward)
        if found is None:
            return None
        kinds, bound = np.array(found, dtype=np.int8), float(rewards.cm_bound)
    if np.any(kinds < 0):  # a plug-in, or a subclass
        return None
    return kinds, bound


def covered(ctrl: Any, sim: Any, state: HexapodState) -> bool:
    """Whether :func:`walk` steps the synthesizer ``ctrl`` (a ``GaitSynthesizer``) on
    ``sim`` from ``state`` as the step by step code would: the synthesizer's class itself
    (the one that defines ``compiled_steps``: a subclass may act otherwise), GARIC's, a
    simulator whose step is ``Simulator.step``, a batch's state; the critic on where
    it learns or explores and sigma worked out without a refusal (else ``Garic.step``
    raises); no body velocity command and a pose on the straight walk's line (the loop
    walks straight ahead)."""
    g = ctrl.garic
    refused = ctrl.explore and not g.settings.constant and np.any(g.alpha < 0)
    return (
        "compiled_steps" in vars(type(ctrl))
        and type(g) is Garic
        and type(sim).step is Simulator.step  # a subclass's own step: step by step
        and state.mode.ndim == 2
        and (ctrl.critic or not (ctrl.learn or ctrl.explore))
        and not refused
        and getattr(ctrl, "command", None) is None  # a command: step by step
        and state.body_y is None
        and state.body_yaw is None
    )


def lift_terms(ctrl: Any, aep: float | np.ndarray) -> tuple:
    """``_modes``'s ``lift_t``: whether the priority lift decides, the legs' body-frame
    offsets x and y (n,) each, where swings end (B,) (``aep``: the AEP or each robot's
    AEP') and the lift margin plus the simulator's guard (B,), as
    ``lifting.priority_lift`` passes them, and the stance shift's speed (m/s: rho under
    ``stance_shift``, else 0)."""
    b, own = len(ctrl.seeds), walk_state.own
    off = np.ascontiguousarray(ctrl.foot_offset, dtype=float)
    aep_b = np.full(b, float(aep)) if np.ndim(aep) == 0 else own(aep, float)
    need = np.full(b, float(ctrl.config.lift_margin) + GUARD)
    priority = ctrl.config.lift == "priority"
    push = float(ctrl.robot.swing_speed) if priority and ctrl.config.stance_shift else 0.0
    return (priority, own(off[:, 0], float), own(off[:, 1], float), aep_b, need, push)


def compiled_steps(
    ctrl: Any,
    sim: Any,
    state: HexapodState,
    steps: int,
    recorder: walk_state.Rows | None = None,
) -> tuple[HexapodState, int]:
    """Up to ``steps`` steps of the synthesizer ``ctrl`` on ``sim`` from ``state`` in one
    compiled loop, each recorded into ``recorder`` if given (as ``Recorder.record``
    records the state, the task shares and ``SIGNALS``): the state after them and how
    many were taken (0: not covered, the caller steps)."""
    return evaluating_steps(ctrl, sim, state, steps, recorder, np.zeros(len(ctrl.seeds)), steps)


def evaluating_steps(
    ctrl: Any,
    sim: Any,
    state: HexapodState,
    steps: int,
    recorder: walk_state.Rows | None,
    total: np.ndarray,
    warmup: int,
) -> tuple[HexapodState, int]:
    """:func:`compiled_steps`, the rewards of the steps from ``warmup`` on added to
    ``total`` (B,) in place as ``search_training.rollout_reward`` adds them. The
    synthesizer's rule base first follows the legs in the gait (``follow_legs``; a move
    of the working spaces it asks for is then left to ``Simulator.step``)."""
    follow = getattr(ctrl, "follow_legs", None)
    if follow is not None:
        follow(state)
    steps = walk_state.room(sim, state, steps)
    by_step = getattr(ctrl, "respreading", False) or getattr(ctrl, "guarding", False)
    if steps < 1 or by_step or not covered(ctrl, sim, state):
        return state, 0
    rewards = reward_kinds(ctrl)
    if rewards is None:
        return state, 0
    held = getattr(ctrl, "held", None)
    b0, n0 = state.mode.shape
    held = walk_state.own(held, np.bool_) if held is not None and held.shape == (b0, n0) else (
        np.zeros((b0, n0), np.bool_))
    g, robot, cfg, own = ctrl.garic, ctrl.robot, ctrl.config, walk_state.own
    asn = g.asn
    b, n = state.mode.shape
    short = ctrl.shortened()
    stroke = check_stroke(ctrl.stroke, b, robot.stroke) if short else np.full(b, robot.stroke)
    pep_w, aep_w = stroke_window(robot, stroke)
    reserve = ctrl.travel_reserve if np.any(ctrl.travel_reserve) else None
    if reserve is not None:
        reserve = check_reserve(reserve, b)  # raises as Simulator.step would
    learn, explore, critic = bool(ctrl.learn), bool(ctrl.explore), bool(ctrl.critic)
    mem = g.memory if critic else None
    kinds, bound = rewards
    recording = recorder is not None
    row0, rows = recorder.rows(steps, SIGNALS) if recording else (0, walk_state.no_rows(b, n, 4))
    stroke_t = (short, own(stroke, float), (robot.aep + robot.pep) / 2, float(robot.stroke),
                float(robot.pep), float(robot.aep), own(aep_w[:, 0], float),
                own(pep_w[:, 0], float))  # fmt: skip
    out_state, out_mem, nets, last = walk(
        steps, walk_state.state_tuple(state), no_memory() if mem is None else mem.arrays(learn),
        mem is not None, tuple(g.nets()), tuple(asn.tables), g.generators.typed(),
        own(g.alpha, float), tuple(g.settings), extras(g.settings), (learn, explore, critic),
        (kinds, bound, float(robot.aep), float(robot.swing_speed), float(robot.cm_max)),
        label_arrays(ctrl.gait_rules.labels), own(ctrl.swing_threshold, float),
        own(ctrl.stance_threshold, float), stroke_t,
        (bool(cfg.search_holes), float(robot.z_top), float(robot.vertical_speed)),
        np.zeros(b) if reserve is None else own(reserve, float),
        sim.tables(), rows, row0, recording, warmup, total,
        np.zeros(0) if state.swing_end is None else own(state.swing_end, float),
        lift_terms(ctrl, aep_w[:, 0] if short else robot.aep), held,
    )  # fmt: skip
    ctrl.held = held
    g.set_nets(nets)
    r, r_hat, v, sigma, w, mu, mu_pos = last
    if critic:  # Garic.step's memory
        g.remember(out_mem, w, mu, mu_pos, learn)
    else:
        g.memory = None
    ctrl.last = {"reward": r, "r_hat": r_hat, "value": v, "sigma": sigma}
    nxt = walk_state.next_state(out_state, state, steps)
    if short:
        nxt = replace(nxt, swing_end=aep_w[:, 0])
    return nxt, steps


# ----- kernels ------------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _rewards(kinds, state, end, reward_t, pep):  # noqa: ANN001, ANN202
    """``GaitSynthesizer.rewards`` of ``state`` (``task.rewards.mixed_rewards``; the
    stability reward's margin only where some robot learns from it, as ``rewards._mixed``
    works it out); ``end`` each robot's AEP' (B,), or (0,) for the AEP."""
    tip, mode, contact, _, disabled, _, vel, speed, cm, sm, _, _, _ = state
    _, bound, aep, rho, cm_max = reward_t
    margin = np.zeros(0)
    if np.any(kinds == 3):
        margin = sm_margin_jit(sm, np.ascontiguousarray(tip[:, :, 0]), mode, contact, disabled, pep)
    return mixed_rewards(kinds, mode, vel, tip, end, aep, cm, speed, margin, rho, cm_max, bound)


@numba.njit(cache=True, inline="always")
def _record(rec_t, k, state, modified, signals):  # noqa: ANN001, ANN202
    """``Recorder.record`` of a synthesizer's step into row k: the state, the applied task
    shares F' and the signals (reward, r_hat, value, sigma: ``SIGNALS``)."""
    record_state(rec_t, k, state)
    put_rows(rec_t[10], k, modified)
    put_row(rec_t[11], k, signals[0])
    put_row(rec_t[12], k, signals[1])
    put_row(rec_t[13], k, signals[2])
    put_row(rec_t[14], k, signals[3])


@numba.njit(cache=True)
def _modes(state, share, t21, t_21, lift_t, sim_t, held):  # noqa: ANN001, ANN202, PLR0913
    """``GaitSynthesizer.modes``: the modes task shares ``share`` (B, n) ask for, then the
    priority lift's order where ``lift_t`` says so (whether, the legs' body-frame x and
    y offsets (n,) each, the AEP' and the margin plus the guard (B,) each), ``held``
    (B, n) the feet that keep supporting (``GaitSynthesizer.held``)."""
    tip, mode, contact = state[0], state[1], state[2]
    wish = modes_from_share(mode, share, t21, t_21)
    priority, off_x, off_y, aep_b, need, _ = lift_t
    if not priority:
        return wish
    nb, n = mode.shape
    tip_x, px, py = np.empty((nb, n)), np.empty((nb, n)), np.empty((nb, n))
    for b in range(nb):
        for i in range(n):  # the synthesizer's feet: offset + tip, as NumPy adds them
            tip_x[b, i] = tip[b, i, 0]
            px[b, i], py[b, i] = off_x[i] + tip[b, i, 0], off_y[i] + tip[b, i, 1]
    return priority_lift_jit(wish, share, mode, contact, tip_x, px, py, aep_b, need,
                             sim_t[18], sim_t[19], sim_t[20], held)  # fmt: skip


# fmt: off
@numba.njit(cache=True)
def walk(  # noqa: ANN201, PLR0913, PLR0915
    n_steps, state, mem, has_mem, nets, tables, gens, alpha, settings, extra, flags, reward_t,
    labels, t21, t_21, stroke_t, search_t, reserve, sim_t, rec_t, row0,
    recording, warmup, total, end0, lift_t, held,
):  # noqa: ANN001
    # fmt: on
    """``n_steps`` >= 1 steps of ``GaitSynthesizer.act`` and ``Simulator.step`` (no events
    in them), from ``state`` (``compiled_walk``'s tuple).

    GARIC's: ``mem`` the memory of the last step (``Memory.arrays``) if ``has_mem``,
    ``nets``, ``tables``, ``gens``, ``alpha``, ``settings`` and ``extra`` as ``learning_step.step``
    takes them, and ``flags``:
    whether the synthesizer learns, explores and evaluates the critic (off: r_hat and
    the value NaN, nothing remembered). The synthesizer's: ``reward_t`` each robot's
    reward kind (``task.rewards.mixed_rewards``), the speed-margin bound, the AEP, rho and
    Cm_max; ``labels`` the label arrays; the thresholds ``t21``, ``t_21`` (B,);
    ``stroke_t`` whether some robot walks a gait stroke, the strokes (B,), the middle of
    the working range, Sd, PEP, AEP, and AEP' and PEP' (B,) each; ``search_t`` whether
    every leg requests a search, the robot's z_top and vertical speed for the GEM;
    ``reserve`` (B,) (zeros: none); ``sim_t`` the simulator's tables
    (``Simulator.tables``); ``recording``: step k's state, F' and signals written
    into row ``row0`` + k of the recorder's arrays ``rec_t`` (``Recorder.rows``); the
    rewards of steps ``warmup`` on added to ``total`` (B,) in place; ``end0`` the AEP'
    where the state's swings ended (its ``swing_end``, or (0,)); ``lift_t`` as
    ``_modes`` takes it; ``held`` (B, n) the synthesizer's held feet, updated in place.

    Returns the state, the memory, the networks, and the last step's reward, r_hat,
    value, sigma, rule strengths and memberships (gated and not)."""
    learn, explore, critic = flags
    kinds, _, aep, rho, _ = reward_t
    lab_c, lab_sl, lab_sr, lab_swing = labels
    short, stroke, mid, sd, pep, robot_aep, aep_row, pep_row = stroke_t
    request_all, z_top, rho_z = search_t
    nb, n = state[1].shape
    request = np.full((nb, n), request_all, dtype=np.bool_)
    window = (aep_row, pep_row) if short else full_stroke(nb, sim_t)
    plan = straight_plan(nb, n)
    end = end0
    no_start = np.zeros(0, dtype=np.bool_)
    r, r_hat, v, sigma = np.zeros(nb), np.full(nb, np.nan), np.full(nb, np.nan), np.zeros(nb)
    w = np.zeros((tables[0].shape[0], nb))
    mu, mu_pos = np.zeros((nb, n, lab_c.size)), np.zeros((nb, n, lab_c.size))
    push, relocate = np.zeros(nb), np.full((nb, n), np.nan)
    for step in range(n_steps):
        tip, mode, _, _, disabled, _, vel, _, _, _, _, _, _ = state
        if lift_t[5] > 0.0:
            release_held(held, mode, disabled)
        r, failure = _rewards(kinds, state, end, reward_t, sim_t[8])
        tip_x = np.ascontiguousarray(tip[:, :, 0])
        if short:  # travel.from_stroke: [PEP', AEP'] stretched onto [PEP, AEP], clipped
            for i in range(nb):
                scale = sd / stroke[i]
                for j in range(n):
                    tip_x[i, j] = np_clip(mid + (tip_x[i, j] - mid) * scale, pep, robot_aep)
        if critic:
            mu, mu_pos, x_eval = memberships_and_inputs(
                tip_x, mode, disabled, lab_c, lab_sl, lab_sr, lab_swing, tip, vel, aep, z_top,
                rho, rho_z,
            )  # fmt: skip
            v, y, r_hat, run, v_ref, nets, w, rec, dfdp, sigma, modified, _ = garic_step(
                x_eval, mu, mu_pos, r, failure, no_start, mem, has_mem, nets, tables, gens,
                alpha, settings, extra, learn, explore,
            )  # fmt: skip
            if not learn:  # GaitSynthesizer.act: counts only while learning
                applied = _modes(state, modified, t21, t_21, lift_t, sim_t, held)
                mask = np.ones(mode.shape, dtype=np.bool_)
            elif lift_t[0]:  # the priority lift: its modes of F' and of F, compared
                applied = _modes(state, modified, t21, t_21, lift_t, sim_t, held)
                wished = _modes(state, rec, t21, t_21, lift_t, sim_t, held)
                mask = np.empty(mode.shape, dtype=np.bool_)
                for b in range(nb):
                    for i in range(n):
                        mask[b, i] = wished[b, i] != applied[b, i] and not disabled[b, i]
            else:
                applied, mask = counted(mode, rec, modified, t21, t_21, disabled)
            mem = (x_eval, y, v, rec, modified, sigma, dfdp, mask, run, v_ref)
            has_mem = True
        else:  # neither learning nor exploring: the ASN's pass alone
            mu, mu_pos = memberships_both(tip_x, mode, disabled, lab_c, lab_sl, lab_sr, lab_swing)
            s = Settings(*settings)  # learn: False here, a bool as garic_step's (one signature)
            w, modified, _ = forward_pass(mu, mu_pos, nets[3], tables, s.k, s.gate_floor,
                                          s.fallback, learn)  # fmt: skip
            applied = _modes(state, modified, t21, t_21, lift_t, sim_t, held)
        if step >= warmup:
            for i in range(nb):
                total[i] += r[i]
        stepping = False
        if lift_t[5] > 0.0:  # GaitSynthesizer.act's stance shift of a stalled gait
            stepping = stall_response(applied, mode, state[2], disabled, tip, lift_t[1],
                                      lift_t[2], state[7], held, sim_t[8], sim_t[9] - sim_t[8],
                                      lift_t[4][0], lift_t[5], sim_t[18], sim_t[19], sim_t[20],
                                      push, relocate)  # fmt: skip
        state = sim_step(state, applied, request, request_all, reserve, window, sim_t, plan,
                         push, relocate, stepping)  # fmt: skip
        end = aep_row if short else np.zeros(0)
        if recording:
            _record(rec_t, row0 + step, state, modified, (r, r_hat, v, sigma))
    return state, mem, nets, (r, r_hat, v, sigma, w, mu, mu_pos)
