"""Converged networks: metadata, provenance, and where to download each encoding."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import BaseModel, Field


class ArchitectureOut(BaseModel):
    hidden: int = Field(description="hidden units (2 -> hidden sigmoid -> 1 sigmoid)")
    distance_scale_m: float = Field(description="the distance input is divided by this, then clipped to [0, 1]")


class NetworkOut(BaseModel):
    id: int
    experiment_id: int
    run_id: int
    run_index: int
    learner: str
    kind: str
    architecture: ArchitectureOut
    n_params: int
    provenance: dict[str, Any] = Field(description="scenario, platform, learner and parameters, seed, episodes")
    created_at: datetime
    downloads: dict[str, str] = Field(description="format -> URL (json, npz, onnx)")
