"""The robot's world: the physics-based simulator of Knudson & Tumer's paper (sections 2.1, 3 and 4)."""

from sim.episode import EpisodeResult, Simulator
from sim.goal_seeking import GoalSeekingPolicy
from sim.noise import NoiseSchedule
from sim.objective import ObjectiveWeights
from sim.platform import PLATFORMS, Platform, get_platform
from sim.policy import N_PATHS, PathQualityPolicy, PathState
from sim.presets import PRESETS, load_preset
from sim.scenario import Scenario
from sim.starts import Start
from sim.trajectory import Trajectory

__all__ = [
    "N_PATHS",
    "PLATFORMS",
    "PRESETS",
    "EpisodeResult",
    "GoalSeekingPolicy",
    "NoiseSchedule",
    "ObjectiveWeights",
    "PathQualityPolicy",
    "PathState",
    "Platform",
    "Scenario",
    "Simulator",
    "Start",
    "Trajectory",
    "get_platform",
    "load_preset",
]
