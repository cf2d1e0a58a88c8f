"""Collision recovery, as the paper's robot interface does it (section 5).

When the robot is about to drive forward and a front sonar reads closer than the stop distance plus its
braking distance, or its body
touches something ahead of its axle (the sonar ring has blind spots between its cones), the interface takes
control: it stops, turns in place away from the obstacle until the front sonars read more than the release
distance and nothing touches ahead, then hands control back to the navigation layer. The time this takes
is the episode's collision time. A recovery that cannot clear within MAX_RECOVERY_S (the robot is boxed in)
gives up and hands back anyway, so the interface can never lock an episode.
"""

from __future__ import annotations

import math

import numpy as np

from sim.platform import Platform

FRONT_HALF_ANGLE_DEG = 30.0
MAX_RECOVERY_S = 5.0


class CollisionRecovery:
    def __init__(self, platform: Platform, dt: float) -> None:
        angles = np.array([(s.angle_deg + 180.0) % 360.0 - 180.0 for s in platform.sonar.sonars])
        self.front = np.flatnonzero(np.abs(angles) <= FRONT_HALF_ANGLE_DEG)
        if self.front.size == 0:  # no sonar looks forward: use the one nearest the nose
            self.front = np.array([int(np.argmin(np.abs(angles)))])
        # As Python ints too: the per-step minimum over a few sonars is cheaper by element than by fancy index.
        self._front_indices = tuple(self.front.tolist())
        self.left = np.flatnonzero((angles > 0) & (angles < 180))
        self.right = np.flatnonzero(angles < 0)
        self.stop = platform.stop_distance_m
        self.half_over_decel = 0.5 / platform.decel_mps2  # braking distance = v^2 / (2 decel)
        self.release = platform.release_distance_m
        self.turn = platform.max_turn_rate
        self.max_steps = int(math.ceil(MAX_RECOVERY_S / dt))
        self.active = False
        self._direction = 1.0
        self._steps = 0

    def reset(self) -> None:
        self.active = False
        self._steps = 0

    def override(self, readings: np.ndarray, target: float, v: float, contact: float | None) -> float | None:
        """The turn rate to use instead of the navigation layer's command (speed 0), or None to leave it.

        `target` is the forward speed the navigation layer asks for, `v` the robot's speed now, `contact` the
        bearing (radians from the nose) at which the body touches something, or None.
        """
        front = min(map(readings.item, self._front_indices))
        blocked = contact is not None and abs(contact) < math.pi / 2
        if not self.active:
            # Stop in time: the stop distance plus what the robot needs to brake from its speed.
            if target <= 0.0 or (front >= self.stop + v * v * self.half_over_decel and not blocked):
                return None
            self.active = True
            self._steps = 0
            if blocked and abs(contact) > 1e-3:
                self._direction = -1.0 if contact > 0 else 1.0
            else:
                left = _mean(readings, self.left)
                right = _mean(readings, self.right)
                self._direction = 1.0 if left >= right else -1.0
        elif (front > self.release and not blocked) or self._steps >= self.max_steps:
            self.active = False
            return None
        self._steps += 1
        return self._direction * self.turn


def _mean(readings: np.ndarray, indices: np.ndarray) -> float:
    """The mean of readings[indices] (0 for none): the same sum and division as ndarray.mean, without its
    Python-level overhead, which shows because a robot pushing into an obstacle re-enters recovery often."""
    return float(np.add.reduce(readings[indices])) / indices.size if indices.size else 0.0
