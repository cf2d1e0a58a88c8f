"""Sensor and actuator noise, and its schedule over a run's episodes.

The paper (section 4.6) injects random noise into the sonar, the inertial (odometry) data and the commands to
the actuators: 5% from the start, phased up to 10% over the 200 episodes around the 1000th. Here a noise level
L means zero-mean Gaussian noise with standard deviation L x the value it disturbs. How the paper applied its
noise it does not say; which signals carry it, and how much, are settings (`sonar`, `actuators`, `odometry`:
each a multiple of the level, 0 for none), so a finding that hangs on the choice can be tested. Whether the
odometry's noise accumulates is one too (`odometry_accumulates`, sim/odometry.py): by default it disturbs each
step's measured motion and builds up in the dead-reckoned pose, as real dead reckoning does; turned off, the robot
reads its pose afresh each step and only that reading is disturbed. So are whether the noise is relative
(`relative`: by default L x the value disturbed; off, L x the signal's full scale, so a standing robot's odometry
drifts and a near reading is as uncertain as a far one) and its distribution (`distribution`: Gaussian, or
uniform of the same standard deviation). The draws are the same whatever the multiples, the odometry model and
relative or absolute, so two such noise models meet the same random numbers; the uniform draws are others.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

SQRT3 = math.sqrt(3.0)  # a uniform draw on [-sqrt(3), sqrt(3)] has standard deviation 1


class NoiseSchedule(BaseModel):
    """The noise level as a function of the episode index (0-based).

    - constant: `level` for every episode;
    - ramp: `level` until `ramp_start`, then linear to `ramp_to` at `ramp_end`, and `ramp_to` after.
    """

    model_config = ConfigDict(extra="forbid")

    kind: Literal["constant", "ramp"] = "constant"
    level: float = Field(0.0, ge=0, le=1, description="relative standard deviation, 0.05 = 5%")
    ramp_to: float = Field(0.0, ge=0, le=1, description="ramp: the level after the ramp")
    ramp_start: int = Field(0, ge=0, description="ramp: first episode of the ramp")
    ramp_end: int = Field(0, ge=0, description="ramp: episode at which ramp_to is reached")
    sonar: float = Field(1.0, ge=0, le=10, description="the sonar readings' noise, as a multiple of the level")
    actuators: float = Field(
        1.0, ge=0, le=10, description="the noise on the speed and turn commands, as a multiple of the level"
    )
    odometry: float = Field(
        1.0, ge=0, le=10, description="the noise on each odometry increment, as a multiple of the level"
    )
    odometry_accumulates: bool = Field(
        True,
        description=(
            "true: the odometry noise disturbs each step's measured motion and builds up in the dead-reckoned "
            "pose (a random walk); false: the pose is read afresh each step, and the destination's distance and "
            "bearing read from it carry relative errors that do not build up"
        ),
    )

    relative: bool = Field(
        True,
        description=(
            "true: each draw's standard deviation is the level x the value it disturbs; false: the level x the "
            "signal's full scale (the sonar's range, the top speed and turn rate, a step's travel and turn at "
            "them); absolute noise needs odometry_accumulates true"
        ),
    )
    distribution: Literal["gaussian", "uniform"] = Field(
        "gaussian", description="the draws' distribution; uniform has the same standard deviation as gaussian"
    )

    @model_validator(mode="after")
    def _ramp_ordered(self) -> NoiseSchedule:
        if self.kind == "ramp" and self.ramp_end <= self.ramp_start:
            raise ValueError("noise: a ramp needs ramp_end > ramp_start")
        if not self.relative and not self.odometry_accumulates:
            raise ValueError(
                "noise: relative=false is defined for dead-reckoned odometry only; with odometry_accumulates=false "
                "the odometry's noise is relative to the destination's distance and bearing (relative=true)"
            )
        return self

    def level_at(self, episode: int) -> float:
        if self.kind == "constant" or episode <= self.ramp_start:
            return self.level
        if episode >= self.ramp_end:
            return self.ramp_to
        f = (episode - self.ramp_start) / (self.ramp_end - self.ramp_start)
        return self.level + f * (self.ramp_to - self.level)
