"""The ASN's forward pass and dF/dp in NumPy (eqs. 2.8-2.11, 3.40), a reference for
``gaitsynth.garic.asn.forward``: rule strengths by softmin over each rule's memberships
(don't-care inputs take no part), per-rule defuzzification, the gated weighted average
and its gradient with respect to each output's consequent labels (c, sL, sR)."""

from __future__ import annotations

import numpy as np

from gaitsynth.garic.asn import RuleBase
from oracles.libm import exp


def softmin(per_rule: np.ndarray, k: float, care: np.ndarray) -> np.ndarray:
    """sum(mu e^{-k (mu - lo)}) / sum(e^{-k (mu - lo)}) along the last axis over the
    entries ``care`` marks, lo their least (eq. 2.9)."""
    lo = np.where(care, per_rule, np.inf).min(axis=-1, keepdims=True)
    e = np.where(care, exp(-k * (np.where(care, per_rule, lo) - lo)), 0.0)
    return (per_rule * e).sum(axis=-1) / e.sum(axis=-1)


def forward(
    rules: RuleBase,
    params: np.ndarray,
    mu: np.ndarray,
    mu_gate: np.ndarray | None = None,
    k: float = 10.0,
    fallback: float = 0.0,
    gate_floor: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rule strengths w (B, R), outputs F (B, n_out) and dF/dp (B, n_out, L, 3) of
    consequent parameters ``params`` (B, n_out, L, 3) for memberships ``mu``
    (B, n_in, L_a), the gates reading ``mu_gate`` (default ``mu``)."""
    ant = np.asarray(rules.antecedents)
    care = ant >= 0
    ant = np.where(care, ant, 0)
    inputs = np.arange(rules.n_inputs)[None, :]

    def per_rule(m: np.ndarray) -> np.ndarray:
        return np.where(care[None], np.asarray(m, dtype=float)[:, inputs, ant], 1.0)

    rule_mu = per_rule(mu)
    gate_rule = rule_mu if mu_gate is None else per_rule(mu_gate)
    w = softmin(rule_mu, k, care[None])  # (B, R)
    cons = np.asarray(rules.consequents)
    o_idx = np.arange(rules.n_outputs)[None, :]
    c = params[:, o_idx, cons, 0]  # (B, R, n_out)
    half = 0.5 * (params[:, o_idx, cons, 2] - params[:, o_idx, cons, 1])
    one_minus = (1.0 - w)[..., None]
    inv = c + half * one_minus  # eq. 2.10
    weight = np.broadcast_to(w[..., None], inv.shape)
    if rules.output_gate is not None:
        g = np.asarray(rules.output_gate)
        gate = np.where(g >= 0, gate_rule[:, :, np.where(g >= 0, g, 0)], 1.0)
        if gate_floor != 0.0:
            gate = gate_floor + (1.0 - gate_floor) * gate
        weight = weight * gate
    total = weight.sum(axis=1)  # (B, n_out)
    ok = total > 1e-12
    safe = np.where(ok, total, 1.0)
    out = np.where(ok, (weight * inv).sum(axis=1) / safe, fallback)
    onehot = np.zeros((rules.n_rules, rules.n_outputs, rules.n_consequent_labels))
    r_idx, o = np.indices(cons.shape)
    onehot[r_idx, o, cons] = 1.0
    gc = np.einsum("bro,rol->bol", weight, onehot) / safe[..., None]
    gs = np.einsum("bro,rol->bol", weight * (0.5 * one_minus), onehot) / safe[..., None]
    grad = np.where(ok[..., None, None], np.stack([gc, -gs, gs], axis=-1), 0.0)
    return w, out, grad
