"""`density`: the dense world with a chosen number of obstacles, 0 to 20, a nested list (section 4.5, figure 10).

Its one parameter, `obstacles`, cuts the dense world's list: the sweep of figure 10 adds obstacles to one
world rather than drawing a new world at each count. Obstacles 16-20 fill the gaps in to 0.3 m, the
"too cluttered" end of the figure.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field

from sim.presets.base import Preset, PresetParameters
from sim.presets.dense import DENSE_OBSTACLES, dense_world

MAX_OBSTACLES = 20


class DensityParameters(PresetParameters):
    obstacles: int = Field(
        DENSE_OBSTACLES, ge=0, le=MAX_OBSTACLES, description="obstacles of the dense world's nested list (figure 10)"
    )


def world(p: DensityParameters) -> dict[str, Any]:
    return {
        "name": "density",
        "description": "The dense world with 0-20 obstacles, a nested list (paper section 4.5, figure 10).",
        **dense_world(p.obstacles),
    }


PRESET = Preset(
    "density", "the dense world with a chosen number of obstacles (0-20)", 50, world, Parameters=DensityParameters
)
