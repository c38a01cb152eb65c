"""Action evaluation network (GARIC's AEN; the thesis's GEM), batch-first.

A two-layer feed-forward net with direct input-output links predicts the
reinforcement v of a state (eqs. 2.1-2.3) and learns from the internal
reinforcement r_hat (eq. 2.4 / 3.42) by the updates of eqs. 2.5-2.7, or by their
directions' eligibility traces (TD(lambda)), optionally normalised by the inputs'
squared length.

The arithmetic is compiled (numba), robot by robot. The sums of eqs. 2.1-2.2 add in the
order ``np.einsum`` adds such rows (NumPy 2.x's ``sum_of_products_contig_contig_outstride0_two``
on x86-64: two lanes, no fused multiply-add): lane l adds the products of elements
2j + l, eight elements a round taken in the order (6, 7), (4, 5), (2, 3), (0, 1), then
the rest two at a time (a missing partner adds 0 x 0), and the two lanes are added at
the end. The sigmoid is NumPy's tanh (not libm's on every machine), which compiled
code calls back (:func:`tanh`).
"""

from __future__ import annotations

import numba
import numpy as np

from gaitsynth.garic.asn import pairwise


def sigmoid(s: np.ndarray) -> np.ndarray:
    """g(s) = 1 / (1 + e^-s) (eq. 2.3), as 0.5 (1 + tanh(s / 2))."""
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
        return sigmoid(hidden_sums(_own(self.a), _own(x)))

    def value(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """v = sum_i b_i x_i + sum_j c_j y_j (eq. 2.2); returns (v (B,), y (B, h))."""
        x = _own(x)
        y = self.hidden(x)
        return value_sums(_own(self.b), x, _own(self.c), y), y

    def update(
        self, r_hat: np.ndarray, x_prev: np.ndarray, y_prev: np.ndarray, beta: float, beta_h: float
    ) -> None:
        """Eqs. 2.5-2.7 with the internal reinforcement r_hat (B,) and the previous
        state's inputs x_prev (B, n) and hidden outputs y_prev (B, h)."""
        r = _own(np.broadcast_to(np.asarray(r_hat, dtype=float), self.b.shape[:1]))
        a, b, c, x, y = (_own(v) for v in (self.a, self.b, self.c, x_prev, y_prev))
        self.a, self.b, self.c = update(a, b, c, r, x, y, float(beta), float(beta_h))


def _own(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=float)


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
    v_prev = _own(v_prev)
    b = v_prev.size
    none = np.zeros(b, dtype=np.int64)
    return judged(_own(np.broadcast_to(r, (b,))), _own(np.broadcast_to(v_now, (b,))), v_prev,
                  v_prev, none, np.ascontiguousarray(failure, dtype=bool), float(gamma), 0,
                  False, np.ascontiguousarray(start, dtype=bool))[0]  # fmt: skip


# ----- kernels ------------------------------------------------------------------------------
@numba.njit(cache=True)
def _sign(v):  # noqa: ANN001, ANN202
    """np.sign: +0 for either zero, NaN for NaN."""
    return 1.0 if v > 0 else (-1.0 if v < 0 else (v if v != v else 0.0))


@numba.njit(cache=True)
def update(a, b, c, r_hat, x, y, beta, beta_h):  # noqa: ANN001, ANN201
    """New weights A (B, h, n), B (B, n), C (B, h) after eqs. 2.5-2.7 with r_hat (B,),
    the previous inputs x (B, n) and hidden outputs y (B, h):
    B + beta r x, C + beta r y, A + beta_h (r y (1 - y) sign(C) x)."""
    nb, nh, nx = a.shape
    a2, b2, c2 = np.empty_like(a), np.empty_like(b), np.empty_like(c)
    for k in range(nb):
        r = r_hat[k]
        br = beta * r
        for i in range(nx):
            b2[k, i] = b[k, i] + br * x[k, i]
        for j in range(nh):
            yj = y[k, j]
            coef = r * yj * (1.0 - yj) * _sign(c[k, j])
            c2[k, j] = c[k, j] + br * yj
            for i in range(nx):
                a2[k, j, i] = a[k, j, i] + beta_h * (coef * x[k, i])
    return a2, b2, c2


@numba.njit(cache=True)
def traced_update(a, b, c, z_a, z_b, z_c, r_hat, x, y, beta, beta_h, decay, traces, normalised):  # noqa: ANN001, ANN201
    """Weights and traces after a step along eqs. 2.5-2.7's directions g (x for B, y for
    C, y (1 - y) sign(C) x for A): with ``traces`` along z = decay z + g (TD(lambda),
    decay = gamma lambda; else along g, the traces left as they are), r_hat (B,) over
    |x|^2 + |y|^2 (its sums NumPy's pairwise ones) where ``normalised`` and that is > 0:
    B + (beta r) z_B, C + (beta r) z_C, A + (beta_h r) z_A. Returns A, B, C and their
    traces."""
    nb, nh, nx = a.shape
    a2, b2, c2 = np.empty_like(a), np.empty_like(b), np.empty_like(c)
    za, zb, zc = (z_a.copy(), z_b.copy(), z_c.copy()) if traces else (z_a, z_b, z_c)
    sq_x, sq_y = np.empty(nx), np.empty(nh)
    for k in range(nb):
        r = r_hat[k]
        if normalised:
            for i in range(nx):
                sq_x[i] = x[k, i] * x[k, i]
            for j in range(nh):
                sq_y[j] = y[k, j] * y[k, j]
            norm = (0.0 + pairwise(sq_x)) + (0.0 + pairwise(sq_y))
            r = r / (norm if norm > 0 else 1.0)
        br, bhr = beta * r, beta_h * r
        for i in range(nx):
            g = x[k, i]
            if traces:
                zb[k, i] = decay * z_b[k, i] + g
                g = zb[k, i]
            b2[k, i] = b[k, i] + br * g
        for j in range(nh):
            yj = y[k, j]
            g = yj
            if traces:
                zc[k, j] = decay * z_c[k, j] + g
                g = zc[k, j]
            c2[k, j] = c[k, j] + br * g
            coef = yj * (1.0 - yj) * _sign(c[k, j])
            for i in range(nx):
                g = coef * x[k, i]
                if traces:
                    za[k, j, i] = decay * z_a[k, j, i] + g
                    g = za[k, j, i]
                a2[k, j, i] = a[k, j, i] + bhr * g
    return a2, b2, c2, za, zb, zc


@numba.njit(cache=True)
def _einsum_dot(p, q):  # noqa: ANN001, ANN202
    """sum_i p_i q_i of two 1-D contiguous rows in ``np.einsum``'s order (module doc)."""
    n = p.size
    a0 = 0.0
    a1 = 0.0
    i = 0
    while n - i >= 8:
        a0 = p[i + 6] * q[i + 6] + a0
        a1 = p[i + 7] * q[i + 7] + a1
        a0 = p[i + 4] * q[i + 4] + a0
        a1 = p[i + 5] * q[i + 5] + a1
        a0 = p[i + 2] * q[i + 2] + a0
        a1 = p[i + 3] * q[i + 3] + a1
        a0 = p[i] * q[i] + a0
        a1 = p[i + 1] * q[i + 1] + a1
        i += 8
    while i < n:
        a0 = p[i] * q[i] + a0
        a1 = (p[i + 1] * q[i + 1] if i + 1 < n else 0.0) + a1
        i += 2
    return 0.0 + (a0 + a1)


@numba.njit(cache=True)
def hidden_sums(a, x):  # noqa: ANN001, ANN201
    """sum_i a_ji x_i (B, h) of eq. 2.1."""
    nb, nh = a.shape[0], a.shape[1]
    out = np.empty((nb, nh))
    for k in range(nb):
        for j in range(nh):
            out[k, j] = _einsum_dot(a[k, j], x[k])
    return out


@numba.njit(cache=True)
def value_sums(b, x, c, y):  # noqa: ANN001, ANN201
    """v = sum_i b_i x_i + sum_j c_j y_j (B,) of eq. 2.2."""
    nb = b.shape[0]
    out = np.empty(nb)
    for k in range(nb):
        out[k] = _einsum_dot(b[k], x[k]) + _einsum_dot(c[k], y[k])
    return out


@numba.njit(cache=True)
def tanh(h):  # noqa: ANN001, ANN201
    """NumPy's tanh of h (B, h), called from compiled code."""
    with numba.objmode(t="float64[:, ::1]"):
        t = np.ascontiguousarray(np.tanh(h))
    return t


@numba.njit(cache=True)
def hidden_values(a, x):  # noqa: ANN001, ANN201
    """The hidden outputs y = g(sum_i a_ji x_i) (B, h) (eqs. 2.1, 2.3): ``sigmoid``'s
    0.5 (1 + tanh(s / 2)), NumPy's tanh."""
    s = hidden_sums(a, x)
    for k in range(s.shape[0]):
        for j in range(s.shape[1]):
            s[k, j] = 0.5 * s[k, j]
    y = tanh(s)
    for k in range(y.shape[0]):
        for j in range(y.shape[1]):
            y[k, j] = 0.5 * (1.0 + y[k, j])
    return y


@numba.njit(cache=True)
def judged(reward, v, v_prev, v_ref_prev, run_prev, failure, gamma, patience, hold, start):  # noqa: ANN001, ANN201
    """The judgement of the last step, robot by robot: r_hat (eq. 2.4: r + gamma v -
    v(t-1); r - v(t-1) at a failure), the run of failures (length; inside it, past
    ``patience`` and if ``hold``, r_hat = r - v_ref, v_ref the evaluation before the run
    began) and the robots whose state is a start state (``start`` (B,) bool, or (0,)
    for none): r_hat 0, no run. Returns r_hat, run lengths, whether inside a run,
    v_ref (B,) each."""
    nb = v.size
    r_hat = np.empty(nb)
    run = np.empty(nb, dtype=np.int64)
    in_run = np.empty(nb, dtype=np.bool_)
    v_ref = np.empty(nb)
    for b in range(nb):
        r = reward[b]
        x = r - v_prev[b] if failure[b] else r + gamma * v[b] - v_prev[b]
        n = run_prev[b] + 1 if failure[b] else 0
        inside = hold and n > patience
        vr = v_ref_prev[b] if n > 1 else v_prev[b]
        if inside:
            x = r - vr
        if start.size and start[b]:
            x, inside, n, vr = 0.0, False, 0, v[b]
        r_hat[b], run[b], in_run[b], v_ref[b] = x, n, inside, vr
    return r_hat, run, in_run, v_ref
