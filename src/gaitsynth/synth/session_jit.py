"""Many learning steps of the gait synthesizer on the simulator in one compiled loop.

One step of ``runner.run`` with a learning ``GaitSynthesizer`` (thesis preset, a few
robots) is about fifteen calls: the rewards, the memberships and GEM inputs, GARIC's
one-call step (``garic.step_jit``), the joint lift's counts and the simulator's step,
with the Python between them. Each call's arguments and returned arrays cost about as
much as its arithmetic at one robot, so this loop calls the same kernels in the same
order with the same operands from compiled code: the same bits as the step by step
loop (``tests/test_session.py`` runs both). The critic's sigmoid is NumPy's tanh,
called from the loop (numba's ``objmode``, about 2 us), as the step by step code calls
it: NumPy's tanh is its own vector code, not libm's. ``synth.session`` decides when
this loop covers a run and makes the objects the step by step code leaves.
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.garic.step_jit import half_hidden, learn_and_select, value_from_tanh
from gaitsynth.robot.compiled_walk_jit import record_state, sim_step
from gaitsynth.synth.synth_jit import counted, memberships_and_inputs, mixed_rewards


@numba.njit(cache=True)
def _tanh(h):  # noqa: ANN001, ANN202
    """NumPy's tanh of h (B, h), called from compiled code."""
    with numba.objmode(t="float64[:, ::1]"):
        t = np.ascontiguousarray(np.tanh(h))
    return t


# fmt: off
@numba.njit(cache=True)
def learning_steps(  # noqa: ANN201, PLR0913, PLR0915
    n_steps, state, mem, nets, reward_t, labels, asn_t, gens, alpha, scal, hold, constant,
    t21, t_21, search_t, reserve, has_reserve, sim_t, rec_t, row0, recording,
):  # noqa: ANN001
    # fmt: on
    """``n_steps`` >= 1 steps of ``GaitSynthesizer.act`` (learning, exploring, the joint
    lift, the full stroke) and ``Simulator.step`` (no events in them), from
    ``state`` (``compiled_walk_jit``'s tuple); ``mem`` GARIC's
    memory of the last step (x, y, v, F, F', sigma, dF/dp, counts, run lengths, v_ref);
    ``nets`` its A, B, C and consequent parameters; ``reward_t`` each robot's reward
    kind (``synth_jit.mixed_rewards``), the speed-margin bound, the AEP, rho and
    Cm_max; ``labels`` the label arrays; ``asn_t`` the ASN's antecedents, gates,
    consequents and labels' rules; ``search_t`` whether every leg requests a search and
    the robot's z_top and vertical speed for the GEM; ``sim_t`` the simulator's tables
    (``simulator_jit._tables``); ``recording``: step k's state, F' and signals written
    into row ``row0`` + k of the recorder's arrays ``rec_t`` (``Recorder.rows``). Returns
    the state after the last step, the memory, the networks, and
    the last step's reward, r_hat, sigma and rule strengths."""
    m_x, m_y, m_v, m_rec, m_mod, m_sigma, m_grad, m_counts, m_run, m_vref = mem
    a, b, c, params = nets
    kinds, bound, aep, rho, cm_max = reward_t
    lab_c, lab_sl, lab_sr, lab_swing = labels
    ant, gate, cons, label_rules = asn_t
    request_all, z_top, rho_z = search_t
    nb, n = state[1].shape
    none_end, no_margin = np.zeros(0), np.zeros(0)
    request = np.full((nb, n), request_all, dtype=np.bool_)
    r_last, r_hat_last, sigma_last = np.zeros(nb), np.zeros(nb), np.zeros(nb)
    w_last = np.zeros((ant.shape[0], nb))
    for step in range(n_steps):
        tip, mode, _, _, disabled, _, vel, speed, cm, _, _, _, _ = state
        # ----- GaitSynthesizer.act: rewards, memberships and GEM inputs, GARIC's step
        r, failure = mixed_rewards(kinds, mode, vel, tip, none_end, aep, cm, speed,
                                   no_margin, rho, cm_max, bound)  # fmt: skip
        tip_x = np.ascontiguousarray(tip[:, :, 0])
        mu, mu_pos, x_eval = memberships_and_inputs(
            tip_x, mode, disabled, lab_c, lab_sl, lab_sr, lab_swing, tip, vel, aep, z_top,
            rho, rho_z,
        )  # fmt: skip
        t = _tanh(half_hidden(a, x_eval))
        v_ref, r_hat, run, a, b, c, params, half_h, w, rec, grad, sigma, modified, _neg = (
            learn_and_select(
                r, failure, x_eval, t, m_v, m_vref, m_run, m_x, m_y, m_mod, m_rec, m_sigma,
                m_counts, m_grad, a, b, c, params, mu, mu_pos, ant, gate, cons, label_rules,
                gens, alpha, scal, hold, constant,
            )
        )  # fmt: skip
        y2, v2 = value_from_tanh(b, x_eval, c, _tanh(half_h))
        applied, mask = counted(mode, rec, modified, t21, t_21, disabled)
        m_x, m_y, m_v, m_rec, m_mod, m_sigma, m_grad, m_counts, m_run, m_vref = (
            x_eval, y2, v2, rec, modified, sigma, grad, mask, run, v_ref)  # fmt: skip
        # ----- Simulator.step, then Recorder.record (the state, F', the signals)
        state = sim_step(state, applied, request, request_all, reserve, has_reserve, sim_t)
        if recording:
            k = row0 + step
            record_state(rec_t, k, state)
            rec_t[10][k] = modified
            rec_t[11][k], rec_t[12][k], rec_t[13][k], rec_t[14][k] = r, r_hat, v2, sigma
        r_last, r_hat_last, sigma_last, w_last = r, r_hat, sigma, w
    out_mem = (m_x, m_y, m_v, m_rec, m_mod, m_sigma, m_grad, m_counts, m_run, m_vref)
    return state, out_mem, (a, b, c, params), (r_last, r_hat_last, sigma_last, w_last)
