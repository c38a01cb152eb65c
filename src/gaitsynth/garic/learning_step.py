"""One control step of GARIC as one compiled kernel (:func:`step`), and the records it
takes and leaves: the settings (:class:`Settings`), the networks' arrays
(:class:`Nets`) and the memory of the last step (:class:`Memory`).

The step (the thesis's control cycle, section 3.2.5): the critic evaluates the new
state (eqs. 2.1-2.3); r_hat judges the last step (eq. 2.4, with runs of failures);
with learning on, r_hat updates the critic (eqs. 2.5-2.7, or TD(lambda) traces of
their directions, optionally normalised) and the consequent labels (eqs. 3.41-3.43,
or an eligibility trace of the estimate), the robots pool their parameters if they
share one learner, and the critic evaluates the state again; the ASN recommends F
(eqs. 2.8-2.11) with dF/dp; the SAM draws F' ~ N(F, sigma). ``Garic.step`` calls the
kernel once a step; ``synth.session`` calls it from its compiled walks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from gaitsynth.garic.aen import hidden_values, judged, traced_update, update, value_sums
from gaitsynth.garic.asn import SelectionOutput, forward_pass, pairwise, step_along
from gaitsynth.garic.sam import coefficients, estimate, perturbed, sigmas


class Settings(NamedTuple):
    """A learner's settings as :func:`step` reads them (``GaricConfig``'s, and the ASN's)."""

    gamma: float  #: discount rate of eq. 2.4
    patience: int  #: failure steps in a row before a run is held
    hold: bool  #: runs of failures held (r_hat against the evaluation before the run)
    beta: float  #: the critic's output-layer rate (eqs. 2.5-2.6)
    beta_h: float  #: the critic's hidden-layer rate (eq. 2.7)
    eta: float  #: the consequents' rate (eq. 3.41)
    min_spread: float  #: the least consequent spread
    actor_decay: float  #: gamma lambda of the ASN's trace (0: the one-step estimate)
    critic_decay: float  #: gamma lambda of the AEN's traces (0: none)
    normalised: bool  #: the critic's step over |x|^2 + |y|^2
    shared: bool  #: every robot's parameters the batch mean after each learning step
    constant: bool  #: sigma = alpha (else alpha e^-r_hat)
    growth: float  #: sigma x (1 + failures in a row / this); 0: off
    clip: float  #: the bound of r_hat in sigma's exponent
    k: float  #: the softmin's hardness
    gate_floor: float  #: the output gate's floor
    fallback: float  #: an output whose weights vanish


class Nets(NamedTuple):
    """The learnt arrays, batch first: the critic's A (B, h, n), B (B, n), C (B, h), the
    consequent parameters (B, n_out, L, 3), and their eligibility traces (alike)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    params: np.ndarray
    z_params: np.ndarray
    z_a: np.ndarray
    z_b: np.ndarray
    z_c: np.ndarray


@dataclass
class Memory:
    """What a step leaves for the next to learn from, per robot: the critic's inputs x
    (B, n) and hidden outputs y (B, h), the value v (B,), F and F' (B, n_out), sigma
    (B,), the ASN's pass (its dF/dp read when learning), which outputs' perturbations
    counted (B, n_out) bool, the runs of failures (B,) int and v_ref (B,)."""

    x: np.ndarray
    y: np.ndarray
    v: np.ndarray
    recommended: np.ndarray
    modified: np.ndarray
    sigma: np.ndarray
    selection: SelectionOutput
    counts: np.ndarray
    run_len: np.ndarray
    v_ref: np.ndarray

    def arrays(self, grad: bool) -> tuple:
        """The memory as :func:`step` takes it (dF/dp only if ``grad``: it is computed
        when first read)."""
        c = np.ascontiguousarray
        g = self.selection.grad if grad else np.zeros((0, 0, 0, 0))
        return (c(self.x, dtype=float), c(self.y, dtype=float), c(self.v, dtype=float),
                c(self.recommended, dtype=float), c(self.modified, dtype=float),
                c(self.sigma, dtype=float), c(g, dtype=float), c(self.counts, dtype=bool),
                c(self.run_len, dtype=np.int64), c(self.v_ref, dtype=float))  # fmt: skip


def extras(settings: Settings) -> bool | None:
    """What :func:`step` takes as ``extra`` for ``settings``: None where they use no
    eligibility trace, no normalised critic step and no shared learner (the step then
    compiles without their code: a run compiles what it uses), else True."""
    plain = (settings.critic_decay == 0.0 and not settings.normalised
             and not settings.actor_decay > 0 and not settings.shared)  # fmt: skip
    return None if plain else True


def no_memory() -> tuple:
    """Stand-ins of :meth:`Memory.arrays` for a step that has no last step (not read)."""
    f1, f2 = np.zeros(0), np.zeros((0, 0))
    return (f2, f2, f1, f2, f2, f1, np.zeros((0, 0, 0, 0)), np.zeros((0, 0), dtype=bool),
            np.zeros(0, dtype=np.int64), f1)  # fmt: skip


# ----- kernels ------------------------------------------------------------------------------
@numba.njit(cache=True)
def pooled(w):  # noqa: ANN001, ANN201
    """Every robot's row of w (B, ...) the batch mean (``w.mean(axis=0)``: added robot
    after robot from 0.0, NumPy's pairwise sum where a row is one number)."""
    nb = w.shape[0]
    flat = np.ascontiguousarray(w).reshape(nb, -1)
    out = np.empty_like(flat)
    m = flat.shape[1]
    col = np.empty(nb if m == 1 else 0)
    for j in range(m):
        if m == 1:
            for b in range(nb):
                col[b] = flat[b, 0]
            s = 0.0 + pairwise(col)
        else:
            s = 0.0
            for b in range(nb):
                s = s + flat[b, j]
        s = s / nb
        for b in range(nb):
            out[b, j] = s
    return out.reshape(w.shape)


@numba.njit(cache=True)
def traced_step(params, z, grad, coef, r_learn, decay, eta, min_spread):  # noqa: ANN001, ANN201
    """The consequents (B, n_out, L, 3) and their trace after a step along the trace of
    eq. 3.43's estimate: z = decay z + coef dF/dp, p + eta (r z), the spreads kept >=
    ``min_spread`` (NaN stays)."""
    z2 = np.empty_like(z)
    inc = estimate(coef, grad)
    out = np.empty_like(params)
    nb, n_out, n_lab = params.shape[0], params.shape[1], params.shape[2]
    for b in range(nb):
        r = r_learn[b]
        for o in range(n_out):
            for lab in range(n_lab):
                for q in range(3):
                    zq = decay * z[b, o, lab, q] + inc[b, o, lab, q]
                    z2[b, o, lab, q] = zq
                    x = params[b, o, lab, q] + eta * (r * zq)
                    out[b, o, lab, q] = x if (q == 0 or x > min_spread or x != x) else min_spread
    return out, z2


@numba.njit(cache=True)
def _cleared(z, start):  # noqa: ANN001, ANN202
    """z (B, ...) with the rows of the robots ``start`` (B,) marks zero."""
    out = z.copy()
    for b in range(start.size):
        if start[b]:
            out[b] = 0.0
    return out


@numba.njit(cache=True, inline="always")
def plain_learnt(nets, mem, r_learn, s):  # noqa: ANN001, ANN201
    """:func:`learnt` of settings without traces, the normalised critic step or a shared
    learner (``extras``): eqs. 2.5-2.7, then eq. 3.43's estimate applied as it is formed."""
    m_x, m_y, _, m_rec, m_mod, m_sigma, m_grad, m_counts, _, _ = mem
    a, b, c, params, z_p, z_a, z_b, z_c = nets
    a, b, c = update(a, b, c, r_learn, m_x, m_y, s.beta, s.beta_h)
    coef = coefficients(r_learn, m_mod, m_rec, m_sigma, m_counts)
    params = step_along(params, m_grad, coef, s.eta, s.min_spread)
    return Nets(a, b, c, params, z_p, z_a, z_b, z_c)


@numba.njit(cache=True, inline="always")
def learnt(nets, mem, r_learn, s):  # noqa: ANN001, ANN201
    """The networks after a learning step from r_hat ``r_learn`` (B,) and the memory of
    the last step (:class:`Nets`, :class:`Settings`)."""
    m_x, m_y, _, m_rec, m_mod, m_sigma, m_grad, m_counts, _, _ = mem
    a, b, c, params, z_p, z_a, z_b, z_c = nets
    if s.critic_decay == 0.0 and not s.normalised:  # eqs. 2.5-2.7 as given
        a, b, c = update(a, b, c, r_learn, m_x, m_y, s.beta, s.beta_h)
    else:
        a, b, c, z_a, z_b, z_c = traced_update(a, b, c, z_a, z_b, z_c, r_learn, m_x, m_y, s.beta,
                                               s.beta_h, s.critic_decay, s.critic_decay > 0,
                                               s.normalised)  # fmt: skip
    if s.actor_decay > 0:
        ones = np.ones(r_learn.size)
        coef = coefficients(ones, m_mod, m_rec, m_sigma, m_counts)
        params, z_p = traced_step(params, z_p, m_grad, coef, r_learn, s.actor_decay, s.eta,
                                  s.min_spread)  # fmt: skip
    else:  # eq. 3.43's estimate, applied as it is formed
        coef = coefficients(r_learn, m_mod, m_rec, m_sigma, m_counts)
        params = step_along(params, m_grad, coef, s.eta, s.min_spread)
    if s.shared:  # pooled on (B, m) views: one signature for every array

        def _rows(w):  # noqa: ANN001, ANN202
            return np.ascontiguousarray(w).reshape(w.shape[0], -1)

        a, b = pooled(_rows(a)).reshape(a.shape), pooled(_rows(b)).reshape(b.shape)
        c, params = pooled(_rows(c)).reshape(c.shape), pooled(_rows(params)).reshape(params.shape)
    return Nets(a, b, c, params, z_p, z_a, z_b, z_c)


# fmt: off
@numba.njit(cache=True)
def step(  # noqa: ANN201, PLR0913
    x, mu, mu_gate, reward, failure, start, mem, has_mem, nets, tables, gens, alpha,
    settings, extra, learn, explore,
):  # noqa: ANN001
    # fmt: on
    """One step of a batch of GARIC learners.

    ``x`` (B, n) the critic's inputs; ``mu``, ``mu_gate`` (B, n_in, L_a) the memberships
    of the rules and of the gates; ``reward`` (B,) and ``failure`` (B,) bool the external
    reinforcement of the step that led here; ``start`` (B,) bool the robots whose state
    is a start state (or (0,)); ``mem`` the last step's memory (:meth:`Memory.arrays`),
    if ``has_mem`` (else a start state for every robot); ``nets`` the networks (the
    fields of :class:`Nets`); ``tables`` the rule base (those of ``asn.Tables``); ``gens``
    each robot's generator (numba's list); ``alpha`` (B,) the exploration scales;
    ``settings`` the fields of :class:`Settings` (plain tuples: a NamedTuple argument
    costs a call microseconds); ``extra`` None where the settings use no trace, no
    normalised critic step and no shared learner (:func:`extras`: their code is left
    out), else True.

    Returns v (B,), the critic's hidden outputs y (B, h), r_hat (B,), the runs of
    failures (B,) int, v_ref (B,), the networks (fields), the rule strengths w (R, B), F
    (B, n_out), dF/dp (B, n_out, L, 3) if ``learn`` (else empty), sigma (B,), F' (B,
    n_out) and whether some alpha is < 0 (refused; sigma from r_hat)."""
    nets, s = Nets(*nets), Settings(*settings)
    a, b, c = nets.a, nets.b, nets.c
    nb = x.shape[0]
    y = hidden_values(a, x)
    v = value_sums(b, x, c, y)
    if has_mem:
        m_v, m_run, m_vref = mem[2], mem[8], mem[9]
        r_hat, run, in_run, v_ref = judged(reward, v, m_v, m_vref, m_run, failure, s.gamma,
                                           s.patience, s.hold, start)  # fmt: skip
        if learn:
            r_learn = np.empty(nb)
            for i in range(nb):
                r_learn[i] = 0.0 if in_run[i] else r_hat[i]
            if extra is None:  # a type, not a value: the other branch is not compiled
                nets = plain_learnt(nets, mem, r_learn, s)
            else:
                nets = learnt(nets, mem, r_learn, s)
            y = hidden_values(nets.a, x)  # v(t, t): the state under the new weights
            v = value_sums(nets.b, x, nets.c, y)
        if extra is None:
            pass  # no trace to clear
        elif start.size and (s.actor_decay > 0 or s.critic_decay > 0):
            # a new trial: no credit to the last one's actions; the traces cleared as
            # (B, m) views, one signature of _cleared for every array

            def _rows(w):  # noqa: ANN001, ANN202
                return np.ascontiguousarray(w).reshape(w.shape[0], -1)

            z_p, z_a = _cleared(_rows(nets.z_params), start), _cleared(_rows(nets.z_a), start)
            z_b, z_c = _cleared(_rows(nets.z_b), start), _cleared(_rows(nets.z_c), start)
            nets = Nets(nets.a, nets.b, nets.c, nets.params, z_p.reshape(nets.z_params.shape),
                        z_a.reshape(nets.z_a.shape), z_b.reshape(nets.z_b.shape),
                        z_c.reshape(nets.z_c.shape))
    else:
        r_hat, run, v_ref = np.zeros(nb), np.zeros(nb, dtype=np.int64), v.copy()
    w, rec, dfdp = forward_pass(mu, mu_gate, nets.params, tables, s.k, s.gate_floor,
                                s.fallback, learn)  # fmt: skip
    negative = False
    if not explore:
        sigma = np.zeros(nb)
    elif s.constant:
        sigma = alpha.copy()
    else:
        sigma, negative = sigmas(alpha, r_hat, s.clip)
    if s.growth > 0:  # exploration widens the longer a run of failures lasts
        for i in range(nb):
            sigma[i] = sigma[i] * (1.0 + run[i] / s.growth)
    modified = perturbed(rec, sigma, gens) if explore else rec.copy()
    fields = (nets.a, nets.b, nets.c, nets.params, nets.z_params, nets.z_a, nets.z_b, nets.z_c)
    return v, y, r_hat, run, v_ref, fields, w, rec, dfdp, sigma, modified, negative
