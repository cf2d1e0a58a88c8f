"""`fence`: an open run-up, then a row of boxes with gaps barely wider than the robot (section 4.2, figure 7)."""

from __future__ import annotations

from typing import Any

from sim.presets.base import NoParameters, Preset

BOX_M = 0.3  # the boxes' side; the gaps between them are 0.5 m, the robot 0.3 m wide
FENCE_Y = 3.0
BOX_X = (0.4, 1.2, 2.0, 2.8, 3.6, 4.4)


def world(_: NoParameters) -> dict[str, Any]:
    return {
        "name": "fence",
        "description": "Open run-up, then a fence of 0.3 m boxes with 0.5 m gaps, barely wider than the 0.3 m robot "
        "(paper section 4.2, figure 7).",
        "obstacles": [{"shape": "square", "x": x, "y": FENCE_Y, "side_m": BOX_M} for x in BOX_X],
        "destination": {"x": 2.5, "y": 4.4},
        "starts": {"regions": [{"x_min": 0.4, "y_min": 0.4, "x_max": 4.6, "y_max": 1.4}]},
    }


PRESET = Preset("fence", "open run-up, then a row of obstacles with robot-wide gaps", 20, world)
