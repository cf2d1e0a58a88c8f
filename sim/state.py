"""From sonar readings and the estimated pose to the paper's 360-path state (section 2.1).

The distance of path i is the reading of the sonar whose axis is nearest to it: the sonar whose cone covers
the path (with the paper's ring of 8 sonars at 45 degree increments and 45 degree cones, each sonar covers
45 paths exactly); on rings with gaps between cones, the nearest cone fills the gap.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sim.geometry import path_sonars
from sim.platform import Platform
from sim.policy import PathState


@numba.njit(cache=True, error_model="numpy")
def _fill(readings, path_sonar, bearing_deg, sonar, distance, heading_diff):
    if sonar.shape[0] != readings.shape[0]:
        raise ValueError("one reading per sonar expected")
    for k in range(readings.shape[0]):  # the state's copy of the raw readings
        sonar[k] = readings[k]
    for i in range(distance.shape[0]):
        distance[i] = readings[path_sonar[i]]
    # heading_diff[i] = (i - bearing + 180) % 360 - 180. With the bearing in [-180, 180], a = i - bearing + 180
    # lies in [0, 720) (and is never -0.0), where a % 360 is exactly a, or a - 360 from 360 up (exact by
    # Sterbenz's lemma, as is the fmod behind %): the same numbers without an fmod call per path, and a loop
    # that vectorises. The fmod made this the costliest part of building the state.
    if -180.0 <= bearing_deg <= 180.0:
        for i in range(heading_diff.shape[0]):
            a = i - bearing_deg + 180.0
            heading_diff[i] = (a - 360.0 if a >= 360.0 else a) - 180.0
    else:
        for i in range(heading_diff.shape[0]):
            heading_diff[i] = (i - bearing_deg + 180.0) % 360.0 - 180.0


class PathStateBuilder:
    """Fills one reusable PathState per control step."""

    def __init__(self, platform: Platform) -> None:
        self.path_sonar = path_sonars(platform)
        self.state = PathState(sonar=np.zeros(len(platform.sonar.sonars)))

    def update(
        self,
        readings: np.ndarray,
        estimate: tuple[float, float, float],
        destination: tuple[float, float],
    ) -> PathState:
        x, y, heading = estimate
        dx, dy = destination[0] - x, destination[1] - y
        bearing = math.degrees(math.atan2(dy, dx) - heading)
        bearing = (bearing + 180.0) % 360.0 - 180.0
        st = self.state
        _fill(readings, self.path_sonar, bearing, st.sonar, st.distance, st.heading_diff)
        st.destination_bearing_deg = bearing
        st.destination_distance_m = math.hypot(dx, dy)
        return st
