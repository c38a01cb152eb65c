"""GARIC's control step in NumPy, a reference for ``gaitsynth.garic.Garic.step``: the
critic (eqs. 2.1-2.7, with TD(lambda) traces and the normalised step), the judgement of
the last step with runs of failures (eq. 2.4), the consequents' step (eqs. 3.41-3.43,
with an eligibility trace), the shared learner's batch mean, the ASN's pass
(``oracles.asn``) and the SAM's draws, from a ``Garic``'s initial state."""

from __future__ import annotations

import copy

import numpy as np

from gaitsynth.garic import Garic
from oracles import asn
from oracles.libm import exp

R_HAT_CLIP = 10.0


def sigmoid(s: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * s))


def value(a: np.ndarray, b: np.ndarray, c: np.ndarray, x: np.ndarray):
    """v (B,) and the hidden outputs y (B, h) (eqs. 2.1-2.3)."""
    y = sigmoid(np.einsum("bhn,bn->bh", a, x))
    return np.einsum("bn,bn->b", b, x) + np.einsum("bh,bh->b", c, y), y


def update(a, b, c, r_hat, x, y, beta, beta_h):
    """Eqs. 2.5-2.7."""
    r = np.asarray(r_hat, dtype=float)[:, None]
    grad_a = (r * y * (1.0 - y) * np.sign(c))[:, :, None] * x[:, None, :]
    return a + beta_h * grad_a, b + beta * r * x, c + beta * r * y


def judge(cfg, reward, v, mem, fail, start):
    """r_hat, the runs of failures' lengths, whether inside one, and v_ref (B,) each."""
    r_hat = np.where(fail, reward - mem["v"], reward + cfg.gamma * v - mem["v"])
    run_len = np.where(fail, mem["run_len"] + 1, 0)
    in_run = run_len > cfg.failure_patience
    if cfg.failure_runs != "hold":
        in_run[:] = False
    v_ref = np.where(run_len > 1, mem["v_ref"], mem["v"])
    r_hat = np.where(in_run, reward - v_ref, r_hat)
    if start is not None:
        st = np.asarray(start, bool)
        r_hat = np.where(st, 0.0, r_hat)
        in_run = in_run & ~st
        run_len = np.where(st, 0, run_len)
        v_ref = np.where(st, v, v_ref)
    return r_hat, run_len, in_run, v_ref


def sigma_of(alpha, r_hat):
    if np.any(np.asarray(alpha) < 0):
        raise ValueError("alpha must be >= 0")
    return alpha * exp(-np.clip(r_hat, -R_HAT_CLIP, R_HAT_CLIP))


def coefficient(r_hat, modified, recommended, sigma, counts):
    """Eq. 3.43's factor r_hat (F' - F) / sigma (B, n_out)."""
    safe = np.where(sigma > 0, sigma, 1.0)[:, None]
    s = np.where(counts & (sigma[:, None] > 0), (modified - recommended) / safe, 0.0)
    return np.asarray(r_hat)[:, None] * s


def with_floor(p: np.ndarray, delta: np.ndarray, min_spread: float = 1e-3) -> np.ndarray:
    p = p + delta
    p[..., 1:] = np.maximum(p[..., 1:], min_spread)
    return p


class Learner:
    """A batch of GARIC learners in NumPy, in the state ``g`` (a ``Garic``) is in."""

    def __init__(self, g: Garic) -> None:
        self.cfg, self.rules = g.config, g.rules
        self.k, self.floor, self.fallback = g.asn.k, g.asn.gate_floor, g.asn.fallback
        self.params = g.asn.params.copy()
        self.a, self.b, self.c = g.aen.a.copy(), g.aen.b.copy(), g.aen.c.copy()
        self.alpha = g.alpha.copy()
        self.rngs = copy.deepcopy(g.rngs)
        self.mem: dict | None = None
        self.z_p = np.zeros_like(self.params)
        self.z = [np.zeros_like(w) for w in (self.a, self.b, self.c)]

    def begin(self) -> None:
        self.mem = None
        self.z_p = np.zeros_like(self.z_p)
        self.z = [np.zeros_like(z) for z in self.z]

    def step(self, mu, x, reward, failure, counts=None, learn=True, explore=True, mu_gate=None,
             start=None) -> dict:  # fmt: skip
        cfg, mem = self.cfg, self.mem
        v, y = value(self.a, self.b, self.c, x)
        fail = np.asarray(failure, bool)
        n = len(x)
        if mem is None:
            r_hat, run_len, v_ref = np.zeros(n), np.zeros(n, dtype=np.int64), v
        else:
            r_hat, run_len, in_run, v_ref = judge(cfg, reward, v, mem, fail, start)
            if learn:
                r_learn = np.where(in_run, 0.0, r_hat)
                self._learn_critic(r_learn, mem)
                if cfg.actor_trace > 0:
                    ones = coefficient(np.ones(n), mem["modified"], mem["recommended"],
                                       mem["sigma"], mem["counts"])  # fmt: skip
                    inc = ones[:, :, None, None] * mem["grad"]
                    self.z_p = cfg.gamma * cfg.actor_trace * self.z_p + inc
                    self.params = with_floor(self.params, cfg.eta * (r_learn[:, None, None, None]
                                                                     * self.z_p))  # fmt: skip
                else:
                    coef = coefficient(r_learn, mem["modified"], mem["recommended"],
                                       mem["sigma"], mem["counts"])  # fmt: skip
                    self.params = with_floor(self.params, cfg.eta * (coef[:, :, None, None]
                                                                     * mem["grad"]))  # fmt: skip
                if cfg.shared:
                    for w in (self.params, self.a, self.b, self.c):
                        w[:] = w.mean(axis=0, keepdims=True)
                v, y = value(self.a, self.b, self.c, x)
            if start is not None:
                st = np.asarray(start, bool)
                self.z_p[st] = 0.0
                for z in self.z:
                    z[st] = 0.0
        w, out, grad = asn.forward(self.rules, self.params, mu, mu_gate, self.k, self.fallback,
                                   self.floor)  # fmt: skip
        if not explore:
            sigma = np.zeros(n)
        elif cfg.exploration == "constant":
            sigma = self.alpha.copy()
        else:
            sigma = sigma_of(self.alpha, r_hat)
        if cfg.failure_growth > 0:
            sigma = sigma * (1.0 + run_len / cfg.failure_growth)
        modified = out.copy()
        if explore:
            noise = np.stack([g.standard_normal(out.shape[1]) for g in self.rngs])
            modified = out + sigma[:, None] * noise
        mask = np.ones(out.shape, bool) if counts is None else counts(out, modified)
        self.mem = {"x": x, "y": y, "v": v, "recommended": out, "modified": modified,
                    "sigma": sigma, "grad": grad, "counts": mask, "run_len": run_len,
                    "v_ref": v_ref}  # fmt: skip
        return {"recommended": out, "modified": modified, "sigma": sigma, "r_hat": r_hat,
                "value": v, "w": w}  # fmt: skip

    def _learn_critic(self, r_learn, mem) -> None:
        cfg = self.cfg
        if cfg.critic_trace == 0 and cfg.critic_step == "plain":
            self.a, self.b, self.c = update(self.a, self.b, self.c, r_learn, mem["x"], mem["y"],
                                            cfg.beta, cfg.beta_h)  # fmt: skip
            return
        x, y = mem["x"], mem["y"]
        g = ((y * (1.0 - y) * np.sign(self.c))[:, :, None] * x[:, None, :], x.copy(), y.copy())
        if cfg.critic_trace > 0:
            decay = cfg.gamma * cfg.critic_trace
            self.z = [decay * z + d for z, d in zip(self.z, g, strict=True)]
            g = tuple(self.z)
        r = r_learn
        if cfg.critic_step == "normalised":
            norm = (x**2).sum(axis=1) + (y**2).sum(axis=1)
            r = r / np.where(norm > 0, norm, 1.0)
        self.b = self.b + cfg.beta * r[:, None] * g[1]
        self.c = self.c + cfg.beta * r[:, None] * g[2]
        self.a = self.a + cfg.beta_h * r[:, None, None] * g[0]
