"""The episode objective, the paper's equation 1.

    R(s) = alpha (d_best - d_actual) + beta (t_best - t_actual) - gamma t_collision

d_best is the straight-line distance from the start to the edge of the goal circle and
t_best = d_best / v_max: what a straight run at full speed without collisions would give, so R <= 0 and a
perfect episode scores 0.

The paper does not say what an episode that runs out of time scores. We charge it as if it finished in a
straight line at full speed from where it stopped: d_actual = path length + remaining distance and
t_actual = t_epi + remaining / v_max. This keeps R continuous across the reached / not reached boundary, so a
robot that ends near the goal scores better than one that ends far away.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydantic import BaseModel, ConfigDict, Field


class ObjectiveWeights(BaseModel):
    model_config = ConfigDict(extra="forbid")

    alpha: float = Field(1.0, ge=0, le=100, description="per metre of extra path")
    beta: float = Field(0.5, ge=0, le=100, description="per second of extra time")
    gamma: float = Field(1.0, ge=0, le=100, description="per second spent recovering from collisions")


@dataclass(frozen=True, slots=True)
class ObjectiveTerms:
    d_best: float
    d_actual: float
    t_best: float
    t_actual: float
    t_collision: float
    objective: float
    remaining_m: float  # d_actual's part still to go: the distance from where it stopped to the goal circle


def objective(
    weights: ObjectiveWeights,
    *,
    straight_line_m: float,
    path_length_m: float,
    time_s: float,
    collision_time_s: float,
    remaining_m: float,
    max_speed_mps: float,
) -> ObjectiveTerms:
    """Equation 1. `remaining_m` is the distance still to go to the goal circle (0 when reached)."""
    d_best = straight_line_m
    t_best = d_best / max_speed_mps
    d_actual = path_length_m + remaining_m
    t_actual = time_s + remaining_m / max_speed_mps
    r = weights.alpha * (d_best - d_actual) + weights.beta * (t_best - t_actual) - weights.gamma * collision_time_s
    return ObjectiveTerms(d_best, d_actual, t_best, t_actual, collision_time_s, r, remaining_m)


def at_goal(x: float, y: float, destination: tuple[float, float], goal_radius_m: float) -> bool:
    """The robot's true position is within the goal radius of the destination: the episode is won."""
    return math.hypot(x - destination[0], y - destination[1]) <= goal_radius_m


def episode_objective(
    weights: ObjectiveWeights,
    *,
    start: tuple[float, float],
    end: tuple[float, float],
    destination: tuple[float, float],
    goal_radius_m: float,
    reached: bool,
    path_length_m: float,
    time_s: float,
    collision_time_s: float,
    max_speed_mps: float,
) -> ObjectiveTerms:
    """Equation 1 for an episode that started at `start` and ended (or is looked at) at `end`.

    The one place that turns an episode into its terms: the simulator at an episode's end, and the live view for
    the objective so far at any step of a recorded one.
    """
    gx, gy = destination
    remaining = 0.0 if reached else max(0.0, math.hypot(end[0] - gx, end[1] - gy) - goal_radius_m)
    straight = max(0.0, math.hypot(start[0] - gx, start[1] - gy) - goal_radius_m)
    return objective(
        weights,
        straight_line_m=straight,
        path_length_m=path_length_m,
        time_s=time_s,
        collision_time_s=collision_time_s,
        remaining_m=remaining,
        max_speed_mps=max_speed_mps,
    )
