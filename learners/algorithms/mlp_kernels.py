"""The network's per-step numba kernels (learners.algorithms.mlp.MLPPolicy.choose_path on the reference engine).

Float32, around numpy's SIMD exp, argmax on the output pre-activation s. The native engine (sim/native)
transcribes them; tests/sim/test_native_engine.py compares the two bit for bit.
"""

from __future__ import annotations

import numba
import numpy as np

from learners.algorithms.network_inputs import HEADING_SCALE_DEG

# fastmath without "nnan"/"ninf": we only want reassociation and FMA contraction for vectorisation,
# not licence to miscompile an infinite or NaN reading. error_model="numpy" matters more: numba's
# default ("python") guards every float division against zero to raise ZeroDivisionError, which
# stops LLVM from vectorising the 1 / (1 + e) loop (measured: 3.3 us -> 0.9 us for 3600 divisions).
_FASTMATH = frozenset({"nsz", "arcp", "contract", "afn", "reassoc"})

# Hidden pre-activations are clamped to +-_CLAMP before exp so float32 exp never overflows (exp(80)
# ~ 5e34 < 3.4e38); sigmoid(+-80) is 1 or 0 to far beyond float32 precision, so nothing is lost.
_CLAMP = 80.0


# The packed float32 vector is the flat layout followed by 1/distance_scale_m (index 4H+1): one
# array argument instead of five, because each array argument costs numba dispatch time. The work
# buffer is (H + 3, 360) float32: rows [0, H) the hidden pre-activations, then exp of them in place;
# row H the output pre-activation s; rows H+1, H+2 the two scaled inputs. Paths are the inner
# (contiguous) axis so every inner loop runs across paths and vectorises.


@numba.njit(cache=True, fastmath=set(_FASTMATH), error_model="numpy")
def hidden_kernel(distance, heading_diff, p, work):  # pragma: no cover - compiled
    """work[j, i] = -(pre-activation of hidden unit j on path i), clamped; False on bad shapes."""
    h = work.shape[0] - 3
    n = work.shape[1]
    if distance.shape[0] != n or heading_diff.shape[0] != n:
        return False
    inv_scale = p[4 * h + 1]
    x0 = work[h + 1]
    x1 = work[h + 2]
    one = np.float32(1.0)
    for i in range(n):
        x0[i] = min(max(np.float32(distance[i] * inv_scale), np.float32(0.0)), one)
        x1[i] = min(np.float32(abs(heading_diff[i]) * (1.0 / HEADING_SCALE_DEG)), one)
    for j in range(h):
        w0 = p[j]
        w1 = p[h + j]
        b = p[2 * h + j]
        row = work[j]
        for i in range(n):
            a = -(w0 * x0[i] + w1 * x1[i] + b)
            row[i] = min(max(a, np.float32(-_CLAMP)), np.float32(_CLAMP))
    return True


@numba.njit(cache=True, fastmath=set(_FASTMATH), error_model="numpy")
def output_kernel(p, work):  # pragma: no cover - compiled
    """s_i = b2 + sum_j w2_j / (1 + exp(-a_ji)) into work[H]; returns argmax s (lowest on ties)."""
    h = work.shape[0] - 3
    n = work.shape[1]
    s = work[h]
    b2 = p[4 * h]
    for i in range(n):
        s[i] = b2
    for j in range(h):
        w = p[3 * h + j]
        row = work[j]
        for i in range(n):
            s[i] += w / (np.float32(1.0) + row[i])
    best = 0
    best_s = s[0]
    for i in range(1, n):
        if s[i] > best_s:  # strict: ties keep the lowest index
            best_s = s[i]
            best = i
    return best
