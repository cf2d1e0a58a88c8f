"""How each error becomes an HTTP answer, in one place: always {"detail": ...}. A service's error
(server/errors.py) keeps its status; FastAPI's own 422s keep their {loc, msg, type} problems; a failing database
is a 503 saying why; anything unexpected a logged 500 with no internals in the body."""

from __future__ import annotations

import logging
import re

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import DBAPIError, OperationalError
from starlette.exceptions import HTTPException as StarletteHTTPException

from server.db import write_health
from server.db.lock import DatabaseLost
from server.errors import InvalidInput, ServiceError, problem

log = logging.getLogger(__name__)


def _allowed_methods(request: Request) -> set[str]:
    """The methods the OpenAPI document lists for the request's path: what the resource supports."""
    app = request.app
    if getattr(app.state, "path_methods", None) is None:
        app.state.path_methods = [
            # The API's paths are plain [a-z/_-] with {parameters}: no other character needs escaping.
            (re.compile("^" + re.sub(r"\{[^/]+\}", "[^/]+", path) + "$"), {m.upper() for m in ops})
            for path, ops in app.openapi()["paths"].items()
        ]
    for pattern, methods in app.state.path_methods:
        if pattern.match(request.url.path):
            return methods
    return set()


def install(app: FastAPI) -> None:
    @app.exception_handler(ServiceError)
    async def _service_error(_request: Request, exc: ServiceError) -> JSONResponse:
        if isinstance(exc, InvalidInput):
            return JSONResponse({"detail": exc.problems}, status_code=422)
        return JSONResponse({"detail": exc.detail}, status_code=exc.status_code, headers=exc.headers)

    @app.exception_handler(RequestValidationError)
    async def _request_invalid(_request: Request, exc: RequestValidationError) -> JSONResponse:
        return JSONResponse({"detail": [problem(e) for e in exc.errors()]}, status_code=422)

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        headers = dict(exc.headers or {})
        if exc.status_code == 405:
            # Starlette's Allow names the methods of the first route on the path only; a path with GET and POST
            # routes must say both.
            headers["Allow"] = ", ".join(sorted(_allowed_methods(request)))
        return JSONResponse({"detail": str(exc.detail)}, status_code=exc.status_code, headers=headers)

    @app.exception_handler(DBAPIError)
    async def _database_error(request: Request, exc: DBAPIError) -> JSONResponse:
        # A full disk, a read-only or locked file, a database server gone: the request could not be served now,
        # and saying why helps; nothing was changed (the transaction rolled back).
        if not isinstance(exc, OperationalError) and not exc.connection_invalidated:
            return await _unexpected(request, exc)
        reason, message = write_health.explain(exc)
        log.warning("%s %s: the database failed (%s: %s)", request.method, request.url.path, reason, message)
        return JSONResponse(
            {"detail": f"the database cannot serve this now ({reason}: {message}); nothing was changed, try again"},
            status_code=503,
            headers={"Retry-After": "5"},
        )

    @app.exception_handler(DatabaseLost)
    async def _database_lost(_request: Request, exc: DatabaseLost) -> JSONResponse:
        return JSONResponse({"detail": f"{exc}; the server is stopping and changes nothing"}, status_code=503)

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        log.exception("unexpected error answering %s %s", request.method, request.url.path)
        return JSONResponse({"detail": "internal error; the server log has the details"}, status_code=500)
