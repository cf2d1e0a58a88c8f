"""Stages on the command line: `--stage 'episodes=500,preset=density,obstacles=5'` (repeatable, in order) or
`--stages FILE` (a JSON list of stages, as POST /api/experiments takes them), checked as the service checks them.

In `--stage`, `episodes`, `preset` and `fitness` are the stage's own; a key with a dot, or one of the scenario's
fields (`platform`, `noise`, `arena`...), changes the preset's scenario (`noise.level=0.1`,
`platform=pioneer-3dx`); any other key is a parameter of the preset (`obstacles=5`). Values are read as JSON
when they parse (5, 0.1, true), as text otherwise. A preset's parameter wins over a scenario field of its name
(`obstacles=5` is the density preset's count of obstacles, not the scenario's list of them).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from learners.running.stages import RunStage
from server.schemas.experiments import StageChoice
from sim.presets import PRESETS
from sim.scenario import Scenario

OWN = ("episodes", "preset", "fitness")


def parse_stage(text: str, index: int) -> dict[str, Any]:
    """One `--stage` value as the API's stage object (a dict; not checked yet)."""
    stage: dict[str, Any] = {"scenario": {}}
    pairs: list[tuple[str, Any]] = []
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        key, eq, raw = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise ValueError(f"--stage {index + 1} ({text!r}): {item!r} is not KEY=VALUE; e.g. "
                             "'episodes=500,preset=density,obstacles=5'")  # fmt: skip
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw.strip()
        pairs.append((key, value))
    preset = next((v for k, v in pairs if k == "preset"), None)
    own = PRESETS[preset].Parameters.model_fields if isinstance(preset, str) and preset in PRESETS else {}
    for key, value in pairs:
        if key in ("episodes", "fitness"):
            stage[key] = value
        elif key == "preset":
            stage["scenario"]["preset"] = value
        elif key not in own and ("." in key or key in Scenario.model_fields):
            node = stage["scenario"]
            *parents, last = key.split(".")
            for part in parents:
                node = node.setdefault(part, {})
                if not isinstance(node, dict):
                    raise ValueError(f"--stage {index + 1}: {key} sets inside a value")
            node[last] = value
        else:
            stage["scenario"].setdefault("parameters", {})[key] = value
    for needed in ("episodes", "preset"):
        if needed not in stage and needed not in stage["scenario"]:
            raise ValueError(f"--stage {index + 1} ({text!r}) has no {needed}=...; every stage needs episodes and "
                             "a preset, e.g. 'episodes=500,preset=density,obstacles=5'")  # fmt: skip
    return stage


def load_stages_file(path: Path) -> list[dict[str, Any]]:
    try:
        stages = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"--stages {path}: cannot read it as JSON ({e})") from None
    if not isinstance(stages, list) or not stages:
        raise ValueError(f"--stages {path}: expected a JSON list of one or more stages, "
                         '[{"episodes": 500, "scenario": {"preset": "density"}}, ...]')  # fmt: skip
    return stages


def check_stages(stages: list[dict[str, Any]]) -> list[RunStage]:
    """The stages as a run trains them; ValueError naming the stage and field otherwise (the API's checks)."""
    from server.services.scenarios import resolve_scenario  # here: the service's modules, only when used

    out, problems = [], []
    for i, raw in enumerate(stages):
        try:
            # As JSON, the way the API reads it: strict about types, but a path is a value like any other.
            choice = StageChoice.model_validate_json(json.dumps(raw))
        except ValidationError as e:
            problems += [f"stage {i + 1}: {'.'.join(map(str, err['loc']))}: {err['msg']}" for err in e.errors()]
            continue
        if choice.start is not None:
            problems.append(f"stage {i + 1}: start: names networks the service stores; the command line has none "
                            "(a learner's initial_network parameter takes a network document)")  # fmt: skip
        scenario, bad = resolve_scenario(choice.scenario, ("scenario",))
        problems += [f"stage {i + 1}: {'.'.join(map(str, p['loc']))}: {p['msg']}" for p in bad]
        if not bad:
            out.append(RunStage(episodes=choice.episodes, scenario=scenario, fitness=choice.fitness))
    if problems:
        raise ValueError("bad stages:\n  " + "\n  ".join(problems))
    return out
