"""A recorded episode: what the live view replays and what users download."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.policy import N_PATHS


@dataclass(frozen=True)
class Trajectory:
    """Per control step k (0..T-1) the state after the step; poses have T+1 rows (the start first)."""

    dt: float
    true_pose: np.ndarray  # (T+1, 3) x m, y m, heading rad
    estimated_pose: np.ndarray  # (T+1, 3) the odometry's estimate
    sonar: np.ndarray  # (T, n_sonar) readings as measured (noisy when noise is on), metres
    quality: np.ndarray  # (T, 360) float32, the path qualities the step was chosen from
    path: np.ndarray  # (T,) chosen path index, degrees CCW from the nose
    speed: np.ndarray  # (T,) the speed map's speed for the chosen path, m/s
    recovering: np.ndarray  # (T,) bool, collision recovery had control
    contact: np.ndarray  # (T,) bool, the body touched an obstacle

    def to_dict(self) -> dict:
        return {
            "dt": self.dt,
            "true_pose": self.true_pose.tolist(),
            "estimated_pose": self.estimated_pose.tolist(),
            "sonar": self.sonar.tolist(),
            "quality": np.round(self.quality.astype(np.float64), 5).tolist(),
            "path": self.path.tolist(),
            "speed": self.speed.tolist(),
            "recovering": self.recovering.tolist(),
            "contact": self.contact.tolist(),
        }


class TrajectoryRecorder:
    def __init__(self, pose, estimate) -> None:
        self.true = [pose]
        self.est = [estimate]
        self.sonar: list[np.ndarray] = []
        self.quality: list[np.ndarray] = []
        self.path: list[int] = []
        self.speed: list[float] = []
        self.recovering: list[bool] = []
        self.contact: list[bool] = []

    def add(self, pose, estimate, sonar, qualities, path, speed, recovering, contact) -> None:
        self.true.append(pose)
        self.est.append(estimate)
        self.sonar.append(sonar.copy())
        self.quality.append(np.full(N_PATHS, np.nan, np.float32) if qualities is None else qualities.astype(np.float32))
        self.path.append(path)
        self.speed.append(speed)
        self.recovering.append(recovering)
        self.contact.append(contact)

    def finish(self, dt: float) -> Trajectory:
        n = len(self.path)
        return Trajectory(
            dt=dt,
            true_pose=np.array(self.true, dtype=np.float64),
            estimated_pose=np.array(self.est, dtype=np.float64),
            sonar=np.array(self.sonar, dtype=np.float64).reshape(n, -1),
            quality=np.array(self.quality, dtype=np.float32).reshape(n, N_PATHS),
            path=np.array(self.path, dtype=np.int16),
            speed=np.array(self.speed, dtype=np.float64),
            recovering=np.array(self.recovering, dtype=bool),
            contact=np.array(self.contact, dtype=bool),
        )
