"""`dense`: 15 obstacles between the starts and the destination, starts on the far edge (section 4.3, figure 8).

The obstacles are the first 15 of one nested list (density-obstacles.json, made by
scripts/make_density_layout.py), which the `density` preset cuts at any count from 0 to 20.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

from sim.presets.base import NoParameters, Preset

DENSE_OBSTACLES = 15
LAYOUT = "density-obstacles.json"


@cache
def _layout() -> tuple[dict[str, Any], ...]:
    text = resources.files(__package__).joinpath(LAYOUT).read_text()
    return tuple(json.loads(text)["obstacles"])


def dense_world(count: int) -> dict[str, Any]:
    """The dense world with the first `count` obstacles of the nested list."""
    # Starts are narrowed to the far edge of the arena so that every path crosses the obstacle field
    # (section 4.3); the heading is still random.
    return {
        "obstacles": [dict(o) for o in _layout()[:count]],
        "destination": {"x": 2.5, "y": 4.55},
        "starts": {"regions": [{"x_min": 0.4, "y_min": 0.3, "x_max": 4.6, "y_max": 0.75}]},
    }


def world(_: NoParameters) -> dict[str, Any]:
    return {
        "name": "dense",
        "description": f"{DENSE_OBSTACLES} obstacles, starts on the far edge, random heading "
        "(paper section 4.3, figure 8).",
        **dense_world(DENSE_OBSTACLES),
    }


PRESET = Preset("dense", "15 obstacles, starts on the far edge, random heading", 30, world)
