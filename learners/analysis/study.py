"""A study: a sweep over any setting of an experiment, launched as one unit.

A study is a base experiment (the body of POST /api/experiments, as a JSON object) and one or more axes: a dotted
path into that body and a list of values. Its points are the product of the axes, the last axis varying
fastest, and each point is one experiment: the base with the point's value set at each axis's path.

Paths name what an experiment can set, the way the API's body spells it:

- `episodes`, `runs`, `seed`, `eval_every`, `eval_starts`;
- `scenario.<field>...`: the scenario's fields (`scenario.noise.level`, `scenario.platform`), the preset itself
  (`scenario.preset`) and its parameters (`scenario.parameters.obstacles`);
- `learners.<label>...`: a learner by its label (its kind when it has none), e.g.
  `learners.neuroevolution.params.epsilon`; a label may itself contain dots.

This module only sets values; what a value may be is checked by whoever validates experiments (the service and
the command line share that: server/services/study_checks.py).
"""

from __future__ import annotations

import copy
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

Loc = tuple[str | int, ...]


class PathError(ValueError):
    """A path that does not lead into the base experiment's body."""


@dataclass(frozen=True)
class Axis:
    path: str
    values: tuple[Any, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", tuple(self.values))


def point_count(axes: Sequence[Axis]) -> int:
    return math.prod(len(a.values) for a in axes)


def point_values(axes: Sequence[Axis]) -> list[dict[str, Any]]:
    """Each point's value per axis path, in point order: the product of the axes, the last varying fastest."""
    return [
        dict(zip((a.path for a in axes), combo, strict=True)) for combo in itertools.product(*(a.values for a in axes))
    ]


def point_at(axes: Sequence[Axis], index: int) -> dict[str, Any]:
    """Point `index`'s values without building the whole product (`point_values(axes)[index]`)."""
    out: dict[str, Any] = {}
    for axis in reversed(axes):
        index, j = divmod(index, len(axis.values))
        out[axis.path] = axis.values[j]
    return {a.path: out[a.path] for a in axes}


def learner_label(choice: Mapping[str, Any]) -> str:
    return str(choice.get("label") or choice.get("kind"))


def locate(body: Mapping[str, Any], path: str) -> Loc:
    """Where `path` leads in `body`, as a loc (list indices for learners): ("learners", 0, "params", "epsilon").

    Raises PathError saying what is wrong and what is allowed.
    """
    head, _, rest = path.partition(".")
    if head != "learners":
        return tuple(path.split("."))
    learners = body.get("learners")
    labels = [learner_label(c) for c in learners] if isinstance(learners, list) else []
    if not rest:
        return ("learners",)
    # The longest label that the rest of the path starts with: labels may contain dots.
    matches = [(i, label) for i, label in enumerate(labels) if rest == label or rest.startswith(label + ".")]
    if not matches:
        allowed = ", ".join(f"learners.{label}" for label in labels) or "none"
        raise PathError(f"{path}: no learner is labelled {rest.split('.')[0]!r}; allowed: {allowed}")
    i, label = max(matches, key=lambda m: len(m[1]))
    tail = rest[len(label) + 1 :]
    return ("learners", i, *(tail.split(".") if tail else ()))


def apply(body: Mapping[str, Any], path: str, value: Any) -> dict[str, Any]:
    """A copy of `body` with `value` at `path`; missing objects on the way are made (a scenario change)."""
    out = copy.deepcopy(dict(body))
    loc = locate(out, path)
    node: Any = out
    for depth, key in enumerate(loc[:-1]):
        nxt = node[key] if isinstance(key, int) else node.get(key)
        if nxt is None and not isinstance(key, int):
            nxt = node[key] = {}
        if not isinstance(nxt, dict | list):
            where = ".".join(map(str, path.split(".")[: depth + 1]))
            raise PathError(f"{path}: {where} is a value ({json.dumps(nxt)}), not an object; a path ends there")
        node = nxt
    node[loc[-1]] = copy.deepcopy(value)
    return out


def point_body(base: Mapping[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """The experiment of one point: the base with each axis's value set."""
    body = dict(base)
    for path, value in values.items():
        body = apply(body, path, value)
    return body


def short_path(path: str) -> str:
    """A path as a point's name shows it: `scenario.parameters.obstacles` -> `obstacles`,
    `learners.neuroevolution.params.epsilon` -> `neuroevolution.epsilon`, `scenario.noise.level` -> `noise.level`."""
    parts = path.split(".")
    if parts[0] in ("scenario", "learners") and len(parts) > 1:
        parts = parts[1:]
    return ".".join(p for p in parts if p not in ("parameters", "params")) or path


def format_value(value: Any) -> str:
    text = value if isinstance(value, str) else json.dumps(value, separators=(",", ":"))
    return text if len(text) <= 40 else text[:39] + "…"


def point_name(study_name: str, values: Mapping[str, Any], limit: int = 200) -> str:
    """`density sweep · obstacles=5, epsilon=0.1`, cut to `limit` characters."""
    label = ", ".join(f"{short_path(p)}={format_value(v)}" for p, v in values.items())
    name = f"{study_name} · {label}" if label else study_name
    return name if len(name) <= limit else name[: limit - 1] + "…"
