"""POST /api/scenario-preview: the full scenario a preset, its parameters and changes make, without running it."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from server.schemas.common import INVALID, error
from server.schemas.experiments import ScenarioChoice
from server.services import scenarios as service

router = APIRouter(tags=["catalog"], responses=INVALID)


@router.post(
    "/scenario-preview",
    summary="Preview a scenario",
    responses={400: error("the body is not readable JSON"), 413: error("the request body is too large")},
)
def scenario_preview(choice: ScenarioChoice) -> dict[str, Any]:
    """The scenario an experiment with this `scenario` would run (every field, defaults included), checked
    exactly as POST /api/experiments checks it: the same 422s, with `loc` under `body` instead of
    `body.scenario`. The launch form uses it to show a parameterised preset's world (density with 10 obstacles)."""
    return service.preview(choice)
