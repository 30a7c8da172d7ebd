"""HTTP request models, generated from the same specs as the dashboard's controls.

Every range, allowed name and field of a request is in its JSON schema, so that what the
schema allows the server accepts and what it does not the server rejects (422, naming the
field): the laws' and slip prevention's parameters (core.params), the perturbation
requests (sim.perturb, a union tagged by kind), the trial (app.batch.trial, a union tagged
by the law, each with that law's parameters and presets).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any, Literal, Union

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    GetCoreSchemaHandler,
    GetJsonSchemaHandler,
    create_model,
)
from pydantic_core import core_schema

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments.document import ExperimentFile
from grasplab.app.experiments.schema import integer
from grasplab.app.experiments.spec import catalogue
from grasplab.app.live.settings import (
    LAB_REFERENCE_SOURCES,
    GripControls,
    RunControls,
    SceneControls,
    StepControls,
)
from grasplab.app.live.settings import REFERENCE_SOURCES as LIVE_REFERENCE_SOURCES
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.cpg import CPG_PRESETS
from grasplab.controllers.presets import PRESETS
from grasplab.controllers.slip import SlipParams
from grasplab.core.models import STRICT, declared_field, params_model
from grasplab.core.params import check_range, param_infos
from grasplab.sim.drag import DragRequest
from grasplab.sim.hand import HandParams
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.perturb import DIRECTIONS, REQUESTS
from grasplab.sim.plans import reachable_objects
from grasplab.sim.scene import STARTS
from grasplab.sim.sensors import READINGS
from grasplab.sim.variability import LEVELS, START_GRASPS

CONTROLLER_PARAMS = {
    name: params_model(c.params_type, f"{name.capitalize()}Params", partial=False)
    for name, c in CONTROLLERS.items()
}
CONTROLLER_PATCH = {
    name: params_model(c.params_type, f"{name.capitalize()}ParamsPatch", partial=True)
    for name, c in CONTROLLERS.items()
}
SLIP_PATCH = params_model(SlipParams, "SlipParamsPatch", partial=True)


def _one_of_names(allowed: tuple[str, ...]) -> Any:
    """The error names the field it is in (the error formatter puts the field first)."""

    def check(v: str) -> str:
        if v not in allowed:
            raise ValueError(f"unknown {v!r}; allowed: {', '.join(allowed)}")
        return v

    return AfterValidator(check)


def _names(what: str, allowed: tuple[str, ...]) -> Any:
    """A name from a catalogue, the allowed values in the schema as an enum."""
    return Annotated[str, Field(json_schema_extra={"enum": list(allowed)}), _one_of_names(allowed)]


ACTIONS = tuple(sorted({a for c in CONTROLLERS.values() for a in c.actions}))
if TYPE_CHECKING:  # names built at import; the type checker sees strings
    ControllerName = str
    ObjectName = str
    GraspName = str
    Direction = str
    FsrReading = str
    PresetName = str
    VariabilityLevel = str
    StartMode = str
    StartGrasp = str
    ActionName = str
    CpgPresetName = str
else:
    ControllerName = _names("controller", tuple(CONTROLLERS))
    ObjectName = _names("object", tuple(OBJECTS))
    GraspName = _names("grasp", GRASPS)
    Direction = _names("direction", tuple(DIRECTIONS))
    FsrReading = _names("fsr_reads", READINGS)
    PresetName = _names("preset", tuple(PRESETS))
    VariabilityLevel = _names("variability", LEVELS)
    StartMode = _names("start", STARTS)
    StartGrasp = _names("start_grasp", START_GRASPS)
    ActionName = _names("action", ACTIONS)
    CpgPresetName = _names("cpg", tuple(CPG_PRESETS))


class Range:
    """Annotation metadata: a number in [lo, hi] (unit), checked before pydantic's own type
    check so that the 422 message names the whole allowed range; also in the JSON schema."""

    def __init__(self, lo: float, hi: float, unit: str = "", integer: bool = False) -> None:
        self.lo, self.hi, self.unit, self.integer = lo, hi, unit, integer

    def check(self, v: object) -> object:
        if v is not None:  # the field name is added by the API's error handler
            x = check_range("", v, self.lo, self.hi, self.unit, self.integer)
            return int(x) if self.integer else v
        return v

    def __get_pydantic_core_schema__(self, source: Any, handler: GetCoreSchemaHandler) -> Any:
        return core_schema.no_info_before_validator_function(self.check, handler(source))

    def __get_pydantic_json_schema__(self, schema: Any, handler: GetJsonSchemaHandler) -> Any:
        out = handler(schema)
        target = out
        if "anyOf" in out:  # Optional: the bounds belong to the number branch
            target = next(s for s in out["anyOf"] if s.get("type") in ("number", "integer"))
        target.update(minimum=self.lo, maximum=self.hi)
        if self.unit:
            target["unit"] = self.unit
        return out


ExperimentName: Any = Literal.__getitem__(tuple(catalogue()))


class _Strict(BaseModel):
    model_config = STRICT


class ControllerIn(_Strict):
    name: ControllerName = Field(description="the control law")


class PresetIn(_Strict):
    name: PresetName = Field(description="a named configuration (GET /api/presets)")


class ActionIn(_Strict):
    name: ActionName = Field(description="an action of a law; 409 if the running law lacks it")


class SlipIn(_Strict):
    enabled: bool = Field(description="slip prevention on (e_s of seed 000 eq. 10)")


# The live lab's own inputs (app.live.settings). A grip body may set a strength, some
# fingers, or default; an empty one changes nothing.
GRIP_IN = params_model(GripControls, "GripIn", partial=True)
# Not every object can be held in every grasp (the hand cannot reach both sides of a book in
# a pinch): the schema lists, per grasp, the objects whose plan exists, so a request the
# schema allows is one the lab can build.
REACHABLE = {g: reachable_objects(g, HandParams()) for g in GRASPS}
_SCENE_BASE = params_model(SceneControls, "SceneBase", partial=False, required=True)


class SCENE_IN(_SCENE_BASE):  # type: ignore[valid-type,misc]  # a model built at import
    model_config = ConfigDict(
        **STRICT,
        title="SceneIn",
        json_schema_extra={
            "anyOf": [
                {"properties": {"grasp": {"const": g}, "object": {"enum": list(objs)}}}
                for g, objs in REACHABLE.items()
            ]
        },
    )


RUN_PATCH = params_model(RunControls, "RunPatch", partial=True)
# A drag's request (sim.drag): where the held point is, required; the spring's settings.
DRAG_IN: type[BaseModel] = create_model(
    "DragIn",
    __config__=STRICT,
    **{i.name: declared_field(i, required=i.name == "target_m") for i in param_infos(DragRequest)},
)
STEPS_IN = params_model(StepControls, "StepsIn", partial=False)
LEARNING_IN = params_model(LearningSpec, "LearningIn", partial=False)


class RecordingIn(_Strict):
    active: bool


class ExperimentIn(_Strict):
    """A shipped experiment by name, or an experiment's tables (app.experiments.document's
    schema: every table's keys, types, ranges and names): one of the two."""

    model_config = ConfigDict(**STRICT, json_schema_extra={"minProperties": 1, "maxProperties": 1})
    name: ExperimentName = Field(None, description="a shipped experiment (its catalogue)")
    # Absent rather than null: the schema allows one of the two keys, neither null.
    spec: ExperimentFile = Field(None, description="the tables of an experiment file, as JSON")


_Tick: Any = integer(0)  # 2.0 taken as 2: JSON Schema's integer allows it
_Seconds: Any = Annotated[float, Field(ge=0.0)]


class ForkIn(_Strict):
    """A moment of the history kept to continue from (app.live.history): a frame's tick, or
    a time (the newest frame at or before it): one of the two."""

    model_config = ConfigDict(**STRICT, json_schema_extra={"minProperties": 1, "maxProperties": 1})
    # Absent rather than null, as ExperimentIn's keys (None: the default when not given).
    tick: _Tick = Field(None, description="a frame's tick, from the session's start")
    time_s: _Seconds = Field(None, description="simulated time, s")


def _request_model(kind: str, cls: type) -> type[BaseModel]:
    """One perturbation request: its kind as the tag, then its own fields (no others)."""
    base = params_model(cls, f"{kind.capitalize()}Request", partial=False, also=("kind",))
    tag: Any = Literal[kind]
    model: type[BaseModel] = create_model(
        f"{kind.capitalize()}In",
        __base__=base,
        kind=(tag, Field(description="the perturbation's kind")),
    )
    return model


PERTURBATION_MODELS = {k: _request_model(k, cls) for k, cls in REQUESTS.items()}


def _references_model(source: str, field: tuple[str, Any, str] | None) -> type[BaseModel]:
    tag: Any = Literal[source]
    fields: dict[str, Any] = {"source": (tag, Field(description="where x_ds comes from"))}
    if field is not None:
        name, kind, doc = field
        fields[name] = (kind, Field(description=doc))
    model: type[BaseModel] = create_model(
        f"{source.capitalize()}References", __config__=STRICT, **fields
    )
    return model


# Where x_ds comes from, a union told apart by `source`; each variant names what it needs.
_REFERENCE_NEEDS: dict[str, tuple[str, Any, str] | None] = {
    "planner": None,
    "cpg": ("preset", CpgPresetName, "a seed 000 Table 5 preset"),
    "job": ("job", Annotated[int, Range(1, 2**31 - 1, integer=True)], "a learning job"),
    "object": ("object", ObjectName, "the object whose planned slider positions"),
}
REFERENCE_MODELS = {k: _references_model(k, _REFERENCE_NEEDS[k]) for k in LAB_REFERENCE_SOURCES}
REFERENCE_SOURCES = LAB_REFERENCE_SOURCES
# A trial runs in a worker, away from the lab's learning jobs: planner, preset or object.
_TRIAL_REFS = tuple(REFERENCE_MODELS[k] for k in LIVE_REFERENCE_SOURCES)
TrialReferences: Any = Annotated[Union.__getitem__(_TRIAL_REFS), Field(discriminator="source")]


def _trial_model(law: str) -> type[BaseModel]:
    """The trial request of one law: TrialSpec's declared fields as declared, `controller`
    the tag, its own presets and parameters only, and where x_ds comes from."""
    presets = tuple(n for n, p in PRESETS.items() if p.law == law)
    tag: Any = Literal[law]
    names: Any = Literal.__getitem__(presets) if presets else None
    preset_type: Any = names | None if presets else None
    fields: dict[str, Any] = {
        "controller": (tag, Field(description="the law (the union's tag)")),
        "preset": (preset_type, Field(None, description="one of this law's presets")),
        "references": (
            TrialReferences | None,
            Field(None, description="where x_ds comes from (default: the planner)"),
        ),
        "controller_params": (CONTROLLER_PATCH[law], Field(default_factory=CONTROLLER_PATCH[law])),
        "slip_params": (SLIP_PATCH, Field(default_factory=SLIP_PATCH)),
    }
    fields |= {i.name: declared_field(i) for i in param_infos(TrialSpec)}
    model: type[BaseModel] = create_model(f"{law.capitalize()}TrialIn", __config__=STRICT, **fields)
    return model


TRIAL_MODELS = {law: _trial_model(law) for law in CONTROLLERS}


def _tagged(models: dict[str, type[BaseModel]], tag: str) -> Any:
    """A union of the models, told apart by the field tag."""
    return Annotated[Union.__getitem__(tuple(models.values())), Field(discriminator=tag)]


if TYPE_CHECKING:  # unions built at import; the type checker sees a model
    PerturbationIn = BaseModel
    TrialIn = BaseModel
    ReferencesIn = BaseModel
else:
    PerturbationIn = _tagged(PERTURBATION_MODELS, "kind")
    TrialIn = _tagged(TRIAL_MODELS, "controller")
    ReferencesIn = _tagged(REFERENCE_MODELS, "source")


def trial_spec(body: BaseModel) -> TrialSpec:
    """The TrialSpec of a validated trial request."""
    values = body.model_dump()
    for key in ("controller_params", "slip_params"):
        values[key] = {k: v for k, v in values[key].items() if v is not None}
        for k, v in values[key].items():
            if isinstance(v, list):
                values[key][k] = tuple(v)
    for key in ("force_ref_n", "offset_m"):
        if values.get(key) is not None:
            values[key] = tuple(values[key])
    refs = values.pop("references", None) or {"source": "planner"}
    values["cpg"] = refs.get("preset") if refs["source"] == "cpg" else None
    values["references_from"] = refs.get("object") if refs["source"] == "object" else None
    return TrialSpec(**values)


def _config_model(law: str) -> type[BaseModel]:
    """B's configuration in an A/B comparison, whole: the law (the union's tag), one of its
    presets, its parameters and slip prevention's over the preset's, slip prevention on or
    off. Every request its schema allows is a configuration the trial can run."""
    presets = tuple(n for n, p in PRESETS.items() if p.law == law)
    tag: Any = Literal[law]
    names: Any = Literal.__getitem__(presets) if presets else None
    slip = next(i for i in param_infos(TrialSpec) if i.name == "slip")
    fields: dict[str, Any] = {
        "controller": (tag, Field(description="B's law (the union's tag)")),
        "preset": (
            names | None if presets else None,
            Field(None, description="one of this law's presets (default: none)"),
        ),
        "controller_params": (CONTROLLER_PATCH[law], Field(default_factory=CONTROLLER_PATCH[law])),
        "slip_params": (SLIP_PATCH, Field(default_factory=SLIP_PATCH)),
        "slip": declared_field(slip),
    }
    model: type[BaseModel] = create_model(
        f"{law.capitalize()}ConfigIn", __config__=STRICT, **fields
    )
    return model


CONFIG_MODELS = {law: _config_model(law) for law in CONTROLLERS}
if TYPE_CHECKING:
    ConfigIn = BaseModel
else:
    ConfigIn = _tagged(CONFIG_MODELS, "controller")


class ComparisonIn(_Strict):
    """An A/B comparison: the trial (A, in its own configuration) and B's configuration;
    both run from the trial's seeded start."""

    trial: TrialIn = Field(description="the trial and A's configuration, as POST /api/trials")
    b: ConfigIn = Field(description="B's configuration: law, preset, parameters, slip")


def config(body: BaseModel) -> dict[str, Any]:
    """B's configuration of a validated comparison, as TrialSpec's fields."""
    values = body.model_dump()
    for key in ("controller_params", "slip_params"):
        values[key] = {
            k: tuple(v) if isinstance(v, list) else v
            for k, v in values[key].items()
            if v is not None
        }
    return values
