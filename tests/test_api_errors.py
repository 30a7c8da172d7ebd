"""Bad input over HTTP, through the Python client and raw: RFC 9457 problem details naming the
field and what it allows, nothing half-applied, and the engine running on."""

from __future__ import annotations

import httpx
import pytest

from grasplab.client import Lab, LabError
from tests.conftest import Served, wait_for


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ('{"kp_n_per_m": 2e6}', "kp_n_per_m: 2e+06 is out of range; allowed [0, 1000000] N/m"),
        ('{"kp_n_per_m": NaN}', "kp_n_per_m: nan is not a finite number; allowed [0, 1000000] N/m"),
        ('{"kp_n_per_m": "stiff"}', "kp_n_per_m: 'stiff' is not a finite number"),
        ('{"kq": 1}', "kq: unknown parameter; allowed: kp_n_per_m, kd_ns_per_m"),
        ("{nope", "body: not valid JSON"),
    ],
)
def test_bad_gains_get_422_naming_the_field_and_range(lab: Lab, body: str, expected: str) -> None:
    before = lab.params()
    with pytest.raises(LabError) as e:
        lab.request(
            "PATCH",
            "/api/controller/params",
            content=body,
            headers={"content-type": "application/json"},
        )
    assert e.value.status == (400 if "JSON" in expected else 422)
    assert e.value.problem["status"] == e.value.status and e.value.problem["title"]
    assert e.value.detail.startswith(expected)
    assert lab.params() == before  # nothing half-applied


def test_errors_are_problem_details(server: Served) -> None:
    r = httpx.put(f"{server.url}/api/scene", json={"object": "melon", "grasp": "tri"})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    problem = r.json()
    assert problem["status"] == 422 and problem["detail"].startswith("object: unknown 'melon'")


@pytest.mark.parametrize(
    ("method", "path", "body", "expected"),
    [
        ("put", "/api/scene", {"object": "melon", "grasp": "tri"}, "object: unknown 'melon'"),
        ("put", "/api/scene", {"object": "cup", "grasp": "fist"}, "grasp: unknown 'fist'"),
        ("put", "/api/controller", {"name": "magic"}, "name: unknown 'magic'; allowed: parallel"),
        ("patch", "/api/run", {"speed": 5}, "speed: 5 is out of range; allowed [0.1, 1]"),
        ("put", "/api/grip", {"grip_n": -1}, "grip_n: -1 is out of range; allowed [0, 20] N"),
        (
            "post",
            "/api/perturbations",
            {"kind": "kick"},
            "kind: unknown 'kick'; allowed: push, shake, impulse",
        ),
        (
            "post",
            "/api/perturbations",
            {"kind": "push", "speed_mps": 0.5},
            "speed_mps: 0.5 is out of range; allowed [0.001, 0.2] m/s",
        ),
        (
            "post",
            "/api/perturbations",
            {"kind": "impulse", "duration_s": 5.0},
            "duration_s: 5 is out of range; allowed [0.001, 1] s",
        ),
        ("post", "/api/run/steps", {"count": 0}, "count: 0 is out of range; allowed [1, 20000]"),
        ("patch", "/api/slip/params", {"threshold_n": -1}, "threshold_n: -1 is out of range"),
        (
            "post",
            "/api/trials",
            {"controller": "pd", "speed_mps": 9},
            "speed_mps: 9 is out of range",
        ),
        ("post", "/api/trials", {"object": "cup"}, "controller: required"),
        (
            "post",
            "/api/trials",
            {"controller": "parallel", "controller_params": {"bogus": 1}},
            "controller_params: bogus: unknown parameter; allowed: kp_n_per_m",
        ),
        (
            "post",
            "/api/trials",
            {"controller": "pd", "preset": "seed000"},
            "preset: unknown 'seed000'; allowed: 'seed000-pd'",
        ),
        (
            "post",
            "/api/trials",
            {"controller": "parallel", "seed": -1},
            "seed: -1 is out of range; allowed [0, 4294967295]",
        ),
    ],
)
def test_bad_requests_get_422_and_the_engine_runs_on(
    lab: Lab, method: str, path: str, body: dict, expected: str
) -> None:
    with pytest.raises(LabError) as e:
        lab.request(method, path, json=body)
    assert e.value.status == 422, e.value.problem
    assert e.value.detail.startswith(expected), e.value.detail
    t = lab.state()["time_s"]
    wait_for(lab, lambda s: s["time_s"] > t)


def test_allowed_names_are_listed_for_unknown_scene_names(lab: Lab) -> None:
    with pytest.raises(LabError, match="allowed: cup, highlighter, egg, cylinder80"):
        lab.set_scene("melon", "tri")


def test_the_scene_schema_allows_only_the_grasps_the_hand_can_reach(lab: Lab) -> None:
    """A scene the schema allows is one the lab can build: per grasp, the objects with a plan
    (the book is too thick for the pinch); asked anyway, the lab says why, and keeps its
    scene."""
    schema = lab.request("GET", "/openapi.json")
    body = schema["paths"]["/api/scene"]["put"]["requestBody"]["content"]["application/json"]
    variants = body["schema"]["anyOf"][0]["anyOf"]
    allowed = {
        v["properties"]["grasp"]["const"]: v["properties"]["object"]["enum"] for v in variants
    }
    assert allowed == lab.request("GET", "/api/scene")["reachable"]
    assert "book" not in allowed["bi"] and "book" in allowed["tri"]
    before = lab.request("GET", "/api/scene")["object"]
    with pytest.raises(
        LabError, match=r"grasp: the hand cannot reach both sides of the book \(bi\)"
    ):
        lab.set_scene("book", "bi")
    assert lab.request("GET", "/api/scene")["object"] == before
