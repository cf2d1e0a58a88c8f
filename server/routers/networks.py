"""/api/networks: the converged networks, their provenance, and downloads as JSON, NPZ or ONNX."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Path, Query, Response

from server.deps import SessionDep
from server.schemas.common import INVALID, NOT_FOUND, Page
from server.schemas.experiments import LABEL_PATTERN
from server.schemas.networks import NetworkOut
from server.services import networks as service

router = APIRouter(prefix="/networks", tags=["networks"], responses=INVALID)

NetworkId = Annotated[int, Path(ge=1, le=2**62, description="the network's id")]
# A label's pattern: every learner a filter can match has one, and other text, such as NUL characters, which
# PostgreSQL refuses to compare (a 500 that schemathesis found), is a 422 instead.
LearnerFilter = Annotated[str | None, Query(pattern=LABEL_PATTERN, description="only this learner (label or kind)")]


@router.get("", summary="List networks")
def list_networks(
    session: SessionDep,
    experiment: Annotated[int | None, Query(ge=1, le=2**62, description="only this experiment's")] = None,
    learner: LearnerFilter = None,
    limit: Annotated[int, Query(ge=1, le=500)] = 100,
    offset: Annotated[int, Query(ge=0, le=2**62)] = 0,
) -> Page[NetworkOut]:
    """Newest first: one network per finished run of a learner that uses one (neuro-evolution, policy gradient)."""
    items, total = service.page(session, experiment, learner, limit, offset)
    return Page[NetworkOut](
        items=[NetworkOut(**d) for d in service.describe(session, items)], total=total, limit=limit, offset=offset
    )


@router.get("/{network_id}", summary="One network", responses=NOT_FOUND)
def get_network(network_id: NetworkId, session: SessionDep) -> NetworkOut:
    """Architecture, size, provenance (scenario, platform, learner and its parameters, seed, episodes) and links."""
    return NetworkOut(**service.describe(session, [service.get(session, network_id)])[0])


@router.get(
    "/{network_id}/download",
    summary="Download a network file",
    response_class=Response,
    responses={
        **NOT_FOUND,
        200: {
            "description": "the network file, as an attachment",
            "content": {
                "application/json": {"schema": {"type": "object"}},
                "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
                "application/onnx": {"schema": {"type": "string", "format": "binary"}},
            },
        },
    },
)
def download(
    network_id: NetworkId,
    session: SessionDep,
    fmt: Annotated[Literal["json", "npz", "onnx"], Query(alias="format", description="the file's encoding")] = "json",
) -> Response:
    """The self-describing network file (learners.algorithms.network_file): JSON (exact, readable), NPZ (exact float64
    arrays) or ONNX (float32; takes the raw 360 x 2 state and scales it itself, ready for onnxruntime on a robot).
    """
    content, media_type, filename = service.download(session, service.get(session, network_id), fmt)
    return Response(
        content, media_type=media_type, headers={"Content-Disposition": f'attachment; filename="{filename}"'}
    )
