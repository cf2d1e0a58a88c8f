"""Shapes every resource shares: error bodies and pages."""

from __future__ import annotations

from typing import Generic, TypeVar

from pydantic import BaseModel, Field

T = TypeVar("T")


class ErrorBody(BaseModel):
    detail: str = Field(description="what went wrong, in words")


class FieldProblem(BaseModel):
    loc: list[str | int] = Field(description="where: e.g. ['body', 'learners', 0, 'params', 'epsilon']")
    msg: str = Field(description="what is wrong and what is allowed")
    type: str


class ValidationErrorBody(BaseModel):
    detail: list[FieldProblem]


class Page(BaseModel, Generic[T]):  # noqa: UP046 - the PEP 695 form needs Python 3.12
    items: list[T]
    total: int = Field(description="items matching, over all pages")
    limit: int
    offset: int


def error(description: str, model: type[BaseModel] = ErrorBody) -> dict:
    return {"model": model, "description": description}


NOT_FOUND = {404: error("no such resource")}
# What a request with a body may get before any field is read.
WRITE_ERRORS: dict[int | str, dict] = {
    400: error("the body is not readable JSON"),
    413: error("the request body is larger than this server accepts"),
}
# Documented on the operations that change something only when the server has a token (server/app.py).
UNAUTHORIZED: dict[int | str, dict] = {401: error("this server has a token: send 'Authorization: Bearer <token>'")}
INVALID = {422: error("a field is invalid; each problem names its field and what is allowed", ValidationErrorBody)}

# The `warnings` of an answer whose intervals may rest on few runs (learners/analysis/statistics.py FEW_RUNS).
SMALL_SAMPLES = "each interval here that rests on fewer than 3 runs, and why it says little, in words"
