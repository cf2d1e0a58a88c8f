"""What can be run, as the API lists it: the presets, the learner kinds, the scenario's JSON schema and the
paper's figures as studies."""

from __future__ import annotations

from functools import cache
from typing import Any

from learners.algorithms.registry import describe_learners
from learners.analysis.palette import LEARNER_COLOURS, OTHER_COLOURS
from learners.analysis.reproduction.findings import FINDINGS
from learners.analysis.reproduction.items import ITEMS, PAPER_EPISODES, PAPER_RUNS
from server.schemas.catalog import LearnerOut, PaletteOut, PresetOut, ReproductionItemOut
from sim.platform import PLATFORMS
from sim.presets import PRESETS, load_preset
from sim.scenario import Scenario


@cache
def presets() -> list[PresetOut]:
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


def learners() -> list[LearnerOut]:
    return [LearnerOut(**d) for d in describe_learners()]


def palette() -> PaletteOut:
    return PaletteOut(kinds=LEARNER_COLOURS, others=list(OTHER_COLOURS))


def scenario_schema() -> dict[str, Any]:
    schema = Scenario.model_json_schema()
    # The model checks the platform's name in its validator; the schema names the choices too.
    schema["properties"]["platform"]["enum"] = list(PLATFORMS)
    return schema


@cache
def reproduction() -> list[ReproductionItemOut]:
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
