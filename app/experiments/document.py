"""An experiment file's tables as models (app.experiments.schema's machinery): a trials
experiment or, with `kind = "learning"`, a learning one. `check_file` checks a file's tables
against them; `ExperimentFile` is a posted experiment's request type (app.web.models)."""

from __future__ import annotations

from importlib import resources
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import ConfigDict, Discriminator, Field, Tag, model_validator

from grasplab.app.experiments.declaring import entries
from grasplab.app.experiments.schema import (
    EXPECT,
    MAX_COUNT,
    STATS,
    CpgLearn,
    FieldProblem,
    LearningSettings,
    ParamValueIn,
    Table,
    TrialSettings,
    check,
    either,
    integer,
    is_int,
    is_number,
    names,
    one_of_schema,
    tag,
    typed,
    whole,
)
from grasplab.app.experiments.values import LEARNING_VALUES, VALUES
from grasplab.core.register import KINDS as SOURCE_KINDS
from grasplab.core.register import REGISTER
from grasplab.sim.variability import START_GRASPS

_COUNT = {"type": "integer", "minimum": 1, "maximum": MAX_COUNT}
_COUNT_OR_EMPTY = {"anyOf": [_COUNT, {"const": ""}]}
_INDEX = {"type": "integer", "minimum": 0}
_NUMBERS_2 = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}


def _count_or_none(v: Any) -> Any:
    if v == "" or (is_int(v) and 1 <= v <= MAX_COUNT):
        return whole(v)
    raise ValueError(f'expected a count of trials in [1, {MAX_COUNT}] or "" (none), got {v!r}')


def _seeds(v: Any) -> Any:
    if is_int(v) and 1 <= v <= 1000:
        return whole(v)
    if isinstance(v, list) and v and all(is_int(s) and s >= 0 for s in v):
        return [whole(s) for s in v]
    raise ValueError(f"expected a count in [1, 1000] or a list of seeds (integers >= 0), got {v!r}")


def _paper_cell(v: Any) -> Any:
    if v == "" or is_number(v) or (isinstance(v, list) and len(v) == 2 and all(map(is_number, v))):
        return v
    raise ValueError(f'expected a number, [mean, sd] or "" (none), got {v!r}')


def _paper_n(v: Any) -> Any:
    if not isinstance(v, list):
        return _count_or_none(v)
    if all(isinstance(r, list) for r in v):
        return [[_count_or_none(x) for x in r] for r in v]
    raise ValueError(f"expected a count, or rows of counts, got {v!r}")


def _indexes(v: Any) -> Any:
    if is_int(v) and v >= 0:
        return whole(v)
    if isinstance(v, list) and v and all(is_int(x) and x >= 0 for x in v):
        return [whole(x) for x in v]
    raise ValueError(f"expected an index or a list of indexes (integers >= 0), got {v!r}")


def _scale(v: Any) -> Any:
    if is_number(v) and v != 0:
        return v
    raise ValueError(f"expected a non-zero number, got {v!r}")


_CALIBRATED = tuple(e.name for e in entries() if e.source.kind == "calibrated")


def _calibrated(v: Any) -> Any:
    """A register entry declared calibrated: a calibration experiment chooses it (a paper
    or assumed value has nothing to choose)."""
    if v in _CALIBRATED:
        return v
    if isinstance(v, str) and v in REGISTER:
        raise ValueError(f"{v!r} is declared {REGISTER[v].source.kind}, not calibrated")
    raise ValueError(f"{v!r} is not a register entry (grasplab assumptions)")


def _vary_key(settings: type[Table]) -> Any:
    """A vary key: a setting, or one parameter of the law's or slip prevention's."""
    mapped = ("controller_params", "slip_params")
    plain = "|".join(f for f in settings.model_fields if f not in mapped)
    pattern = rf"^({plain})$|^(controller_params|slip_params)\.[A-Za-z_][A-Za-z0-9_]*$"
    return Annotated[str, Field(pattern=pattern)]


_SHIPPED = tuple(
    sorted(
        e.name.removesuffix(".toml")
        for e in resources.files(__package__).joinpath("catalogue").iterdir()
        if e.name.endswith(".toml")
    )
)
if TYPE_CHECKING:  # types built at import; the type checker sees Any
    Index = int
    PoseSeeds = int
    CountOrNone = Any
    Seeds = Any
    PaperCell = Any
    PaperN = Any
    Indexes = Any
    Scale = Any
    Calibrated = Any
    TrialValue = Any
    LearningValue = Any
    Stat = Any
    Expect = Any
    SourceKind = Any
    StartGrasp = Any
    ScanRegister = Any
    Shipped = Any
    TrialVaryKey = Any
    LearningVaryKey = Any
    Values = Any
else:
    Index = integer(0)
    PoseSeeds = integer(1, 20)
    # Values that take more than one shape, each with its JSON schema.
    CountOrNone = typed(_count_or_none, _COUNT_OR_EMPTY)
    Seeds = typed(
        _seeds,
        {"anyOf": [{**_COUNT, "maximum": 1000}, {"type": "array", "items": _INDEX, "minItems": 1}]},
    )
    PaperCell = typed(_paper_cell, {"anyOf": [{"type": "number"}, _NUMBERS_2, {"const": ""}]})
    PaperN = typed(
        _paper_n,
        {
            "anyOf": [
                _COUNT_OR_EMPTY,
                {"type": "array", "items": {"type": "array", "items": _COUNT_OR_EMPTY}},
            ]
        },
    )
    Indexes = typed(
        _indexes, {"anyOf": [_INDEX, {"type": "array", "items": _INDEX, "minItems": 1}]}
    )
    Scale = typed(_scale, {"type": "number", "not": {"const": 0}})
    Calibrated = typed(_calibrated, {"enum": list(_CALIBRATED)})
    # Names from the lab's catalogues.
    TrialValue = names(tuple(VALUES))
    LearningValue = names(tuple(LEARNING_VALUES))
    Stat = names(STATS)
    Expect = names(EXPECT)
    SourceKind = names(SOURCE_KINDS)
    StartGrasp = names(START_GRASPS)
    ScanRegister = names(tuple(e.name for e in entries() if e.scan))
    Shipped = names(_SHIPPED)
    TrialVaryKey = _vary_key(TrialSettings)
    LearningVaryKey = _vary_key(LearningSettings)
    Values = Annotated[list[ParamValueIn], Field(min_length=1)]


# A key a table may leave out, with no value a table could give for it instead: TOML has no
# null, so neither has the schema (JSON's null is refused).
ABSENT: Any = None
_CLOSED: Any = {"additionalProperties": False}  # a vary table's keys: the pattern's only


class Axis(Table):
    """A row or a column: a label, its settings over the experiment's, values per
    repetition (cycled), the paper's trials per cell."""

    label: str
    paper_n: CountOrNone = None


class TrialsAxis(Axis):
    trial: TrialSettings = Field(ABSENT)
    vary: dict[TrialVaryKey, Values] = Field(default_factory=dict, json_schema_extra=_CLOSED)


class LearningAxis(Axis):
    trial: LearningSettings = Field(ABSENT)
    vary: dict[LearningVaryKey, Values] = Field(default_factory=dict, json_schema_extra=_CLOSED)


class Metric(Table):
    """A per-trial value's aggregate (`of`: app.experiments.values), with the paper's
    numbers (rows x columns) beside it."""

    name: str
    stat: Stat = "mean"
    label: str = ""
    scale: Scale = 1.0  # on each trial's value (1000: m shown as mm)
    paper: list[list[PaperCell]] = Field(ABSENT)  # rows x columns: a number, [mean, sd] or ""
    paper_n: PaperN = None
    agreement: Literal["test", "none"] = "test"
    why: str = ""  # why not compared, with agreement = "none"


class TrialsMetric(Metric):
    of: TrialValue
    where: TrialValue = Field(ABSENT)  # only the trials whose value is 1


class LearningMetric(Metric):
    of: LearningValue
    where: LearningValue = Field(ABSENT)


class BarsPlot(Table):
    kind: Literal["bars"]  # sim beside paper with error bars
    metric: str  # a declared metric
    title: str = ""


class GridPlot(Table):
    kind: Literal["grid"]  # each trial's start offset by layer, marked by a metric
    metric: str
    title: str = ""


class CostsPlot(Table):
    kind: Literal["costs"]  # a learning experiment's cost curves, one per cell
    title: str = ""


class TracesPlot(Table):
    kind: Literal["traces"]  # one trial's recorded series
    row: Index = 0
    column: Index = 0
    seed: Index = 0  # the repetition
    series: Annotated[list[str], Field(min_length=1)]  # column patterns (globs)
    title: str = ""


TrialsPlot: Any = Annotated[
    BarsPlot | GridPlot | CostsPlot | TracesPlot, Field(discriminator="kind")
]
LearningPlot: Any = Annotated[BarsPlot | GridPlot | CostsPlot, Field(discriminator="kind")]


class Selection(Table):
    """Cells of a metric a claim pools: rows and columns (absent: all of them)."""

    metric: str = Field(ABSENT)
    rows: Indexes = None
    columns: Indexes = None


class Claim(Table):
    """A conclusion of the paper: a's values `expect` (less, greater) than b's or than."""

    model_config = ConfigDict(**Table.model_config, json_schema_extra=one_of_schema("b", "than"))
    name: str
    metric: str = Field(ABSENT)
    expect: Expect
    a: Selection
    b: Selection = Field(ABSENT)
    than: float = Field(ABSENT)
    text: str = ""  # the paper's words
    _one = either("b", "than")


class Scan(Table):
    """An unstated value run at several settings: `path` as --set takes it, and its values
    or a register entry's scan."""

    model_config = ConfigDict(
        **Table.model_config, json_schema_extra=one_of_schema("values", "register")
    )
    path: Annotated[str, Field(min_length=1)]
    values: Annotated[list[Any], Field(min_length=2)] = Field(ABSENT)
    # (`register` is a method of every class: the field has another name, the key is the same)
    entry: ScanRegister = Field(ABSENT, alias="register")
    _one = either("values", "entry", ("values", "register"))


class Assumption(Table):
    """An unstated value that lives in the file, with its source (core.register)."""

    name: str
    value: Any
    unit: str = ""
    source: SourceKind
    text: str


class PosesLearn(Table):
    """Seed 001's pose model learned before the cells."""

    name: str
    what: Literal["poses"]
    seeds: PoseSeeds = 2
    start_grasp: StartGrasp = "planned"


Learn: Any = Annotated[
    Annotated[CpgLearn, Tag("cpg")] | Annotated[PosesLearn, Tag("poses")],
    Discriminator(lambda v: tag(v, "what", "cpg")),
]
Name = Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$")]


class Experiment(Table):
    """An experiment file (app.experiments.spec): rows x columns of cells, each repeated
    over seeds, the values aggregated, the paper's numbers and claims beside them. A file
    that extends a shipped one may leave out its rows and metrics."""

    model_config = ConfigDict(
        **Table.model_config,
        json_schema_extra={"anyOf": [{"required": ["rows", "metrics"]}, {"required": ["extends"]}]},
    )

    name: Name
    paper: str = ""
    figure: str = ""
    measures: str = ""
    seeds: Seeds = 1
    learn: list[Learn] = Field(default_factory=list)
    skip: list[Annotated[list[Index], Field(min_length=2, max_length=2)]] = Field(
        default_factory=list
    )
    paper_n: CountOrNone = None
    claims: list[Claim] = Field(default_factory=list)
    scan: list[Scan] = Field(default_factory=list)
    extends: Shipped = Field(ABSENT)
    assumptions: list[Assumption] = Field(default_factory=list)
    calibrates: list[Calibrated] = Field(default_factory=list)

    @model_validator(mode="after")
    def _tables(self) -> Any:
        for key in ("rows", "metrics"):
            if self.extends is None and key not in self.model_fields_set:
                raise FieldProblem(key, "required (or extends = a shipped experiment)")
        return self


class TrialsExperiment(Experiment):
    kind: Literal["trials"] = "trials"
    trial: TrialSettings = Field(ABSENT)
    rows: Annotated[list[TrialsAxis], Field(min_length=1)] = Field(ABSENT)
    columns: Annotated[list[TrialsAxis], Field(min_length=1)] = Field(ABSENT)
    metrics: Annotated[list[TrialsMetric], Field(min_length=1)] = Field(ABSENT)
    plots: list[TrialsPlot] = Field(default_factory=list)


class LearningExperiment(Experiment):
    """A learning experiment: each cell's repetition a learning run."""

    kind: Literal["learning"]
    trial: LearningSettings = Field(ABSENT)
    rows: Annotated[list[LearningAxis], Field(min_length=1)] = Field(ABSENT)
    columns: Annotated[list[LearningAxis], Field(min_length=1)] = Field(ABSENT)
    metrics: Annotated[list[LearningMetric], Field(min_length=1)] = Field(ABSENT)
    plots: list[LearningPlot] = Field(default_factory=list)


ExperimentFile: Any = Annotated[
    Annotated[TrialsExperiment, Tag("trials")] | Annotated[LearningExperiment, Tag("learning")],
    Discriminator(lambda v: tag(v, "kind", "trials")),
]


def check_file(declared: Any, where: str) -> dict[str, Any]:
    """The file's tables checked against their models, each value in its declared type;
    raises ParamError naming the first entry that its table's model refuses
    (`where.rows[0].trial.object: ...`)."""
    out: dict[str, Any] = check(ExperimentFile, declared, where)
    return out
