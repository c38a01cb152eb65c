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
from gaitsynth.garic import learning_step
from gaitsynth.garic.aen import ActionEvaluationNetwork
from gaitsynth.garic.asn import ActionSelectionNetwork, RuleBase, SelectionOutput, forward_pass
from gaitsynth.garic.learning_step import Memory, Nets, Settings
from gaitsynth.garic.sam import R_HAT_CLIP, Generators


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


Counts = Callable[[np.ndarray, np.ndarray], np.ndarray]


class Garic:
    """A batch of independent GARIC learners, robot b seeded by ``seeds[b]``."""

    def __init__(
        self, rules: RuleBase, n_eval_inputs: int, config: GaricConfig, seeds: list[int]
    ) -> None:
        self.rules = rules
        self.seeds = list(seeds)
        streams = [np.random.SeedSequence(s).spawn(2) for s in self.seeds]
        init_rngs = [np.random.default_rng(s[0]) for s in streams]
        #: each robot's exploration generator (``rngs``), with numba's view of them
        self.generators = Generators([np.random.default_rng(s[1]) for s in streams])
        self.asn = ActionSelectionNetwork(
            rules, len(self.seeds), k=config.softmin_k, gate_floor=config.gate_floor
        )
        self.aen = ActionEvaluationNetwork(
            n_eval_inputs, config.hidden, init_rngs, config.init_scale
        )
        self.config = config
        #: (B,) each robot's exploration scale alpha: the config's for every robot, unless
        #: a caller batches robots of several settings
        self.alpha = np.full(len(self.seeds), float(config.alpha))
        #: the last step, which the next learns from (None: the next is a start state)
        self.memory: Memory | None = None
        # eligibility traces (only with actor_trace / critic_trace > 0), batch first
        self._z_params = np.zeros_like(self.asn.params)
        self._z_a, self._z_b, self._z_c = (np.zeros_like(w) for w in (self.aen.a, self.aen.b,
                                                                      self.aen.c))  # fmt: skip

    @property
    def config(self) -> GaricConfig:
        return self._config

    @config.setter
    def config(self, config: GaricConfig) -> None:
        self._config = config
        asn = self.asn
        #: the settings as the compiled step reads them (``learning_step.Settings``)
        self.settings = Settings(
            gamma=config.gamma, patience=config.failure_patience,
            hold=config.failure_runs == "hold", beta=config.beta, beta_h=config.beta_h,
            eta=config.eta, min_spread=1e-3, actor_decay=config.gamma * config.actor_trace,
            critic_decay=config.gamma * config.critic_trace,
            normalised=config.critic_step == "normalised", shared=config.shared,
            constant=config.exploration == "constant", growth=config.failure_growth,
            clip=R_HAT_CLIP, k=asn.k, gate_floor=asn.gate_floor, fallback=asn.fallback,
        )  # fmt: skip

    @property
    def batch(self) -> int:
        return len(self.seeds)

    @property
    def rngs(self) -> list[np.random.Generator]:
        """Each robot's exploration generator (B,), the SAM's."""
        return self.generators.rngs

    @rngs.setter
    def rngs(self, rngs: list[np.random.Generator]) -> None:
        self.generators = Generators(list(rngs))

    def nets(self) -> Nets:
        """The networks' arrays and their traces as the compiled step takes them."""
        c = np.ascontiguousarray
        aen = self.aen
        return Nets(c(aen.a, dtype=float), c(aen.b, dtype=float), c(aen.c, dtype=float),
                    c(self.asn.params, dtype=float), self._z_params, self._z_a, self._z_b,
                    self._z_c)  # fmt: skip

    def set_nets(self, nets: Nets | tuple[np.ndarray, ...]) -> None:
        """Keep the networks and traces a compiled step returned (:class:`Nets`' fields)."""
        self.aen.a, self.aen.b, self.aen.c, self.asn.params = nets[:4]
        self._z_params, self._z_a, self._z_b, self._z_c = nets[4:]

    def use_rules(self, rules: RuleBase) -> None:
        """Select by ``rules`` from now on (``ActionSelectionNetwork.use_rules``): the
        critic, the learnt consequent labels, the exploration streams and the last
        step's memory carry over (none depends on the rules)."""
        self.asn.use_rules(rules)
        self.rules = rules

    def begin(self) -> None:
        """The next step is a start state: r_hat = 0, nothing to learn from."""
        self.memory = None
        self._z_params, self._z_a, self._z_b, self._z_c = (
            np.zeros_like(z) for z in (self._z_params, self._z_a, self._z_b, self._z_c)
        )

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
        b = self.batch
        if not critic:
            if learn or explore:
                raise ValueError("critic=False needs learning and exploration off")
            self.memory = None
            sel = self.asn.forward(mu, mu_gate, grad=False)
            nan = np.full(b, np.nan)
            return GaricStep(recommended=sel.output, modified=sel.output.copy(),
                             sigma=np.zeros(b), r_hat=nan, value=nan, w=sel.w)  # fmt: skip
        if x_eval is None:
            raise ValueError("x_eval (the AEN's state vector) is needed with the critic on")
        c = np.ascontiguousarray
        x = c(x_eval, dtype=float)
        if x.shape != self.aen.b.shape:
            raise ValueError(f"x_eval of shape {self.aen.b.shape} expected, got {x.shape}")
        asn, mem = self.asn, self.memory
        mu = asn.memberships(mu)
        gate = mu if mu_gate is None else asn.memberships(mu_gate)
        st = _NO_START if start is None else _row(start, b, bool)
        v, y, r_hat, run, v_ref, nets, w, rec, dfdp, sigma, modified, negative = (
            learning_step.step(
                x, mu, gate, _row(reward, b, float), _row(failure, b, bool), st,
                learning_step.no_memory() if mem is None else mem.arrays(learn), mem is not None,
                tuple(self.nets()), tuple(asn.tables), self.generators.typed(),
                _row(self.alpha, b, float), tuple(self.settings),
                learning_step.extras(self.settings), learn, explore,
            )
        )  # fmt: skip
        if negative:
            raise ValueError(f"alpha must be >= 0, got {self.alpha}")
        self.set_nets(nets)
        mask = np.ones(modified.shape, bool) if counts is None else counts(rec, modified)
        sel = self.remember((x, y, v, rec, modified, sigma, dfdp, np.asarray(mask, bool), run,
                             v_ref), w, mu, gate, learn)  # fmt: skip
        return GaricStep(
            recommended=rec, modified=modified, sigma=sigma, r_hat=r_hat, value=v, w=sel.w
        )

    def remember(
        self, arrays: tuple[np.ndarray, ...], w: np.ndarray, mu: np.ndarray,
        gate: np.ndarray, learn: bool,
    ) -> SelectionOutput:  # fmt: skip
        """Keep a step's memory, what the next step learns from: ``arrays`` (x, y, v, F,
        F', sigma, dF/dp, counts, run lengths, v_ref, as ``learning_step.step`` and the
        synthesizer's loop leave them), the rule strengths ``w`` (R, B) and the
        memberships the ASN's pass read. Without learning dF/dp was not worked out: the
        pass runs again should it be read. Returns the step's selection."""
        x, y, v, rec, modified, sigma, dfdp, counts, run_len, v_ref = arrays
        if learn:
            grad = lambda: dfdp  # noqa: E731
        else:
            asn = self.asn
            args = (mu, gate, self.nets()[3], asn.tables, asn.k, asn.gate_floor, asn.fallback,
                    True)  # fmt: skip
            grad = lambda: forward_pass(*args)[2]  # noqa: E731
        sel = SelectionOutput(w=w.T, output=rec, grad=grad)
        self.memory = Memory(
            x=x, y=y, v=v, recommended=rec, modified=modified, sigma=sigma, selection=sel,
            counts=counts, run_len=run_len, v_ref=v_ref,
        )  # fmt: skip
        return sel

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


_NO_START = np.zeros(0, bool)


def _row(a: np.ndarray | float, b: int, dtype: type) -> np.ndarray:
    """``a`` as a C-ordered (B,) row of ``dtype`` (a scalar or (1,) broadcast)."""
    a = np.ascontiguousarray(a, dtype=dtype)
    return a if a.shape == (b,) else np.ascontiguousarray(np.broadcast_to(a, (b,)))
