"""The HTTP API: every GUI action is also a resource here (OpenAPI at /docs, served offline).

One router per resource (app/web/routes/), one error shape (app/web/errors.py), the token
check as a dependency (app/web/auth.py).
"""

from __future__ import annotations

from concurrent.futures import Executor
from importlib import resources

from fastapi import Depends, FastAPI
from fastapi.responses import HTMLResponse
from fastapi_offline import FastAPIOffline

from grasplab import __version__
from grasplab.app.batch.compare import ComparisonJobs
from grasplab.app.batch.jobs import TrialJobs
from grasplab.app.batch.learning_jobs import LearningJobs
from grasplab.app.experiments.jobs import ExperimentJobs
from grasplab.app.live.engine import Engine
from grasplab.app.web import errors
from grasplab.app.web.auth import token_guard
from grasplab.app.web.routes import comparisons as comparisons_routes
from grasplab.app.web.routes import (
    controller,
    grip,
    perturbations,
    recording,
    references,
    run,
    scene,
    session,
    slip,
    state,
    telemetry,
    trials,
)
from grasplab.app.web.routes import drag as drag_routes
from grasplab.app.web.routes import experiments as experiments_routes
from grasplab.app.web.routes import learning as learning_routes
from grasplab.app.web.routes.common import Lab
from grasplab.app.web.serialize import state_dict

STATIC = resources.files("grasplab.static")
__all__ = ["create_app", "state_dict"]


def create_app(
    engine: Engine,
    jobs: TrialJobs | None = None,
    learning: LearningJobs | None = None,
    experiments: ExperimentJobs | None = None,
    comparisons: ComparisonJobs | None = None,
    *,
    token: str | None = None,
    viser_port: int | None = None,
    export: Executor | None = None,
) -> FastAPI:
    """The FastAPI app around a running engine. With a token, every state-changing request
    needs it (header `Authorization: Bearer <token>` or `X-Grasplab-Token`)."""
    app = FastAPIOffline(
        title="grasplab",
        description="Live grasp and slip control of a simulated IH2-style hand.",
        version=__version__,
        dependencies=[Depends(token_guard(token))],
    )
    errors.install(app)
    lab = Lab(engine, jobs, learning, experiments, comparisons, export)

    @app.get("/", include_in_schema=False)
    def index() -> HTMLResponse:
        return HTMLResponse(STATIC.joinpath("index.html").read_text())

    app.include_router(state.router(lab, token=token, viser_port=viser_port))
    for module in (
        controller,
        grip,
        slip,
        scene,
        perturbations,
        drag_routes,
        run,
        telemetry,
        recording,
        trials,
        session,
        references,
        learning_routes,
        experiments_routes,
        comparisons_routes,
    ):
        app.include_router(module.router(lab))
    return app
