"""Experiments in the live lab over HTTP: a posted spec runs in the lab's workers, its
progress and results come back, its report is served; bad requests are named."""

from __future__ import annotations

import pytest

from grasplab.client import Lab, LabError
from tests.test_experiments import SMALL


def test_the_catalogue_lists_the_shipped_experiments(lab: Lab) -> None:
    names = {e["name"]: e for e in lab.experiment_catalogue()}
    assert names["seed000-table6"]["trials"] == 72
    assert names["seed000-table6"]["figure"].startswith("Tables 6 and 7")


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ({"name": "table9"}, "name: unknown 'table9'; allowed: 'seed000-force-gains', "),
        ({}, "name: give either name (a shipped experiment) or spec, not both"),
        ({"spec": {**SMALL, "seeds": "many"}}, "spec.seeds: expected a count in [1, 1000]"),
        (
            {"spec": {**SMALL, "trial": {"pushes": 99}}},
            "spec.trial.pushes: 99 is out of range; allowed [0, 10]",
        ),
        ({"spec": {**SMALL, "colour": "red"}}, "spec.colour: unknown key; allowed: name,"),
    ],
)
def test_a_bad_experiment_request_is_422_naming_the_field(
    lab: Lab, body: dict[str, object], message: str
) -> None:
    before = len(lab.experiments())
    with pytest.raises(LabError) as e:
        lab.request("POST", "/api/experiments", json=body)
    assert e.value.status == 422
    assert message in e.value.problem["detail"]
    assert len(lab.experiments()) == before  # nothing started
    assert lab.state()["health"]["ticks"] > 0  # the engine answers


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        (  # a paper matrix of another shape than the table's
            {**SMALL, "metrics": [{"name": "h", "of": "held", "paper": [[1]]}], "plots": []},
            "spec.metrics[0].paper: expected 2 rows (one per [[rows]])",
        ),
        (  # settings each valid that do not fit together
            {**SMALL, "columns": [{"label": "c", "trial": {"controller": "hybrid"}}]},
            "columns[0] 'c': controller: 'hybrid', but preset 'seed000' configures",
        ),
        (
            {
                **SMALL,
                "seeds": 1000,
                "columns": [{"label": "a"}, {"label": "b"}],
                "metrics": [{"name": "h", "of": "held"}],
                "plots": [],
            },
            "spec: 4000 trials is too many for the lab; allowed up to 2000",
        ),
        (  # refused from its size before a trial is expanded
            {**SMALL, "seeds": 1000, "scan": [{"path": "trial.pushes", "values": list(range(99))}]},
            "trials to check is too many for the lab; allowed up to 2000 trials",
        ),
    ],
)
def test_tables_their_schema_allows_that_do_not_fit_fail_as_a_job_naming_the_entry(
    lab: Lab, spec: dict[str, object], message: str
) -> None:
    """Accepted (the schema holds), read in a worker, failed with the entry at fault."""
    job = lab.start_experiment(spec=spec)
    done = lab.wait_experiment(job["id"], timeout=120.0, poll_s=0.2)
    assert done["status"] == "failed" and done["done"] == 0
    assert message in done["error"]
    assert lab.state()["health"]["ticks"] > 0  # the engine answers


@pytest.mark.slow
def test_a_posted_experiment_runs_in_the_workers_and_serves_its_report(lab: Lab) -> None:
    t0 = lab.state()["time_s"]
    job = lab.start_experiment(spec={**SMALL, "seeds": 1})
    assert job["status"] in ("queued", "running") and job["trials"] == 2
    with pytest.raises(LabError) as e:  # no report before it is done
        lab.experiment_report(job["id"])
    assert e.value.status == 409
    done = lab.wait_experiment(job["id"], timeout=300.0)
    assert done["status"] == "done", done.get("error")
    assert (done["done"], done["failed"]) == (2, 0)
    cells = done["results"]["cells"]
    assert [c["row_label"] for c in cells] == ["cup", "highlighter"]
    assert cells[0]["metrics"]["held_pct"]["paper"] == {"mean": 100.0, "sd": None, "n": None}
    page = lab.experiment_report(job["id"])
    assert page.startswith("<!doctype html>") and "<svg" in page and "held_pct" in page
    listed = {e["id"]: e for e in lab.experiments()}
    assert listed[job["id"]]["report"] == f"/api/experiments/{job['id']}/report"
    assert lab.state()["time_s"] > t0  # the engine went on stepping meanwhile
    with pytest.raises(LabError) as e:
        lab.experiment(999)
    assert e.value.status == 404 and "experiment 999: not found" in e.value.problem["detail"]
