"""Seed 002's hybrid force/position control, by layer: the transformed space (transform), the
parameters (params), the state machine and law (law)."""

from grasplab.controllers.hybrid.law import HybridController
from grasplab.controllers.hybrid.params import HybridParams
from grasplab.controllers.hybrid.transform import (
    ACTIONS,
    FORCE_ROW,
    PAPER_RATIO,
    STATES,
    errors,
    joint_command,
    transform,
    transformed,
)

__all__ = [
    "ACTIONS",
    "FORCE_ROW",
    "PAPER_RATIO",
    "STATES",
    "HybridController",
    "HybridParams",
    "errors",
    "joint_command",
    "transform",
    "transformed",
]
