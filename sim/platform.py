"""Robot platforms: footprint, drive limits and sonar ring.

The paper trains on one differential-drive robot and transfers the learned network to a second one (the
Pioneer 3-DX of section 5). Nothing a policy sees depends on these numbers except through the 360-path state,
which is what makes that transfer possible.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Positive = Annotated[float, Field(gt=0)]


class Sonar(BaseModel):
    """One ultrasonic transducer, mounted on the body and pointing outwards."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    x: float = Field(description="mount position, metres forward of the rotation centre")
    y: float = Field(description="mount position, metres to the left of the rotation centre")
    angle_deg: float = Field(ge=-180, le=360, description="pointing direction, degrees CCW from the nose")


class SonarRing(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    sonars: list[Sonar] = Field(min_length=1, max_length=64)
    range_m: Positive = Field(le=20, description="maximum range; nothing nearer means this reading")
    cone_deg: Positive = Field(le=180, description="full opening angle of each sonar's cone")


class SpeedMap(BaseModel):
    """F: the chosen path's quality to a speed, v = top_speed_fraction x v_max x min(1, X / full_speed_quality).

    The paper: 90% quality or more is full speed. Section 5 tuned this "speed control function" for the Pioneer
    and kept it for the network (5.2: "The tuned speed controller was left in place"), so it belongs to the
    platform; a scenario may set its own.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    full_speed_quality: float = Field(0.9, gt=0, le=1, description="the path quality from which the speed is full")
    top_speed_fraction: float = Field(1.0, gt=0, le=1, description="full speed as a fraction of the platform's top")


class Platform(BaseModel):
    """A differential-drive robot: footprint, limits and sensors."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(min_length=1, max_length=64)
    footprint: Literal["circle", "box"] = "circle"
    radius_m: Positive = Field(le=2, description="circle footprint radius (box: half the diagonal)")
    length_front_m: float = Field(0.0, ge=0, le=2, description="box: nose to rotation centre")
    length_rear_m: float = Field(0.0, ge=0, le=2, description="box: rotation centre to tail")
    width_m: float = Field(0.0, ge=0, le=2, description="box: side to side")
    axle_width_m: Positive = Field(le=2, description="distance between the drive wheels")
    max_speed_mps: Positive = Field(le=10)
    accel_mps2: Positive = Field(le=20)
    decel_mps2: Positive = Field(le=20)
    max_turn_rate_dps: Positive = Field(le=1080)
    mass_kg: Positive = 5.0
    sonar: SonarRing
    stop_distance_m: Positive = Field(
        0.12, le=2, description="collision recovery takes over when a front sonar reads less"
    )
    release_distance_m: Positive = Field(
        0.30, le=5, description="collision recovery hands back once the front sonars read more"
    )
    speed_map: SpeedMap = Field(default_factory=SpeedMap, description="F, unless a scenario sets its own")

    @model_validator(mode="after")
    def _box_has_dimensions(self) -> Platform:
        if self.footprint == "box" and min(self.length_front_m + self.length_rear_m, self.width_m) <= 0:
            raise ValueError("a box footprint needs length_front_m + length_rear_m > 0 and width_m > 0")
        return self

    @model_validator(mode="after")
    def _recovery_hysteresis(self) -> Platform:
        if self.release_distance_m <= self.stop_distance_m:
            raise ValueError("release_distance_m must be greater than stop_distance_m")
        return self

    @property
    def max_turn_rate(self) -> float:
        """radians per second"""
        return math.radians(self.max_turn_rate_dps)

    def box_corners(self) -> list[tuple[float, float]]:
        """Footprint corners in the robot frame (box footprints), counter-clockwise."""
        w = self.width_m / 2
        return [
            (-self.length_rear_m, -w),
            (self.length_front_m, -w),
            (self.length_front_m, w),
            (-self.length_rear_m, w),
        ]


def _ring(count: int, radius: float) -> list[Sonar]:
    out = []
    for k in range(count):
        a = 360.0 * k / count
        out.append(
            Sonar(
                x=radius * math.cos(math.radians(a)),
                y=radius * math.sin(math.radians(a)),
                angle_deg=a,
            )
        )
    return out


# The training robot: our choice where the paper is silent (design notes, section 3). The sonar is the
# paper's (section 3.1): "8 sensors are used to provide a 360 degree field of view in 45 degree increments"
# with a 4 m range, so each cone is 45 degrees wide and the ring has no blind gaps.
COMPACT = Platform(
    name="compact",
    footprint="circle",
    radius_m=0.15,
    axle_width_m=0.26,
    max_speed_mps=0.5,
    accel_mps2=1.0,
    decel_mps2=1.0,
    max_turn_rate_dps=180.0,
    mass_kg=3.0,
    sonar=SonarRing(sonars=_ring(8, 0.15), range_m=4.0, cone_deg=45.0),
)

# Pioneer 3-DX, from ARIA's p3dx.p parameter file and MobileSim: body 511 x 425 mm with the rotation centre
# 210 mm behind the nose; 16 sonars, the front ring at +-10, 30, 50, 90 degrees and the mirrored rear ring.
_P3DX_SONARS_MM = [
    (69, 136, 90),
    (114, 119, 50),
    (148, 78, 30),
    (166, 27, 10),
    (166, -27, -10),
    (148, -78, -30),
    (114, -119, -50),
    (69, -136, -90),
    (-157, -136, -90),
    (-203, -119, -130),
    (-237, -78, -150),
    (-255, -27, -170),
    (-255, 27, 170),
    (-237, 78, 150),
    (-203, 119, 130),
    (-157, 136, 90),
]
PIONEER_3DX = Platform(
    name="pioneer-3dx",
    footprint="box",
    radius_m=math.hypot(0.301, 0.2125),
    length_front_m=0.210,
    length_rear_m=0.301,
    width_m=0.425,
    axle_width_m=0.33,
    max_speed_mps=0.75,
    accel_mps2=0.3,
    decel_mps2=0.6,
    max_turn_rate_dps=100.0,
    mass_kg=9.0,
    stop_distance_m=0.15,
    release_distance_m=0.40,
    # Tuned with the rule-based navigator in the lab, as section 5.1 tuned "the speed control function", and kept
    # for the network (5.2): full speed from 90% quality, but 80% of the Pioneer's top speed (it needs 0.47 m to
    # brake from 0.75 m/s). `python scripts/tune_rule_based.py --scenario lab --trials 4 --speed-map`: -8.56
    # against -30.74 with the compact robot's map and the default distributions (docs/results.md, table 1).
    speed_map=SpeedMap(full_speed_quality=0.9, top_speed_fraction=0.8),
    sonar=SonarRing(
        sonars=[Sonar(x=x / 1000, y=y / 1000, angle_deg=a) for x, y, a in _P3DX_SONARS_MM],
        range_m=5.0,
        cone_deg=30.0,
    ),
)

PLATFORMS: dict[str, Platform] = {p.name: p for p in (COMPACT, PIONEER_3DX)}


def get_platform(name: str) -> Platform:
    try:
        return PLATFORMS[name]
    except KeyError:
        allowed = ", ".join(sorted(PLATFORMS))
        raise ValueError(f"unknown platform {name!r}; allowed: {allowed}") from None
