"""The token guard: with EVONAV_API_TOKEN set, every request that changes something needs that bearer token.

Reading stays open (the service binds to 127.0.0.1 by default); the guard is a dependency of the mutating
routes only, and appears in the OpenAPI document only when a token is configured.
"""

from __future__ import annotations

import secrets
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from server.errors import Unauthorized

bearer = HTTPBearer(auto_error=False, description="the server's EVONAV_API_TOKEN")


def require_token(
    request: Request, credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]
) -> None:
    expected: str | None = request.app.state.settings.token()
    if expected is None:
        return
    if credentials is None:
        raise Unauthorized("this request changes something: it needs the header 'Authorization: Bearer <token>'")
    # Constant-time comparison, so the token cannot be guessed one character at a time.
    if not secrets.compare_digest(credentials.credentials.encode(), expected.encode()):
        raise Unauthorized("the bearer token is wrong")
