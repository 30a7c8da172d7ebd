"""The running law: switch it, load a preset, trigger its actions, set its parameters."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request, Response
from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError

from grasplab.app.live.records import ConflictError
from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import READ, WRITE, Lab, body_of, json_response, read_json
from grasplab.app.web.serialize import spec_list
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import PRESETS
from grasplab.core.params import ParamValue

CONFLICT = WRITE | error_responses(409)


def _for_running_law(
    running: str, variants: dict[str, Any], body: Any
) -> tuple[dict[str, Any], None] | tuple[None, str]:
    """The body validated for the running law, or the other law it fits (409)."""
    try:
        return variants[running].model_validate(body).model_dump(exclude_unset=True), None
    except ValidationError as first:
        for name, model in variants.items():
            if name == running:
                continue
            try:
                model.model_validate(body)
            except ValidationError:
                continue
            return None, name
        raise RequestValidationError(first.errors()) from None


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["controller"])
    engine = lab.engine

    def controller_dict() -> dict[str, Any]:
        snap = engine.snapshot()
        st = snap.settings
        cls = CONTROLLERS[st.controller]
        return {
            "name": st.controller,
            "preset": st.preset,
            "slip_input": cls.slip_input,
            "actions": list(cls.actions),
            "hands_over": cls.hands_over,
            "state": snap.controller_state,
            "available": list(CONTROLLERS),
            "params": st.params,
            "spec": spec_list(cls.params_type),
            "slip_enabled": st.slip_enabled,
        }

    @r.get("/api/controller", responses=READ)
    async def get_controller() -> Response:
        return json_response(controller_dict())

    @r.put("/api/controller", responses=WRITE)
    def put_controller(body: models.ControllerIn) -> dict[str, Any]:
        """Switch the law: it takes over the live grasp without a jump if it can, otherwise
        the grasp is reset; `switch` says which."""
        how = engine.set_controller(body.name)
        return controller_dict() | {"switch": how}

    @r.get("/api/presets")
    def get_presets() -> list[dict[str, Any]]:
        """The named configurations (the papers' published ones and the lab's own)."""
        return [p.to_dict() for p in PRESETS.values()]

    @r.put("/api/controller/preset", responses=WRITE)
    def put_preset(body: models.PresetIn) -> dict[str, Any]:
        """Load a preset: its law (taking over the live grasp if it can), its parameters and
        slip prevention's; the rest go back to their defaults. `switch` says how."""
        how = engine.apply_preset(body.name)
        return controller_dict() | {"switch": how}

    @r.post("/api/controller/actions", status_code=201, responses=CONFLICT)
    def post_action(body: models.ActionIn) -> dict[str, Any]:
        """Trigger an action of the running law (the hybrid law's "release"); 409 if the
        running law has no such action."""
        actions = CONTROLLERS[engine.snapshot().settings.controller].actions
        if body.name not in actions:
            name = engine.snapshot().settings.controller
            raise ConflictError(f"action: {body.name!r} is not an action of {name}")
        engine.act(body.name)
        return controller_dict()

    @r.get("/api/controller/params", responses=READ)
    def get_params() -> dict[str, ParamValue]:
        return engine.snapshot().settings.params

    async def _set(request: Request, variants: dict[str, Any], replace: bool) -> Response:
        running = engine.snapshot().settings.controller
        values, other = _for_running_law(running, variants, await read_json(request))
        if values is None:
            raise ConflictError(
                f"params: these fit the {other} law, but {running} is running; "
                f"switch to {other} first"
            )
        values = {k: v for k, v in values.items() if v is not None}
        return json_response(await engine.set_params_async(values, replace))

    @r.put(
        "/api/controller/params",
        responses=CONFLICT,
        openapi_extra=body_of(models.CONTROLLER_PARAMS),
    )
    async def put_params(request: Request) -> Response:
        """Replace every gain of the running law (omitted ones take their default); 409 for
        another law's parameters."""
        return await _set(request, models.CONTROLLER_PARAMS, True)

    @r.patch(
        "/api/controller/params", responses=CONFLICT, openapi_extra=body_of(models.CONTROLLER_PATCH)
    )
    async def patch_params(request: Request) -> Response:
        """Change some gains of the running law at the start of the next tick; 409 for
        another law's parameters."""
        return await _set(request, models.CONTROLLER_PATCH, False)

    return r
