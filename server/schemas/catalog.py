"""What can be run: the presets (scenarios of the paper's experiments) and the learner kinds."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field


class PresetOut(BaseModel):
    name: str
    summary: str
    parameters: list[str] = Field(description="preset parameters, given as scenario.parameters (e.g. obstacles)")
    parameter_schema: dict[str, Any] = Field(description="JSON schema of the preset's parameters: ranges, defaults")
    scenario: dict[str, Any] = Field(description="the full scenario with every default (see /api/scenario-schema)")


class LearnerOut(BaseModel):
    kind: str
    summary: str
    uses_network: bool = Field(description="whether runs of this learner produce a downloadable network")
    parameters: dict[str, Any] = Field(description="JSON schema of the parameters: defaults, ranges, descriptions")


class PaletteOut(BaseModel):
    kinds: dict[str, str] = Field(description="each learner kind's colour (#rrggbb)")
    others: list[str] = Field(
        description="for a second learner of one kind in a chart, or an unknown kind: the next of these, in order"
    )


class HealthOut(BaseModel):
    status: str = Field(description="'ok' when the database answers and writes and the supervisor runs, or 'degraded'")
    version: str
    database: str = Field(
        description="'ok', or why not in a word or two: 'disk full', 'read-only', 'locked', 'unreachable', 'gone'"
    )
    problem: str | None = Field(None, description="what is wrong, in words (none when all is well)")
    supervisor: bool
    workers: int
    runs_running: int | None = Field(description="none when the database cannot be read")
    runs_queued: int | None = Field(description="none when the database cannot be read")


class ReproductionItemOut(BaseModel):
    """One of the paper's figures or tables as `evonav reproduce` runs it."""

    name: str = Field(description="the item, as `evonav reproduce --only` names it (fig6 ... fig14, table1)")
    title: str = Field(description="what the paper's figure or table shows")
    study: dict[str, Any] | None = Field(
        description="the body of POST /api/studies that trains it at the paper's scale (40 runs x 2000 "
        "episodes); null for an item drawn from another's runs"
    )
    source: str | None = Field(description="the item whose runs it reads, when it trains none of its own")
    findings: list[str] = Field(description="the ids of the paper's findings judged from it (docs/results.md)")
