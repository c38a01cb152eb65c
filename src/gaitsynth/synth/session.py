"""A learning synthesizer's steps on the simulator in one compiled loop, where it covers them.

``runner.run`` asks ``GaitSynthesizer.compiled_steps`` for a run's next steps (recorded
or not); this module says whether ``session_jit.learning_steps`` covers them
and, if so, runs it and leaves what the step by step loop leaves: the simulator's
state, GARIC's networks and memory, and the synthesizer's ``last`` signals (the same
bits). Covered: numba installed, ``GAITSYNTH_JIT`` not 0; a plain ``GaitSynthesizer``
and ``Simulator``; learning and exploration on; GARIC's one-call step usable
(``garic.learning_step.usable``: the thesis preset's updates, robots learning alone;
fewer than ``LOOP_BELOW`` robots); every robot on the full stroke; built-in rewards; a step that
is not a start state. With learning and exploration off (a recorded evaluation, a
search's rollout: ``evaluating_steps``): any batch, gait strokes and the critic on or
off too. The loop stops before
a step with an event (a leg lost), which the step by step code then takes. Anything
else: nothing is done, and the caller steps as before.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from gaitsynth.garic import asn as asn_mod
from gaitsynth.garic import learning_step
from gaitsynth.garic.aen import _compiled_sums, _contiguous
from gaitsynth.garic.agent import Garic, _Memory
from gaitsynth.garic.asn import SelectionOutput
from gaitsynth.garic.sam import R_HAT_CLIP
from gaitsynth.robot import compiled_walk as walk
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.robot.travel import check_reserve, check_stroke, stroke_window
from gaitsynth.synth import session_jit
from gaitsynth.synth.lifting import _GUARD
from gaitsynth.synth.rules import label_arrays
from gaitsynth.task.rewards import _KINDS

if TYPE_CHECKING:
    from gaitsynth.synth.synthesizer import GaitSynthesizer


#: the learning loop below this batch: its one-call step, robot by robot, against the
#: step by step code's kernels that keep the robots innermost (measured learning
#: robot-steps/s, loop against steps: B = 32 142k / 89k, 64 151k / 107k, 128 143k /
#: 150k; the one-call step alone, called step by step, pays below 32 only)
LOOP_BELOW = 128


def reward_kinds(ctrl: GaitSynthesizer) -> tuple[np.ndarray, float] | None:
    """Each robot's ``synth_jit.mixed_rewards`` kind (B,) and the speed-margin bound, as
    ``GaitSynthesizer.rewards`` would pass them; None unless every robot learns from a
    built-in reward (``synth_jit.mixed_rewards``'s)."""
    rewards, b = ctrl._rewards, len(ctrl.seeds)
    groups = rewards.groups(ctrl.reward_name)
    if len(groups) == 1 and groups[0][0] == rewards.default_name:
        kinds = np.full(b, _KINDS.get(type(ctrl.reward), -1), dtype=np.int8)
        bound = float(getattr(ctrl.reward, "bound", 0.0))
    else:
        found = rewards._kinds(groups, ctrl.reward)
        if found is None:
            return None
        kinds, bound = np.array(found, dtype=np.int8), float(rewards.cm_bound)
    if np.any(kinds < 0):  # a plug-in, or a subclass
        return None
    return kinds, bound


def covered(ctrl: GaitSynthesizer, sim: Simulator, state: HexapodState) -> bool:
    """Whether ``session_jit.learning_steps`` covers the next step of ``ctrl`` on ``sim``
    from ``state`` (the module's list)."""
    from gaitsynth.synth.synthesizer import GaitSynthesizer

    g = ctrl.garic
    mem = g._mem
    n = ctrl.robot.n_legs
    return (
        asn_mod.USE_JIT
        and type(ctrl) is GaitSynthesizer
        and type(sim) is Simulator
        and type(g) is Garic
        and ctrl.learn
        and ctrl.explore
        and ctrl.critic
        and mem is not None
        and not ctrl._short()
        and state.swing_end is None
        and state.mode.shape == (len(ctrl.seeds), n)
        and g.asn.rules.n_inputs == n
        and g.asn.params.shape[1] == n
        and learning_step.usable(g, np.empty((len(ctrl.seeds), n, 0)), mem.x, None, LOOP_BELOW)
        and (g.config.exploration == "constant" or not np.any(g.alpha < 0))
    )


def lift_terms(ctrl: GaitSynthesizer, aep: float | np.ndarray) -> tuple:
    """``session_jit._modes``'s ``lift_t``: whether the priority lift decides, the legs'
    body-frame offsets x and y (n,) each, where swings end (B,) (``aep``: the AEP or each
    robot's AEP') and the lift margin plus the simulator's guard (B,), as
    ``lifting.priority_lift`` passes them."""
    b = len(ctrl.seeds)
    off = np.ascontiguousarray(ctrl._foot_offset, dtype=float)
    aep_b = np.full(b, float(aep)) if np.ndim(aep) == 0 else walk.own(aep, float)
    need = np.full(b, float(ctrl.config.lift_margin) + _GUARD)
    return (ctrl.config.lift == "priority", walk.own(off[:, 0], float),
            walk.own(off[:, 1], float), aep_b, need)  # fmt: skip


def _start(
    ctrl: GaitSynthesizer,
    sim: Simulator,
    state: HexapodState,
    steps: int,
    check: Callable[[GaitSynthesizer, Simulator, HexapodState], bool],
) -> tuple[int, tuple[np.ndarray, float], ModuleType, tuple] | None:
    """How many of ``steps`` a loop may take, the rewards' kinds and bound, the loops'
    module and the simulator's tables; None where the simulator, ``check`` or the
    rewards say the loop does not cover them."""
    steps = walk.room(sim, state, steps)
    if steps < 1 or not check(ctrl, sim, state):
        return None
    rewards = reward_kinds(ctrl)
    if rewards is None:
        return None
    return steps, rewards, session_jit, sim.tables()


#: the synthesizer's signals a recorded step keeps (``GaitSynthesizer.last``'s, in order)
SIGNALS = ("reward", "r_hat", "value", "sigma")


def compiled_steps(
    ctrl: GaitSynthesizer,
    sim: Simulator,
    state: HexapodState,
    steps: int,
    recorder: walk.Rows | None = None,
) -> tuple[HexapodState, int]:
    """Up to ``steps`` steps of ``ctrl`` on ``sim`` from ``state`` in one compiled loop,
    each recorded into ``recorder`` if given (as ``Recorder.record`` records the state,
    the task shares and ``SIGNALS``): the state after them and how many were taken (0:
    not covered, the caller steps)."""
    if not ctrl.learn:
        return evaluating_steps(ctrl, sim, state, steps, recorder, np.zeros(len(ctrl.seeds)), steps)
    go = _start(ctrl, sim, state, steps, covered)
    if go is None:
        return state, 0
    steps, rewards, session_jit, tables = go

    g, robot, cfg = ctrl.garic, ctrl.robot, ctrl.config
    asn, aen, mem = g.asn, g.aen, g._mem
    b, n = state.mode.shape
    reserve = ctrl.travel_reserve if np.any(ctrl.travel_reserve) else None
    if reserve is not None:
        reserve = check_reserve(reserve, b)  # raises as Simulator.step would

    own = walk.own
    me = (own(mem.x, float), own(mem.y, float), own(mem.v, float), own(mem.recommended, float),
          own(mem.modified, float), own(mem.sigma, float), own(mem.selection.grad, float),
          own(mem.counts, np.bool_), own(mem.run_len, np.int64), own(mem.v_ref, float))  # fmt: skip
    nets = (own(aen.a, float), own(aen.b, float), own(aen.c, float), own(asn.params, float))
    kinds, bound = rewards
    reward_t = (kinds, bound, float(robot.aep), float(robot.swing_speed), float(robot.cm_max))
    scal = learning_step._scalars(g.config, asn.k, asn.gate_floor, asn.fallback)
    recording = recorder is not None
    row0, rows = recorder.rows(steps, SIGNALS) if recording else (0, walk.no_rows(b, n, 4))
    out_state, out_mem, out_nets, last = session_jit.learning_steps(
        steps, walk.state_tuple(state), me, nets, reward_t,
        label_arrays(ctrl.rule_base.labels),
        (asn._ant_c, asn._gate, asn._cons_c, asn._label_rules), g._gens._compiled(),
        own(g.alpha, float), scal, g.config.failure_runs == "hold",
        g.config.exploration == "constant", own(ctrl.swing_threshold, float),
        own(ctrl.stance_threshold, float),
        (bool(cfg.search_holes), float(robot.z_top), float(robot.vertical_speed)),
        np.zeros(b) if reserve is None else own(reserve, float), reserve is not None,
        tables, rows, row0, recording, lift_terms(ctrl, robot.aep),
    )  # fmt: skip
    aen.a, aen.b, aen.c, asn.params = out_nets
    learning_step._MADE[:] = list(out_nets)
    x, y, v, rec, mod, sigma, grad, counts, run_len, v_ref = out_mem
    sel = SelectionOutput(w=last[3].T, output=rec, grad=lambda: grad)
    g._mem = _Memory(x=x, y=y, v=v, recommended=rec, modified=mod, sigma=sigma, selection=sel,
                     counts=counts, run_len=run_len, v_ref=v_ref)  # fmt: skip
    ctrl.last = {"reward": last[0], "r_hat": last[1], "value": v, "sigma": last[2]}
    return walk.next_state(out_state, state, steps), steps


def evaluation_covered(ctrl: GaitSynthesizer, sim: Simulator, state: HexapodState) -> bool:
    """Whether ``session_jit.evaluating_steps`` covers the next step of ``ctrl`` on
    ``sim`` from ``state``: learning and exploration off, the joint lift, the compiled
    ASN pass, and with the critic on its compiled sums (the rest as ``covered``)."""
    from gaitsynth.synth.inputs import N_EVAL_PER_LEG
    from gaitsynth.synth.synthesizer import GaitSynthesizer

    g, b, n = ctrl.garic, len(ctrl.seeds), ctrl.robot.n_legs
    asn, aen = g.asn, g.aen
    probe = np.empty((b, N_EVAL_PER_LEG * n + 1))
    return (
        asn_mod.USE_JIT
        and type(ctrl) is GaitSynthesizer
        and type(g) is Garic
        and not ctrl.learn
        and (not ctrl.explore or _explores(ctrl))
        and state.mode.shape == (b, n)
        and asn.rules.n_inputs == n
        and asn.params.shape[1] == n
        and asn._care_all
        and asn._gate_all
        and (not ctrl.critic or (_compiled_sums(aen.a, probe) and _contiguous(aen.b, aen.c)))
    )


def _explores(ctrl: GaitSynthesizer) -> bool:
    """Whether ``evaluating_steps`` draws as ``Garic.step`` does for ``ctrl`` exploring:
    the critic on, the compiled draws, and sigma worked out without a refusal."""
    g = ctrl.garic
    return (
        ctrl.critic
        and g._gens._compiled() is not None
        and (g.config.exploration == "constant" or not np.any(g.alpha < 0))
    )


def evaluating_steps(
    ctrl: GaitSynthesizer,
    sim: Simulator,
    state: HexapodState,
    steps: int,
    recorder: walk.Rows | None,
    total: np.ndarray,
    warmup: int,
) -> tuple[HexapodState, int]:
    """``compiled_steps`` for a synthesizer that does not learn (the GMM exploring or not): up to
    ``steps`` steps, the rewards of those from ``warmup`` on added to ``total`` (B,) in
    place as ``search_training.rollout_reward`` adds them; (state, 0) where not covered."""
    go = _start(ctrl, sim, state, steps, evaluation_covered)
    if go is None:
        return state, 0
    steps, rewards, session_jit, tables = go

    g, robot, cfg, own = ctrl.garic, ctrl.robot, ctrl.config, walk.own
    asn, aen, mem = g.asn, g.aen, g._mem
    b, n = state.mode.shape
    short = ctrl._short()
    stroke = check_stroke(ctrl.stroke, b, robot.stroke) if short else np.full(b, robot.stroke)
    pep_w, aep_w = stroke_window(robot, stroke)
    reserve = ctrl.travel_reserve if np.any(ctrl.travel_reserve) else None
    if reserve is not None:
        reserve = check_reserve(reserve, b)  # raises as Simulator.step would
    kinds, bound = rewards
    if mem is None or not ctrl.critic:
        mem_t = (np.zeros(b), np.zeros(b), np.zeros(b, np.int64), False)
    else:
        mem_t = (own(mem.v, float), own(mem.v_ref, float), own(mem.run_len, np.int64), True)
    stroke_t = (short, own(stroke, float), (robot.aep + robot.pep) / 2, float(robot.stroke),
                float(robot.pep), float(robot.aep), own(aep_w[:, 0], float),
                own(pep_w[:, 0], float))  # fmt: skip
    gc = g.config
    recording = recorder is not None
    row0, rows = recorder.rows(steps, SIGNALS) if recording else (0, walk.no_rows(b, n, 4))
    out_state, out_mem, last = session_jit.evaluating_steps(
        steps, walk.state_tuple(state), mem_t, bool(ctrl.critic),
        (own(aen.a, float), own(aen.b, float), own(aen.c, float), asn._params_t()),
        (kinds, bound, float(robot.aep), float(robot.swing_speed), float(robot.cm_max)),
        label_arrays(ctrl.rule_base.labels),
        (asn._ant_c, asn._gate, asn._cons_c, asn.k, asn.gate_floor, asn.fallback),
        (float(gc.gamma), int(gc.failure_patience), gc.failure_runs == "hold",
         float(gc.failure_growth)),
        own(ctrl.swing_threshold, float), own(ctrl.stance_threshold, float), stroke_t,
        (bool(cfg.search_holes), float(robot.z_top), float(robot.vertical_speed)),
        np.zeros(b) if reserve is None else own(reserve, float), reserve is not None,
        tables, rows, row0, recording, warmup, total,
        np.zeros(0) if state.swing_end is None else own(state.swing_end, float),
        lift_terms(ctrl, aep_w[:, 0] if short else robot.aep),
        (bool(ctrl.explore), g._gens._compiled(), own(g.alpha, float),
         gc.exploration == "constant", R_HAT_CLIP),
    )  # fmt: skip
    x, y, v, out, modified, sigma, run_len, v_ref, mu, mu_pos = out_mem
    if ctrl.critic:  # Garic.step's memory; the pass again for its dF/dp closure
        sel = asn._forward_jit(mu, mu_pos, False)
        g._mem = _Memory(x=x, y=y, v=v, recommended=sel.output, modified=modified, sigma=sigma,
                         selection=sel, counts=np.ones(out.shape, bool), run_len=run_len,
                         v_ref=v_ref)  # fmt: skip
    else:
        g._mem = None
    ctrl.last = {"reward": last[0], "r_hat": last[1], "value": last[2], "sigma": sigma}
    nxt = walk.next_state(out_state, state, steps)
    if short:
        nxt = replace(nxt, swing_end=aep_w[:, 0])
    return nxt, steps
