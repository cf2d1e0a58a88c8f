"""Inertial odometry: the robot's own estimate of its pose, integrated from measured motion.

The robot knows its initial pose (it must, to know where the destination is: paper section 3.1) and then only
what its inertial sensing measures of each step's motion: the forward and sideways displacement and the turn,
in its own frame. Noise on those measurements makes the estimate drift like a random walk, and the
destination heading the policy sees is taken from this estimate, never from the true pose.
"""

from __future__ import annotations

import math


class Odometry:
    def __init__(self) -> None:
        self.x = self.y = self.heading = 0.0

    def reset(self, x: float, y: float, heading: float) -> None:
        self.x, self.y, self.heading = x, y, heading

    def update(
        self,
        before: tuple[float, float, float],
        after: tuple[float, float, float],
        noise: tuple[float, float, float] | None = None,
    ) -> None:
        """Integrate one step of true motion `before` -> `after`, disturbed by relative `noise` factors.

        `noise` holds (forward, sideways, turn) multipliers minus one, i.e. sigma * N(0, 1) draws.
        """
        x0, y0, h0 = before
        dx, dy = after[0] - x0, after[1] - y0
        c, s = math.cos(h0), math.sin(h0)
        forward = c * dx + s * dy
        side = -s * dx + c * dy
        turn = after[2] - h0
        if noise is not None:
            forward *= 1.0 + noise[0]
            side *= 1.0 + noise[1]
            turn *= 1.0 + noise[2]
        c, s = math.cos(self.heading), math.sin(self.heading)
        self.x += c * forward - s * side
        self.y += s * forward + c * side
        self.heading += turn

    def pose(self) -> tuple[float, float, float]:
        return self.x, self.y, self.heading
