"""What can be run: GET /api/presets, GET /api/learners, GET /api/scenario-schema, GET /api/reproduction; and how a
learner is drawn: GET /api/palette."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from server.schemas.catalog import LearnerOut, PaletteOut, PresetOut, ReproductionItemOut
from server.services import catalog as service

router = APIRouter(tags=["catalog"])


@router.get("/presets", summary="Preset scenarios")
def presets() -> list[PresetOut]:
    """Every preset (the paper's experiments) with its full scenario: every parameter at its default.

    An experiment names a preset and may change any field of its scenario (see POST /api/experiments).
    """
    return service.presets()


@router.get("/learners", summary="Learner kinds")
def learners() -> list[LearnerOut]:
    """Every learner kind with its parameters as a JSON schema: defaults, allowed ranges, descriptions."""
    return service.learners()


@router.get("/palette", summary="The learners' colours")
def palette() -> PaletteOut:
    """The colour each learner kind is drawn in, on the dashboard and in every figure the server and the
    command line write, so a learner looks the same everywhere: a chart's first learner of a kind takes the
    kind's colour, any other the next of `others`."""
    return service.palette()


@router.get("/scenario-schema", summary="The scenario's JSON schema")
def scenario_schema() -> dict[str, Any]:
    """Every field of a scenario, with types, ranges and defaults: what an experiment's scenario may change."""
    return service.scenario_schema()


@router.get("/reproduction", summary="The paper's figures and table as studies")
def reproduction() -> list[ReproductionItemOut]:
    """Every item of `evonav reproduce` (the paper's figures 6-14 and table 1) with the study that trains it at
    the paper's scale, ready to POST to /api/studies (change `base.runs` and `base.episodes` for a smaller one);
    the dashboard's New study page launches them from its "The paper's figures" list."""
    return service.reproduction()
