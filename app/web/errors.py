"""One error shape for every failure: RFC 9457 problem details, with the fields at fault.

Every route documents the statuses it can answer with this body (error_responses), so the
OpenAPI document describes every response the server gives.
"""

from __future__ import annotations

from http import HTTPStatus
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from grasplab.app.experiments.schema import message as table_message
from grasplab.app.live.records import ConflictError, EngineError
from grasplab.app.live.settings import LAB_REFERENCE_SOURCES
from grasplab.controllers import CONTROLLERS
from grasplab.core.params import ParamError
from grasplab.sim.perturb import PERTURBATION_KINDS

PROBLEM_TYPE = "application/problem+json"
# The tags of the request unions (perturbation kinds, law names), which pydantic puts first
# in an error's location.
UNION_TAGS = frozenset(CONTROLLERS) | frozenset(PERTURBATION_KINDS)
# The tags of the references union (PUT /api/references; a trial's `references`).
REFERENCE_TAGS = frozenset(LAB_REFERENCE_SOURCES)
ALL_TAGS = UNION_TAGS | REFERENCE_TAGS


class FieldError(BaseModel):
    field: str = Field(description="the input at fault, dotted (body.x, query.y)")
    message: str = Field(description="what is wrong, naming the field and what it allows")


class Problem(BaseModel):
    """RFC 9457 problem details; `detail` names the field and what it allows."""

    type: str = Field("about:blank", description="RFC 9457: the problem type")
    title: str = Field(description="the HTTP status phrase")
    status: int = Field(description="the HTTP status code")
    detail: str = Field(description="what went wrong, in one line")
    errors: list[FieldError] | None = Field(None, description="every field at fault")


# What each status means here, for the OpenAPI document.
MEANING = {
    400: "the body is not valid JSON",
    401: "a state-changing request without the server's token",
    404: "no such resource",
    405: "the method is not allowed on this path",
    409: "the request does not fit the lab's current state",
    422: "a field is unknown, out of range or of the wrong kind; `detail` names it",
    429: "too many requests are waiting",
    503: "the engine did not answer",
}


def error_responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """The `responses` of a route: each status with the Problem body."""
    return {
        c: {"model": Problem, "description": MEANING[c], "content": {PROBLEM_TYPE: {}}}
        for c in codes
    }


def problem(status: int, detail: str, errors: list[dict[str, Any]] | None = None) -> JSONResponse:
    body = Problem(
        type="about:blank",
        title=HTTPStatus(status).phrase,
        status=status,
        detail=detail,
        errors=[FieldError(**e) for e in errors] if errors else None,
    )
    return JSONResponse(
        body.model_dump(exclude_none=True), status_code=status, media_type=PROBLEM_TYPE
    )


def format_errors(errors: list[Any]) -> list[dict[str, Any]]:
    """Pydantic errors as {field, message}: the message names the field and what it allows."""
    out = []
    for e in errors:
        loc = [str(p) for p in e.get("loc", ()) if p not in ("body", "query", "path")]
        if loc[:1] == ["spec"]:  # a posted experiment's tables: as a file's error says it
            inner = [p for p in e.get("loc", ()) if p not in ("body",)][1:]
            text = table_message({**e, "loc": tuple(inner)}, "spec")
            out.append({"field": text.partition(": ")[0], "message": text})
            continue
        # A tagged union puts the chosen variant's tag into the location (a law's name, a
        # perturbation's kind, a references source), at the top or under the field that
        # holds the union (a comparison's `b`, a trial's `references`): drop it.
        loc = [p for i, p in enumerate(loc) if not (p in ALL_TAGS and i < len(loc) - 1)]
        field = ".".join(loc) or "body"
        msg = str(e.get("msg", "invalid")).removeprefix("Value error, ")
        ctx = e.get("ctx") or {}
        kind = e.get("type", "")
        if kind in ("greater_than_equal", "less_than_equal", "greater_than", "less_than"):
            msg = f"{e.get('input')!r} is out of range ({msg.lower()})"
        elif kind == "literal_error":
            msg = f"unknown {e.get('input')!r}; allowed: {ctx.get('expected', '')}"
        elif kind == "extra_forbidden":
            msg = "unknown field"
        elif kind == "missing":
            msg = "required"
        elif kind == "json_invalid":
            msg = "body: not valid JSON"
        elif kind == "union_tag_invalid":
            tags = str(ctx.get("expected_tags", "")).replace("'", "")
            field = (
                ".".join([*loc, str(ctx.get("discriminator", "")).strip("'")])
                if loc
                else str(ctx.get("discriminator", "")).strip("'")
            )
            msg = f"unknown {ctx.get('tag')!r}; allowed: {tags}"
        elif kind == "union_tag_not_found":
            field = str(ctx.get("discriminator", "")).strip("'") or field
            msg = "required: it tells which kind of request this is"
        if field != "body" and not msg.startswith(field + ":"):
            msg = f"{field}: {msg}"
        out.append({"field": field, "message": msg})
    return out


def _allowed_methods(app: FastAPI, request: Request) -> list[str]:
    """Every method some route serves on this path (Starlette names only the first route's)."""
    methods: set[str] = set()
    for route in app.routes:
        match, _ = route.matches({**request.scope, "method": "__none__"})
        if match != Match.NONE:
            methods |= set(getattr(route, "methods", None) or ())
    return sorted(methods)


def install(app: FastAPI) -> None:
    """The exception handlers that turn every failure into a Problem."""

    @app.exception_handler(RequestValidationError)
    async def on_validation(_: Request, exc: RequestValidationError) -> JSONResponse:
        errors = format_errors(list(exc.errors()))
        if errors and errors[0]["message"].endswith("not valid JSON"):
            return problem(400, errors[0]["message"], errors)
        return problem(422, errors[0]["message"] if errors else "invalid request", errors)

    @app.exception_handler(ParamError)
    async def on_param(_: Request, exc: ParamError) -> JSONResponse:
        return problem(422, str(exc))

    @app.exception_handler(ConflictError)
    async def on_conflict(_: Request, exc: ConflictError) -> JSONResponse:
        return problem(409, str(exc))

    @app.exception_handler(EngineError)
    async def on_engine(_: Request, exc: EngineError) -> JSONResponse:
        return problem(503, str(exc))

    @app.exception_handler(StarletteHTTPException)
    async def on_http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        detail = exc.detail if isinstance(exc.detail, str) else HTTPStatus(exc.status_code).phrase
        if exc.status_code == 400 and "parsing the body" in detail:
            detail = "body: not valid JSON"
        response = problem(exc.status_code, detail)
        if exc.status_code == 405:
            response.headers["Allow"] = ", ".join(_allowed_methods(app, request))
        elif exc.headers:
            response.headers.update(exc.headers)
        return response
