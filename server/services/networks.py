"""Converged networks: listing, metadata, and the self-describing files of learners.algorithms.network_file."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
from sqlalchemy import func, or_, select
from sqlalchemy.orm import Session

from learners.algorithms.mlp import MLPArchitecture
from learners.algorithms.network_file import MEDIA_TYPES, Network, Provenance, dumps
from server.db.models import ExperimentRecord, NetworkRecord, RunRecord
from server.errors import NotFound


def page(
    s: Session, experiment_id: int | None, learner: str | None, limit: int, offset: int
) -> tuple[list[NetworkRecord], int]:
    """Newest first; `learner` matches a label or a kind."""
    conditions = []
    if experiment_id is not None:
        conditions.append(NetworkRecord.experiment_id == experiment_id)
    if learner is not None:
        conditions.append(or_(NetworkRecord.learner == learner, NetworkRecord.kind == learner))
    items = s.scalars(
        select(NetworkRecord).where(*conditions).order_by(NetworkRecord.id.desc()).limit(limit).offset(offset)
    ).all()
    total = s.scalar(select(func.count()).select_from(NetworkRecord).where(*conditions)) or 0
    return list(items), total


def get(s: Session, network_id: int) -> NetworkRecord:
    record = s.get(NetworkRecord, network_id)
    if record is None:
        raise NotFound(f"no network {network_id}")
    return record


def describe(s: Session, records: list[NetworkRecord]) -> list[dict[str, Any]]:
    indices = dict(
        s.execute(select(RunRecord.id, RunRecord.run_index).where(RunRecord.id.in_([r.run_id for r in records]))).all()
    )
    return [
        {
            "id": r.id,
            "experiment_id": r.experiment_id,
            "run_id": r.run_id,
            "run_index": indices.get(r.run_id, 0),
            "learner": r.learner,
            "kind": r.kind,
            "architecture": r.architecture,
            "n_params": len(r.params),
            "provenance": r.provenance,
            "created_at": r.created_at,
            "downloads": {fmt: f"/api/networks/{r.id}/download?format={fmt}" for fmt in MEDIA_TYPES},
        }
        for r in records
    ]


def network_file(record: NetworkRecord) -> Network:
    return Network.from_params(
        MLPArchitecture(**record.architecture),
        np.asarray(record.params, dtype=np.float64),
        provenance=Provenance(**record.provenance),
    )


def download(s: Session, record: NetworkRecord, fmt: str) -> tuple[bytes, str, str]:
    """(content, media type, file name) of the network in `fmt`."""
    exp = s.get(ExperimentRecord, record.experiment_id)
    run_index = s.scalar(select(RunRecord.run_index).where(RunRecord.id == record.run_id))
    stem = _slug(exp.name if exp else "experiment")
    filename = f"{stem}-{record.learner}-run{run_index or 0:02d}-network{record.id}.{fmt}"
    return dumps(network_file(record), fmt), MEDIA_TYPES[fmt], filename


def _slug(text: str) -> str:
    # File names travel through headers and shells: keep them to [a-z0-9-].
    slug = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return slug[:60] or "experiment"
