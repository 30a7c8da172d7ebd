"""The live lab's own inputs, declared once with the parameter spec (core.params): the
run controls, single steps, the grip and the scene. The engine's commands check against
them, the HTTP models are generated from them, and the dashboard builds its controls from
them, so a range or a name cannot disagree between the three."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.core.params import choice, integer, param, switch
from grasplab.sim.objects import GRASPS, OBJECTS

REFERENCE_SOURCES = ("planner", "cpg", "object")
# What the lab's API also takes: a learning job's result, resolved to its CPG by the route.
LAB_REFERENCE_SOURCES = (*REFERENCE_SOURCES, "job")
FORCE_MAX_N = 20.0  # the FSR's measurement range (seed 000): no reference beyond it


def _force(label: str, doc: str) -> float:
    value: float = param(0.0, lo=0.0, hi=FORCE_MAX_N, unit="N", doc=doc, label=label)
    return value


@dataclass(frozen=True)
class RunControls:
    paused: bool = switch(
        False, doc="simulated time stands still; single steps advance it", label="Paused"
    )
    speed: float = param(
        1.0,
        lo=0.1,
        hi=1.0,
        unit="x real time",
        doc="pace of simulated time against the wall clock",
        label="Speed",
    )


@dataclass(frozen=True)
class StepControls:
    count: int = integer(
        1, lo=1, hi=20000, unit="ticks of 0.5 ms", doc="ticks to advance while paused"
    )


@dataclass(frozen=True)
class GripControls:
    """Desired fingertip forces: a grip strength (the thumb's force; the opposing fingers
    share it), some fingers' own values, or back to the object's default."""

    grip_n: float = _force("Grip strength", "desired thumb force; index and middle share it")
    thumb_n: float = _force("thumb force f_d", "the thumb's desired force (seed 000 f_d)")
    index_n: float = _force("index force f_d", "the index's desired force")
    middle_n: float = _force("middle force f_d", "the middle finger's desired force")
    default: bool = switch(False, doc="back to the object's precarious default")


@dataclass(frozen=True)
class SceneControls:
    object: str = choice("cup", tuple(OBJECTS), doc="the object in the hand", label="Object")
    grasp: str = choice("tri", GRASPS, doc="seed 000 Fig. 8's grasp types", label="Grasp")
