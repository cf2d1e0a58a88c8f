"""What a preset is: a name, a summary, a parameter model, and the world those parameters make.

The parameter model is a pydantic model, as a learner's parameters are (learners/algorithms/base.py): its fields' types,
defaults, bounds and descriptions are the single source of what a preset takes. From it come the JSON schema
of GET /api/presets (which the launch form draws), the command line's flags, the live view's paths and the
REST replay's query, and the one error message every one of them gives for a bad value.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError


class PresetParameters(BaseModel):
    """A preset's own parameters; subclass with one field per parameter (a default, bounds, a description)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @classmethod
    def schema_of(cls) -> dict[str, Any]:
        """The JSON schema of the parameters: type, bounds, default and description per field (no titles)."""
        schema = cls.model_json_schema()
        properties = {name: {k: v for k, v in p.items() if k != "title"} for name, p in schema["properties"].items()}
        return {"type": "object", "properties": properties, "additionalProperties": False}

    @classmethod
    def allowed(cls, name: str) -> str:
        """The values parameter `name` takes, in words: '0 to 20', 'true or false', 'a, b'."""
        p = cls.schema_of()["properties"][name]
        if "enum" in p:
            return ", ".join(map(str, p["enum"]))
        if p.get("type") == "boolean":
            return "true or false"
        low, high = p.get("minimum", p.get("exclusiveMinimum")), p.get("maximum", p.get("exclusiveMaximum"))
        if low is not None and high is not None:
            return f"{low} to {high}"
        if low is not None:
            return f"at least {low}"
        if high is not None:
            return f"at most {high}"
        return "any"

    @classmethod
    def describe(cls, name: str) -> str:
        """Parameter `name` in words: 'an integer from 0 to 20', 'a number of at least 0'."""
        p = cls.schema_of()["properties"][name]
        what = {"integer": "an integer", "number": "a number", "string": "text", "boolean": "true or false"}
        kind = what.get(p.get("type", ""), "a value")
        allowed = cls.allowed(name)
        if "enum" in p or p.get("type") == "boolean":
            return f"one of {allowed}"
        if allowed == "any":
            return kind
        return f"{kind} from {allowed}" if " to " in allowed else f"{kind} of {allowed}"


class NoParameters(PresetParameters):
    """A preset without parameters."""


class PresetParameterError(ValueError):
    """Bad parameters for a preset: `problems` pairs each offending parameter (None: the set of names) with
    what is wrong and what is allowed; str() says it all in one line."""

    def __init__(self, problems: list[tuple[str | None, str]]) -> None:
        self.problems = problems
        super().__init__("; ".join(msg if name is None else f"{name}: {msg}" for name, msg in problems))


@dataclass(frozen=True)
class Preset:
    name: str
    summary: str
    order: int  # where it is listed (the paper's order)
    build: Callable[[Any], dict[str, Any]]  # the scenario's fields from an instance of Parameters
    Parameters: type[PresetParameters] = NoParameters

    def parameters(self, given: dict[str, Any], *, strict: bool = False) -> PresetParameters:
        """`given` checked against the parameter model; PresetParameterError naming each bad one."""
        fields = self.Parameters.model_fields
        unknown = sorted(set(given) - set(fields))
        if unknown:
            allowed = ", ".join(fields) or "none"
            raise PresetParameterError(
                [(None, f"preset {self.name!r} takes no parameter {unknown}; allowed: {allowed}")]
            )
        try:
            return self.Parameters.model_validate(given, strict=strict)
        except ValidationError as e:
            problems = []
            for err in e.errors():
                name = str(err["loc"][0])
                allowed = self.Parameters.allowed(name)
                problems.append(
                    (name, f"{given.get(name)!r} is not {self.Parameters.describe(name)}; allowed: {allowed}")
                )
            raise PresetParameterError(problems) from None

    def world(self, parameters: PresetParameters) -> dict[str, Any]:
        """The scenario's fields (name and description included) for these parameters."""
        return self.build(parameters)
