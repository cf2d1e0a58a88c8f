"""The neuro-evolved path-quality network (Knudson & Tumer, section 2.3 and figure 4).

"The baseline network structure created is a two layer, sigmoid activated, artificial neural
network", run once per candidate path on that path's two state variables (section 2.1) to give the
path's quality X(theta_i):

    x0 = clip(distance / distance_scale_m, 0, 1)    object distance on the path
    x1 = min(|heading_diff| / 180, 1)               destination heading; the state is symmetrical
                                                    about the destination, so only |.| matters
    h  = sigmoid(x @ W1 + b1)                       H hidden units (default 10)
    s  = h @ w2 + b2                                output pre-activation
    X  = sigmoid(s)                                 path quality in [0, 1]

`distance_scale_m` belongs to the network, not to the platform: a network trained with 4 m sonar
runs unchanged on a 5 m one (section 5's transfer), where everything beyond 4 m reads as "far".

Flat parameter layout (float64, length n_params = 4 H + 1), the vector the evolver mutates:

    [0, 2H)      W1, shape (2, H), row-major: W1[0, j] weighs x0 (distance), W1[1, j] x1 (heading)
    [2H, 3H)     b1, shape (H,)
    [3H, 4H)     w2, shape (H,)
    4H           b2

Two evaluations exist. `forward` is the plain float64 numpy reference, used for `path_quality` and
tests (its gradients, which the policy gradient's kernel is checked against, are in
tests/learners/oracles.py). `MLPPolicy.choose_path` is the per-control-step hot path (figure 4, steps
3.1-3.2): float32, two small numba kernels around numpy's SIMD exp, argmax on the pre-activation s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import numpy as np

from learners.algorithms.network_inputs import HEADING_SCALE_DEG
from sim.native import policies as native
from sim.policy import N_PATHS, PathQualityPolicy, PathState


@dataclass(frozen=True, slots=True)
class MLPArchitecture:
    """Shape and input scaling of the path-quality network (2 -> hidden sigmoid -> 1 sigmoid)."""

    hidden: int = 10
    distance_scale_m: float = 4.0

    def __post_init__(self) -> None:
        if not (isinstance(self.hidden, int | np.integer) and 1 <= self.hidden <= 1024):
            raise ValueError(f"hidden must be an integer in [1, 1024], got {self.hidden!r}")
        if not (math.isfinite(self.distance_scale_m) and self.distance_scale_m > 0):
            raise ValueError(f"distance_scale_m must be finite and > 0, got {self.distance_scale_m!r}")

    @property
    def n_params(self) -> int:
        """Length of the flat parameter vector: W1 (2H) + b1 (H) + w2 (H) + b2 (1)."""
        return 4 * self.hidden + 1


class Unpacked(NamedTuple):
    """Views into a flat parameter vector (no copies)."""

    W1: np.ndarray  # (2, H)
    b1: np.ndarray  # (H,)
    w2: np.ndarray  # (H,)
    b2: float


class ForwardPass(NamedTuple):
    hidden: np.ndarray  # (N, H) sigmoid activations
    preactivation: np.ndarray  # (N,) output pre-activation s
    output: np.ndarray  # (N,) path quality sigmoid(s)


def _check_params(arch: MLPArchitecture, params: np.ndarray) -> np.ndarray:
    p = np.asarray(params, dtype=np.float64)
    if p.shape != (arch.n_params,):
        raise ValueError(f"params must have shape ({arch.n_params},) for hidden={arch.hidden}, got {p.shape}")
    return p


def unpack(params: np.ndarray, arch: MLPArchitecture | None = None) -> Unpacked:
    """Split a flat vector into (W1, b1, w2, b2) following the module's layout.

    H is inferred from the length (4 H + 1) unless `arch` is given; then the length is checked.
    """
    p = np.asarray(params, dtype=np.float64)
    if arch is not None:
        p = _check_params(arch, p)
    if p.ndim != 1 or (p.size - 1) % 4 or p.size < 5:
        raise ValueError(f"a flat parameter vector has length 4*H+1 with H >= 1, got shape {p.shape}")
    h = (p.size - 1) // 4
    return Unpacked(p[: 2 * h].reshape(2, h), p[2 * h : 3 * h], p[3 * h : 4 * h], float(p[4 * h]))


def pack(W1: np.ndarray, b1: np.ndarray, w2: np.ndarray, b2: float) -> np.ndarray:
    """Inverse of `unpack`: a new flat float64 vector."""
    W1 = np.asarray(W1, dtype=np.float64)
    h = W1.shape[1] if W1.ndim == 2 else -1
    if W1.shape != (2, h) or np.shape(b1) != (h,) or np.shape(w2) != (h,) or np.ndim(b2) != 0:
        raise ValueError("pack expects W1 (2,H), b1 (H,), w2 (H,), scalar b2")
    return np.concatenate([W1.ravel(), np.asarray(b1, float), np.asarray(w2, float), [float(b2)]])


def init_params(arch: MLPArchitecture, rng: np.random.Generator) -> np.ndarray:
    """Small random parameters: every weight and bias ~ Normal(0, 1/sqrt(fan_in)).

    The paper does not say how its population is initialised (figure 4, "Initialize N networks");
    this keeps hidden units out of saturation at the start, so the first Cauchy mutations have
    something to act on.
    """
    h = arch.hidden
    return np.concatenate(
        [
            rng.normal(0.0, 1.0 / math.sqrt(2.0), size=3 * h),  # W1, b1: fan-in 2
            rng.normal(0.0, 1.0 / math.sqrt(h), size=h + 1),  # w2, b2: fan-in H
        ]
    )


def scale_inputs(arch: MLPArchitecture, distance: np.ndarray, heading_diff: np.ndarray) -> np.ndarray:
    """Network inputs (N, 2) from raw distances (m) and heading differences (deg), section 2.1."""
    x = np.empty((np.shape(distance)[0], 2))
    np.clip(np.asarray(distance, dtype=np.float64) / arch.distance_scale_m, 0.0, 1.0, out=x[:, 0])
    np.minimum(np.abs(np.asarray(heading_diff, dtype=np.float64)) / HEADING_SCALE_DEG, 1.0, out=x[:, 1])
    return x


def sigmoid(a: np.ndarray) -> np.ndarray:
    """Logistic function without overflow warnings for large |a| (uses exp(-|a|) only)."""
    a = np.asarray(a, dtype=np.float64)
    e = np.exp(-np.abs(a))
    return np.where(a >= 0, 1.0 / (1.0 + e), e / (1.0 + e))


def forward_pass(arch: MLPArchitecture, params: np.ndarray, x: np.ndarray) -> ForwardPass:
    """Float64 reference evaluation on already-scaled inputs x (N, 2)."""
    W1, b1, w2, b2 = unpack(params, arch)
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 2:
        raise ValueError(f"x must have shape (N, 2), got {x.shape}")
    hidden = sigmoid(x @ W1 + b1)
    s = hidden @ w2 + b2
    return ForwardPass(hidden, s, sigmoid(s))


def forward(
    arch: MLPArchitecture, params: np.ndarray, x: np.ndarray, *, return_hidden: bool = False
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Path qualities (N,) for scaled inputs x (N, 2); with return_hidden, also the hidden layer."""
    fp = forward_pass(arch, params, x)
    return (fp.output, fp.hidden) if return_hidden else fp.output


# --- the fast path --------------------------------------------------------------------------------
#
# The packed float32 vector is the flat layout followed by 1/distance_scale_m (index 4H+1); the work buffer
# is (H + 3, 360) float32 (learners/algorithms/mlp_kernels.py says what each row holds). The numba kernels live in a
# module of their own, imported on first use: the native engine (sim/native) runs this network without them,
# so a worker process never loads numba.


@cache
def _kernels():
    from learners.algorithms import mlp_kernels

    return mlp_kernels.hidden_kernel, mlp_kernels.output_kernel


def _sigmoid_scalar(s: float) -> float:
    if s >= 0.0:
        return 1.0 / (1.0 + math.exp(-s))
    e = math.exp(s)
    return e / (1.0 + e)


class MLPPolicy(PathQualityPolicy):
    """Drives by the network: quality of each path = MLP(its scaled state), figure 4 steps 3.1-3.3.

    Construction copies the parameters (float64 for `path_quality`, packed float32 for
    `choose_path`) and allocates one 16 kB work buffer; the numba kernels are module-level and
    compiled once per process (cached on disk), so building a policy per episode is cheap.
    Not thread-safe: calls on the same instance share the work buffer.
    """

    __slots__ = ("arch", "_params", "_packed", "_work", "_exp_view", "_h")

    def __init__(self, arch: MLPArchitecture, params: np.ndarray) -> None:
        p = _check_params(arch, params).copy()
        if not np.all(np.isfinite(p)):
            raise ValueError("params contain non-finite values")
        p.flags.writeable = False
        self.arch = arch
        self._params = p
        self._h = arch.hidden
        self._packed = np.empty(arch.n_params + 1, dtype=np.float32)
        self._packed[:-1] = p
        self._packed[-1] = 1.0 / arch.distance_scale_m
        self._work = np.empty((arch.hidden + 3, N_PATHS), dtype=np.float32)
        self._exp_view = self._work[: arch.hidden]  # made once: slicing per call costs ~0.1 us

    @property
    def params(self) -> np.ndarray:
        """The flat float64 parameters (read-only)."""
        return self._params

    def path_quality(self, state: PathState) -> np.ndarray:
        """Float64 reference qualities of all 360 paths."""
        x = scale_inputs(self.arch, state.distance, state.heading_diff)
        return forward(self.arch, self._params, x)

    def choose_path(self, state: PathState, qualities: np.ndarray | None = None) -> tuple[int, float]:
        """argmax of the quality, in float32 (a few microseconds); ties go to the lowest index.

        The argmax is taken on the output pre-activation: sigmoid is monotone but saturates in
        float32, which would turn distinct good paths into ties. `qualities`, when given, receives
        the 360 qualities of this float32 evaluation (for recording).
        """
        hidden_kernel, output_kernel = _kernels()
        work = self._work
        if not hidden_kernel(state.distance, state.heading_diff, self._packed, work):
            raise ValueError(
                f"state arrays must have length {N_PATHS}, got "
                f"{np.shape(state.distance)} and {np.shape(state.heading_diff)}"
            )
        np.exp(self._exp_view, out=self._exp_view)
        i = output_kernel(self._packed, work)
        if qualities is not None:
            qualities[:] = sigmoid(work[self._h].astype(np.float64))
        return i, _sigmoid_scalar(float(work[self._h, i]))

    def native(self) -> native.NativeSpec | None:
        return native.network(self._h, self._packed, self._work) if type(self) is MLPPolicy else None

    def fast_preactivation(self, state: PathState) -> np.ndarray:
        """The float32 output pre-activations s (360,) the fast path computed (a copy)."""
        self.choose_path(state)
        return self._work[self._h].copy()
