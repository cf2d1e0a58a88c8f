"""The paper's experiments as named scenarios (sections 4 and 5; design notes section 4), one module each.

Every preset is defined the same way: a module of this package with a `PRESET` (`Preset`: its name, a one-line
summary, where it is listed, its parameter model and the function that builds its world from them). The
registry finds them here, so adding a preset, with or without parameters, is its own file (and its test):
the API's presets and their JSON schema, the command line's flags, the live view's paths and the launch form
all derive from the parameter model (base.py).

Layouts are data checked in with the code, so a preset is the same world on every machine; start positions
are drawn from the episode's seeded generator.
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import Any

from sim.presets.base import NoParameters, Preset, PresetParameterError, PresetParameters
from sim.scenario import Scenario

__all__ = [
    "PRESETS",
    "NoParameters",
    "Preset",
    "PresetParameterError",
    "PresetParameters",
    "get_preset",
    "load_preset",
    "preset_dict",
    "preset_parameters",
]


def _discover() -> dict[str, Preset]:
    found: list[Preset] = []
    for module in pkgutil.iter_modules(__path__):
        preset = getattr(importlib.import_module(f"{__name__}.{module.name}"), "PRESET", None)
        if isinstance(preset, Preset):
            found.append(preset)
    found.sort(key=lambda p: (p.order, p.name))
    names = [p.name for p in found]
    if len(set(names)) != len(names):
        raise RuntimeError(f"two presets share a name: {sorted(names)}")
    return {p.name: p for p in found}


PRESETS: dict[str, Preset] = _discover()


def get_preset(name: str) -> Preset:
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; allowed: {', '.join(PRESETS)}") from None


def preset_parameters() -> dict[str, list[Preset]]:
    """Every preset parameter's name, with the presets that take it (in the presets' order)."""
    names: dict[str, list[Preset]] = {}
    for p in PRESETS.values():
        for name in p.Parameters.model_fields:
            names.setdefault(name, []).append(p)
    return names


def _merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Deep-merge `overrides` into `base` (dicts merge, everything else replaces)."""
    out = dict(base)
    for k, v in overrides.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def preset_dict(name: str, *, strict: bool = False, **parameters: Any) -> dict[str, Any]:
    """The scenario fields of a preset with these parameters (PresetParameterError, a ValueError, if bad)."""
    preset = get_preset(name)
    return preset.world(preset.parameters(parameters, strict=strict))


def load_preset(
    name: str, overrides: dict[str, Any] | None = None, *, strict: bool = False, **parameters: Any
) -> Scenario:
    """A preset as a validated Scenario, with `overrides` deep-merged over its fields first.

    `parameters` are the preset's own (e.g. obstacles=10 for density); `strict` takes them only as their
    exact types (JSON from the API), otherwise "10" reads as 10 (a path, a command-line flag).
    """
    data = preset_dict(name, strict=strict, **parameters)
    if overrides:
        data = _merge(data, overrides)
    return Scenario.model_validate(data)
