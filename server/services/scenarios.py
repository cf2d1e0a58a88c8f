"""A scenario as a request chooses it (a preset, its parameters and changes) made whole, or the problems with it,
each located where the request said it: for an experiment, each of its stages, the scenario preview and the
command line's stages alike."""

from __future__ import annotations

import re
from typing import Any

from pydantic import ValidationError

from server.errors import InvalidInput
from server.schemas.experiments import ScenarioChoice
from sim.presets import PresetParameterError, load_preset

_FIELD_PREFIX = re.compile(r"^(?:Value error, )?(?P<path>[a-z_][a-z0-9_]*(?:\.[a-z0-9_]+)*): (?P<msg>.+)$", re.DOTALL)


def _located(problems: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Move a field named at the start of a message ("destination: outside the arena") into its loc.

    The scenario's cross-field checks and the presets name the field they reject that way; a client that
    highlights fields by `loc` should find it there.
    """
    for p in problems:
        match = _FIELD_PREFIX.match(p["msg"])
        if match:
            path = [int(part) if part.isdigit() else part for part in match["path"].split(".")]
            if p["loc"][-len(path) :] != path:  # a model's own check is located at the model already
                p["loc"] = [*p["loc"], *path]
            p["msg"] = f"{match['path']}: {match['msg']}"
    return problems


def resolve_scenario(
    choice: ScenarioChoice, where: tuple[str, ...] = ("body", "scenario")
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The full scenario of a preset, its parameters and changes; or the problems, located under `where`."""
    try:
        scenario = load_preset(choice.preset, choice.model_extra or None, strict=True, **choice.parameters)
    except ValidationError as e:
        return {}, _located(InvalidInput.from_pydantic(e, where).problems)
    except PresetParameterError as e:  # a preset parameter unknown or out of range
        problems = []
        for name, msg in e.problems:
            at = (*where, "parameters") if name is None else (*where, "parameters", name)
            problems += InvalidInput.at(at, msg if name is None else f"{name}: {msg}").problems
        return {}, problems
    return scenario.model_dump(mode="json"), []


def preview(choice: ScenarioChoice) -> dict[str, Any]:
    """The full scenario `choice` makes, as a posted body by itself; InvalidInput with its problems under `body`."""
    scenario, problems = resolve_scenario(choice, ("body",))
    if problems:
        raise InvalidInput(problems)
    return scenario
