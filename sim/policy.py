"""The contract between the robot and whatever navigates it: the paper's state and action spaces (2.1).

Each control step the robot offers, for each of 360 candidate paths (path i heads i degrees counter-clockwise
from the robot's nose), the distance to the nearest object on that path and the difference between the path's
heading and the vehicle-relative bearing to the destination. A policy answers with a quality for every path.
The navigation layer, the same for every policy, drives along the path of greatest quality at a speed given
by that quality. The policy never sees wheel speeds, which is why a network trained on one platform can drive
another.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from sim.native.policies import NativeSpec

N_PATHS = 360


@dataclass(slots=True)
class PathState:
    """The 360-path state of one control step.

    The arrays are reused from step to step: a policy that wants to keep them must copy them.
    """

    distance: np.ndarray = field(default_factory=lambda: np.zeros(N_PATHS))
    """metres to the nearest object on path i (the reading of the sonar covering it; beyond range = range)"""
    heading_diff: np.ndarray = field(default_factory=lambda: np.zeros(N_PATHS))
    """degrees, path i's heading minus the vehicle-relative destination bearing, wrapped to [-180, 180)"""
    sonar: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """metres, the raw reading of each sonar (after noise)"""
    destination_bearing_deg: float = 0.0
    """vehicle-relative bearing to the destination, from the estimated (odometry) pose"""
    destination_distance_m: float = 0.0
    """distance to the destination, from the estimated pose"""


class PathQualityPolicy(ABC):
    """Assigns a quality X(theta_i) in [0, 1] to each of the 360 paths."""

    @abstractmethod
    def path_quality(self, state: PathState) -> np.ndarray:
        """Qualities of all 360 paths, shape (360,)."""

    def choose_path(self, state: PathState, qualities: np.ndarray | None = None) -> tuple[int, float]:
        """The path to take and its quality: argmax of the quality (ties go to the lowest index, the nose).

        When `qualities` (shape (360,)) is given, the qualities the choice was made from are written into
        it: the recorder asks for them, and they must be the same draw that chose the path, not a new one.
        Policies override this when they can find the argmax without all 360 qualities, or choose
        stochastically (the policy-gradient learner samples).
        """
        q = self.path_quality(state)
        if qualities is not None:
            qualities[:] = q
        i = int(np.argmax(q))
        return i, float(q[i])

    def begin_episode(self) -> None:  # noqa: B027 - a hook most policies do not need
        """Called before the first step of every episode."""

    def native(self) -> NativeSpec | None:
        """This policy's form for the native engine (a spec from sim.native.policies), or None to be driven by
        the reference loop. A policy returns one only when the native transcription computes exactly what its
        own `choose_path` does; a subclass that changes how paths are chosen must return None."""
        return None
