"""GET /api/compare: several experiments' differing settings and final performance (figures 10 and 14)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from server.deps import SessionDep
from server.schemas.common import INVALID, NOT_FOUND
from server.schemas.compare import ComparisonOut
from server.services import compare as service

router = APIRouter(tags=["curves"], responses={**INVALID, **NOT_FOUND})

MAX_COMPARED = 50


@router.get("/compare", summary="Compare experiments")
def compare(
    session: SessionDep,
    experiments: Annotated[
        list[Annotated[int, Query(ge=1, le=2**62)]],
        Query(min_length=1, max_length=MAX_COMPARED, description="experiment ids, e.g. ?experiments=3&experiments=4"),
    ],
) -> ComparisonOut:
    """Each experiment's settings flattened to dotted paths (`noise.level`, `obstacles.count`,
    `learners.neuroevolution.epsilon`), which of them differ between the experiments, and per learner the mean
    and standard deviation over runs of the final performance: what to plot against a parameter that changes
    between experiments, like the paper's figures 10 (obstacle count) and 14 (noise level). Learning curves
    for the same experiments come from /api/experiments/{id}/curves."""
    return ComparisonOut(**service.compare(session, experiments))
