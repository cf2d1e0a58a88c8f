"""`dense-noise`: the dense world with 5% sensor and actuator noise, ramped to 10% (section 4.6, figure 12)."""

from __future__ import annotations

from typing import Any

from sim.presets import dense
from sim.presets.base import NoParameters, Preset


def world(_: NoParameters) -> dict[str, Any]:
    return {
        **dense.world(NoParameters()),
        "name": "dense-noise",
        "description": "dense with 5% sensor and actuator noise, ramped to 10% over episodes 900-1100 "
        "(paper section 4.6, figure 12).",
        "noise": {"kind": "ramp", "level": 0.05, "ramp_to": 0.10, "ramp_start": 900, "ramp_end": 1100},
    }


PRESET = Preset("dense-noise", "dense with 5% noise ramped to 10% over episodes 900-1100", 40, world)
