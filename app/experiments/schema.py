"""The experiment file's schema: a pydantic model of every table (app.experiments.spec's
format), from which come both the check of a TOML file, with its "rows[0].trial.object"
locations, and the JSON schema of a posted experiment (POST /api/experiments).

The models say everything about one table that a JSON schema can say: its keys (no others),
each value's type, range and allowed names (a trial setting as its declaration in
core.params says), the required ones, one of two keys where a table takes either. What a
schema cannot say, because it relates one table to another (a paper matrix of the table's
shape, a plot naming a declared metric, a cell index inside the table, an `@learned/NAME`
naming a [[learn]] run, a trial whose settings fit together), is checked when the
experiment is built from the tables (app.experiments.experiment.parse and the modules it
calls); a posted experiment that fails there is accepted and reported failed with the
reason, as a trial that fails is.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainValidator,
    StringConstraints,
    TypeAdapter,
    ValidationError,
    WithJsonSchema,
    create_model,
    model_validator,
)

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import PRESETS
from grasplab.core.models import declared_field
from grasplab.core.params import ParamError, param_infos
from grasplab.sim.objects import OBJECTS

LEARNED = "@learned/"  # a [[learn]] run's result: a trial's cpg or pose model, a run's init
STATS = ("mean", "percent", "count", "largest", "second-largest", "smallest", "second-smallest")
EXPECT = ("less", "greater")  # a claim's direction: the first selection's values below the other's
MAX_COUNT = 100000  # a paper's trials per cell, at most
# How `grasplab experiment run` calls it, and its results folder's name: no path in it.
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$"
# Settings a table may not give, and why.
_REFUSED = {"seed": "set by the experiment's seeds, not per trial"}


class FieldProblem(ValueError):
    """A check's error about one key of the table being validated (its location, below the
    table's)."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(f"{key}: {message}")
        self.key, self.message = key, message


class Table(BaseModel):
    """A table of an experiment file: its own keys only, each value of its declared type (no
    coercion: "1" is not a number, true is not 1)."""

    # Patterns read as a JSON schema validator in Python reads them (its `$` also matches
    # before a final newline), so that the models and the schema agree on every string.
    model_config = ConfigDict(
        extra="forbid", allow_inf_nan=False, strict=True, regex_engine="python-re"
    )

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        """Name an unknown key and the keys the table has (pydantic's own error names none)."""
        if isinstance(data, dict):
            keys = [f.alias or n for n, f in cls.model_fields.items()]
            for k in data:
                if k in _REFUSED and k not in keys:
                    raise FieldProblem(str(k), _REFUSED[k])
                if k not in keys:
                    allowed = ", ".join(keys)
                    raise FieldProblem(str(k), f"unknown key; allowed: {allowed}")
        return data


def typed(check: Callable[[Any], Any], schema: dict[str, Any]) -> Any:
    """A value that takes more than one shape (a count or a list): checked by one function,
    whose error says every shape allowed, and described by its JSON schema."""
    return Annotated[Any, PlainValidator(check), WithJsonSchema(schema)]


def is_number(v: Any) -> bool:
    """A finite number, not a boolean."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def is_int(v: Any) -> bool:
    """A whole number: an int, or a float without a fraction (JSON Schema's integer counts
    2.0 as one, and a JSON client may send it so); not a boolean."""
    if isinstance(v, bool):
        return False
    return isinstance(v, int) or (isinstance(v, float) and math.isfinite(v) and v.is_integer())


def whole(v: Any) -> Any:
    """An integer as its int (2.0 as 2); anything else as it is, for the type check."""
    return int(v) if is_int(v) else v


def integer(lo: int, hi: int | None = None) -> Any:
    """An integer in [lo, hi] in a table: 2.0 taken as 2, as the JSON schema's integer
    allows (the bounds first: after the validator, pydantic would not write them into the
    schema)."""
    return Annotated[int, Field(ge=lo, le=hi), BeforeValidator(whole)]


def names(allowed: tuple[str, ...] | list[str]) -> Any:
    """One of the names; the error lists them."""
    return Literal.__getitem__(tuple(allowed))


# A law's or slip prevention's parameter value in a file: its law may be set by another row
# or column, so its name and range are checked once the cell's trial is made.
_PARAM_VALUE_SCHEMA: dict[str, Any] = {
    "anyOf": [
        {"type": "string"},
        {"type": "boolean"},
        {"type": "number"},
        {"type": "array", "items": {"type": "number"}},
    ]
}


def _param_value(v: Any) -> Any:
    if isinstance(v, str | bool) or is_number(v):
        return v
    if isinstance(v, list) and all(map(is_number, v)):
        return v
    raise ValueError(
        f"expected a parameter value (text, true or false, a number, numbers), got {v!r}"
    )


def _learned_or(choices: tuple[str, ...], doc: str) -> tuple[Any, Any]:
    """A name from choices, or `@learned/NAME` (a [[learn]] run's result)."""

    def check(v: Any) -> Any:
        if isinstance(v, str) and (v in choices or (v.startswith(LEARNED) and len(v) > 9)):
            return v
        allowed = ", ".join(choices)
        raise ValueError(f"unknown {v!r}; allowed: {allowed}, or {LEARNED}NAME of a [[learn]] run")

    schema = {"anyOf": [{"enum": list(choices)}, {"type": "string", "pattern": f"^{LEARNED}.+$"}]}
    return (typed(check, schema), Field(None, description=doc))


def _text(doc: str) -> tuple[Any, Any]:
    return (Annotated[str, StringConstraints(min_length=1)], Field(None, description=doc))


def _settings_fields() -> dict[str, Any]:
    """A trial's settings in a table: TrialSpec's declared fields as declared (core.params),
    the law, the preset, the law's and slip prevention's parameters, the references'
    sources; each optional (the table adds to the ones above it)."""
    fields: dict[str, Any] = {
        i.name: declared_field(i) for i in param_infos(TrialSpec) if i.name not in _REFUSED
    }
    fields |= {
        "controller": (names(tuple(CONTROLLERS)) | None, Field(None, description="the law")),
        "preset": (names(tuple(PRESETS)) | None, Field(None, description="a configuration")),
        "controller_params": (ParamTable, Field(None)),
        "slip_params": (ParamTable, Field(None)),
        "pose_model": _text("seed 001's pose model: a file or @learned/NAME"),
        "cpg": _text("x_ds from a CPG: a Table 5 preset, a file or @learned/NAME"),
        "references_from": (
            names(tuple(OBJECTS)) | None,
            Field(None, description="x_ds: another object's planned slider positions"),
        ),
    }
    return fields


def _learning_fields(required: tuple[str, ...] = (), keep_seed: bool = False) -> dict[str, Any]:
    """A learning run's settings (LearningSpec's declarations); `init` may name a [[learn]]
    run; required: the ones a table must give; keep_seed: a [[learn]] run's own seed (a
    cell's comes from the experiment's seeds)."""
    fields: dict[str, Any] = {
        i.name: declared_field(i, required=i.name in required)
        for i in param_infos(LearningSpec)
        if i.name not in _REFUSED or keep_seed
    }
    init = next(i for i in param_infos(LearningSpec) if i.name == "init")
    fields["init"] = _learned_or(init.choices, init.doc)
    return fields


def model(name: str, fields: dict[str, Any], doc: str = "") -> type[Table]:
    """A table model of generated fields."""
    out: type[Table] = create_model(name, __base__=Table, __doc__=doc, **fields)
    return out


if TYPE_CHECKING:  # models built at import; the type checker sees a table
    TrialSettings = Table
    LearningSettings = Table
    CpgLearn = Table
    ParamValueIn = Any
    ParamTable = Any
else:
    ParamValueIn = typed(_param_value, _PARAM_VALUE_SCHEMA)
    ParamTable = Annotated[dict[str, ParamValueIn], Field(description="a law's parameters")]
    TrialSettings = model("TrialSettings", _settings_fields(), "a trial's settings (TrialSpec)")
    LearningSettings = model(
        "LearningSettings", _learning_fields(), "a learning run's (LearningSpec)"
    )
    # A [[learn]] table that learns a CPG: its name, then a learning run's settings.
    CpgLearn = model(
        "CpgLearn",
        {
            "name": (str, Field(..., description="what @learned/NAME calls it")),
            "what": (Literal["cpg"], Field("cpg", description="what it learns")),
            **_learning_fields(required=("object", "grasp"), keep_seed=True),
        },
        "a CPG learned before the cells (seed 000's PIBB)",
    )


def either(a: str, b: str, keys: tuple[str, str] | None = None) -> Any:
    """A table takes field a or b (keys: as a file calls them), one of them: checked, and
    said in its JSON schema (one_of_schema)."""
    ka, kb = keys or (a, b)

    def one(self: Any) -> Any:
        if (a in self.model_fields_set) == (b in self.model_fields_set):
            raise ValueError(f"give {ka} or {kb}, one of them")
        return self

    return model_validator(mode="after")(one)


def one_of_schema(a: str, b: str) -> dict[str, Any]:
    return {"oneOf": [{"required": [a]}, {"required": [b]}]}


def tag(v: Any, key: str, default: str) -> str:
    """Which kind of table v is (a table as read, or its model when written back): `key`,
    or the default kind where a table leaves it out."""
    tag = v.get(key, default) if isinstance(v, dict) else getattr(v, key, default)
    return str(tag)


def check(kind: Any, data: Any, where: str) -> Any:
    """Data validated against a model (or a type), its values in their declared types (2.0
    as 2 where an integer is declared), a table as plain data with only the keys it had;
    raises ParamError naming the first entry at fault as `where.rows[0].trial.object: ...`."""
    try:
        value = TypeAdapter(kind).validate_python(data)
    except ValidationError as e:
        raise ParamError(message(e.errors()[0], where)) from None
    if isinstance(value, Table):
        return value.model_dump(mode="json", by_alias=True, exclude_unset=True)
    return value


# The tags of the tables that come in kinds (pydantic puts the chosen kind in a location).
_TAGS = frozenset({"trials", "learning", "cpg", "poses", "bars", "costs", "grid", "traces"})


_EXPECTED = {
    "int_type": "an integer",
    "float_type": "a number",
    "finite_number": "a finite number",
    "bool_type": "true or false",
    "string_type": "text",
}


def message(e: Any, where: str) -> str:
    """One pydantic error as a file's error: `where.rows[0].trial.object: what is wrong`."""
    path = where
    for i, part in enumerate(e.get("loc", ())):
        if isinstance(part, int):
            path += f"[{part}]"
        elif part in _TAGS and (i == 0 or isinstance(e["loc"][i - 1], int)):
            continue
        else:
            path += f".{part}"
    kind, got = e.get("type", ""), e.get("input")
    error = (e.get("ctx") or {}).get("error")
    if isinstance(error, FieldProblem):
        return f"{path}.{error.key}: {error.message}"
    msg = str(e.get("msg", "invalid")).removeprefix("Value error, ")
    last = path.rsplit(".", 1)[-1]
    msg = msg.removeprefix(f"{last}: ")  # a declaration's message names its field itself
    ctx = e.get("ctx") or {}
    if kind == "missing":
        msg = "required"
    elif kind == "literal_error":
        allowed = str(ctx.get("expected", "")).replace("'", "").replace(" or ", ", ")
        msg = f"unknown {got!r}; allowed: {allowed}"
    elif kind == "union_tag_invalid":
        allowed = str(ctx.get("expected_tags", "")).replace("'", "")
        tag = str(ctx.get("discriminator", "")).strip("'")
        return f"{path}.{tag}: unknown {ctx.get('tag')!r}; allowed: {allowed}"
    elif kind == "string_pattern_mismatch" and path.endswith(".[key]"):
        path = path.removesuffix(".[key]")
        return (
            f"{path}: unknown setting; allowed: a trial setting, or "
            "controller_params.NAME, slip_params.NAME"
        )
    elif kind == "string_pattern_mismatch":
        msg = (
            f"{got!r} is not a name of letters, digits and . _ - (starting with a letter or digit)"
        )
    elif kind in ("greater_than_equal", "less_than_equal", "greater_than", "less_than"):
        msg = f"{got!r} is out of range ({msg.lower()})"
    elif kind in ("dict_type", "model_type", "model_attributes_type"):
        msg = f"expected a table, got {got!r}"
    elif kind == "list_type":
        msg = f"expected a list, got {got!r}"
    elif kind == "too_short":
        msg = f"expected a list of at least {ctx.get('min_length')} entries"
    elif kind in _EXPECTED:
        msg = f"expected {_EXPECTED[kind]}, got {got!r}"
    elif kind.endswith("_type") or kind.endswith("_parsing"):
        msg = f"{msg.lower().removeprefix('input should be ')}, got {got!r}"
        msg = "expected " + msg
    return f"{path}: {msg}"
