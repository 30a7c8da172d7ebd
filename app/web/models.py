"""HTTP request and response models, generated from the same parameter specs as the sliders."""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from typing import Annotated, Any, Literal, TypeAlias

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    GetCoreSchemaHandler,
    GetJsonSchemaHandler,
    create_model,
    model_validator,
)
from pydantic_core import core_schema

from grasplab.app.batch.trial import TrialSpec
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import PRESETS
from grasplab.controllers.slip import SlipParams
from grasplab.controllers.spec import ParamInfo, ParamValue, check_range, check_value, param_infos
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.perturb import DIRECTIONS
from grasplab.sim.scene import STARTS
from grasplab.sim.variability import LEVELS


def _checker(info: ParamInfo) -> Any:
    def check(v: object) -> ParamValue | None:
        return None if v is None else check_value(info, v)

    return check


def _forbid_unknown(allowed: tuple[str, ...]) -> Any:
    """A before-validator that names unknown fields and the ones that exist."""

    def check(cls: type, data: object) -> object:
        if isinstance(data, Mapping):
            unknown = [k for k in data if k not in allowed]
            if unknown:
                raise ValueError(f"{unknown[0]}: unknown parameter; allowed: {', '.join(allowed)}")
        return data

    return model_validator(mode="before")(check)


def params_model(cls: type, title: str, *, partial: bool) -> type[BaseModel]:
    """A pydantic model of a params dataclass: every field a number in its [min, max] with
    its unit; partial (PATCH) makes every field optional."""
    infos = param_infos(cls)
    fields: dict[str, Any] = {}
    for info in infos:
        extra: dict[str, Any] = (
            {"enum": list(info.choices)}
            if info.choices
            else {"minimum": info.min, "maximum": info.max, "unit": info.unit}
        )
        meta = Field(
            default=None if partial else info.default,
            description=f"{info.doc} [{info.unit}]" if info.unit else info.doc,
            json_schema_extra=extra,
        )
        base: Any = str if info.choices else float
        kind = base | None if partial else base
        fields[info.name] = (Annotated[kind, BeforeValidator(_checker(info))], meta)
    names = tuple(i.name for i in infos)
    return create_model(
        title,
        __config__=ConfigDict(extra="forbid"),
        __validators__={"unknown": _forbid_unknown(names)},
        **fields,
    )


CONTROLLER_PARAMS = {
    name: params_model(c.params_type, f"{name.capitalize()}Params", partial=False)
    for name, c in CONTROLLERS.items()
}
CONTROLLER_PATCH = {
    name: params_model(c.params_type, f"{name.capitalize()}ParamsPatch", partial=True)
    for name, c in CONTROLLERS.items()
}
SLIP_PARAMS = params_model(SlipParams, "SlipParams", partial=False)
SLIP_PATCH = params_model(SlipParams, "SlipParamsPatch", partial=True)


def _one_of_names(what: str, allowed: tuple[str, ...]) -> Any:
    def check(v: str) -> str:
        if v not in allowed:
            raise ValueError(f"{what}: unknown {v!r}; allowed: {', '.join(allowed)}")
        return v

    return AfterValidator(check)


# Names from the catalogues, with the allowed values in the OpenAPI schema as an enum.
ControllerName: TypeAlias = Annotated[
    str,
    Field(json_schema_extra={"enum": list(CONTROLLERS)}),
    _one_of_names("controller", tuple(CONTROLLERS)),
]
ObjectName: TypeAlias = Annotated[
    str, Field(json_schema_extra={"enum": list(OBJECTS)}), _one_of_names("object", tuple(OBJECTS))
]
GraspName: TypeAlias = Annotated[
    str, Field(json_schema_extra={"enum": list(GRASPS)}), _one_of_names("grasp", GRASPS)
]
Direction: TypeAlias = Annotated[
    str,
    Field(json_schema_extra={"enum": list(DIRECTIONS)}),
    _one_of_names("direction", tuple(DIRECTIONS)),
]
PresetName: TypeAlias = Annotated[
    str, Field(json_schema_extra={"enum": list(PRESETS)}), _one_of_names("preset", tuple(PRESETS))
]
VariabilityLevel: TypeAlias = Annotated[
    str, Field(json_schema_extra={"enum": list(LEVELS)}), _one_of_names("variability", LEVELS)
]
StartMode: TypeAlias = Annotated[
    str, Field(json_schema_extra={"enum": list(STARTS)}), _one_of_names("start", STARTS)
]


class Range:
    """Annotation metadata: a number in [lo, hi] (unit), checked before pydantic's own type
    check so that the 422 message names the whole allowed range; also in the JSON schema."""

    def __init__(self, lo: float, hi: float, unit: str = "", integer: bool = False) -> None:
        self.lo, self.hi, self.unit, self.integer = lo, hi, unit, integer

    def check(self, v: object) -> object:
        if v is not None:  # the field name is added by the API's error handler
            check_range("", v, self.lo, self.hi, self.unit, self.integer)
        return v

    def __get_pydantic_core_schema__(self, source: Any, handler: GetCoreSchemaHandler) -> Any:
        return core_schema.no_info_before_validator_function(self.check, handler(source))

    def __get_pydantic_json_schema__(self, schema: Any, handler: GetJsonSchemaHandler) -> Any:
        out = handler(schema)
        out.update(minimum=self.lo, maximum=self.hi)
        if self.unit:
            out["unit"] = self.unit
        return out


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class ControllerIn(_Strict):
    name: ControllerName = Field(description="the control law")


class PresetIn(_Strict):
    name: PresetName = Field(description="a named configuration (GET /api/presets)")


class ActionIn(_Strict):
    name: str = Field(description="an action of the active law (GET /api/controller: actions)")


class SlipIn(_Strict):
    enabled: bool = Field(description="slip prevention on (e_s of seed 000 eq. 10)")


Force = Annotated[float | None, Range(0.0, 20.0, "N")]


class GripIn(_Strict):
    """Set the desired fingertip forces: a grip strength (the thumb's force, the opposing
    fingers share it), per-finger values, or the object's default."""

    grip_n: Force = Field(None, description="the thumb's force; index and middle share it")
    thumb_n: Force = None
    index_n: Force = None
    middle_n: Force = None
    default: bool = Field(False, description="back to the object's precarious default")


class SceneIn(_Strict):
    object: ObjectName
    grasp: GraspName


class RunPatch(_Strict):
    paused: bool | None = None
    speed: Annotated[float | None, Range(0.1, 1.0, "x real time")] = None


class StepsIn(_Strict):
    count: Annotated[int, Range(1, 20000, "ticks of 0.5 ms", integer=True)] = 1


class RecordingIn(_Strict):
    active: bool


class PerturbationIn(_Strict):
    """A probe push (seed 000), a wrist shake (seed 001 III-C) or a force impulse on the
    object, starting delay_s from now. Fields of the other kinds are ignored."""

    kind: Literal["push", "shake", "impulse"]
    delay_s: Annotated[float, Range(0.0, 10.0, "s")] = 0.0
    distance_m: Annotated[float, Range(0.0, 0.05, "m")] = 0.01
    speed_mps: Annotated[float, Range(0.001, 0.2, "m/s")] = 0.04
    direction: Direction = "down"
    count: Annotated[int, Range(1, 10, "pushes", integer=True)] = 1
    interval_s: Annotated[float, Range(0.2, 10.0, "s")] = 1.5
    period_s: Annotated[float, Range(0.05, 5.0, "s")] = 0.5
    amplitude_deg: Annotated[float, Range(0.0, 30.0, "deg")] = 5.0
    duration_s: Annotated[float | None, Range(0.001, 10.0, "s")] = None
    force_n: tuple[
        Annotated[float, Range(-50.0, 50.0, "N")],
        Annotated[float, Range(-50.0, 50.0, "N")],
        Annotated[float, Range(-50.0, 50.0, "N")],
    ] = (0.0, 0.0, -2.0)


def _trial_model() -> type[BaseModel]:
    """TrialIn mirrors app.batch.trial.TrialSpec field by field (its validate() checks ranges)."""
    hints = typing.get_type_hints(TrialSpec)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(TrialSpec):
        kind = hints[f.name]
        if f.name == "pose_model":
            continue  # a server-side file: not for remote clients to name
        if f.name in ("controller_params", "slip_params"):
            fields[f.name] = (dict[str, float | str], Field(default_factory=dict))
        elif f.name == "object":
            fields[f.name] = (ObjectName, f.default)
        elif f.name == "grasp":
            fields[f.name] = (GraspName, f.default)
        elif f.name == "controller":
            fields[f.name] = (ControllerName | None, f.default)
        elif f.name == "preset":
            fields[f.name] = (PresetName | None, f.default)
        elif f.name == "direction":
            fields[f.name] = (Direction, f.default)
        elif f.name == "variability":
            fields[f.name] = (VariabilityLevel, f.default)
        elif f.name == "start":
            fields[f.name] = (StartMode, f.default)
        else:
            fields[f.name] = (kind, f.default)
    return create_model(
        "TrialIn", __config__=ConfigDict(extra="forbid", allow_inf_nan=False), **fields
    )


TrialIn = _trial_model()
