"""The HTTP API: every GUI action is also a resource here (OpenAPI at /docs)."""

from __future__ import annotations

import asyncio
import hmac
import json
import math
import time
from importlib import resources
from typing import Any

from fastapi import Depends, FastAPI, HTTPException, Query, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, PlainTextResponse, Response
from pydantic import BaseModel, ValidationError
from starlette.requests import HTTPConnection

from grasplab import __version__
from grasplab.app.batch.jobs import TrialJobs
from grasplab.app.batch.trial import TrialSpec
from grasplab.app.live.engine import ConflictError, Engine, EngineError, Snapshot
from grasplab.app.live.telemetry import to_csv
from grasplab.app.rig import DRIVES, SENSED, SERIES_COLUMNS, grip_refs
from grasplab.app.web import models
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import PRESETS
from grasplab.controllers.slip import SlipParams
from grasplab.controllers.spec import ParamError, ParamValue, param_infos
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.perturb import DIRECTIONS

STATIC = resources.files("grasplab.static")
TELEMETRY_MAX_ROWS = 120_000
WS_PERIOD_S = 0.05
SAFE_METHODS = ("GET", "HEAD", "OPTIONS")


def _error(status: int, message: str, errors: list[dict[str, Any]] | None = None) -> JSONResponse:
    body: dict[str, Any] = {"detail": message}
    if errors:
        body["errors"] = errors
    return JSONResponse(body, status_code=status)


def _format_errors(errors: list[Any]) -> list[dict[str, Any]]:
    """Pydantic errors as {field, message}: the message names the field and what it allows."""
    out = []
    for e in errors:
        loc = [str(p) for p in e.get("loc", ()) if p not in ("body", "query", "path")]
        field = ".".join(loc) or "body"
        msg = str(e.get("msg", "invalid"))
        msg = msg.removeprefix("Value error, ")
        ctx = e.get("ctx") or {}
        kind = e.get("type", "")
        if kind in ("greater_than_equal", "less_than_equal", "greater_than", "less_than"):
            msg = f"{e.get('input')!r} is out of range ({msg.lower()})"
        elif kind == "literal_error":
            msg = f"unknown {e.get('input')!r}; allowed: {ctx.get('expected', '')}"
        elif kind == "extra_forbidden":
            msg = "unknown field"
        if field != "body" and not msg.startswith(field + ":"):
            msg = f"{field}: {msg}"
        out.append({"field": field, "message": msg})
    return out


def _fingertips(s: Snapshot) -> list[dict[str, Any]]:
    return [
        {
            "name": name,
            "force_n": s.force_n[k],
            "force_ref_n": s.force_ref_n[k],
            "true_normal_n": s.tip_normal_n[k],
            "true_tangential_n": s.tip_tangential_n[k],
            "contact": s.tip_contact[k],
            "slipping": s.tip_slipping[k],
            "slip_signal": s.slip_signal[k],
        }
        for k, name in enumerate(SENSED)
    ]


def state_dict(s: Snapshot) -> dict[str, Any]:
    st = s.settings
    return {
        "time_s": s.time_s,
        "episode": s.episode,
        "run": {"paused": s.paused, "speed": s.speed},
        "health": {
            "rtf": s.rtf,
            "tick_lag_p99_ms": s.tick_lag_p99_ms,
            "tick_lag_max_ms": s.tick_lag_max_ms,
            "dropped_ticks": s.dropped_ticks,
            "ticks": s.ticks,
        },
        "grasp": {
            "outcome": s.outcome,
            "failure_reason": s.failure_reason,
            "released": s.released,
            "slip_events": s.slip_events,
            "object_slip_m": s.object_slip_m,
            "slip_integral_m": s.slip_integral_m,
            "quality": s.quality,
        },
        "fingertips": _fingertips(s),
        "drives": [
            {"name": n, "pos": s.drive_pos[i], "target": s.drive_target[i]}
            for i, n in enumerate(DRIVES)
        ],
        "probe_travel_m": s.probe_travel_m,
        "object_pos_m": list(s.object_pos_m),
        "settings": {
            "version": st.version,
            "controller": st.controller,
            "preset": st.preset,
            "params": st.params,
            "slip_enabled": st.slip_enabled,
            "slip_params": st.slip_params,
            "object": st.object,
            "grasp": st.grasp,
            "force_ref_n": list(st.force_ref_n),
        },
        "events": [
            {"time_s": e.time_s, "wall_time": e.wall_time, "kind": e.kind, "message": e.message}
            for e in s.events
        ],
        "recording": {"active": s.recording, "rows": s.recorded_rows},
    }


def _spec_list(cls: type) -> list[dict[str, Any]]:
    """Each parameter's spec: a number with unit and range, or its named choices."""
    out: list[dict[str, Any]] = []
    for i in param_infos(cls):
        d: dict[str, Any] = {"name": i.name, "unit": i.unit, "default": i.default, "doc": i.doc}
        d |= {"choices": list(i.choices)} if i.choices else {"min": i.min, "max": i.max}
        out.append(d)
    return out


def _validate(model: type[BaseModel], body: Any) -> dict[str, Any]:
    """Validate a body against a generated model; raises RequestValidationError (422)."""
    try:
        return model.model_validate(body).model_dump(exclude_unset=True)
    except ValidationError as e:
        raise RequestValidationError(e.errors()) from None


def _one_of(ms: dict[str, type[BaseModel]]) -> dict[str, Any]:
    """OpenAPI body for routes whose model depends on the active controller."""
    schemas = [m.model_json_schema() for m in ms.values()]
    return {
        "requestBody": {
            "required": True,
            "content": {"application/json": {"schema": {"oneOf": schemas}}},
        }
    }


def create_app(
    engine: Engine,
    jobs: TrialJobs | None = None,
    *,
    token: str | None = None,
    viser_port: int | None = None,
) -> FastAPI:
    """The FastAPI app around a running engine. With a token, every state-changing request
    needs it (header `Authorization: Bearer <token>` or `X-Grasplab-Token`)."""

    async def require_token(request: HTTPConnection) -> None:
        """Every state-changing request needs the token, if the server has one (the
        telemetry WebSocket only reads)."""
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

    # A dependency, not an HTTP middleware: Starlette's BaseHTTPMiddleware costs about a
    # millisecond per request here (grasplab bench --live).
    app = FastAPI(
        title="grasplab",
        description="Live grasp and slip control of a simulated IH2-style hand.",
        version=__version__,
        dependencies=[Depends(require_token)],
    )

    @app.exception_handler(RequestValidationError)
    async def on_validation(_: Request, exc: RequestValidationError) -> JSONResponse:
        errors = _format_errors(list(exc.errors()))
        return _error(422, errors[0]["message"] if errors else "invalid request", errors)

    @app.exception_handler(ParamError)
    async def on_param(_: Request, exc: ParamError) -> JSONResponse:
        return _error(422, str(exc))

    @app.exception_handler(ConflictError)
    async def on_conflict(_: Request, exc: ConflictError) -> JSONResponse:
        return _error(409, str(exc))

    @app.exception_handler(EngineError)
    async def on_engine(_: Request, exc: EngineError) -> JSONResponse:
        return _error(503, str(exc))

    # --- the page ------------------------------------------------------------------------

    @app.get("/", include_in_schema=False)
    def index() -> HTMLResponse:
        return HTMLResponse(STATIC.joinpath("index.html").read_text())

    @app.get("/api/info")
    def info() -> dict[str, Any]:
        """Where the viewer is, and what this server accepts."""
        return {
            "viser_port": viser_port,
            "docs": "/docs",
            "token_required": bool(token),
            "objects": list(OBJECTS),
            "grasps": list(GRASPS),
            "controllers": list(CONTROLLERS),
            "presets": list(PRESETS),
            "directions": list(DIRECTIONS),
        }

    # --- world state -----------------------------------------------------------------------

    @app.get("/api/state", response_class=JSONResponse)
    async def get_state() -> Response:
        """The live world: simulated time, health, grasp, fingertips, drives, settings."""
        # Serialised directly (plain floats, lists and dicts): FastAPI's generic encoder
        # walk costs more than the rest of the request.
        body = json.dumps(state_dict(engine.snapshot()))
        return Response(body, media_type="application/json")

    # --- controller ------------------------------------------------------------------------

    def controller_dict() -> dict[str, Any]:
        snap = engine.snapshot()
        st = snap.settings
        return {
            "name": st.controller,
            "preset": st.preset,
            "slip_input": CONTROLLERS[st.controller].slip_input,
            "actions": list(getattr(CONTROLLERS[st.controller], "actions", ())),
            "state": snap.controller_state,
            "available": list(CONTROLLERS),
            "params": st.params,
            "spec": _spec_list(CONTROLLERS[st.controller].params_type),
            "slip_enabled": st.slip_enabled,
        }

    @app.get("/api/controller")
    async def get_controller() -> Response:
        return Response(json.dumps(controller_dict()), media_type="application/json")

    @app.put("/api/controller")
    def put_controller(body: models.ControllerIn) -> dict[str, Any]:
        """Switch the control law: it takes over the live grasp without a jump if it can,
        otherwise the grasp is reset; `switch` says which."""
        how = engine.set_controller(body.name)
        return controller_dict() | {"switch": how}

    @app.get("/api/presets")
    def get_presets() -> list[dict[str, Any]]:
        """The named configurations (the papers' published ones and the lab's own)."""
        return [p.to_dict() for p in PRESETS.values()]

    @app.put("/api/controller/preset")
    def put_preset(body: models.PresetIn) -> dict[str, Any]:
        """Load a preset: its law (taking over the live grasp if it can), its parameters and
        slip prevention's; the rest go back to their defaults. `switch` says how the law
        changed."""
        how = engine.apply_preset(body.name)
        return controller_dict() | {"switch": how}

    @app.post("/api/controller/actions", status_code=201)
    def post_action(body: models.ActionIn) -> dict[str, Any]:
        """Trigger an action of the active law (the hybrid law's "release")."""
        engine.act(body.name)
        return controller_dict()

    @app.get("/api/controller/params")
    def get_params() -> dict[str, ParamValue]:
        return engine.snapshot().settings.params

    @app.put("/api/controller/params", openapi_extra=_one_of(models.CONTROLLER_PARAMS))
    async def put_params(request: Request) -> dict[str, ParamValue]:
        """Replace every gain of the active controller (omitted ones take their default)."""
        name = engine.snapshot().settings.controller
        values = _validate(models.CONTROLLER_PARAMS[name], await _json(request))
        return await asyncio.to_thread(engine.set_params, values, True)

    @app.patch("/api/controller/params", openapi_extra=_one_of(models.CONTROLLER_PATCH))
    async def patch_params(request: Request) -> dict[str, ParamValue]:
        """Change some gains of the active controller; applied at the start of the next tick."""
        name = engine.snapshot().settings.controller
        values = _validate(models.CONTROLLER_PATCH[name], await _json(request))
        values = {k: v for k, v in values.items() if v is not None}
        return await asyncio.to_thread(engine.set_params, values)

    # --- grip, slip, scene -----------------------------------------------------------------

    def grip_dict() -> dict[str, Any]:
        st = engine.snapshot().settings
        thumb, index, middle = st.force_ref_n
        return {
            "thumb_n": thumb,
            "index_n": index,
            "middle_n": middle,
            "custom": st.custom_force_ref,
        }

    @app.get("/api/grip")
    def get_grip() -> dict[str, Any]:
        """Desired fingertip forces (the grip strength), N."""
        return grip_dict()

    @app.put("/api/grip")
    def put_grip(body: models.GripIn) -> dict[str, Any]:
        if body.default:
            engine.set_force_refs(None)
            return grip_dict()
        st = engine.snapshot().settings
        if body.grip_n is not None:
            refs = grip_refs(body.grip_n, st.grasp)
        else:
            given = (body.thumb_n, body.index_n, body.middle_n)
            if all(v is None for v in given):
                raise ParamError("grip: give grip_n, thumb_n/index_n/middle_n or default: true")
            refs = tuple(c if v is None else v for v, c in zip(given, st.force_ref_n, strict=True))  # type: ignore[assignment]
        engine.set_force_refs(refs)
        return grip_dict()

    @app.get("/api/slip")
    def get_slip() -> dict[str, Any]:
        st = engine.snapshot().settings
        return {
            "enabled": st.slip_enabled,
            "params": st.slip_params,
            "spec": _spec_list(SlipParams),
        }

    @app.put("/api/slip")
    def put_slip(body: models.SlipIn) -> dict[str, Any]:
        """Slip prevention on or off (off sets e_s to zero, as the paper's interface did)."""
        engine.set_slip(body.enabled)
        return get_slip()

    @app.patch("/api/slip/params", openapi_extra=_one_of({"slip": models.SLIP_PATCH}))
    async def patch_slip_params(request: Request) -> dict[str, ParamValue]:
        values = _validate(models.SLIP_PATCH, await _json(request))
        values = {k: v for k, v in values.items() if v is not None}
        return await asyncio.to_thread(engine.set_slip_params, values)

    @app.get("/api/scene")
    def get_scene() -> dict[str, Any]:
        st = engine.snapshot().settings
        return {
            "object": st.object,
            "grasp": st.grasp,
            "objects": list(OBJECTS),
            "grasps": list(GRASPS),
        }

    @app.put("/api/scene")
    def put_scene(body: models.SceneIn) -> dict[str, Any]:
        """Change object and grasp: a new episode starts with the hand open."""
        engine.set_scene(body.object, body.grasp)
        return get_scene()

    # --- perturbations ---------------------------------------------------------------------

    @app.get("/api/perturbations")
    def list_perturbations() -> list[dict[str, Any]]:
        return [_pert_dict(r, status) for r, status in engine.perturbations()]

    @app.post("/api/perturbations", status_code=201)
    def post_perturbation(body: models.PerturbationIn) -> dict[str, Any]:
        """A probe push (seed 000), a wrist shake (seed 001) or a force impulse, from now."""
        spec = body.model_dump(exclude_unset=True)
        kind = spec.pop("kind")
        if "force_n" in spec:
            spec["force_n"] = list(spec["force_n"])
        rec = engine.perturb(kind, **spec)
        return _pert_dict(rec, rec.status(engine.snapshot().time_s, rec.episode))

    # --- run state -------------------------------------------------------------------------

    def run_dict() -> dict[str, Any]:
        s = engine.snapshot()
        return {"paused": s.paused, "speed": s.speed, "time_s": s.time_s, "episode": s.episode}

    @app.get("/api/run")
    def get_run() -> dict[str, Any]:
        return run_dict()

    @app.patch("/api/run")
    def patch_run(body: models.RunPatch) -> dict[str, Any]:
        """Pause, resume, or set the speed factor (0.1x to 1x real time)."""
        engine.set_run(paused=body.paused, speed=body.speed)
        return run_dict()

    @app.post("/api/run/steps", status_code=201)
    def post_steps(body: models.StepsIn) -> dict[str, Any]:
        """Advance a number of ticks while paused (409 while running)."""
        engine.step(body.count)
        return run_dict()

    @app.post("/api/run/resets", status_code=201)
    def post_reset() -> dict[str, Any]:
        """Back to the open hand, settings kept: a new episode."""
        engine.reset()
        return run_dict()

    # --- telemetry and recording -----------------------------------------------------------

    @app.get("/api/telemetry", response_model=None)
    def get_telemetry(
        since: float = Query(-1.0, description="simulated time, s; rows after it"),
        every: int = Query(1, ge=1, le=10000, description="every n-th row (2 kHz rows)"),
        max_rows: int = Query(20000, ge=1, le=TELEMETRY_MAX_ROWS),
        format: str = Query("json", pattern="^(json|csv)$"),
    ) -> dict[str, Any] | PlainTextResponse:
        """The telemetry ring (the last 60 s of this episode) since a time, as JSON or CSV."""
        if not math.isfinite(since):
            raise ParamError(f"since: {since!r} is not finite; allowed any finite time, s")
        rows = engine.telemetry.since(since, every, max_rows)
        if format == "csv":
            return PlainTextResponse(to_csv(SERIES_COLUMNS, rows), media_type="text/csv")
        return {
            "episode": engine.snapshot().episode,
            "columns": list(SERIES_COLUMNS),
            "rows": rows.tolist(),
        }

    @app.websocket("/api/telemetry/stream")
    async def telemetry_stream(ws: WebSocket, every: int = 20) -> None:
        """Telemetry for headless clients: a header with the columns, then batches of rows
        (every n-th 2 kHz row) about 20 times a second."""
        await ws.accept()
        every = min(max(int(every), 1), 10000)
        await ws.send_json({"columns": list(SERIES_COLUMNS), "every": every})
        last_t, episode = -1.0, engine.snapshot().episode
        quiet_since = time.monotonic()
        try:
            while True:
                snap = engine.snapshot()
                if snap.episode != episode:
                    last_t, episode = -1.0, snap.episode
                rows = engine.telemetry.since(last_t, every, 2000)
                if len(rows) or time.monotonic() - quiet_since > 1.0:
                    # While paused an empty batch once a second: a send is how a closed
                    # connection shows up, and the client learns the stream is alive.
                    if len(rows):
                        last_t = float(rows[-1, 0]) + 0.25 * every * 5e-4
                    await ws.send_json({"episode": episode, "rows": rows.tolist()})
                    quiet_since = time.monotonic()
                await asyncio.sleep(WS_PERIOD_S)
        except (WebSocketDisconnect, RuntimeError):
            return

    @app.get("/api/session")
    async def get_session() -> Response:
        """The session so far (seed, start settings, every applied command with its tick):
        `grasplab replay FILE` re-runs it headless to the same trajectory."""
        session = await asyncio.to_thread(engine.session)
        return Response(
            session.to_json(),
            media_type="application/json",
            headers={"Content-Disposition": 'attachment; filename="grasplab-session.json"'},
        )

    @app.get("/api/recording")
    def get_recording() -> dict[str, Any]:
        s = engine.snapshot()
        return {"active": s.recording, "rows": s.recorded_rows, "csv": "/api/recording.csv"}

    @app.put("/api/recording")
    def put_recording(body: models.RecordingIn) -> dict[str, Any]:
        """Start (a fresh recording) or stop recording the full-rate time series."""
        engine.set_recording(body.active)
        return get_recording()

    @app.get("/api/recording.csv", response_class=PlainTextResponse)
    def get_recording_csv() -> PlainTextResponse:
        return PlainTextResponse(
            to_csv(SERIES_COLUMNS, engine.recorded()),
            media_type="text/csv",
            headers={"Content-Disposition": 'attachment; filename="grasplab-recording.csv"'},
        )

    # --- headless trials -------------------------------------------------------------------

    @app.get("/api/trials")
    def list_trials() -> list[dict[str, Any]]:
        if jobs is None:
            return []
        return [j.to_dict() for j in jobs.list()]

    @app.post("/api/trials", status_code=202)
    def post_trial(body: models.TrialIn) -> dict[str, Any]:  # type: ignore[valid-type]
        """Run one trial in a worker process; poll GET /api/trials/{id} for its result."""
        if jobs is None:
            raise HTTPException(503, "trials: this server runs no trial workers")
        values = body.model_dump()  # type: ignore[attr-defined]
        if values.get("force_ref_n") is not None:
            values["force_ref_n"] = tuple(values["force_ref_n"])
        try:
            job = jobs.submit(TrialSpec(**values))
        except OverflowError as e:
            raise HTTPException(429, str(e)) from None
        return job.to_dict()

    @app.get("/api/trials/{trial_id}")
    def get_trial(trial_id: int) -> dict[str, Any]:
        if jobs is None:
            raise HTTPException(404, f"trial {trial_id}: not found; this server runs no trials")
        try:
            return jobs.get(trial_id).to_dict()
        except KeyError as e:
            raise HTTPException(404, str(e.args[0])) from None

    return app


async def _json(request: Request) -> Any:
    try:
        return await request.json()
    except ValueError:
        raise RequestValidationError(
            [{"loc": ("body",), "msg": "body: not valid JSON", "type": "json_invalid"}]
        ) from None


def _pert_dict(rec: Any, status: str) -> dict[str, Any]:
    return {
        "id": rec.id,
        "kind": rec.kind,
        "onset_s": rec.onset_s,
        "end_s": rec.end_s,
        "episode": rec.episode,
        "status": status,
        "spec": rec.spec,
    }
