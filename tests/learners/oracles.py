"""The float64 numpy references the fast kernels are checked against: test oracles, not evonav's code.

`preactivation_and_grad` and `output_and_grad` (the network's output and its gradient, learners/algorithms/mlp.py's flat
layout) with `softmax` and `log_softmax_grad` are, together, what the policy gradient's numba kernel
(`learners.algorithms.policy_gradient._sample_and_trace`) computes in one pass; the tests compare the two, and these
against finite differences.
"""

from __future__ import annotations

import numpy as np

from learners.algorithms.mlp import MLPArchitecture, forward_pass, sigmoid, unpack


def preactivation_and_grad(arch: MLPArchitecture, params: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Output pre-activation s (N,) and ds/dparams (N, n_params), columns in the flat layout.

    ds/dW1[k, j] = w2_j h_j (1 - h_j) x_k,   ds/db1_j = w2_j h_j (1 - h_j),
    ds/dw2_j = h_j,                          ds/db2 = 1.
    """
    _, b1, w2, _ = unpack(params, arch)
    fp = forward_pass(arch, params, x)
    x = np.asarray(x, dtype=np.float64)
    n, h = fp.hidden.shape
    delta = fp.hidden * (1.0 - fp.hidden) * w2  # (N, H): ds / d(hidden pre-activation)
    grad = np.empty((n, arch.n_params))
    grad[:, : 2 * h] = (x[:, :, None] * delta[:, None, :]).reshape(n, 2 * h)  # row-major W1
    grad[:, 2 * h : 3 * h] = delta
    grad[:, 3 * h : 4 * h] = fp.hidden
    grad[:, 4 * h] = 1.0
    return fp.preactivation, grad


def output_and_grad(arch: MLPArchitecture, params: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Path quality q (N,) and dq/dparams (N, n_params) = q (1 - q) ds/dparams.

    For the policy-gradient learner: with a softmax over qualities at temperature T,
    grad log p_i = (dq_i - sum_k p_k dq_k) / T.
    """
    s, ds = preactivation_and_grad(arch, params, x)
    q = sigmoid(s)
    return q, ds * (q * (1.0 - q))[:, None]


def softmax(q: np.ndarray, temperature: float) -> np.ndarray:
    """p_i = exp(q_i / T) / sum_k exp(q_k / T), computed without overflow."""
    logits = q / temperature
    logits -= logits.max()
    p = np.exp(logits)
    p /= p.sum()
    return p


def log_softmax_grad(p: np.ndarray, dq: np.ndarray, temperature: float, i: int) -> np.ndarray:
    """grad log p_i w.r.t. the network's parameters, from p and dq/dparams (360, n_params)."""
    return (dq[i] - p @ dq) / temperature
