"""One OLPOMDP step in numba (learners.algorithms.policy_gradient.StochasticPathPolicy.choose_path on the reference
engine); the native engine (sim/native/policies.c) transcribes it."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy")
def sample_and_trace(distance, heading_diff, params, hidden, q, inv_scale, temperature, u, decay, trace):
    """One OLPOMDP step on all paths at once (float64): qualities, a softmax draw, the trace update.

    Same arithmetic as the numpy reference of tests/learners/oracles.py (`output_and_grad` + `softmax` +
    `log_softmax_grad`), without the (360, n_params) Jacobian: E_p[dq] is accumulated directly. Returns the
    chosen path. `hidden` (360, H) and `q` (360,) are work buffers; `q` holds the qualities afterwards.
    """
    n, h = hidden.shape
    b2 = params[4 * h]
    for i in range(n):
        x0 = min(max(distance[i] * inv_scale, 0.0), 1.0)
        x1 = min(abs(heading_diff[i]) / 180.0, 1.0)
        s = b2
        for j in range(h):
            a = params[j] * x0 + params[h + j] * x1 + params[2 * h + j]
            hj = 1.0 / (1.0 + np.exp(-a))
            hidden[i, j] = hj
            s += params[3 * h + j] * hj
        q[i] = 1.0 / (1.0 + np.exp(-s))
    top = q.max()
    total = 0.0
    for i in range(n):
        total += np.exp((q[i] - top) / temperature)
    target = u * total
    chosen = n - 1
    acc = 0.0
    for i in range(n):
        acc += np.exp((q[i] - top) / temperature)
        if acc > target:
            chosen = i
            break
    # grad log p_chosen = (dq_chosen - sum_k p_k dq_k) / T, with dq_k = q_k (1 - q_k) ds_k
    for t in range(trace.shape[0]):
        trace[t] *= decay
    inv_t = 1.0 / temperature
    for k in range(n):
        pk = np.exp((q[k] - top) / temperature) / total
        c = -pk * q[k] * (1.0 - q[k]) * inv_t
        if k == chosen:
            c += q[k] * (1.0 - q[k]) * inv_t
        if c == 0.0:
            continue
        x0 = min(max(distance[k] * inv_scale, 0.0), 1.0)
        x1 = min(abs(heading_diff[k]) / 180.0, 1.0)
        trace[4 * h] += c
        for j in range(h):
            hj = hidden[k, j]
            trace[3 * h + j] += c * hj
            d = c * params[3 * h + j] * hj * (1.0 - hj)
            trace[2 * h + j] += d
            trace[j] += d * x0
            trace[h + j] += d * x1
    return chosen
