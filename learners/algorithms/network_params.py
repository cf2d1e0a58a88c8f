"""Parameters shared by the learners that drive with the path-quality network."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

from learners.algorithms.base import LearnerParams
from learners.algorithms.mlp import MLPArchitecture


class NetworkParams(LearnerParams):
    hidden: int = Field(10, ge=1, le=64, description="hidden sigmoid units of the 2 -> H -> 1 network")
    distance_scale_m: float = Field(4.0, gt=0, le=20, description="the network sees distance / this, clipped to [0, 1]")
    initial_network: dict[str, Any] | None = Field(
        None,
        description="warm start: a network document (the JSON network file) to start from; its "
        "architecture replaces hidden and distance_scale_m",
    )

    def architecture(self) -> MLPArchitecture:
        return MLPArchitecture(hidden=self.hidden, distance_scale_m=self.distance_scale_m)

    def warm_start(self) -> tuple[MLPArchitecture, np.ndarray] | None:
        """(architecture, params) of the initial network, or None."""
        if self.initial_network is None:
            return None
        # here, not at the top: network_file imports onnx, which a worker only needs for a warm start
        from learners.algorithms.network_file import Network, NetworkFileError

        try:
            return Network.model_validate(self.initial_network).to_mlp()
        except (ValueError, NetworkFileError) as e:
            raise ValueError(f"initial_network: {e}") from None
