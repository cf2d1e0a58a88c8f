"""The paper's experiments as named scenarios (section 4 and 5; design notes section 4).

Layouts are data files in sim/presets/, checked in, so a preset is the same world on every machine; start
positions are drawn from the episode's seeded generator.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

from sim.scenario import Scenario

DENSE_OBSTACLES = 15
MAX_DENSITY = 20


@cache
def _data(name: str) -> dict[str, Any]:
    text = resources.files("sim").joinpath("presets", f"{name}.json").read_text()
    return json.loads(text)


def _density_obstacles(count: int) -> list[dict[str, Any]]:
    if not 0 <= count <= MAX_DENSITY:
        raise ValueError(f"obstacles: {count} is out of range; allowed: 0 to {MAX_DENSITY}")
    return _data("density-obstacles")["obstacles"][:count]


def _dense_world(count: int) -> dict[str, Any]:
    # Starts are narrowed to the far edge of the arena so that every path crosses the obstacle field
    # (section 4.3); the heading is still random.
    return {
        "obstacles": _density_obstacles(count),
        "destination": {"x": 2.5, "y": 4.55},
        "starts": {"regions": [{"x_min": 0.4, "y_min": 0.3, "x_max": 4.6, "y_max": 0.75}]},
    }


def no_obstacles() -> dict[str, Any]:
    return dict(_data("no-obstacles"))


def fence() -> dict[str, Any]:
    return dict(_data("fence"))


def dense() -> dict[str, Any]:
    return {
        "name": "dense",
        "description": f"{DENSE_OBSTACLES} obstacles, starts on the far edge, random heading "
        "(paper section 4.3, figure 8).",
        **_dense_world(DENSE_OBSTACLES),
    }


def dense_noise() -> dict[str, Any]:
    return {
        **dense(),
        "name": "dense-noise",
        "description": "dense with 5% sensor and actuator noise, ramped to 10% over episodes 900-1100 "
        "(paper section 4.6, figure 12).",
        "noise": {
            "kind": "ramp",
            "level": 0.05,
            "ramp_to": 0.10,
            "ramp_start": 900,
            "ramp_end": 1100,
        },
    }


def density(obstacles: int = DENSE_OBSTACLES) -> dict[str, Any]:
    return {
        "name": "density",
        "description": "The dense world with 0-20 obstacles, a nested list (paper section 4.5, figure 10).",
        **_dense_world(obstacles),
    }


def lab() -> dict[str, Any]:
    return dict(_data("lab"))


@dataclass(frozen=True)
class Preset:
    name: str
    summary: str
    build: Callable[..., dict[str, Any]]
    parameters: tuple[str, ...] = ()


PRESETS: dict[str, Preset] = {
    p.name: p
    for p in (
        Preset("no-obstacles", "open arena, wide start region, one destination", no_obstacles),
        Preset("fence", "open run-up, then a row of obstacles with robot-wide gaps", fence),
        Preset("dense", "15 obstacles, starts on the far edge, random heading", dense),
        Preset("dense-noise", "dense with 5% noise ramped to 10% over episodes 900-1100", dense_noise),
        Preset("density", "the dense world with a chosen number of obstacles (0-20)", density, ("obstacles",)),
        Preset("lab", "lab room, 14-inch boxes, starts A-E, Pioneer 3-DX (table 1)", lab),
    )
}


def _merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Deep-merge `overrides` into `base` (dicts merge, everything else replaces)."""
    out = dict(base)
    for k, v in overrides.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def preset_dict(name: str, **parameters: Any) -> dict[str, Any]:
    try:
        p = PRESETS[name]
    except KeyError:
        allowed = ", ".join(PRESETS)
        raise ValueError(f"unknown preset {name!r}; allowed: {allowed}") from None
    unknown = set(parameters) - set(p.parameters)
    if unknown:
        allowed = ", ".join(p.parameters) or "none"
        raise ValueError(f"preset {name!r} takes no parameter {sorted(unknown)}; allowed: {allowed}")
    return p.build(**parameters)


def load_preset(name: str, overrides: dict[str, Any] | None = None, **parameters: Any) -> Scenario:
    """A preset as a validated Scenario, with `overrides` deep-merged over its fields first."""
    data = preset_dict(name, **parameters)
    if overrides:
        data = _merge(data, overrides)
    return Scenario.model_validate(data)
