"""What one episode leaves, whichever engine drove it: its counts, its end and its objective's terms.

`episode_result` is the one place an episode's numbers become an EpisodeResult: the reference loop calls it at
an episode's end (sim.episode.Simulator.result), the native engine with what C counted (sim/native).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from sim.engine_contract import EngineContract
from sim.objective import ObjectiveTerms, episode_objective
from sim.starts import Start
from sim.trajectory import Trajectory


@dataclass(frozen=True, slots=True)
class EpisodeResult:
    reached: bool
    steps: int
    time_s: float
    path_length_m: float
    collision_time_s: float
    recovery_time_s: float
    contact_time_s: float
    remaining_m: float
    noise_level: float
    start: Start
    end: tuple[float, float, float]
    terms: ObjectiveTerms
    trajectory: Trajectory | None = field(default=None, compare=False)

    @property
    def objective(self) -> float:
        return self.terms.objective

    def summary(self) -> dict:
        """The JSON-friendly result (no trajectory)."""
        t = self.terms
        return {
            "reached": self.reached,
            "steps": self.steps,
            "time_s": round(self.time_s, 6),
            "path_length_m": self.path_length_m,
            "collision_time_s": round(self.collision_time_s, 6),
            "recovery_time_s": round(self.recovery_time_s, 6),
            "contact_time_s": round(self.contact_time_s, 6),
            "remaining_m": self.remaining_m,
            "objective": t.objective,
            "d_best_m": t.d_best,
            "d_actual_m": t.d_actual,
            "t_best_s": t.t_best,
            "t_actual_s": t.t_actual,
            "noise_level": self.noise_level,
            "start": self.start.as_dict(),
            "end": {
                "x": self.end[0],
                "y": self.end[1],
                "heading_deg": (math.degrees(self.end[2]) + 180.0) % 360.0 - 180.0,
            },
        }


def episode_result(
    contract: EngineContract,
    *,
    start: Start,
    noise_level: float,
    end: tuple[float, float, float],
    reached: bool,
    steps: int,
    path_length_m: float,
    recovery_steps: int,
    contact_steps: int,
    collision_steps: int,
    trajectory: Trajectory | None,
) -> EpisodeResult:
    dt, task = contract.drive.dt, contract.task
    terms = episode_objective(
        task.objective,
        start=(start.x, start.y),
        end=end[:2],
        destination=task.destination,
        goal_radius_m=task.goal_radius,
        reached=reached,
        path_length_m=path_length_m,
        time_s=steps * dt,
        collision_time_s=collision_steps * dt,
        max_speed_mps=contract.drive.max_speed,
    )
    return EpisodeResult(
        reached=reached,
        steps=steps,
        time_s=steps * dt,
        path_length_m=path_length_m,
        collision_time_s=collision_steps * dt,
        recovery_time_s=recovery_steps * dt,
        contact_time_s=contact_steps * dt,
        remaining_m=terms.remaining_m,
        noise_level=noise_level,
        start=start,
        end=end,
        terms=terms,
        trajectory=trajectory,
    )
