"""Inertial odometry: the robot's own estimate of its pose, integrated from measured motion.

The robot knows its initial pose (it must, to know where the destination is: paper section 3.1) and then only
what its inertial sensing measures of each step's motion: the forward and sideways displacement and the turn,
in its own frame. Noise on those measurements makes the estimate drift like a random walk, and the
destination heading the policy sees is taken from this estimate, never from the true pose.

The paper does not say whether its inertial noise accumulated, so the other model is here too (`read`): the
robot reads its pose afresh every step, and the noise disturbs that reading only, in what the policy takes from
it, the destination's distance and bearing, each by a relative error. It never builds up.
"""

from __future__ import annotations

import math


class Odometry:
    def __init__(self, scale: tuple[float, float, float] | None = None) -> None:
        """`scale`: None for relative noise; else absolute noise's full scale of (forward, sideways, turn)."""
        self.x = self.y = self.heading = 0.0
        self.scale = scale

    def reset(self, x: float, y: float, heading: float) -> None:
        self.x, self.y, self.heading = x, y, heading

    def update(
        self,
        before: tuple[float, float, float],
        after: tuple[float, float, float],
        noise: tuple[float, float, float] | None = None,
    ) -> None:
        """Integrate one step of true motion `before` -> `after`, disturbed by `noise`.

        `noise` holds (forward, sideways, turn) draws of standard deviation sigma: relative errors (multipliers
        minus one), or with a `scale`, errors in units of it.
        """
        x0, y0, h0 = before
        dx, dy = after[0] - x0, after[1] - y0
        c, s = math.cos(h0), math.sin(h0)
        forward = c * dx + s * dy
        side = -s * dx + c * dy
        turn = after[2] - h0
        if noise is not None and self.scale is None:
            forward *= 1.0 + noise[0]
            side *= 1.0 + noise[1]
            turn *= 1.0 + noise[2]
        elif noise is not None:
            forward += noise[0] * self.scale[0]
            side += noise[1] * self.scale[1]
            turn += noise[2] * self.scale[2]
        c, s = math.cos(self.heading), math.sin(self.heading)
        self.x += c * forward - s * side
        self.y += s * forward + c * side
        self.heading += turn

    def read(
        self,
        true_pose: tuple[float, float, float],
        destination: tuple[float, float],
        noise: tuple[float, float, float] | None = None,
    ) -> None:
        """Read the pose afresh: the true pose, or, with `noise`, the pose from which the destination lies at
        (1 + noise[0]) x its true distance and (1 + noise[1]) x its true bearing (noise[2] is not used).

        Scaling the offset to the destination scales the distance and keeps its direction; turning the heading
        by -bearing x noise[1] turns the bearing seen from it by +bearing x noise[1].
        """
        x, y, h = true_pose
        if noise is None:
            self.x, self.y, self.heading = x, y, h
            return
        gx, gy = destination
        dx, dy = gx - x, gy - y
        bearing = (math.atan2(dy, dx) - h + math.pi) % (2.0 * math.pi) - math.pi
        k = 1.0 + noise[0]
        self.x = gx - k * dx
        self.y = gy - k * dy
        self.heading = h - bearing * noise[1]

    def pose(self) -> tuple[float, float, float]:
        return self.x, self.y, self.heading
