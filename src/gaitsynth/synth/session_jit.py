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
from gaitsynth.robot.simulator_jit import step_jit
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
    ``state``: tip, mode, contact, body x, disabled, blocked, tip velocity, speed, Cm,
    the search phases and targets, whether a search is under way; ``mem`` GARIC's
    memory of the last step (x, y, v, F, F', sigma, dF/dp, counts, run lengths, v_ref);
    ``nets`` its A, B, C and consequent parameters; ``reward_t`` each robot's reward
    kind (``synth_jit.mixed_rewards``), the speed-margin bound, the AEP, rho and
    Cm_max; ``labels`` the label arrays; ``asn_t`` the ASN's antecedents, gates,
    consequents and labels' rules; ``search_t`` whether every leg requests a search and
    the robot's z_top and vertical speed for the GEM; ``sim_t`` the simulator's tables
    (``simulator_jit._tables``); ``recording``: step k's state, F' and signals written
    into row ``row0`` + k of the recorder's arrays ``rec_t`` (``Recorder.rows``). Returns
    the state after the last step (as ``state``, with Sm), the memory, the networks, and
    the last step's reward, r_hat, sigma and rule strengths."""
    tip, mode, contact, body_x, disabled, blocked, vel, speed, cm, ph, tx, srch = state
    m_x, m_y, m_v, m_rec, m_mod, m_sigma, m_grad, m_counts, m_run, m_vref = mem
    a, b, c, params = nets
    kinds, bound, aep, rho, cm_max = reward_t
    lab_c, lab_sl, lab_sr, lab_swing = labels
    ant, gate, cons, label_rules = asn_t
    request_all, z_top, rho_z = search_t
    nb, n = mode.shape
    none_end, no_margin = np.zeros(0), np.zeros(0)
    request = np.ones((nb, n), dtype=np.bool_) if request_all else np.zeros((nb, n), dtype=np.bool_)
    zeros_i8, zeros_f = np.zeros((nb, n), dtype=np.int8), np.zeros((nb, n))
    aep_row, pep_row = np.full(nb, sim_t[11]), np.full(nb, sim_t[10])
    sm = np.zeros(nb)
    r_last, r_hat_last, sigma_last = np.zeros(nb), np.zeros(nb), np.zeros(nb)
    w_last = np.zeros((ant.shape[0], nb))
    for step in range(n_steps):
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
        # ----- Simulator.step (simulator_jit.step_compiled)
        active = request_all or srch
        floats, rows = np.empty((2, nb, n, 3)), np.empty((4, nb))
        modes, flags = np.empty((2, nb, n), dtype=np.int8), np.empty((2, nb, n), dtype=np.bool_)
        targets = np.empty((nb, n)) if active else zeros_f
        ph0 = ph if srch else zeros_i8  # (out of the call: numba's bytecode limits)
        tx0 = tx if srch else zeros_f
        desired = applied.astype(np.int64)
        step_jit(
            tip, mode, contact, body_x, disabled, blocked, desired, request,
            ph0, tx0, active, aep_row, pep_row, False,
            reserve, has_reserve, sim_t[0], sim_t[1], sim_t[2], sim_t[3], sim_t[4], sim_t[5],
            sim_t[6], sim_t[7], sim_t[8], sim_t[9], sim_t[10], sim_t[11], sim_t[12], sim_t[13],
            sim_t[14], sim_t[15], sim_t[16], sim_t[17], sim_t[18], sim_t[19], sim_t[20],
            sim_t[21], sim_t[22], floats, rows, modes, flags, targets,
        )  # fmt: skip
        tip, vel = floats[0], floats[1]
        body_x, speed, cm, sm = rows[0], rows[1], rows[2], rows[3]
        mode, ph = modes[0], modes[1]
        contact, blocked = flags[0], flags[1]
        srch = active and np.any(ph != 0)
        tx = targets
        if recording:  # as Recorder.record: the state, the task shares, the signals
            k = row0 + step
            rec_t[0][k], rec_t[1][k], rec_t[2][k], rec_t[3][k] = body_x, speed, cm, sm
            rec_t[4][k], rec_t[5][k], rec_t[6][k], rec_t[7][k] = mode, contact, tip, vel
            rec_t[8][k], rec_t[9][k], rec_t[10][k] = disabled, blocked, modified
            rec_t[11][k], rec_t[12][k], rec_t[13][k], rec_t[14][k] = r, r_hat, v2, sigma
        r_last, r_hat_last, sigma_last, w_last = r, r_hat, sigma, w
    out_state = (tip, mode, contact, body_x, blocked, vel, speed, cm, sm, ph, tx, srch)
    out_mem = (m_x, m_y, m_v, m_rec, m_mod, m_sigma, m_grad, m_counts, m_run, m_vref)
    return out_state, out_mem, (a, b, c, params), (r_last, r_hat_last, sigma_last, w_last)
