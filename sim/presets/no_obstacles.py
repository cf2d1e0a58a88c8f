"""`no-obstacles`: an open arena, driven from a wide start region to one destination (section 4.1, figure 6)."""

from __future__ import annotations

from typing import Any

from sim.presets.base import NoParameters, Preset


def world(_: NoParameters) -> dict[str, Any]:
    return {
        "name": "no-obstacles",
        "description": "Open arena: drive to the destination from a wide start region (paper section 4.1, figure 6).",
        "destination": {"x": 2.5, "y": 4.25},
        "starts": {"regions": [{"x_min": 0.4, "y_min": 0.4, "x_max": 4.6, "y_max": 2.2}]},
    }


PRESET = Preset("no-obstacles", "open arena, wide start region, one destination", 10, world)
