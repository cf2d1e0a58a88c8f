"""What can be run: GET /api/presets, GET /api/learners, GET /api/scenario-schema."""

from __future__ import annotations

from functools import cache
from typing import Any

from fastapi import APIRouter

from learners.registry import describe_learners
from server.schemas.catalog import LearnerOut, PresetOut
from sim.platform import PLATFORMS
from sim.presets import DENSE_OBSTACLES, MAX_DENSITY, PRESETS, load_preset
from sim.scenario import Scenario

router = APIRouter(tags=["catalog"])

# The presets' own parameters, as JSON schema, so a client can check them before it posts (sim/presets.py).
PRESET_PARAMETERS: dict[str, dict[str, Any]] = {
    "obstacles": {
        "type": "integer",
        "minimum": 0,
        "maximum": MAX_DENSITY,
        "default": DENSE_OBSTACLES,
        "description": "obstacles of the dense world's nested list (figure 10)",
    },
}


def _parameter_schema(names: tuple[str, ...]) -> dict[str, Any]:
    properties = {n: PRESET_PARAMETERS.get(n, {"type": "integer"}) for n in names}
    return {"type": "object", "properties": properties, "additionalProperties": False}


@cache
def _presets() -> list[PresetOut]:
    return [
        PresetOut(
            name=p.name,
            summary=p.summary,
            parameters=list(p.parameters),
            parameter_schema=_parameter_schema(p.parameters),
            scenario=load_preset(p.name).model_dump(mode="json"),
        )
        for p in PRESETS.values()
    ]


@router.get("/presets", summary="Preset scenarios")
def presets() -> list[PresetOut]:
    """Every preset (the paper's experiments) with its full scenario: every parameter at its default.

    An experiment names a preset and may change any field of its scenario (see POST /api/experiments).
    """
    return _presets()


@router.get("/learners", summary="Learner kinds")
def learners() -> list[LearnerOut]:
    """Every learner kind with its parameters as a JSON schema: defaults, allowed ranges, descriptions."""
    return [LearnerOut(**d) for d in describe_learners()]


@router.get("/scenario-schema", summary="The scenario's JSON schema")
def scenario_schema() -> dict[str, Any]:
    """Every field of a scenario, with types, ranges and defaults: what an experiment's scenario may change."""
    schema = Scenario.model_json_schema()
    # The model checks the platform's name in its validator; the schema names the choices too.
    schema["properties"]["platform"]["enum"] = list(PLATFORMS)
    return schema
