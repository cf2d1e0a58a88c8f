"""What one request may ask of this machine, in one place: the size of its body, and the episodes, runs and study
points this server allows (EVONAV_MAX_*).

The episode and run limits are a request model's field constraints (`AtMost`), so that a 422 lists a field over
its limit with every other problem of the body, and the OpenAPI document (which the dashboard's form reads)
says what this server accepts. One model class serves every app in a process: the field reads the limits bound
for the request being served (`BindLimits`) and for the document being made (`bound`). Outside both, as on the
command line, the limits are the most the settings allow.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import GetCoreSchemaHandler, GetJsonSchemaHandler
from pydantic_core import PydanticCustomError, core_schema
from starlette.exceptions import HTTPException
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.settings import Settings


@dataclass(frozen=True)
class Limits:
    episodes: int  # per run (a staged run's stages together)
    runs: int  # per learner of one experiment
    study_points: int  # experiments of one study

    @classmethod
    def of(cls, settings: Settings) -> Limits:
        return cls(settings.max_episodes, settings.max_runs, settings.max_study_points)


def _most(field: str) -> int:
    return next(m.le for m in Settings.model_fields[field].metadata if getattr(m, "le", None) is not None)


CEILING = Limits(_most("max_episodes"), _most("max_runs"), _most("max_study_points"))
_bound: ContextVar[Limits] = ContextVar("evonav_limits", default=CEILING)


def current() -> Limits:
    """The limits of the server whose request (or document) is being served; the ceiling outside one."""
    return _bound.get()


@contextmanager
def bound(limits: Limits) -> Iterator[None]:
    token = _bound.set(limits)
    try:
        yield
    finally:
        _bound.reset(token)


@dataclass(frozen=True)
class AtMost:
    """An integer field held to one of the bound limits: `Annotated[int, Field(ge=1), AtMost("runs")]`. Over it
    is the error pydantic's own `le` gives, and the field's JSON schema has the limit as its maximum."""

    limit: Literal["episodes", "runs"]

    def most(self) -> int:
        return getattr(current(), self.limit)

    def check(self, value: int) -> int:
        most = self.most()
        if value > most:
            raise PydanticCustomError("less_than_equal", "Input should be less than or equal to {le}", {"le": most})
        return value

    def __get_pydantic_core_schema__(self, source: Any, handler: GetCoreSchemaHandler) -> core_schema.CoreSchema:
        return core_schema.no_info_after_validator_function(self.check, handler(source))

    def __get_pydantic_json_schema__(
        self, schema: core_schema.CoreSchema, handler: GetJsonSchemaHandler
    ) -> dict[str, Any]:
        return {**handler(schema), "maximum": self.most()}


def described(text: Callable[[Limits], str], **extra: Any) -> Callable[[dict[str, Any]], None]:
    """A model's `json_schema_extra` that describes it with the bound limits (and adds `extra`)."""

    def describe(schema: dict[str, Any]) -> None:
        schema.update(extra, description=text(current()))

    return describe


class BindLimits:
    """Binds this server's limits for each request it serves (every app of a process has its own)."""

    def __init__(self, app: ASGIApp, limits: Limits) -> None:
        self.app = app
        self.limits = limits

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        with bound(self.limits):
            await self.app(scope, receive, send)


class RequestSizeLimit:
    """A cap on request bodies: larger ones get 413 before any handler reads them (or as soon as they grow past
    it)."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    def too_large(self, size: int | str) -> str:
        return f"the request body is too large ({size} bytes); this server accepts at most {self.max_bytes}"

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope["headers"]).get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.max_bytes):
            response = JSONResponse({"detail": self.too_large(declared.decode("latin-1"))}, status_code=413)
            await response(scope, receive, send)
            return
        received = 0

        async def limited_receive() -> Message:
            # A body sent without a length (chunked) is counted as it arrives. The exception reaches the app's
            # exception handlers, which answer with the usual {"detail": ...}.
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    raise HTTPException(413, self.too_large(f"more than {self.max_bytes}"))
            return message

        await self.app(scope, limited_receive, send)
