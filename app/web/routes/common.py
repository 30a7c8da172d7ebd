"""What the routers share: the engine and the trial pool, body parsing, the error docs."""

from __future__ import annotations

import copy
import json
import math
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

from fastapi import HTTPException, Request, Response
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError

from grasplab.app.batch.compare import ComparisonJobs
from grasplab.app.batch.jobs import TrialJobs
from grasplab.app.batch.learning_jobs import LearningJobs
from grasplab.app.experiments.jobs import ExperimentJobs
from grasplab.app.live.engine import Engine
from grasplab.app.web.errors import error_responses

# The statuses every route may answer with a Problem: a state-changing one also 400 (bad
# JSON), 401 (the token) and 503 (the engine did not answer).
READ = error_responses(503)
WRITE = error_responses(400, 401, 422, 503)


@dataclass(frozen=True)
class Lab:
    """What a router serves."""

    engine: Engine
    jobs: TrialJobs | None
    learning: LearningJobs | None = None
    experiments: ExperimentJobs | None = None
    comparisons: ComparisonJobs | None = None
    export: Executor | None = None  # where recordings are made into files (app.export)


def job_or_404(registry: Any, job_id: int, what: str) -> Any:
    """A job of a registry (comparisons, experiments: get(id) raises KeyError with the
    message), or 404 saying so; the registry is None where the server runs no such jobs."""
    if registry is None:
        raise HTTPException(404, f"{what} {job_id}: not found; no {what}s here")
    try:
        return registry.get(job_id)
    except KeyError as e:
        raise HTTPException(404, str(e.args[0])) from None


def json_response(data: Any) -> Response:
    """Plain data serialised directly: FastAPI's generic encoder walk costs more than the
    rest of the request. JSON has no NaN or infinity: such a value (a law's state entry not
    yet defined, a diverged reading) goes out as null."""
    try:
        text = json.dumps(data, allow_nan=False)
    except ValueError:  # the rare body with a non-finite number: walk it once
        text = json.dumps(finite(data), allow_nan=False)
    return Response(text, media_type="application/json")


def finite(data: Any) -> Any:
    """data with every NaN and infinity replaced by None."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: finite(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [finite(v) for v in data]
    return data


async def read_json(request: Request) -> Any:
    try:
        return await request.json()
    except ValueError:
        raise RequestValidationError(
            [{"loc": ("body",), "msg": "body: not valid JSON", "type": "json_invalid"}]
        ) from None


def validate(model: type[BaseModel], body: Any) -> dict[str, Any]:
    """Validate a body against a generated model; raises RequestValidationError (422)."""
    try:
        return model.model_validate(body).model_dump(exclude_unset=True)
    except ValidationError as e:
        raise RequestValidationError(e.errors()) from None


def _inlined(schema: dict[str, Any]) -> dict[str, Any]:
    """A JSON schema with its `$defs` written in where they are referred to: a request
    body's schema sits inside the OpenAPI document, where `#/$defs/...` would point at the
    document's root (the models are not recursive)."""
    defs = schema.pop("$defs", {})

    def walk(x: Any) -> Any:
        if isinstance(x, dict):
            ref = x.get("$ref", "")
            if ref.startswith("#/$defs/"):
                return walk(copy.deepcopy(defs[ref.removeprefix("#/$defs/")]))
            return {k: walk(v) for k, v in x.items()}
        if isinstance(x, list):
            return [walk(v) for v in x]
        return x

    out: dict[str, Any] = walk(schema)
    return out


def body_of(models: dict[str, type[BaseModel]]) -> dict[str, Any]:
    """OpenAPI request body for routes whose model depends on the running law (or that
    read their body themselves)."""
    schemas = [_inlined(m.model_json_schema()) for m in models.values()]
    return {
        "requestBody": {
            "required": True,
            "content": {"application/json": {"schema": {"anyOf": schemas}}},
        }
    }
