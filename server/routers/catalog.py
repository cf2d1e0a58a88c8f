"""What can be run: GET /api/presets, GET /api/learners, GET /api/scenario-schema."""

from __future__ import annotations

from functools import cache
from typing import Any

from fastapi import APIRouter

from learners.registry import describe_learners
from learners.reproduction.findings import FINDINGS
from learners.reproduction.items import ITEMS, PAPER_EPISODES, PAPER_RUNS
from server.schemas.catalog import LearnerOut, PresetOut, ReproductionItemOut
from sim.platform import PLATFORMS
from sim.presets import PRESETS, load_preset
from sim.scenario import Scenario

router = APIRouter(tags=["catalog"])


@cache
def _presets() -> list[PresetOut]:
    # A preset's parameters, as its parameter model's JSON schema, so a client can check them before it posts.
    return [
        PresetOut(
            name=p.name,
            summary=p.summary,
            parameters=list(p.Parameters.model_fields),
            parameter_schema=p.Parameters.schema_of(),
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


@cache
def _reproduction() -> list[ReproductionItemOut]:
    return [
        ReproductionItemOut(
            name=name,
            title=item.title,
            study=item.study(PAPER_RUNS, PAPER_EPISODES, 0),
            source=item.source,
            findings=[f.id for f in FINDINGS if name in f.items],
        )
        for name, item in ITEMS.items()
    ]


@router.get("/reproduction", summary="The paper's figures and table as studies")
def reproduction() -> list[ReproductionItemOut]:
    """Every item of `evonav reproduce` (the paper's figures 6-14 and table 1) with the study that trains it at
    the paper's scale, ready to POST to /api/studies (change `base.runs` and `base.episodes` for a smaller one);
    the dashboard's New study page launches them from its "The paper's figures" list."""
    return _reproduction()
