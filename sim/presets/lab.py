"""`lab`: a lab-like room with 14-inch boxes, starts A-E, driven by the Pioneer 3-DX (section 5, table 1)."""

from __future__ import annotations

from typing import Any

from sim.presets.base import NoParameters, Preset

BOX_M = 0.3556  # 14 inches
BOXES = ((2.3, 1.4), (2.3, 4.6), (3.4, 3.0), (4.5, 1.9), (4.5, 4.1), (5.4, 3.0), (3.4, 0.6), (3.4, 5.4))
STARTS = {"A": (0.7, 0.8), "B": (0.7, 3.0), "C": (0.7, 5.2), "D": (1.6, 2.0), "E": (1.6, 4.0)}


def world(_: NoParameters) -> dict[str, Any]:
    return {
        "name": "lab",
        "description": "A lab-like room with 14-inch boxes, starts A-E, driven by the Pioneer 3-DX (paper section 5, "
        "figure 15, table 1).",
        "arena": {"width_m": 7.0, "height_m": 6.0},
        "obstacles": [{"shape": "square", "x": x, "y": y, "side_m": BOX_M} for x, y in BOXES],
        "destination": {"x": 6.4, "y": 3.0},
        "goal_radius_m": 0.3,
        "starts": {"poses": [{"label": k, "x": x, "y": y} for k, (x, y) in STARTS.items()]},
        "platform": "pioneer-3dx",
    }


PRESET = Preset("lab", "lab room, 14-inch boxes, starts A-E, Pioneer 3-DX (table 1)", 60, world)
