"""The access token: every state-changing request needs it, if the server has one."""

from __future__ import annotations

import hmac
from collections.abc import Awaitable, Callable

from fastapi import HTTPException
from starlette.requests import HTTPConnection

SAFE_METHODS = ("GET", "HEAD", "OPTIONS")


def token_guard(token: str | None) -> Callable[[HTTPConnection], Awaitable[None]]:
    """A FastAPI dependency (not an HTTP middleware: Starlette's BaseHTTPMiddleware costs
    about a millisecond per request here). The token comes as `Authorization: Bearer T` or
    `X-Grasplab-Token: T`; the telemetry WebSocket only reads and needs none."""

    async def require_token(request: HTTPConnection) -> None:
        if not token or request.scope["type"] != "http" or request.scope["method"] in SAFE_METHODS:
            return
        given = request.headers.get("x-grasplab-token", "")
        auth = request.headers.get("authorization", "")
        if auth.lower().startswith("bearer "):
            given = auth[7:]
        if not hmac.compare_digest(given.encode(), token.encode()):
            raise HTTPException(
                401, "token: missing or wrong; this server needs one to change state"
            )

    return require_token
