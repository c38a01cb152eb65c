"""Many learning steps of the gait synthesizer on the simulator in one compiled loop.

One step of ``runner.run`` with a learning ``GaitSynthesizer`` (thesis preset, a few
robots) is about fifteen calls: the rewards, the memberships and GEM inputs, GARIC's
one-call step (``garic.step_jit``), the joint lift's counts and the simulator's step,
with the Python between them. Each call's arguments and returned arrays cost about as
much as its arithmetic at one robot, so this loop calls the same kernels in the same
order with the same operands from compiled code: the same bits as the step by step
loop (``tests/synth/test_session.py`` runs both). The critic's sigmoid is NumPy's tanh,
called from the loop (numba's ``objmode``, about 2 us), as the step by step code calls
it: NumPy's tanh is its own vector code, not libm's. ``synth.session`` decides when
this loop covers a run and makes the objects the step by step code leaves.
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.garic import aen_jit, asn_jit, sam_jit
from gaitsynth.garic.step_jit import half_hidden, learn_and_select, value_from_tanh
from gaitsynth.robot.compiled_walk import full_stroke, put_row, put_rows, record_state, sim_step
from gaitsynth.robot.stability import np_clip, sm_margin_jit
from gaitsynth.synth.inputs import memberships_and_inputs
from gaitsynth.synth.lifting import priority_lift_jit
from gaitsynth.synth.rules import memberships_both
from gaitsynth.task.modes import counted, modes_from_share
from gaitsynth.task.rewards import mixed_rewards


@numba.njit(cache=True)
def _tanh(h):  # noqa: ANN001, ANN202
    """NumPy's tanh of h (B, h), called from compiled code."""
    with numba.objmode(t="float64[:, ::1]"):
        t = np.ascontiguousarray(np.tanh(h))
    return t


@numba.njit(cache=True)
def _rewards(kinds, state, end, reward_t, pep):  # noqa: ANN001, ANN202
    """``GaitSynthesizer.rewards`` of ``state`` (``synth_jit.mixed_rewards``; the
    stability reward's margin only where some robot learns from it, as ``rewards._mixed``
    works it out); ``end`` each robot's AEP' (B,), or (0,) for the AEP."""
    tip, mode, contact, _, disabled, _, vel, speed, cm, sm, _, _, _ = state
    _, bound, aep, rho, cm_max = reward_t
    margin = np.zeros(0)
    if np.any(kinds == 3):
        margin = sm_margin_jit(sm, np.ascontiguousarray(tip[:, :, 0]), mode, contact, disabled, pep)
    return mixed_rewards(kinds, mode, vel, tip, end, aep, cm, speed, margin, rho, cm_max, bound)


@numba.njit(cache=True)
def _record(rec_t, k, state, modified, signals):  # noqa: ANN001, ANN202
    """``Recorder.record`` of a synthesizer's step into row k: the state, the applied task
    shares F' and the signals (reward, r_hat, value, sigma: ``session.SIGNALS``)."""
    record_state(rec_t, k, state)
    put_rows(rec_t[10], k, modified)
    put_row(rec_t[11], k, signals[0])
    put_row(rec_t[12], k, signals[1])
    put_row(rec_t[13], k, signals[2])
    put_row(rec_t[14], k, signals[3])


@numba.njit(cache=True)
def _modes(state, share, t21, t_21, lift_t, sim_t):  # noqa: ANN001, ANN202
    """``GaitSynthesizer.modes``: the modes task shares ``share`` (B, n) ask for, then the
    priority lift's order where ``lift_t`` says so (whether, the legs' body-frame x and
    y offsets (n,) each, the AEP' and the margin plus the guard (B,) each)."""
    tip, mode, contact = state[0], state[1], state[2]
    wish = modes_from_share(mode, share, t21, t_21)
    priority, off_x, off_y, aep_b, need = lift_t
    if not priority:
        return wish
    nb, n = mode.shape
    tip_x, px, py = np.empty((nb, n)), np.empty((nb, n)), np.empty((nb, n))
    for b in range(nb):
        for i in range(n):  # the synthesizer's feet: offset + tip, as NumPy adds them
            tip_x[b, i] = tip[b, i, 0]
            px[b, i], py[b, i] = off_x[i] + tip[b, i, 0], off_y[i] + tip[b, i, 1]
    return priority_lift_jit(wish, share, mode, contact, tip_x, px, py, aep_b, need,
                             sim_t[20], sim_t[21], sim_t[22])  # fmt: skip


# fmt: off
@numba.njit(cache=True)
def learning_steps(  # noqa: ANN201, PLR0913, PLR0915
    n_steps, state, mem, nets, reward_t, labels, asn_t, gens, alpha, scal, hold, constant,
    t21, t_21, search_t, reserve, has_reserve, sim_t, rec_t, row0, recording, lift_t,
):  # noqa: ANN001
    # fmt: on
    """``n_steps`` >= 1 steps of ``GaitSynthesizer.act`` (learning, exploring, the joint
    lift, the full stroke) and ``Simulator.step`` (no events in them), from
    ``state`` (``compiled_walk.state_tuple``); ``mem`` GARIC's
    memory of the last step (x, y, v, F, F', sigma, dF/dp, counts, run lengths, v_ref);
    ``nets`` its A, B, C and consequent parameters; ``reward_t`` each robot's reward
    kind (``synth_jit.mixed_rewards``), the speed-margin bound, the AEP, rho and
    Cm_max; ``labels`` the label arrays; ``asn_t`` the ASN's antecedents, gates,
    consequents and labels' rules; ``search_t`` whether every leg requests a search and
    the robot's z_top and vertical speed for the GEM; ``sim_t`` the simulator's tables
    (``Simulator.tables``); ``recording``: step k's state, F' and signals written
    into row ``row0`` + k of the recorder's arrays ``rec_t`` (``Recorder.rows``);
    ``lift_t`` the lift as ``_modes`` takes it (the joint lift: ``synth_jit.counted``). Returns
    the state after the last step, the memory, the networks, and
    the last step's reward, r_hat, sigma and rule strengths."""
    m_x, m_y, m_v, m_rec, m_mod, m_sigma, m_grad, m_counts, m_run, m_vref = mem
    a, b, c, params = nets
    kinds, _, aep, rho, _ = reward_t
    lab_c, lab_sl, lab_sr, lab_swing = labels
    ant, gate, cons, label_rules = asn_t
    request_all, z_top, rho_z = search_t
    nb, n = state[1].shape
    none_end = np.zeros(0)
    request = np.full((nb, n), request_all, dtype=np.bool_)
    window = full_stroke(nb, sim_t)
    r_last, r_hat_last, sigma_last = np.zeros(nb), np.zeros(nb), np.zeros(nb)
    w_last = np.zeros((ant.shape[0], nb))
    for step in range(n_steps):
        tip, mode, _, _, disabled, _, vel, _, _, _, _, _, _ = state
        # ----- GaitSynthesizer.act: rewards, memberships and GEM inputs, GARIC's step
        r, failure = _rewards(kinds, state, none_end, reward_t, sim_t[10])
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
        if lift_t[0]:  # the priority lift: GaitSynthesizer.act's counts, two orders
            applied = _modes(state, modified, t21, t_21, lift_t, sim_t)
            wished = _modes(state, rec, t21, t_21, lift_t, sim_t)
            mask = np.empty(mode.shape, dtype=np.bool_)
            for b_ in range(nb):
                for i in range(n):
                    mask[b_, i] = wished[b_, i] != applied[b_, i] and not disabled[b_, i]
        else:
            applied, mask = counted(mode, rec, modified, t21, t_21, disabled)
        m_x, m_y, m_v, m_rec, m_mod, m_sigma, m_grad, m_counts, m_run, m_vref = (
            x_eval, y2, v2, rec, modified, sigma, grad, mask, run, v_ref)  # fmt: skip
        # ----- Simulator.step, then Recorder.record (the state, F', the signals)
        state = sim_step(state, applied, request, request_all, reserve, window, sim_t)
        if recording:
            _record(rec_t, row0 + step, state, modified, (r, r_hat, v2, sigma))
        r_last, r_hat_last, sigma_last, w_last = r, r_hat, sigma, w
    out_mem = (m_x, m_y, m_v, m_rec, m_mod, m_sigma, m_grad, m_counts, m_run, m_vref)
    return state, out_mem, (a, b, c, params), (r_last, r_hat_last, sigma_last, w_last)


# fmt: off
@numba.njit(cache=True)
def evaluating_steps(  # noqa: ANN201, PLR0913, PLR0915
    n_steps, state, mem, critic, nets, reward_t, labels, asn_t, judge_t, t21, t_21,
    stroke_t, search_t, reserve, has_reserve, sim_t, rec_t, row0, recording, warmup, total,
    end0, lift_t, explore_t,
):  # noqa: ANN001
    # fmt: on
    """``n_steps`` >= 1 steps of ``GaitSynthesizer.act`` with learning and exploration
    off (the joint lift) and ``Simulator.step`` (no events in them), from ``state``
    (``compiled_walk.state_tuple``): the critic evaluated if ``critic`` (r_hat judged
    against ``mem``: v, v_ref, run lengths and whether there is one, else a start
    state), else r_hat and the value NaN; ``nets`` the AEN's A, B, C and the ASN's
    consequents as ``asn_jit.params_t`` lays them out; ``asn_t`` its antecedents, gates,
    consequents, k, gate floor and fallback; ``judge_t`` gamma, failure patience, held
    runs, failure growth; ``stroke_t`` whether some robot walks a gait stroke, the
    strokes (B,), the middle of the working range, Sd, PEP, AEP, and AEP' and PEP'
    (B,) each; the rest as ``learning_steps``. The rewards of steps ``warmup`` on are
    added to ``total`` (B,) in place, step after step (``search_training.rollout_reward``);
    ``end0`` the AEP' where the state's swings ended (the state's ``swing_end``, or (0,));
    ``lift_t`` as ``_modes`` takes it; ``explore_t``: whether the GMM explores (the
    critic on), each robot's generator, alpha (B,), whether sigma is alpha itself and
    the clip of r_hat.
    Returns the state, the memory (x, y, v, F, F', sigma, run lengths, v_ref, the last
    memberships gated and not), and the last reward, r_hat and value."""
    m_v, m_vref, m_run, has_mem = mem
    a, b, c, p_t = nets
    kinds, _, aep, rho, _ = reward_t
    lab_c, lab_sl, lab_sr, lab_swing = labels
    ant, gate, cons, k, gate_floor, fallback = asn_t
    gamma, patience, hold, growth = judge_t
    explore, gens, alpha, constant, clip = explore_t
    short, stroke, mid, sd, pep, robot_aep, aep_row, pep_row = stroke_t
    request_all, z_top, rho_z = search_t
    nb, n = state[1].shape
    request = np.full((nb, n), request_all, dtype=np.bool_)
    window = (aep_row, pep_row) if short else full_stroke(nb, sim_t)
    end = end0
    nan, no_start = np.full(nb, np.nan), np.zeros(0, dtype=np.bool_)
    x_eval, y = np.zeros((nb, 8 * n + 1)), np.zeros((nb, c.shape[1]))
    r, r_hat, v, sigma = np.zeros(nb), nan, nan, np.zeros(nb)
    out = modified = np.zeros((nb, gate.size))
    mu, mu_pos = np.zeros((nb, n, lab_c.size)), np.zeros((nb, n, lab_c.size))
    for step in range(n_steps):
        tip, mode, _, _, disabled, _, vel, _, _, _, _, _, _ = state
        r, failure = _rewards(kinds, state, end, reward_t, sim_t[10])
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
            y, v = value_from_tanh(b, x_eval, c, _tanh(half_hidden(a, x_eval)))
            if has_mem:
                r_hat, run, _, v_ref = aen_jit.judged(r, v, m_v, m_vref, m_run, failure, gamma,
                                                      patience, hold, no_start)  # fmt: skip
            else:
                r_hat, run, v_ref = np.zeros(nb), np.zeros(nb, np.int64), v
            m_v, m_vref, m_run, has_mem = v, v_ref, run, True
        else:
            mu, mu_pos = memberships_both(tip_x, mode, disabled, lab_c, lab_sl, lab_sr, lab_swing)
        # ----- the ASN's pass (ActionSelectionNetwork._forward_jit), no gated weights
        n_lab = lab_c.size
        mu_t, gate_t = np.empty((n, n_lab, nb)), np.empty((n, n_lab, nb))
        for i in range(nb):
            for j in range(n):
                for lab in range(n_lab):
                    mu_t[j, lab, i], gate_t[j, lab, i] = mu[i, j, lab], mu_pos[i, j, lab]
        _, out_t, _, _, _, _ = asn_jit.forward_gated(mu_t, gate_t, ant, gate, k, gate_floor,
                                                     p_t, cons, fallback, False)  # fmt: skip
        out = np.ascontiguousarray(out_t.T)
        # ----- Garic._step's sigma (0 without exploration) and F' (the SAM's draws)
        if not explore:
            sigma = np.zeros(nb)
        elif constant:
            sigma = alpha.copy()
        else:
            sigma = sam_jit.exploration_sigma(alpha, r_hat, clip)[0]
        if critic and growth > 0:  # widened by the run of failures
            for i in range(nb):
                sigma[i] = sigma[i] * (1.0 + m_run[i] / growth)
        modified = out
        if explore:
            draws = np.empty((nb, out.shape[1]))
            sam_jit.standard_normals(gens, draws)
            modified = np.empty_like(out)
            for i in range(nb):
                for o in range(out.shape[1]):
                    modified[i, o] = out[i, o] + sigma[i] * draws[i, o]
        if step >= warmup:
            for i in range(nb):
                total[i] += r[i]
        applied = _modes(state, modified, t21, t_21, lift_t, sim_t)
        state = sim_step(state, applied, request, request_all, reserve, window, sim_t)
        end = aep_row if short else np.zeros(0)
        if recording:
            _record(rec_t, row0 + step, state, modified, (r, r_hat, v, sigma))
    out_mem = (x_eval, y, m_v, out, modified, sigma, m_run, m_vref, mu, mu_pos)
    return state, out_mem, (r, r_hat, v)
