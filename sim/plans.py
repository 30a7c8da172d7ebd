"""Grasp plans kept: the catalogue's shipped with the package (the same on every machine),
any other computed once and cached on disk per version of the code."""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
from pathlib import Path

from grasplab.core.jit import cache_dir
from grasplab.sim.hand import HandParams
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.planner import solve_plan
from grasplab.sim.scene import GraspPlan, SceneConfig, SceneError

# The catalogue's plans (`grasplab plans --write` computes them): data, the same on every
# machine, where a solve on the machine at hand still rests on its libm (README
# "Reproducibility": 5 of 33 plans differ with glibc's FMA builds masked).
SHIPPED = Path(__file__).with_name("plans.json")
# Bump when the planner's method changes (the hand's and objects' parameters are in the key).
PLANNER_VERSION = 2


def plan_key(object_name: str, grasp: str, hand: HandParams) -> str:
    """What a plan depends on: the object's and the hand's parameters, the grasp and the
    planner's version."""
    text = f"{object_name}|{grasp}|{OBJECTS[object_name]!r}|{hand!r}|{PLANNER_VERSION}"
    return hashlib.sha256(text.encode()).hexdigest()[:24]


@functools.cache
def shipped() -> dict[str, dict[str, object]]:
    """The shipped plans by key: {"plan": fields} or {"error": message}."""
    try:
        doc = json.loads(SHIPPED.read_text())
    except (OSError, ValueError):
        return {}
    return {e["key"]: e for e in doc["plans"].values()}


@functools.cache
def plan_grasp(object_name: str, grasp: str, hand: HandParams) -> GraspPlan:
    """The grasp's plan (sim.planner.solve_plan): shipped for the catalogue's objects and
    hand; otherwise solved once (0.7-2 s) and kept on disk
    (core.jit.cache_dir) for every later process and worker.

    Raises:
        SceneError: the hand cannot reach both sides of the object.
    """
    key = plan_key(object_name, grasp, hand)
    entry = shipped().get(key)
    if entry is None:
        entry = _cached(key, object_name, grasp, hand)
    if "error" in entry:
        raise SceneError(str(entry["error"]))
    return plan_from(entry["plan"])  # type: ignore[arg-type]


def plan_scene(cfg: SceneConfig) -> GraspPlan:
    """The grasp plan of a scene (plan_grasp): what World takes. Picklable, so a worker
    can plan a scene while another one runs.

    Raises:
        SceneError: the hand cannot reach the grasp.
    """
    return plan_grasp(cfg.object_name, cfg.grasp, cfg.hand)


def _cached(key: str, object_name: str, grasp: str, hand: HandParams) -> dict[str, object]:
    path = cache_dir("plans") / f"{key}.json"
    try:
        saved = json.loads(path.read_text())
    except (OSError, ValueError):
        saved = None
    if saved is not None and saved.get("key") == key:
        return dict(saved)
    entry = solved(key, object_name, grasp, hand)
    _write_atomic(path, json.dumps(entry))
    return entry


def solved(key: str, object_name: str, grasp: str, hand: HandParams) -> dict[str, object]:
    """A plan's entry as solved here: {"key", "plan"} or {"key", "error"}."""
    try:
        like = OBJECTS[object_name].placed_like
        # An object placed like another is pinched on that one's plan (sim.planner).
        like_plan = plan_grasp(like, grasp, hand) if like is not None and grasp != "power" else None
        plan = solve_plan(object_name, grasp, hand, like_plan)
        return {"key": key, "plan": dataclasses.asdict(plan)}
    except SceneError as e:
        return {"key": key, "error": str(e)}


def plan_from(d: dict[str, object]) -> GraspPlan:
    """A GraspPlan from its JSON (lists back to tuples; floats round-trip exactly)."""
    return GraspPlan(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})  # type: ignore[arg-type]


def catalogue_entries(workers: int = 1) -> dict[str, dict[str, object]]:
    """Every catalogue object's plan for every grasp with the default hand, solved here,
    by "object/grasp" (the shipped file's layout)."""
    hand = HandParams()
    jobs = [(o, g) for o in OBJECTS for g in GRASPS]
    args = [(plan_key(o, g, hand), o, g, hand) for o, g in jobs]
    if workers <= 1:
        entries = [solved(*a) for a in args]
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers) as pool:
            entries = list(pool.map(solved, *zip(*args, strict=True)))
    return {f"{o}/{g}": e for (o, g), e in zip(jobs, entries, strict=True)}


def write_shipped(entries: dict[str, dict[str, object]], path: Path = SHIPPED) -> None:
    doc = {
        "about": "grasp plans of the catalogue's objects; written by `grasplab plans --write`",
        "planner_version": PLANNER_VERSION,
        "plans": entries,
    }
    path.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")


def _write_atomic(path: Path, text: str) -> None:
    """Write via a temporary file and a rename: parallel workers never see half a plan."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only cache folder: plan again next time


@functools.cache
def reachable_objects(grasp: str, hand: HandParams) -> tuple[str, ...]:
    """The catalogue's objects the hand can hold in this grasp: those whose plan is not an
    error (shipped for the catalogue's hand; solved and cached for another)."""
    out = []
    for name in OBJECTS:
        try:
            plan_grasp(name, grasp, hand)
        except SceneError:
            continue
        out.append(name)
    return tuple(out)
