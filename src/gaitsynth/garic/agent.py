"""GARIC's three networks run together, one control step at a time, batch-first.

Per step (the thesis's control cycle, section 3.2.5, Fig. 3.8):

1. the AEN evaluates the new state, v(t), and forms r_hat(t) (eq. 2.4);
2. with learning on, r_hat(t) updates the AEN (eqs. 2.5-2.7) and, through the
   gradient estimate of the last modification (eq. 3.43), the ASN's consequent
   parameters (eq. 3.41);
3. the ASN recommends F(t) (eqs. 2.8-2.11); the SAM applies F'(t) ~ N(F, sigma)
   with sigma = alpha exp(-r_hat(t)).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import BaseModel, Field

from gaitsynth.errors import STRICT
from gaitsynth.garic import asn as asn_mod
from gaitsynth.garic import learning_step
from gaitsynth.garic.aen import ActionEvaluationNetwork, internal_reinforcement
from gaitsynth.garic.asn import ActionSelectionNetwork, RuleBase, SelectionOutput
from gaitsynth.garic.sam import (
    Generators,
    exploration_sigma,
    gradient_coefficient,
    gradient_estimate,
    perturb,
)


class GaricConfig(BaseModel):
    """Learning and exploration settings of GARIC (defaults in docs/decisions/learning-rates.md)."""

    model_config = STRICT

    alpha: float = Field(
        0.15, ge=0, le=100.0, description="exploration scale of sigma = alpha e^-r_hat"
    )
    gamma: float = Field(0.9, ge=0, le=1, description="discount rate of eq. 2.4")
    beta: float = Field(
        0.002, ge=0, le=10.0, description="AEN output-layer learning rate (eqs. 2.5-2.6)"
    )
    beta_h: float = Field(
        0.0005, ge=0, le=10.0, description="AEN hidden-layer learning rate (eq. 2.7)"
    )
    eta: float = Field(0.002, ge=0, le=10.0, description="ASN consequent learning rate (eq. 3.41)")
    hidden: int = Field(10, ge=0, le=1000, description="AEN hidden units")
    softmin_k: float = Field(30.0, gt=0, le=1000, description="softmin hardness k (eq. 2.9)")
    init_scale: float = Field(0.1, ge=0, le=10.0, description="AEN initial weights ~ U(-s, s)")
    failure_runs: Literal["hold", "bootstrap"] = Field(
        "bootstrap",
        description="in a run of failure steps: hold r_hat against the evaluation before the "
        "run and learn nothing (hold), or apply eq. 2.4 at every step (bootstrap)",
    )
    failure_patience: int = Field(
        1, ge=0, le=10**9, description="failure steps in a row before a run is held, steps"
    )
    failure_growth: float = Field(
        20.0, ge=0, le=1e6, description="sigma x (1 + failures in a row / this); 0: off"
    )
    gate_floor: float = Field(
        0.0, ge=0, le=1, description="output gating floor (1: no gating, plain eq. 2.11)"
    )
    actor_trace: float = Field(
        0.0,
        ge=0,
        lt=1,
        description="lambda of the ASN's eligibility trace of eq. 3.43's estimate, decaying "
        "by gamma lambda per step (0: the thesis's one-step estimate)",
    )
    critic_trace: float = Field(
        0.0,
        ge=0,
        lt=1,
        description="lambda of the AEN's eligibility traces, TD(lambda) (0: eqs. 2.5-2.7)",
    )
    critic_step: Literal["plain", "normalised"] = Field(
        "plain",
        description="AEN step: beta as given (plain), or beta / |x|^2 (normalised, as in "
        "normalised LMS), so that beta is a fraction of the error and not scale-bound",
    )
    shared: bool = Field(
        False,
        description="one learner for the whole batch: after each learning step every "
        "robot's parameters become the batch mean, so B robots give one rule base and one "
        "critic B samples a step (False: B independent learners)",
    )
    exploration: Literal["r_hat", "constant"] = Field(
        "r_hat", description="sigma = alpha e^-r_hat (the thesis's GMM) or sigma = alpha"
    )


@dataclass(frozen=True)
class GaricStep:
    """What one step produced, per robot: F (B, n_out), F' (B, n_out), sigma (B,),
    r_hat (B,), v (B,), rule strengths w (B, R)."""

    recommended: np.ndarray
    modified: np.ndarray
    sigma: np.ndarray
    r_hat: np.ndarray
    value: np.ndarray
    w: np.ndarray


#: named learners, as overrides of GaricConfig's defaults: ``thesis`` is eqs. 2.4-2.7 and
#: 3.41-3.43 as the thesis gives them (the defaults themselves); ``traces`` adds
#: eligibility traces to both networks, a normalised critic step, a longer horizon and a
#: constant exploration scale (docs/garic.md says why)
PRESETS: dict[str, dict[str, object]] = {
    "thesis": {},
    "traces": {
        "gamma": 0.99,
        "actor_trace": 0.95,
        "critic_trace": 0.8,
        "critic_step": "normalised",
        "exploration": "constant",
    },
}


def preset(name: str, **overrides: object) -> GaricConfig:
    """The GaricConfig of a named learner (``PRESETS``), with ``overrides``."""
    if name not in PRESETS:
        raise ValueError(f"unknown GARIC preset {name!r} (expected {', '.join(PRESETS)})")
    return GaricConfig(**{**PRESETS[name], **overrides})  # type: ignore[arg-type]


@dataclass
class _Memory:
    x: np.ndarray
    y: np.ndarray
    v: np.ndarray
    recommended: np.ndarray
    modified: np.ndarray
    sigma: np.ndarray
    selection: SelectionOutput  # its grad: dF/dp of the recommendation (read when learning)
    counts: np.ndarray
    run_len: np.ndarray
    v_ref: np.ndarray


Counts = Callable[[np.ndarray, np.ndarray], np.ndarray]


class Garic:
    """A batch of independent GARIC learners, robot b seeded by ``seeds[b]``."""

    def __init__(
        self, rules: RuleBase, n_eval_inputs: int, config: GaricConfig, seeds: list[int]
    ) -> None:
        self.rules = rules
        self.config = config
        self.seeds = list(seeds)
        streams = [np.random.SeedSequence(s).spawn(2) for s in self.seeds]
        init_rngs = [np.random.default_rng(s[0]) for s in streams]
        #: each robot's exploration generator (``rngs``), with perturb's compiled view
        self._gens = Generators([np.random.default_rng(s[1]) for s in streams])
        self.asn = ActionSelectionNetwork(
            rules, len(self.seeds), k=config.softmin_k, gate_floor=config.gate_floor
        )
        self.aen = ActionEvaluationNetwork(
            n_eval_inputs, config.hidden, init_rngs, config.init_scale
        )
        #: (B,) each robot's exploration scale alpha: the config's for every robot, unless
        #: a caller batches robots of several settings
        self.alpha = np.full(len(self.seeds), float(config.alpha))
        self._mem: _Memory | None = None
        # eligibility traces (only with actor_trace / critic_trace > 0), batch first
        self._z_asn = np.zeros_like(self.asn.params)
        self._z_aen = [np.zeros_like(w) for w in (self.aen.a, self.aen.b, self.aen.c)]

    @property
    def batch(self) -> int:
        return len(self.seeds)

    @property
    def rngs(self) -> list[np.random.Generator]:
        """Each robot's exploration generator (B,), the SAM's."""
        return self._gens.rngs

    @rngs.setter
    def rngs(self, rngs: list[np.random.Generator]) -> None:
        self._gens = Generators(list(rngs))

    def begin(self) -> None:
        """The next step is a start state: r_hat = 0, nothing to learn from."""
        self._mem = None
        self._clear_traces(np.ones(self.batch, bool))

    def _clear_traces(self, which: np.ndarray) -> None:
        self._z_asn[which] = 0.0
        for z in self._z_aen:
            z[which] = 0.0

    def step(
        self,
        mu: np.ndarray,
        x_eval: np.ndarray | None,
        reward: np.ndarray,
        failure: np.ndarray,
        counts: Counts | None = None,
        learn: bool = True,
        explore: bool = True,
        mu_gate: np.ndarray | None = None,
        start: np.ndarray | None = None,
        critic: bool = True,
    ) -> GaricStep:
        """One control step: evaluate, learn, recommend, perturb.

        ``mu`` (B, n_in, L_a) antecedent memberships of the state; ``x_eval`` (B, n_eval)
        the AEN's state vector; ``reward`` (B,) and ``failure`` (B,) bool the external
        reinforcement of the step that led here.  ``counts(F, F')`` marks which outputs'
        perturbations mattered (default: all). ``start`` (B,) bool, optional: robots
        whose state is a start state (a new trial): r_hat = 0 and nothing is learnt for
        them, as for every robot after :meth:`begin`. ``critic=False`` (learning and
        exploration off): the AEN is not evaluated, r_hat and the value are NaN, and the
        next step is a start state (``x_eval`` is not read: None will do).
        """
        if not critic:
            if learn or explore:
                raise ValueError("critic=False needs learning and exploration off")
            self._mem = None
            sel = self.asn.forward(mu, mu_gate, grad=False)
            nan = np.full(self.batch, np.nan)
            return GaricStep(recommended=sel.output, modified=sel.output.copy(),
                             sigma=np.zeros(self.batch), r_hat=nan, value=nan, w=sel.w)  # fmt: skip
        if x_eval is None:
            raise ValueError("x_eval (the AEN's state vector) is needed with the critic on")
        if learn and explore and start is None and learning_step.usable(self, mu, x_eval, mu_gate):
            fused = learning_step.step(self, mu, x_eval, reward, failure, mu_gate)
        else:
            fused = self._step(mu, x_eval, reward, failure, learn, explore, mu_gate, start)
        v, y, r_hat, run_len, v_ref, sel, sigma, modified = fused
        mask = (
            np.ones(modified.shape, bool)
            if counts is None
            else np.asarray(counts(sel.output, modified), bool)
        )
        self._mem = _Memory(x=np.asarray(x_eval, float), y=y, v=v, recommended=sel.output,
                            modified=modified, sigma=sigma, selection=sel, counts=mask,
                            run_len=run_len, v_ref=v_ref)  # fmt: skip
        return GaricStep(
            recommended=sel.output, modified=modified, sigma=sigma, r_hat=r_hat, value=v, w=sel.w
        )

    def _step(
        self, mu: np.ndarray, x_eval: np.ndarray, reward: np.ndarray, failure: np.ndarray,
        learn: bool, explore: bool, mu_gate: np.ndarray | None, start: np.ndarray | None,
    ) -> learning_step.StepParts:  # fmt: skip
        """``step``'s evaluation, learning, recommendation and draws, kernel by kernel
        (any settings; ``learning_step`` does the plain case in one call)."""
        cfg = self.config
        v, y = self.aen.value(x_eval)
        mem = self._mem
        fail = np.asarray(failure, bool)
        if mem is None:
            r_hat = np.zeros(self.batch)
            in_run = np.zeros(self.batch, bool)
            run_len = np.zeros(self.batch, dtype=np.int64)
            v_ref = v
        else:
            r_hat, run_len, in_run, v_ref = _judge(cfg, np.asarray(reward, float), v, mem,
                                                   fail, start)  # fmt: skip
            if learn:
                r_learn = np.where(in_run, 0.0, r_hat)
                self._learn_aen(r_learn, mem)
                if cfg.actor_trace > 0:
                    ones = np.ones(self.batch)
                    inc = gradient_estimate(ones, mem.modified, mem.recommended, mem.sigma,
                                            mem.selection.grad, mem.counts)  # fmt: skip
                    self._z_asn = cfg.gamma * cfg.actor_trace * self._z_asn + inc
                    dp = r_learn[:, None, None, None] * self._z_asn
                    self.asn.update(cfg.eta * dp)
                else:  # eq. 3.43's estimate, applied as it is formed
                    coef = gradient_coefficient(
                        r_learn, mem.modified, mem.recommended, mem.sigma, mem.counts
                    )
                    self.asn.step_along(mem.selection, coef, cfg.eta)
                if cfg.shared:
                    self._pool()
                v, y = self.aen.value(x_eval)  # v(t, t): the state under the new weights
            if start is not None:  # a new trial: no credit to the last one's actions
                self._clear_traces(np.asarray(start, bool))
        sel = self.asn.forward(mu, mu_gate, grad=learn)
        if not explore:
            sigma = np.zeros(self.batch)
        elif cfg.exploration == "constant":
            sigma = self.alpha.copy()
        else:
            sigma = exploration_sigma(self.alpha, r_hat)
        if cfg.failure_growth > 0:
            # exploration widens the longer a run of failures lasts (steps / growth)
            sigma = sigma * (1.0 + run_len / cfg.failure_growth)
        modified = perturb(sel.output, sigma, self._gens) if explore else sel.output.copy()
        return v, y, r_hat, run_len, v_ref, sel, sigma, modified

    def _pool(self) -> None:
        """Every robot's parameters to the batch mean (``GaricConfig.shared``)."""
        self.asn.params[:] = self.asn.params.mean(axis=0, keepdims=True)
        for w in (self.aen.a, self.aen.b, self.aen.c):
            w[:] = w.mean(axis=0, keepdims=True)

    def _learn_aen(self, r_learn: np.ndarray, mem: _Memory) -> None:
        """The AEN's step from r_hat: eqs. 2.5-2.7 as given, or with TD(lambda) traces
        and / or a normalised step (GaricConfig.critic_trace, critic_step)."""
        cfg = self.config
        if cfg.critic_trace == 0 and cfg.critic_step == "plain":
            self.aen.update(r_learn, mem.x, mem.y, cfg.beta, cfg.beta_h)
            return
        g_a, g_b, g_c = self.aen.gradient(mem.x, mem.y)
        if cfg.critic_trace > 0:
            decay = cfg.gamma * cfg.critic_trace
            self._z_aen = [decay * z + g for z, g in zip(self._z_aen, (g_a, g_b, g_c), strict=True)]
            z_a, z_b, z_c = self._z_aen
        else:
            z_a, z_b, z_c = g_a, g_b, g_c
        r = r_learn
        if cfg.critic_step == "normalised":
            norm = (mem.x**2).sum(axis=1) + (mem.y**2).sum(axis=1)
            r = r / np.where(norm > 0, norm, 1.0)
        self.aen.step(r, z_a, z_b, z_c, cfg.beta, cfg.beta_h)

    # ----- parameters -----------------------------------------------------------------------
    def state_dict(self) -> dict[str, np.ndarray]:
        """All learned parameters, batch axis first."""
        return {
            "consequents": self.asn.params.copy(),
            "aen_a": self.aen.a.copy(),
            "aen_b": self.aen.b.copy(),
            "aen_c": self.aen.c.copy(),
        }

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        for key, cur in (
            ("consequents", self.asn.params),
            ("aen_a", self.aen.a),
            ("aen_b", self.aen.b),
            ("aen_c", self.aen.c),
        ):
            if np.shape(d[key]) != cur.shape:
                raise ValueError(
                    f"parameter {key} has shape {np.shape(d[key])}, expected {cur.shape}"
                )
        self.asn.params = np.array(d["consequents"], dtype=float)
        self.aen.a = np.array(d["aen_a"], dtype=float)
        self.aen.b = np.array(d["aen_b"], dtype=float)
        self.aen.c = np.array(d["aen_c"], dtype=float)


def _judge(
    cfg: GaricConfig,
    reward: np.ndarray,
    v: np.ndarray,
    mem: _Memory,
    fail: np.ndarray,
    start: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """r_hat (eq. 2.4), the runs of failures' lengths, whether inside one, and v_ref (B,)
    each, for the step after ``mem``. A run of failures (the robot stands still): eq.
    2.4's failure case keeps judging against the evaluation before the run began, and
    nothing is learnt inside the run, so exploration stays wide until the robot moves
    again -- the counterpart of GARIC's restart after a failure. ``start`` (B,) bool:
    start states (r_hat 0, no run). Compiled (``aen_jit.judged``), the same bits."""
    hold = cfg.failure_runs == "hold"
    if asn_mod.USE_JIT:
        aen_jit = asn_mod.kernels("gaitsynth.garic.aen_jit")

        c = np.ascontiguousarray
        st = np.zeros(0, bool) if start is None else c(start, dtype=bool)
        return aen_jit.judged(c(reward), c(v, dtype=float), c(mem.v, dtype=float),
                              c(mem.v_ref, dtype=float), c(mem.run_len, dtype=np.int64),
                              c(fail), cfg.gamma, cfg.failure_patience, hold, st)  # fmt: skip
    zeros = np.zeros(len(v), bool)
    r_hat = internal_reinforcement(reward, v, mem.v, cfg.gamma, start=zeros, failure=fail)
    run_len = np.where(fail, mem.run_len + 1, 0)
    in_run = run_len > cfg.failure_patience
    if not hold:
        in_run[:] = False
    v_ref = np.where(run_len > 1, mem.v_ref, mem.v)
    r_hat = np.where(in_run, reward - v_ref, r_hat)
    if start is not None:
        st = np.asarray(start, bool)
        r_hat = np.where(st, 0.0, r_hat)
        in_run = in_run & ~st
        run_len = np.where(st, 0, run_len)
        v_ref = np.where(st, v, v_ref)
    return r_hat, run_len, in_run, v_ref
