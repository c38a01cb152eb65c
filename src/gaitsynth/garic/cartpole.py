"""The classic cart-pole (Barto, Sutton and Anderson 1983) as an example plant of GARIC.

Run ``python -m gaitsynth.garic.cartpole --seeds 20 --json`` for the learning test of
``docs/garic.md``. The plant: a cart of 1 kg on a track, a pole of 0.1 kg and half-length
0.5 m hinged on it, a force of at most 10 N on the cart, Euler steps of 0.02 s; a trial
fails when the pole leans more than 12 deg or the cart leaves +-2.4 m. The reinforcement
is -1 on failure and 0 otherwise. Angles in rad, positive when the pole leans towards +x;
a positive force pushes the cart towards +x.

The rule base is Berenji and Khedkar's (1992) thirteen rules: nine over the pole's angle
and angular velocity, four that bring the cart back when the pole is nearly upright.
Consequents are force labels in newtons; ``scale`` multiplies their centres and spreads
(a rule base at 30 % of scale is too weak to hold the pole, so learning must find the
force). Nothing here knows of legs; this module imports only :mod:`gaitsynth.garic`.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass

import numpy as np

from gaitsynth.garic.agent import PRESETS, Garic, preset
from gaitsynth.garic.asn import RuleBase
from gaitsynth.garic.fuzzy import triangular


@dataclass(frozen=True)
class CartPole:
    """Physical constants (SI units) and failure limits of the cart-pole."""

    gravity: float = 9.8
    cart_mass: float = 1.0
    pole_mass: float = 0.1
    half_length: float = 0.5
    dt: float = 0.02
    force_max: float = 10.0
    theta_limit: float = 12.0 * np.pi / 180.0
    x_limit: float = 2.4
    start_range: float = 0.05  # each state variable starts uniform in +-this

    def step(self, state: np.ndarray, force: np.ndarray) -> np.ndarray:
        """One Euler step of the frictionless equations of Barto et al. (1983) (as
        Gymnasium's CartPole writes them), batch
        (B, 4) = (x, x_dot, theta, theta_dot); the force is clipped to +-force_max."""
        x, x_dot, th, th_dot = state.T
        f = np.clip(force, -self.force_max, self.force_max)
        total = self.cart_mass + self.pole_mass
        sin, cos = np.sin(th), np.cos(th)
        tmp = (-f - self.pole_mass * self.half_length * th_dot**2 * sin) / total
        th_acc = (self.gravity * sin + cos * tmp) / (
            self.half_length * (4.0 / 3.0 - self.pole_mass * cos**2 / total)
        )
        x_acc = (f + self.pole_mass * self.half_length * (th_dot**2 * sin - th_acc * cos)) / total
        return np.stack(
            [
                x + self.dt * x_dot,
                x_dot + self.dt * x_acc,
                th + self.dt * th_dot,
                th_dot + self.dt * th_acc,
            ],
            axis=1,
        )

    def failed(self, state: np.ndarray) -> np.ndarray:
        """(B,) bool: the pole fell or the cart left the track."""
        return (np.abs(state[:, 2]) > self.theta_limit) | (np.abs(state[:, 0]) > self.x_limit)

    def start(self, rngs: list[np.random.Generator], which: np.ndarray) -> np.ndarray:
        """Start states (B, 4) for the robots in ``which`` (others zero), each from its own
        generator."""
        s = self.start_range
        return np.stack(
            [g.uniform(-s, s, 4) if w else np.zeros(4) for g, w in zip(rngs, which, strict=True)]
        )


# ----- the fuzzy rule base ----------------------------------------------------------------
#: inputs in the order of the rule table
INPUTS = ("theta", "theta_dot", "x", "x_dot")
#: antecedent labels per input: NE, ZE, PO, VS (very small); (c, sL, sR) in SI units;
#: inputs are clipped to +-(the outer centre) first, so NE and PO are shoulders
ANTECEDENT_LABELS = ("NE", "ZE", "PO", "VS")
ANTECEDENTS = np.array(
    [
        [[-0.21, 0.21, 0.21], [0.0, 0.21, 0.21], [0.21, 0.21, 0.21], [0.0, 0.04, 0.04]],
        [[-1.0, 1.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 1.0], [0.0, 0.2, 0.2]],
        [[-2.4, 2.4, 2.4], [0.0, 2.4, 2.4], [2.4, 2.4, 2.4], [0.0, 0.5, 0.5]],
        [[-1.0, 1.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 1.0], [0.0, 0.2, 0.2]],
    ]
)
#: force labels (N): centres; spreads start at 1 N (times the scale)
FORCE_LABELS = ("NL", "NM", "NS", "NVS", "ZE", "PVS", "PS", "PM", "PL")
FORCE_CENTRES = np.array([-10.0, -6.0, -3.0, -1.0, 0.0, 1.0, 3.0, 6.0, 10.0])
#: Berenji and Khedkar's 13 rules: (theta, theta_dot, x, x_dot) labels -> force label
RULES = (
    (("PO", "PO", None, None), "PL"),
    (("PO", "ZE", None, None), "PM"),
    (("PO", "NE", None, None), "ZE"),
    (("ZE", "PO", None, None), "PS"),
    (("ZE", "ZE", None, None), "ZE"),
    (("ZE", "NE", None, None), "NS"),
    (("NE", "PO", None, None), "ZE"),
    (("NE", "ZE", None, None), "NM"),
    (("NE", "NE", None, None), "NL"),
    (("VS", "VS", "PO", "PO"), "PS"),
    (("VS", "VS", "PO", "NE"), "PVS"),
    (("VS", "VS", "NE", "PO"), "NVS"),
    (("VS", "VS", "NE", "NE"), "NS"),
)


def rule_base(scale: float = 1.0) -> RuleBase:
    """The 13-rule base with consequents at ``scale`` (1: the full force labels)."""
    if not scale > 0:
        raise ValueError(f"scale must be > 0, got {scale}")
    lab = {n: i for i, n in enumerate(ANTECEDENT_LABELS)}
    ant = np.array([[lab[a] if a else -1 for a in cond] for cond, _ in RULES])
    cons = np.array([[FORCE_LABELS.index(f)] for _, f in RULES])
    init = np.stack([FORCE_CENTRES, np.ones(9), np.ones(9)], axis=1) * scale
    return RuleBase(
        antecedents=ant,
        consequents=cons,
        consequent_init=init,
        antecedent_names=ANTECEDENT_LABELS,
        consequent_names=FORCE_LABELS,
    )


def memberships(state: np.ndarray) -> np.ndarray:
    """Antecedent memberships mu (B, 4 inputs, 4 labels) of states (B, 4)."""
    x = state[:, [2, 3, 0, 1]]  # theta, theta_dot, x, x_dot
    bound = ANTECEDENTS[:, 2, 0]
    x = np.clip(x, -bound, bound)
    a = ANTECEDENTS
    return triangular(x[:, :, None], a[None, :, :, 0], a[None, :, :, 1], a[None, :, :, 2])


def critic_inputs(state: np.ndarray) -> np.ndarray:
    """The critic's state vector (B, 82): "fuzzy boxes", the products of one NE / ZE / PO
    membership per input (3^4 = 81, summing to 1; the fuzzy counterpart of Barto et al.'s
    162 boxes), and a bias. A critic must tell a cart near the end of the track from one
    at the centre, which no rule strength does."""
    m = memberships(state)[:, :, :3]
    boxes = np.einsum("bi,bj,bk,bl->bijkl", m[:, 0], m[:, 1], m[:, 2], m[:, 3])
    return np.concatenate([boxes.reshape(len(state), -1), np.ones((len(state), 1))], axis=1)


N_CRITIC_INPUTS = 82


@dataclass(frozen=True)
class TrialResult:
    """Per robot: the length (steps) of each trial, and whether the last one balanced."""

    lengths: list[list[int]]
    balanced: list[bool]


def run_trials(
    agent: Garic,
    trials: int,
    max_steps: int,
    seed_offset: int = 0,
    plant: CartPole | None = None,
    learn: bool = True,
    explore: bool = True,
    stop_when_balanced: bool = True,
) -> TrialResult:
    """Up to ``trials`` trials per robot, each until failure or ``max_steps`` steps.

    Robots run as one batch; a robot that fails starts its next trial at once (a start
    state for GARIC). With ``stop_when_balanced`` a robot stops after its first trial of
    ``max_steps`` steps. Start states come from each robot's seed (plus ``seed_offset``),
    the same for learning on and off."""
    plant = plant or CartPole()
    b = agent.batch
    rngs = [np.random.default_rng([s, seed_offset, 7]) for s in agent.seeds]
    active = np.ones(b, bool)
    state = plant.start(rngs, active)
    start = np.ones(b, bool)  # the next call sees a start state
    ended = np.zeros(b, bool)  # the last call delivered the end of a trial
    steps = np.zeros(b, dtype=np.int64)
    lengths: list[list[int]] = [[] for _ in range(b)]
    balanced = np.zeros(b, bool)
    reward = np.zeros(b)
    failure = np.zeros(b, bool)
    agent.begin()
    while active.any():
        out = agent.step(
            memberships(state),
            critic_inputs(state),
            reward,
            failure,
            learn=learn,
            explore=explore,
            start=start,
        )
        # a trial that ended (its failure now learnt from) restarts from a new state
        restart = ended & active
        if restart.any():
            state = np.where(restart[:, None], plant.start(rngs, restart), state)
            steps = np.where(restart, 0, steps)
        start = restart | ~active  # nothing is learnt for a robot that has finished
        moving = active & ~restart
        force = np.where(moving, out.modified[:, 0], 0.0)
        state = np.where(moving[:, None], plant.step(state, force), state)
        steps = steps + moving
        failure = plant.failed(state) & moving
        reward = np.where(failure, -1.0, 0.0)
        ended = (failure | (steps >= max_steps)) & moving
        for i in np.flatnonzero(ended):
            lengths[i].append(int(steps[i]))
            balanced[i] = not failure[i]
            if (balanced[i] and stop_when_balanced) or len(lengths[i]) >= trials:
                active[i] = False
    return TrialResult(lengths=lengths, balanced=[bool(v) for v in balanced])


# ----- the learning test ------------------------------------------------------------------
#: settings of the cart-pole learner besides the preset's (force in N, so alpha is 1 N)
CARTPOLE_SETTINGS: dict[str, object] = {
    "alpha": 1.0,
    "gamma": 0.995,  # a 4 s horizon: the cart drifts out over seconds
    "beta": 0.1,
    "eta": 0.5,
    "hidden": 0,  # a linear critic over the fuzzy boxes
    "init_scale": 0.0,  # a random critic invents reinforcement where there is none
    "softmin_k": 10.0,
    "failure_growth": 0.0,
    "failure_runs": "bootstrap",
}


def learner(name: str, scale: float, seeds: list[int], **overrides: object) -> Garic:
    """A batch of GARIC learners (preset ``name``) on the 13-rule base at ``scale``; scale
    0 starts every force label at 0 N (spreads 1 N)."""
    rules = rule_base(scale) if scale > 0 else _zero_rule_base()
    cfg = preset(name, **{**CARTPOLE_SETTINGS, **overrides})
    return Garic(rules, N_CRITIC_INPUTS, cfg, seeds)


def _zero_rule_base() -> RuleBase:
    base = rule_base(1.0)
    init = np.stack([np.zeros(9), np.ones(9), np.ones(9)], axis=1)
    return RuleBase(
        base.antecedents, base.consequents, init, base.antecedent_names, base.consequent_names
    )


def learning_test(
    name: str = "traces",
    seeds: int = 20,
    balance: int = 10_000,
    keep_trials: int = 50,
    keep_steps: int = 1000,
    learn_trials: int = 100,
    zero_trials: int = 300,
    weak_scale: float = 0.3,
) -> dict[str, object]:
    """The four figures of the cart-pole test, each over seeds 0..seeds-1:

    - ``keep_balanced``: the full rule base, after ``keep_trials`` trials of learning
      (of at most ``keep_steps`` steps), balances ``balance`` steps with learning and
      exploration off, from a new start;
    - ``learned_balanced``: from consequents at ``weak_scale``, a trial of ``balance``
      steps within ``learn_trials`` trials (learning and exploration on, as Barto et
      al. count);
    - ``off_balanced``: the same with learning off (same starts, same noise);
    - ``zero_init_trials``: per seed, the trial that first balances from all-zero
      consequents (None where none within ``zero_trials``)."""
    ids = list(range(seeds))
    keep = learner(name, 1.0, ids)
    run_trials(keep, keep_trials, keep_steps, stop_when_balanced=False)
    kept = run_trials(keep, 1, balance, seed_offset=1, learn=False, explore=False)
    weak_on = run_trials(learner(name, weak_scale, ids), learn_trials, balance)
    weak_off = run_trials(learner(name, weak_scale, ids), learn_trials, balance, learn=False)
    zero = run_trials(learner(name, 0.0, ids), zero_trials, balance)
    return {
        "preset": name,
        "seeds": seeds,
        "keep_balanced": int(sum(kept.balanced)),
        "learned_balanced": int(sum(weak_on.balanced)),
        "off_balanced": int(sum(weak_off.balanced)),
        "zero_init_trials": [
            len(n) if ok else None for n, ok in zip(zero.lengths, zero.balanced, strict=True)
        ],
        "learned_trials": [
            len(n) if ok else None for n, ok in zip(weak_on.lengths, weak_on.balanced, strict=True)
        ],
        "settings": preset(name, **CARTPOLE_SETTINGS).model_dump(mode="json"),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m gaitsynth.garic.cartpole",
        description="GARIC on the cart-pole: does the learning learn? (docs/garic.md)",
    )
    ap.add_argument("--seeds", type=int, default=20, help="learners 0..N-1 (default 20)")
    ap.add_argument("--preset", default="traces", help=f"learner: {', '.join(PRESETS)}")
    ap.add_argument("--balance", type=int, default=10_000, help="steps that count as balanced")
    ap.add_argument("--keep-trials", type=int, default=50, help="trials of learning (keep)")
    ap.add_argument("--learn-trials", type=int, default=100, help="trials to learn in (30 %%)")
    ap.add_argument("--zero-trials", type=int, default=300, help="trials to learn in (zero)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    for opt in ("seeds", "balance", "keep_trials", "learn_trials", "zero_trials"):
        if getattr(args, opt) < 1:
            flag = "--" + opt.replace("_", "-")
            print(f"error: {flag} must be >= 1, got {getattr(args, opt)}", file=sys.stderr)
            return 2
    if args.preset not in PRESETS:
        print(
            f"error: unknown --preset {args.preset!r} (expected {', '.join(PRESETS)})",
            file=sys.stderr,
        )
        return 2
    res = learning_test(
        args.preset,
        args.seeds,
        balance=args.balance,
        keep_trials=args.keep_trials,
        keep_steps=min(1000, args.balance),
        learn_trials=args.learn_trials,
        zero_trials=args.zero_trials,
    )
    if args.json:
        print(json.dumps(res))
    else:
        n = args.seeds
        print(
            f"preset {res['preset']}: kept {res['keep_balanced']}/{n}, learned "
            f"{res['learned_balanced']}/{n}, learning off {res['off_balanced']}/{n}; "
            f"trials from zero: {res['zero_init_trials']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
