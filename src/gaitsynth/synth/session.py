"""A learning synthesizer's steps on the simulator in one compiled loop, where it covers them.

``runner.run`` asks ``GaitSynthesizer.compiled_steps`` for a run's next steps (recorded
or not); this module says whether ``session_jit.learning_steps`` covers them
and, if so, runs it and leaves what the step by step loop leaves: the simulator's
state, GARIC's networks and memory, and the synthesizer's ``last`` signals (the same
bits). Covered: numba installed, ``GAITSYNTH_JIT`` not 0; a plain ``GaitSynthesizer``
and ``Simulator``; learning and exploration on; GARIC's one-call step usable
(``garic.learning_step.usable``: the thesis preset's updates, robots learning alone,
fewer than 32 robots); the joint lift; every robot on the full stroke; built-in speed,
margin or speed-margin rewards; a step that is not a start state. The loop stops before
a step with an event (a leg lost), which the step by step code then takes. Anything
else: nothing is done, and the caller steps as before.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from gaitsynth.garic import asn as asn_mod
from gaitsynth.garic import learning_step
from gaitsynth.garic.agent import Garic, _Memory
from gaitsynth.garic.asn import SelectionOutput
from gaitsynth.robot import compiled_walk as walk
from gaitsynth.robot import stability
from gaitsynth.robot.simulator import HexapodState, Simulator
from gaitsynth.robot.travel import check_reserve
from gaitsynth.synth.rewards import _KINDS
from gaitsynth.synth.rules import label_arrays

if TYPE_CHECKING:
    from gaitsynth.synth.synthesizer import GaitSynthesizer


def reward_kinds(ctrl: GaitSynthesizer) -> tuple[np.ndarray, float] | None:
    """Each robot's ``synth_jit.mixed_rewards`` kind (B,) and the speed-margin bound, as
    ``GaitSynthesizer.rewards`` would pass them; None unless every robot learns from a
    built-in speed, margin or speed-margin reward."""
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
    if np.any((kinds < 0) | (kinds > 2)):  # a plug-in, or the stability reward's Sm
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
        stability.USE_JIT
        and asn_mod.USE_JIT
        and type(ctrl) is GaitSynthesizer
        and type(sim) is Simulator
        and type(g) is Garic
        and ctrl.learn
        and ctrl.explore
        and ctrl.critic
        and ctrl.config.lift == "joint"
        and mem is not None
        and not ctrl._short()
        and state.mode.shape == (len(ctrl.seeds), n)
        and g.asn.rules.n_inputs == n
        and g.asn.params.shape[1] == n
        and learning_step.usable(g, np.empty((len(ctrl.seeds), n, 0)), mem.x, None)
        and (g.config.exploration == "constant" or not np.any(g.alpha < 0))
    )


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
    steps = walk.room(sim, state, steps)
    if steps < 1 or not (walk.simulator_covered(sim, state) and covered(ctrl, sim, state)):
        return state, 0
    rewards = reward_kinds(ctrl)
    if rewards is None:
        return state, 0
    session_jit = stability.kernels("gaitsynth.synth.session_jit")
    sim_jit = stability.kernels("gaitsynth.robot.simulator_jit")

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
        sim_jit._tables(sim), rows, row0, recording,
    )  # fmt: skip
    aen.a, aen.b, aen.c, asn.params = out_nets
    learning_step._MADE[:] = list(out_nets)
    x, y, v, rec, mod, sigma, grad, counts, run_len, v_ref = out_mem
    sel = SelectionOutput(w=last[3].T, output=rec, grad=lambda: grad)
    g._mem = _Memory(x=x, y=y, v=v, recommended=rec, modified=mod, sigma=sigma, selection=sel,
                     counts=counts, run_len=run_len, v_ref=v_ref)  # fmt: skip
    ctrl.last = {"reward": last[0], "r_hat": last[1], "value": v, "sigma": last[2]}
    return walk.next_state(out_state, state, steps), steps
