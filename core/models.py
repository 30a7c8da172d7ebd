"""Pydantic models from the parameter declarations (core.params): one field per declaration,
with its kind and range or choices, unit, meaning and default, so that the HTTP schemas and
the experiment files' schema check what the declarations allow, in their words."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, create_model, model_validator

from grasplab.core.params import ParamInfo, ParamValue, check_value, param_infos

STRICT = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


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


def _spec_type(info: ParamInfo) -> tuple[Any, dict[str, Any]]:
    """The Python type and the extra JSON schema of one spec'd parameter."""
    if info.kind == "choice":
        return str, {"enum": list(info.choices)}
    if info.kind == "switch":
        return bool, {}
    bounds = {"minimum": info.min, "maximum": info.max, "unit": info.unit}
    if info.kind == "integer":
        return int, bounds
    if info.kind == "vector":
        item = {"type": "number", "minimum": info.min, "maximum": info.max}
        n = info.length
        return tuple[float, ...], {"items": item, "minItems": n, "maxItems": n, "unit": info.unit}
    return float, bounds


def declared_field(info: ParamInfo, *, partial: bool = False, required: bool = False) -> Any:
    """A pydantic field (type, Field) from one declaration (core.params): its kind and range
    or choices, unit, meaning and default; partial: null leaves it out (a PATCH); optional
    declarations take null too."""
    base, extra = _spec_type(info)
    nullable = partial or info.optional
    if nullable and "enum" in extra:
        extra = {"enum": [*extra["enum"], None]}  # null: not given
    meta = Field(
        default=... if required else None if partial else info.default,
        title=info.title,
        description=info.doc,
        json_schema_extra=extra,
    )
    kind = base | None if nullable else base
    return (Annotated[kind, BeforeValidator(_checker(info))], meta)


def params_model(
    cls: type, title: str, *, partial: bool, also: tuple[str, ...] = (), required: bool = False
) -> type[BaseModel]:
    """A pydantic model of a params dataclass: every field of its kind and range, with its
    unit; partial (PATCH) makes every field optional, required makes every field needed;
    also: fields a subclass adds."""
    infos = param_infos(cls)
    fields = {i.name: declared_field(i, partial=partial, required=required) for i in infos}
    names = tuple(i.name for i in infos) + also
    model: type[BaseModel] = create_model(
        title,
        __config__=STRICT,
        __validators__={"unknown": _forbid_unknown(names)},
        **fields,
    )
    return model
