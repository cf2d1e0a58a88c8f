"""Checking a study before anything is made: every point of it, as POST /api/experiments checks one experiment
(the service and `evonav study` both check with this). The study model (paths, points, names) is
learners/analysis/study.py.

Checks run in this order, and nothing is stored unless all pass:
1. the base experiment alone, as POST /api/experiments would check it (problems under `body.base`);
2. each axis's path: it must lead to something an experiment can set (problems at `body.axes.<i>.path`), and
   no two axes may set the same thing;
3. each value of each axis set into the base alone (problems at `body.axes.<i>.values.<j>`): every problem then
   is that value's doing, wherever in the experiment it shows (a platform too large for the preset's starts);
4. the number of points against this server's limit (server/limits.py);
5. each point, when there are two or more axes: a combination of values that are each fine alone may not be
   (problems at `body.axes`, naming the point and its values).
Experiment checks are memoised by body, so points that share a scenario are checked once.
"""

from __future__ import annotations

import json
import types
import typing
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ValidationError

from learners.algorithms.registry import LEARNERS
from learners.analysis import study as model
from server import limits
from server.errors import InvalidInput
from server.schemas.experiments import ExperimentCreate
from server.schemas.studies import StudyCreate
from server.services import experiments
from server.services.experiments import Prepared
from sim.presets import PRESETS
from sim.scenario import Scenario

Problem = dict[str, Any]
TOP_LEVEL = tuple(f for f in ExperimentCreate.model_fields if f != "name")  # what an axis may start with
NUMBERS = tuple(f for f in TOP_LEVEL if f not in ("scenario", "learners"))


@dataclass(frozen=True)
class Point:
    index: int
    values: dict[str, Any]
    name: str
    prepared: Prepared


@dataclass(frozen=True)
class Resolved:
    """A study that passed every check: its points, each a prepared experiment."""

    name: str
    base: dict[str, Any]
    axes: list[model.Axis]
    points: list[Point]

    @property
    def runs(self) -> int:
        return sum(p.prepared.runs for p in self.points)


def resolve(request: StudyCreate) -> Resolved:
    """Check the whole study (see the module's docstring); raises InvalidInput with every problem found."""
    base = request.base.model_dump(mode="json", exclude_unset=True)
    check = _Checker()
    _, problems = check(base)
    if problems:
        raise InvalidInput([_moved(p, ("body", "base")) for p in problems])
    axes = [model.Axis(a.path, a.values) for a in request.axes]
    locs: list[model.Loc | None] = []
    for i, axis in enumerate(axes):
        loc, problem = _check_path(base, axis.path)
        for j in range(i):
            other = locs[j]
            if problem is None and other is not None and (loc[: len(other)] == other or other[: len(loc)] == loc):
                problem = f"{axis.path}: sets what axis {j} ({axes[j].path}) sets; each axis needs a path of its own"
        locs.append(None if problem else loc)
        if problem:
            problems.append(_problem(("body", "axes", i, "path"), problem))
    for i, axis in enumerate(axes):
        if locs[i] is None:
            continue
        seen: dict[str, int] = {}
        for j, value in enumerate(axis.values):
            key = json.dumps(value, sort_keys=True)
            if key in seen:
                problems.append(
                    _problem(
                        ("body", "axes", i, "values", j), f"{model.format_value(value)} is value {seen[key]} already"
                    )
                )
                continue
            seen[key] = j
            problems += _value_problems(check, base, axis.path, value, ("body", "axes", i, "values", j))
    if problems:
        raise InvalidInput(problems)

    count = model.point_count(axes)
    most = limits.current().study_points
    if count > most:
        longest = max(range(len(axes)), key=lambda i: len(axes[i].values))
        sizes = " x ".join(str(len(a.values)) for a in axes)
        raise InvalidInput.at(
            ("body", "axes", longest, "values"),
            f"the axes make {count} points ({sizes}); this server runs at most {most} points "
            f"per study: shorten this axis ({len(axes[longest].values)} values) or another",
            "too_long",
        )
    points = []
    for index, values in enumerate(model.point_values(axes)):
        body = model.point_body(base, values)
        prepared, bad = check(body)
        if prepared is None:
            label = ", ".join(f"{p}={model.format_value(v)}" for p, v in values.items())
            problems += [
                _problem(("body", "axes"), f"point {index} ({label}): {_placed(body, p['loc'], p['msg'])}") for p in bad
            ]
            continue
        points.append(Point(index, values, model.point_name(request.name, values), prepared))
    if problems:
        raise InvalidInput(problems)
    return Resolved(request.name, base, axes, points)


class _Checker:
    """An experiment body -> (prepared, problems under `body`), memoised by the body's JSON."""

    def __init__(self) -> None:
        self.seen: dict[str, tuple[Prepared | None, list[Problem]]] = {}

    def __call__(self, body: dict[str, Any]) -> tuple[Prepared | None, list[Problem]]:
        body = {**body, "name": body.get("name") or "study point"}
        key = json.dumps(body, sort_keys=True)
        if key not in self.seen:
            self.seen[key] = self._check(body)
        return self.seen[key]

    def _check(self, body: dict[str, Any]) -> tuple[Prepared | None, list[Problem]]:
        try:
            request = ExperimentCreate.model_validate(body)
        except ValidationError as e:
            return None, InvalidInput.from_pydantic(e, ("body",)).problems
        return experiments.prepare(request)


def _value_problems(check: _Checker, base: dict[str, Any], path: str, value: Any, where: model.Loc) -> list[Problem]:
    try:
        body = model.apply(base, path, value)
    except model.PathError as e:
        return [_problem(where, str(e))]
    axis_loc = ["body", *model.locate(base, path)]
    _, problems = check(body)
    # A problem deeper than the path, or elsewhere (the starts a bigger platform no longer fits), says where.
    return [
        {**p, "loc": list(where), "msg": p["msg"] if p["loc"] == axis_loc else _placed(body, p["loc"], p["msg"])}
        for p in problems
    ]


def _placed(body: dict[str, Any], loc: list[Any], msg: str) -> str:
    """`msg` prefixed with where it happened, as a path a user would write (a learner by its label)."""
    loc = loc[1:] if loc[:1] == ["body"] else loc
    parts: list[str] = []
    if len(loc) >= 2 and loc[0] == "learners" and isinstance(loc[1], int):
        learners = body.get("learners") or []
        parts = ["learners", model.learner_label(learners[loc[1]]) if loc[1] < len(learners) else str(loc[1])]
        loc = loc[2:]
    dotted = ".".join(parts + [str(x) for x in loc])
    if not dotted or msg.startswith(dotted + ":"):
        return msg
    parent, _, last = dotted.rpartition(".")
    if parent and msg.startswith(f"{last}: "):  # the message names its field already ("noise: a ramp needs ...")
        return f"{parent}.{msg}"
    return f"{dotted}: {msg}"


def _moved(p: Problem, prefix: model.Loc) -> Problem:
    loc = p["loc"][1:] if p["loc"][:1] == ["body"] else p["loc"]
    return {**p, "loc": [*prefix, *loc]}


def _problem(loc: model.Loc, msg: str, type_: str = "value_error") -> Problem:
    return {"loc": list(loc), "msg": msg, "type": type_}


def _check_path(base: dict[str, Any], path: str) -> tuple[model.Loc, str | None]:
    """Where the path leads in the base, and what is wrong with it (None: it leads to something settable)."""
    try:
        loc = model.locate(base, path)
    except model.PathError as e:
        return (), str(e)
    head, rest = loc[0], loc[1:]
    if head == "name":
        return loc, "name: a point's name is made from the study's name and its values; it cannot be an axis"
    if head not in TOP_LEVEL:
        allowed = "scenario.<field>, learners.<label>.params.<parameter>, " + ", ".join(NUMBERS)
        return loc, f"{path}: an experiment has no field {head!r}; allowed: {allowed}"
    staged = base.get("stages") is not None
    if head == "stages":
        return loc, f"{path}: an axis sets the whole list of stages; a path ends at stages" if rest else None
    if staged and head in ("scenario", "episodes"):
        return loc, (f"{path}: the base experiment is staged, so its scenario and episodes are its stages'; sweep "
                     "`stages` (each value a whole list of stages) instead")  # fmt: skip
    if head in NUMBERS:
        return loc, f"{path}: {head} is a number; a path ends there" if rest else None
    if head == "scenario":
        return loc, _scenario_path(base, rest, path)
    return loc, _learner_path(base, rest, path)


def _scenario_path(base: dict[str, Any], rest: tuple, path: str) -> str | None:
    if not rest:
        return None
    if rest[0] == "preset":
        return f"{path}: the preset is a name; a path ends there" if len(rest) > 1 else None
    if rest[0] == "parameters":
        preset = PRESETS[base["scenario"]["preset"]]
        names = list(preset.Parameters.model_fields)
        if len(rest) == 1:
            return None
        if rest[1] not in names or len(rest) > 2:
            allowed = ", ".join(f"scenario.parameters.{n}" for n in names) or "none"
            return f"{path}: preset {preset.name!r} takes no parameter {'.'.join(rest[1:])!r}; allowed: {allowed}"
        return None
    return _model_path(Scenario, rest, "scenario", hidden={"name", "description"})


def _learner_path(base: dict[str, Any], rest: tuple, path: str) -> str | None:
    if len(rest) == 1:
        return None  # the whole learner: {"kind", "label", "params"}
    choice = base["learners"][rest[0]]
    label = model.learner_label(choice)
    field, deeper = rest[1], rest[2:]
    if field == "label":
        return f"{path}: a learner's label names it at every point of the study; it cannot be an axis"
    if field == "kind":
        return f"{path}: the kind is a name; a path ends there" if deeper else None
    if field != "params":
        allowed = f"learners.{label}.params.<parameter>, learners.{label}.kind"
        return f"{path}: a learner has no field {field!r}; allowed: {allowed}"
    if not deeper:
        return None
    return _model_path(LEARNERS[choice["kind"]].Params, deeper, f"learners.{label}.params")


def _model_path(cls: type[BaseModel], segments: tuple, prefix: str, hidden: set[str] = frozenset()) -> str | None:
    """Walk a pydantic model's fields along `segments`; what is wrong, or None."""
    where = prefix
    for i, seg in enumerate(segments):
        fields = {k: f for k, f in cls.model_fields.items() if k not in hidden}
        if seg not in fields:
            allowed = ", ".join(f"{where}.{k}" for k in fields)
            return f"{where}.{seg}: no such field; allowed: {allowed}"
        where = f"{where}.{seg}"
        inner = _model_in(fields[seg].annotation)
        if i + 1 < len(segments) and inner is None:
            return (
                f"{where}.{'.'.join(map(str, segments[i + 1 :]))}: {where} is a value, not an object; a path ends there"
            )
        cls = inner  # type: ignore[assignment]
        hidden = frozenset()
    return None


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model an annotation holds (through Optional and Annotated), or None."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _model_in(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        models = [m for m in map(_model_in, typing.get_args(annotation)) if m is not None]
        return models[0] if len(models) == 1 else None
    return None
