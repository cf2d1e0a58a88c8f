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


# The clamps below spell out min(a, b) as `b if b < a else a` and max(a, b) as `b if b > a else a`, exactly
# what the builtins return (ties keep a), at a fraction of their call cost: they run several times per step.


def speed_from_quality(quality: float, max_speed: float, full_speed_quality: float) -> float:
    """F(X(alpha_u)): linear in the chosen path's quality, full speed at `full_speed_quality` and above."""
    q = quality if quality > 0.0 else 0.0  # max(0.0, quality)
    f = q / full_speed_quality
    return max_speed * (f if f < 1.0 else 1.0)  # min(1.0, f)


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

    def plan(self, path_rad: float, speed: float) -> tuple[float, float]:
        """(target forward speed, turn rate) towards the vehicle-relative path angle `path_rad` in (-pi, pi]
        at up to `speed`; nothing is committed until `limit` (collision recovery may overrule the plan)."""
        turn = self.max_turn
        omega = path_rad / TURN_TIME_S
        omega = omega if omega < turn else turn  # min(max_turn, omega)
        omega = omega if omega > -turn else -turn  # max(-max_turn, omega)
        target = speed * math.cos(path_rad) if abs(path_rad) < FORWARD_CONE_RAD else 0.0
        # Differential drive: the outer wheel runs at v + |omega| * axle / 2, which may not exceed top speed.
        wheel = self.max_speed - abs(omega) * self.half_axle
        return (wheel if wheel < target else target), omega

    def turn_within_wheels(self, omega: float, v: float) -> float:
        """The turn rate nearest `omega` that keeps the outer wheel within top speed at forward speed v.

        Deceleration can hold v above what the turn leaves the wheels, so the turn gives way: a
        differential drive at top speed cannot turn until it slows down.
        """
        cap = (self.max_speed - v) / self.half_axle
        return omega if -cap <= omega <= cap else (cap if omega > 0 else -cap)

    def limit(self, target: float) -> float:
        """Move the forward speed towards `target` within the acceleration limits; remember it."""
        v = self.v
        if target >= v:
            up = v + self.accel_step
            v = up if up < target else target  # min(target, v + accel_step)
        else:
            down = v - self.decel_step
            v = down if down > target else target  # max(target, v - decel_step)
        self.v = v if v > 0.0 else 0.0  # max(0.0, v)
        return self.v
