"""Rule-based navigation: the paper's figure 2.

Each path's quality is the product of two engineered probabilities: that it leads to the destination
(P_direct, from the destination heading) and that it is safe (P_safe, from the distance to the nearest object
on it). Nothing is learned; the parameters are explicit so the navigator can be tuned per platform, as the
paper had to do when moving to the Pioneer (section 5.1).

    P_direct(hd) = ((1 + cos hd) / 2) ** direct_exponent
    P_safe(d)    = 0 below safe_min_m, rising linearly to 1 at safe_full_m
    X(theta_i)   = P_direct x P_safe
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from sim.native import policies as native
from sim.policy import PathQualityPolicy, PathState


class RuleBasedParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    direct_exponent: float = Field(
        1.0, ge=0.1, le=20, description="sharpness of P_direct; larger prefers paths nearer the goal"
    )
    safe_min_m: float = Field(0.3, ge=0, le=5, description="P_safe is 0 at or below this distance")
    safe_full_m: float = Field(1.2, gt=0, le=10, description="P_safe is 1 at or beyond this distance")

    @model_validator(mode="after")
    def _ordered(self) -> RuleBasedParams:
        if self.safe_full_m <= self.safe_min_m:
            raise ValueError("safe_full_m must be greater than safe_min_m")
        return self


class RuleBasedPolicy(PathQualityPolicy):
    def __init__(self, params: RuleBasedParams | None = None) -> None:
        self.params = params or RuleBasedParams()
        self._direct = np.zeros(360)
        self._safe = np.zeros(360)

    def p_direct(self, heading_diff: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        out = np.cos(np.radians(heading_diff), out=out)
        out += 1.0
        out *= 0.5
        if self.params.direct_exponent != 1.0:
            np.power(out, self.params.direct_exponent, out=out)
        return out

    def p_safe(self, distance: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        p = self.params
        out = np.subtract(distance, p.safe_min_m, out=out)
        out *= 1.0 / (p.safe_full_m - p.safe_min_m)
        return np.clip(out, 0.0, 1.0, out=out)

    def native(self) -> native.NativeSpec | None:
        if type(self) is not RuleBasedPolicy:
            return None
        p = self.params
        return native.rule_based(p.direct_exponent, p.safe_min_m, p.safe_full_m)

    def path_quality(self, state: PathState) -> np.ndarray:
        q = self.p_direct(state.heading_diff, self._direct)
        q *= self.p_safe(state.distance, self._safe)
        return q
