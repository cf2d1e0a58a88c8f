"""The service's errors: what services raise (never HTTPException), so they read as domain code, and the command
line, which has no HTTP, reports them in its own words. server/error_handlers.py makes each an HTTP answer.

A validation problem is a list of {loc, msg, type}, the shape FastAPI uses for its own 422s, so a client
handles both alike."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pydantic import ValidationError

Loc = tuple[str | int, ...]


class ServiceError(Exception):
    status_code = 500
    headers: dict[str, str] | None = None

    def __init__(self, detail: str) -> None:
        super().__init__(detail)
        self.detail = detail


class NotFound(ServiceError):
    status_code = 404


class Conflict(ServiceError):
    status_code = 409


class LimitExceeded(ServiceError):
    """The server's queue is full; try again when runs have finished."""

    status_code = 429
    headers = {"Retry-After": "60"}


class Unauthorized(ServiceError):
    status_code = 401
    headers = {"WWW-Authenticate": "Bearer"}


class InvalidInput(ServiceError):
    """One or more fields of a request are wrong; each problem names its field and what is allowed."""

    status_code = 422

    def __init__(self, problems: Sequence[dict[str, Any]]) -> None:
        super().__init__("; ".join(f"{'.'.join(map(str, p['loc']))}: {p['msg']}" for p in problems))
        self.problems = list(problems)

    @classmethod
    def at(cls, loc: Loc, msg: str, type_: str = "value_error") -> InvalidInput:
        return cls([{"loc": list(loc), "msg": msg, "type": type_}])

    @classmethod
    def from_pydantic(cls, error: ValidationError, prefix: Loc) -> InvalidInput:
        return cls([problem(e, prefix) for e in error.errors()])


def problem(e: Any, prefix: Loc = ()) -> dict[str, Any]:
    # Only loc, msg and type: `input` may be bytes or huge, and `ctx` may hold exceptions, none of it JSON.
    return {"loc": [*prefix, *e.get("loc", ())], "msg": str(e.get("msg", "invalid")), "type": str(e.get("type"))}
