"""The follow-up's three transfers (Tumer & Knudson, "Efficient State Spaces and Policy Transfer for Robot
Navigation"), each a source world and a target world as the API spells a scenario: train in the source, carry
on in the target, and compare with training in the target from scratch (learners/analysis/transfer.py).

- `obstacles`: more obstacles, the density preset's 5 -> 15 (figure 10's range; 20 is where everything broke
  down in the paper, so 15 is hard but learnable);
- `noise`: more noise, the dense world at 0% -> 10% (sonar, actuators and odometry, figure 14's kind);
- `sensors`: another sensor set and body, the compact robot's 8 sonars -> the Pioneer 3-DX's ring of 16 in the
  dense world: the network never sees a sonar (its inputs are a path's distance and heading), which is what
  lets one network drive both.
"""

from __future__ import annotations

from typing import Any

TRANSFERS: dict[str, dict[str, Any]] = {
    "obstacles": {
        "description": "more obstacles: density 5 -> 15",
        "source": {"preset": "density", "parameters": {"obstacles": 5}},
        "target": {"preset": "density", "parameters": {"obstacles": 15}},
    },
    "noise": {
        "description": "more noise: dense at 0% -> 10%",
        "source": {"preset": "dense"},
        "target": {"preset": "dense", "noise": {"level": 0.1}},
    },
    "sensors": {
        "description": "another sensor set: compact (8 sonars) -> Pioneer 3-DX (16 sonars), dense",
        "source": {"preset": "dense"},
        "target": {"preset": "dense", "platform": "pioneer-3dx"},
    },
}


def transfer_stages(name: str, source_episodes: int, target_episodes: int, fitness: str) -> list[dict[str, Any]]:
    """A preset's two stages, as POST /api/experiments takes them."""
    if name not in TRANSFERS:
        raise ValueError(f"unknown transfer {name!r}; allowed: {', '.join(TRANSFERS)}")
    t = TRANSFERS[name]
    return [
        {"episodes": source_episodes, "scenario": t["source"]},
        {"episodes": target_episodes, "scenario": t["target"], "fitness": fitness},
    ]
