"""The navigation layer below the policy: from the chosen path to wheel-feasible motion.

The policy picks a path (alpha_u) and the speed map F gives a speed from its quality (V_u). This controller
turns that into a forward speed and a turn rate within the platform's limits: it turns towards the path,
slowing with the cosine of the angle off the nose and turning in place for a path behind it, respects
acceleration, deceleration and turn rate, and keeps both wheels within the top speed. None of this is
visible to the policy (paper section 2.1).
"""

from __future__ import annotations

import math

from sim.platform import Platform

TURN_TIME_S = 0.25  # proportional heading control: aim to face the path within about this long
FORWARD_CONE_RAD = math.radians(90.0)  # beyond this the robot turns in place before driving


def speed_from_quality(quality: float, max_speed: float, full_speed_quality: float) -> float:
    """F(X(alpha_u)): linear in the chosen path's quality, full speed at `full_speed_quality` and above."""
    return max_speed * min(1.0, max(0.0, quality) / full_speed_quality)


class Drive:
    def __init__(self, platform: Platform, dt: float) -> None:
        self.dt = dt
        self.max_speed = platform.max_speed_mps
        self.max_turn = platform.max_turn_rate
        self.half_axle = platform.axle_width_m / 2
        self.accel_step = platform.accel_mps2 * dt
        self.decel_step = platform.decel_mps2 * dt
        self.v = 0.0

    def reset(self) -> None:
        self.v = 0.0

    def command(self, path_rad: float, speed: float) -> tuple[float, float]:
        """(v, omega) towards the vehicle-relative path angle `path_rad` in (-pi, pi] at up to `speed`."""
        omega = max(-self.max_turn, min(self.max_turn, path_rad / TURN_TIME_S))
        target = speed * math.cos(path_rad) if abs(path_rad) < FORWARD_CONE_RAD else 0.0
        # Differential drive: the outer wheel runs at v + |omega| * axle / 2, which may not exceed top speed.
        target = min(target, self.max_speed - abs(omega) * self.half_axle)
        return self.limit(target), omega

    def limit(self, target: float) -> float:
        """Move the forward speed towards `target` within the acceleration limits; remember it."""
        v = self.v
        v = min(target, v + self.accel_step) if target >= v else max(target, v - self.decel_step)
        self.v = max(0.0, v)
        return self.v
