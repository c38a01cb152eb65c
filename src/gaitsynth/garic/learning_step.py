"""``Garic.step``'s learning step in one compiled call (``step_jit``) for small batches.

A step of the thesis preset at one robot was about fifteen kernels and NumPy calls of
10-50 us each, mostly the cost of calling them (arguments, returned arrays, the Python
between). Here the critic's hidden sums, then its sigmoid (NumPy's tanh, as
``aen.sigmoid``), then one kernel for the rest up to the SAM's draws, then the sigmoid
and the value under the new weights: the same kernels' arithmetic in the same order,
so the same bits (``tests/garic/test_jit.py`` runs both paths). Used where everything it
covers is the plain case: numba there, learning and exploration on, no traces, a plain
critic step, robots learning alone, a rule base the compiled pass takes, compiled
critic sums and draws; else ``Garic.step`` runs its NumPy-level code.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from gaitsynth.garic import asn as asn_mod
from gaitsynth.garic.aen import _compiled_sums, _contiguous, _sums_agree
from gaitsynth.garic.asn import SelectionOutput
from gaitsynth.garic.sam import R_HAT_CLIP

if TYPE_CHECKING:
    from gaitsynth.garic.agent import Garic, GaricConfig

#: the one-call step below this batch (larger ones: the kernels that keep the robot axis
#: innermost; measured learning robot-steps/s, one call against kernel by kernel: B = 4
#: 21k / 13k, 16 48k / 39k, 32 58k / 57k, 64 69k / 81k)
FUSED_BELOW = 32

#: what a step works out before its counts: v, y, r_hat, run lengths, v_ref, the ASN's
#: pass, sigma, F' (``Garic.step`` makes its memory and result from them)
StepParts = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, SelectionOutput,
                  np.ndarray, np.ndarray]  # fmt: skip


def usable(
    g: Garic, mu: np.ndarray, x_eval: np.ndarray, mu_gate: np.ndarray | None, below: int = 0
) -> bool:
    """Whether :func:`step` covers this step of ``g`` (learning and exploration on, no
    start state: the caller's part), for batches under ``below`` (0: ``FUSED_BELOW``)."""
    cfg, asn, aen = g.config, g.asn, g.aen
    if not (asn_mod.USE_JIT and g._mem is not None and len(mu) < (below or FUSED_BELOW)):
        return False
    a = aen.a
    made = bool(_MADE) and _MADE[0] is a and _MADE[1] is aen.b and _MADE[2] is aen.c
    if made and _MADE[3] is asn.params:  # the last step's arrays: only x_eval is new
        sums = _contiguous(x_eval) and x_eval.shape == a.shape[::2] and _sums_agree(*a.shape[1:])
    else:
        sums = _compiled_sums(a, x_eval) and _contiguous(aen.b, aen.c, asn.params)
    return (
        sums
        and cfg.actor_trace == 0
        and cfg.critic_trace == 0
        and cfg.critic_step == "plain"
        and not cfg.shared
        and asn._care_all
        and asn._gate_all
        and isinstance(mu, np.ndarray)
        and (mu_gate is None or isinstance(mu_gate, np.ndarray))
        and g._gens._compiled() is not None
    )


#: the critic's weights and the parameters the last :func:`step` made (C-contiguous
#: float arrays: ``usable`` need not look at them again while they are in place)
_MADE: list[np.ndarray] = []


def step(
    g: Garic, mu: np.ndarray, x_eval: np.ndarray, reward: np.ndarray, failure: np.ndarray,
    mu_gate: np.ndarray | None,
) -> StepParts:  # fmt: skip
    """v, y, r_hat, run lengths, v_ref, the ASN's pass, sigma and F' of ``Garic.step``
    (learning and exploration on), having updated ``g``'s networks as it does."""
    step_jit = asn_mod.kernels("gaitsynth.garic.step_jit")
    cfg, asn, aen, mem = g.config, g.asn, g.aen, g._mem
    if mem is None:
        raise ValueError("no last step to learn from (usable() says so)")
    mu = np.ascontiguousarray(mu, dtype=float)
    gate = mu if mu_gate is None else np.ascontiguousarray(mu_gate, dtype=float)
    for m in (mu, gate):
        if m.ndim != 3 or m.shape[1] != asn.rules.n_inputs:
            got = m.shape[1] if m.ndim == 3 else f"shape {m.shape}"
            raise ValueError(f"memberships for {asn.rules.n_inputs} inputs expected, got {got}")
    c = np.ascontiguousarray
    t = np.tanh(step_jit.half_hidden(aen.a, x_eval))  # aen.sigmoid's tanh
    scal = _scalars(cfg, asn.k, asn.gate_floor, asn.fallback)
    v_ref, r_hat, run, a2, b2, c2, p2, half_h, w, out, grad, sigma, modified, negative = (
        step_jit.learn_and_select(
            c(reward, dtype=float), c(failure, dtype=bool), x_eval, t,
            c(mem.v, dtype=float), c(mem.v_ref, dtype=float), c(mem.run_len, dtype=np.int64),
            c(mem.x, dtype=float), c(mem.y, dtype=float), c(mem.modified, dtype=float),
            c(mem.recommended, dtype=float), c(mem.sigma, dtype=float),
            c(mem.counts, dtype=bool), c(mem.selection.grad, dtype=float),
            aen.a, aen.b, aen.c, asn.params, mu, gate, asn._ant_c, asn._gate, asn._cons_c,
            asn._label_rules, g._gens._compiled(), c(g.alpha, dtype=float), scal,
            cfg.failure_runs == "hold", cfg.exploration == "constant",
        )
    )  # fmt: skip
    if negative:
        raise ValueError(f"alpha must be >= 0, got {g.alpha}")
    aen.a, aen.b, aen.c = a2, b2, c2
    asn.params = p2
    _MADE[:] = [a2, b2, c2, p2]
    y2, v2 = step_jit.value_from_tanh(b2, x_eval, c2, np.tanh(half_h))
    sel = SelectionOutput(w=w.T, output=out, grad=lambda: grad)
    return v2, y2, r_hat, run, v_ref, sel, sigma, modified


#: the last settings' ``scal`` by the settings' identity (hashing them costs as much as
#: making the array): [(cfg, (k, gate floor, fallback), scal)]
_LAST_SCAL: list[tuple[GaricConfig, tuple[float, float, float], np.ndarray]] = []


def _scalars(cfg: GaricConfig, k: float, gate_floor: float, fallback: float) -> np.ndarray:
    """``step_jit.learn_and_select``'s ``scal`` of settings ``cfg`` (frozen) and the ASN's
    k, gate floor and fallback (read only, kept while they stand)."""
    asn_part = (k, gate_floor, fallback)
    if _LAST_SCAL and _LAST_SCAL[0][0] is cfg and _LAST_SCAL[0][1] == asn_part:
        return _LAST_SCAL[0][2]
    out = np.array([cfg.gamma, cfg.failure_patience, cfg.beta, cfg.beta_h, cfg.eta, 1e-3, k,
                    gate_floor, fallback, cfg.failure_growth, R_HAT_CLIP])  # fmt: skip
    out.flags.writeable = False
    _LAST_SCAL[:] = [(cfg, asn_part, out)]
    return out
