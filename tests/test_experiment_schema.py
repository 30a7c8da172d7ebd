"""The experiment file's schema (app.experiments.document): what its JSON schema allows, the
models accept, and what it refuses they refuse with one error naming the entry; read by a
JSON schema validator of its own (jsonschema), not by the models that made it."""

from __future__ import annotations

import copy
import tomllib
from typing import Any

import jsonschema
import pytest
from pydantic import TypeAdapter

from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments.document import ExperimentFile, check_file
from grasplab.app.experiments.experiment import parse
from grasplab.app.experiments.spec import catalogue
from grasplab.core.params import ParamError

SCHEMA = TypeAdapter(ExperimentFile).json_schema()
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)

SMALL: dict[str, Any] = {
    "name": "small",
    "seeds": 2,
    "trial": {"preset": "seed000", "duration_s": 1.5, "pushes": 0},
    "rows": [{"label": "cup", "trial": {"object": "cup", "grasp": "tri"}}],
    "columns": [{"label": "slip on", "trial": {"slip": True}, "vary": {"speed_mps": [0.02]}}],
    "metrics": [{"name": "held_pct", "of": "held", "stat": "percent", "paper": [[100]]}],
    "plots": [{"kind": "traces", "series": ["force_*_n"]}],
    "claims": [{"name": "c", "expect": "greater", "a": {"rows": 0}, "than": 50}],
    "scan": [{"path": "trial.safety_factor", "register": "trial.safety_factor"}],
    "learn": [{"name": "p", "what": "poses"}],
}


def test_every_shipped_file_is_valid_under_the_json_schema() -> None:
    files = catalogue()
    assert len(files) > 20
    for name, path in files.items():
        declared = tomllib.loads(path.read_text())
        errors = [e.message for e in VALIDATOR.iter_errors(declared)]
        assert errors == [], f"{name}: {errors[:2]}"
        check_file(declared, name)  # and the models accept it


def test_the_schema_refuses_unknown_keys_itself() -> None:
    """Unknown keys are refused by the schema (additionalProperties: false), at every level."""
    assert SCHEMA["$defs"]["TrialsExperiment"]["additionalProperties"] is False
    assert SCHEMA["$defs"]["TrialSettings"]["additionalProperties"] is False
    assert VALIDATOR.is_valid(SMALL)
    check_file(SMALL, "small")


def _set(d: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    out = copy.deepcopy(d)
    at: Any = out
    for p in path[:-1]:
        at = at[p]
    at[path[-1]] = value
    return out


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("colour",), "red", "small.colour: unknown key; allowed: name,"),
        (("rows", 0, "trial", "teapot"), 1, "small.rows[0].trial.teapot: unknown key"),
        (("rows", 0, "trial", "speed_mps"), 3.0, "rows[0].trial.speed_mps: 3 is out of range"),
        (("rows", 0, "trial", "object"), "teapot", "rows[0].trial.object: unknown 'teapot'"),
        (("rows", 0, "trial", "slip"), "yes", "rows[0].trial.slip: expected true or false"),
        (("rows", 0, "trial", "pushes"), 1.5, "rows[0].trial.pushes: 1.5 is not an integer"),
        (("rows", 0, "trial", "seed"), 3, "rows[0].trial.seed: set by the experiment's seeds"),
        (("rows", 0, "label"), 7, "small.rows[0].label: expected text, got 7"),
        (
            ("columns", 0, "vary", "nonsense"),
            [1],
            "small.columns[0].vary.nonsense: unknown setting",
        ),
        (("seeds",), 0, "small.seeds: expected a count in [1, 1000] or a list of seeds"),
        (("seeds",), True, "small.seeds: expected a count in [1, 1000]"),
        (("name",), "../etc", "small.name: '../etc' is not a name"),
        (("rows",), [], "small.rows: expected a list of at least 1 entries"),
        (("metrics", 0, "of"), "grip", "small.metrics[0].of: unknown 'grip'; allowed: "),
        (("metrics", 0, "scale"), 0, "small.metrics[0].scale: expected a non-zero number"),
        (("metrics", 0, "paper"), [["many"]], "metrics[0].paper[0][0]: expected a number"),
        (("plots", 0, "kind"), "pie", "small.plots[0].kind: unknown 'pie'; allowed: bars,"),
        (("plots", 0, "series"), [], "small.plots[0].series: expected a list of at least 1"),
        (("claims", 0, "b"), {"rows": 0}, "small.claims[0]: give b or than, one of them"),
        (("claims", 0, "expect"), "lower", "claims[0].expect: unknown 'lower'; allowed: less"),
        (("scan", 0, "values"), [1, 2], "small.scan[0]: give values or register, one of them"),
        (("scan", 0, "register"), "hand.none", "scan[0].register: unknown 'hand.none'"),
        (("learn", 0, "seeds"), 99, "small.learn[0].seeds: 99 is out of range"),
        (("learn", 0, "what"), "cpg", "small.learn[0].object: required"),
        (("calibrates",), ["hand.none"], "calibrates[0]: 'hand.none' is not a register entry"),
    ],
)
def test_what_the_schema_refuses_the_models_refuse_naming_the_entry(
    path: tuple[Any, ...], value: Any, message: str
) -> None:
    bad = _set(SMALL, path, value)
    assert not VALIDATOR.is_valid(bad), "the JSON schema allows it"
    with pytest.raises(ParamError) as e:
        check_file(bad, "small")
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_a_learning_experiment_takes_a_learning_runs_settings_and_no_traces() -> None:
    learning = {
        "name": "l",
        "kind": "learning",
        "trial": {"periods": 2, "rollouts": 2},
        "rows": [{"label": "cup", "trial": {"object": "cup", "grasp": "tri"}}],
        "metrics": [{"name": "cost", "of": "end_cost"}],
    }
    assert VALIDATOR.is_valid(learning)
    check_file(learning, "l")
    for bad, message in (
        (_set(learning, ("trial", "speed_mps"), 0.02), "l.trial.speed_mps: unknown key"),
        (_set(learning, ("plots",), [{"kind": "traces", "series": ["x"]}]), "plots[0].kind"),
        (_set(learning, ("metrics", 0, "of"), "held"), "l.metrics[0].of: unknown 'held'"),
    ):
        assert not VALIDATOR.is_valid(bad)
        with pytest.raises(ParamError, match=message.replace("[", r"\[").replace("]", r"\]")):
            check_file(bad, "l")


def test_a_file_that_extends_a_shipped_one_may_leave_out_its_tables() -> None:
    extends = {"name": "mine", "extends": "seed000-table6", "seeds": 2}
    assert VALIDATOR.is_valid(extends)
    check_file(extends, "mine")
    alone = {"name": "mine", "seeds": 2}
    assert not VALIDATOR.is_valid(alone)
    with pytest.raises(ParamError, match=r"mine.rows: required \(or extends"):
        check_file(alone, "mine")


def test_a_whole_float_is_an_integer_as_the_json_schema_says_and_is_read_as_one() -> None:
    """JSON Schema counts 2.0 as an integer (a JSON client may send it so): accepted, and
    read as 2, so the trial and its cache key are those of 2."""
    floats = _set(_set(SMALL, ("seeds",), 2.0), ("rows", 0, "paper_n"), 3.0)
    floats = _set(floats, ("trial", "pushes"), 1.0)
    floats = _set(floats, ("columns", 0, "vary"), {"pushes": [2.0]})
    assert VALIDATOR.is_valid(floats)
    read = check_file(floats, "small")
    assert (read["seeds"], read["rows"][0]["paper_n"], read["trial"]["pushes"]) == (2, 3, 1)
    assert all(isinstance(v, int) for v in (read["seeds"], read["trial"]["pushes"]))
    jobs = parse({**floats, "scan": [], "learn": []}, "small").jobs()
    specs = [j.spec for j in jobs if isinstance(j.spec, TrialSpec)]
    assert [type(s.pushes) for s in specs] == [int, int]  # vary's too
    assert (
        jobs[0].spec
        == parse(
            {**_set(SMALL, ("columns", 0, "vary"), {"pushes": [2]}), "scan": [], "learn": []},
            "small",
        )
        .jobs()[0]
        .spec
    )
