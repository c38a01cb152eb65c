"""Action evaluation network (GARIC's AEN; the thesis's GEM), batch-first.

A two-layer feed-forward net with direct input-output links predicts the
reinforcement v of a state (eqs. 2.1-2.3) and learns from the internal
reinforcement r_hat (eq. 2.4 / 3.42) by the updates of eqs. 2.5-2.7.
"""

from __future__ import annotations

import functools

import numpy as np

from gaitsynth.garic import asn


def sigmoid(s: np.ndarray) -> np.ndarray:
    """g(s) = 1 / (1 + e^-s) (eq. 2.3)."""
    return 0.5 * (1.0 + np.tanh(0.5 * np.asarray(s, dtype=float)))


class ActionEvaluationNetwork:
    """Weights per robot: A (B, h, n) input->hidden, B (B, n) input->output, C (B, h)."""

    def __init__(
        self, n_inputs: int, n_hidden: int, rngs: list[np.random.Generator], scale: float = 0.1
    ) -> None:
        if n_inputs < 1 or n_hidden < 0:
            raise ValueError("need n_inputs >= 1 and n_hidden >= 0")
        self.a = np.stack([g.uniform(-scale, scale, (n_hidden, n_inputs)) for g in rngs])
        self.b = np.stack([g.uniform(-scale, scale, n_inputs) for g in rngs])
        self.c = np.stack([g.uniform(-scale, scale, n_hidden) for g in rngs])

    @property
    def batch(self) -> int:
        return self.b.shape[0]

    def hidden(self, x: np.ndarray) -> np.ndarray:
        """y_j = g(sum_i a_ji x_i) (eq. 2.1), (B, h)."""
        return self._hidden(x, _compiled_sums(self.a, x))

    def _hidden(self, x: np.ndarray, compiled: bool) -> np.ndarray:
        if compiled:
            aen_jit = asn.kernels("gaitsynth.garic.aen_jit")

            return sigmoid(aen_jit.hidden_sums(self.a, x))
        return sigmoid(np.einsum("bhn,bn->bh", self.a, x))

    def value(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """v = sum_i b_i x_i + sum_j c_j y_j (eq. 2.2); returns (v (B,), y (B, h))."""
        compiled = _compiled_sums(self.a, x)
        y = self._hidden(x, compiled)
        if compiled and _contiguous(self.b, self.c, y):
            aen_jit = asn.kernels("gaitsynth.garic.aen_jit")

            return aen_jit.value_sums(self.b, x, self.c, y), y
        v = np.einsum("bn,bn->b", self.b, x) + np.einsum("bh,bh->b", self.c, y)
        return v, y

    def update(
        self, r_hat: np.ndarray, x_prev: np.ndarray, y_prev: np.ndarray, beta: float, beta_h: float
    ) -> None:
        """Eqs. 2.5-2.7 with the internal reinforcement r_hat (B,) and the previous
        state's inputs x_prev (B, n) and hidden outputs y_prev (B, h)."""
        if asn.USE_JIT:  # the same bits, compiled (garic.aen_jit)
            aen_jit = asn.kernels("gaitsynth.garic.aen_jit")

            c = np.ascontiguousarray
            self.a, self.b, self.c = aen_jit.update(
                c(self.a, dtype=float), c(self.b, dtype=float), c(self.c, dtype=float),
                c(np.broadcast_to(np.asarray(r_hat, dtype=float), self.b.shape[:1])),
                c(x_prev, dtype=float), c(y_prev, dtype=float), float(beta), float(beta_h),
            )  # fmt: skip
            return
        r = np.asarray(r_hat, dtype=float)[:, None]
        sgn = np.sign(self.c)
        self.b = self.b + beta * r * x_prev
        c_old = self.c
        self.c = c_old + beta * r * y_prev
        grad_a = (r * y_prev * (1.0 - y_prev) * sgn)[:, :, None] * x_prev[:, None, :]
        self.a = self.a + beta_h * grad_a

    def gradient(
        self, x_prev: np.ndarray, y_prev: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The directions of eqs. 2.5-2.7 without r_hat: for A (B, h, n), B (B, n) and
        C (B, h) (A's uses sign(c), as eq. 2.7 does), for traces and :meth:`step`.
        :meth:`update` applies the same directions with the thesis's order of arithmetic,
        which the thesis preset keeps bit for bit."""
        g_a = (y_prev * (1.0 - y_prev) * np.sign(self.c))[:, :, None] * x_prev[:, None, :]
        return g_a, np.array(x_prev, dtype=float), np.array(y_prev, dtype=float)

    def step(
        self,
        r_hat: np.ndarray,
        z_a: np.ndarray,
        z_b: np.ndarray,
        z_c: np.ndarray,
        beta: float,
        beta_h: float,
    ) -> None:
        """Weights += rate r_hat (B,) times the directions (or their traces) z_*."""
        r = np.asarray(r_hat, dtype=float)
        self.b = self.b + beta * r[:, None] * z_b
        self.c = self.c + beta * r[:, None] * z_c
        self.a = self.a + beta_h * r[:, None, None] * z_a


def _contiguous(*arrays: np.ndarray) -> bool:
    for v in arrays:
        if not (isinstance(v, np.ndarray) and v.dtype == np.float64 and v.flags.c_contiguous):
            return False
    return True


def _compiled_sums(a: np.ndarray, x: np.ndarray) -> bool:
    """Whether eqs. 2.1-2.2's sums run compiled for A (B, h, n) and x (B, n): numba
    there, contiguous float arrays (the order einsum adds in depends on the strides),
    and the kernels equal to einsum on this machine for A's shape, checked once on
    random weights (``aen_jit``'s doc)."""
    if not (asn.USE_JIT and _contiguous(a, x) and a.ndim == 3 and x.shape == a.shape[::2]):
        return False
    return _sums_agree(*a.shape[1:])


@functools.cache
def _sums_agree(n_hidden: int, n_inputs: int) -> bool:
    """Whether ``aen_jit``'s sums equal ``np.einsum``'s for A (., n_hidden, n_inputs)."""
    aen_jit = asn.kernels("gaitsynth.garic.aen_jit")

    rng = np.random.default_rng(0)

    def draw(*shape: int) -> np.ndarray:
        return rng.standard_normal(shape) * np.exp(rng.uniform(-6.0, 6.0, shape))

    a, x = draw(5, n_hidden, n_inputs), draw(5, n_inputs)
    b, c, y = draw(5, n_inputs), draw(5, n_hidden), draw(5, n_hidden)
    hid = np.einsum("bhn,bn->bh", a, x)
    val = np.einsum("bn,bn->b", b, x) + np.einsum("bh,bh->b", c, y)
    return np.array_equal(hid, aen_jit.hidden_sums(a, x)) and np.array_equal(
        val, aen_jit.value_sums(b, x, c, y)
    )


def internal_reinforcement(
    r: np.ndarray,
    v_now: np.ndarray,
    v_prev: np.ndarray,
    gamma: float,
    start: np.ndarray,
    failure: np.ndarray,
) -> np.ndarray:
    """r_hat (eq. 2.4): 0 at a start state; r - v(t-1) at a failure state;
    r + gamma v(t) - v(t-1) otherwise.  All arrays (B,)."""
    r_hat = r + gamma * v_now - v_prev
    r_hat = np.where(failure, r - v_prev, r_hat)
    return np.where(start, 0.0, r_hat)
