"""`fence`: an open run-up, then a row of boxes with gaps barely wider than the robot (section 4.2, figure 7).

The paper does not give the gaps' width. Its parameter, `gap_width_m`, is 0.5 m by default (1.7 robot widths): at
0.4 m even the rule-based navigator stays stuck behind the fence in most episodes with the paper's 45-degree
sonar cones (docs/results.md has the measurements).
"""

from __future__ import annotations

from typing import Any

from pydantic import Field

from sim.presets.base import Preset, PresetParameters

BOX_M = 0.3  # the boxes' side; the robot is 0.3 m wide
FENCE_Y = 3.0
CENTRE_X = 2.4  # the row is symmetric about this x: the destination (2.5) lies just off a gap's middle
ARENA_M = 5.0


class FenceParameters(PresetParameters):
    gap_width_m: float = Field(
        0.5, ge=0.3, le=2.0, description="the width of the gaps between the fence's boxes, metres"
    )


def box_centres(gap_width_m: float) -> list[float]:
    """Box centres along the fence: half a spacing either side of CENTRE_X, then every spacing, inside the arena."""
    spacing = BOX_M + gap_width_m
    out = []
    for k in range(-20, 20):
        x = round(CENTRE_X + (k + 0.5) * spacing, 6)
        if BOX_M / 2 <= x <= ARENA_M - BOX_M / 2:
            out.append(x)
    return out


def world(p: FenceParameters) -> dict[str, Any]:
    return {
        "name": "fence",
        "description": f"Open run-up, then a fence of 0.3 m boxes with {p.gap_width_m:g} m gaps, barely wider than the "
        "0.3 m robot (paper section 4.2, figure 7).",
        "obstacles": [{"shape": "square", "x": x, "y": FENCE_Y, "side_m": BOX_M} for x in box_centres(p.gap_width_m)],
        "destination": {"x": 2.5, "y": 4.4},
        "starts": {"regions": [{"x_min": 0.4, "y_min": 0.4, "x_max": 4.6, "y_max": 1.4}]},
    }


PRESET = Preset(
    "fence", "open run-up, then a row of obstacles with robot-wide gaps", 20, world, Parameters=FenceParameters
)
