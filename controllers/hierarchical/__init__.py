"""Seed 001's hierarchical grasp controller, by layer: grip (the grasp's force model), pose
(features and quality indexes), law (the controller)."""

from grasplab.controllers.hierarchical.grip import (
    centroid,
    grip_strength,
    object_angle,
    partition,
    resultant,
    u_limits,
)
from grasplab.controllers.hierarchical.law import HierarchicalController
from grasplab.controllers.hierarchical.params import HierarchicalParams
from grasplab.controllers.hierarchical.pose import (
    bounds_penalty,
    contact_offsets,
    contact_penalty,
    edge_lengths,
    pose_features,
)

__all__ = [
    "HierarchicalController",
    "HierarchicalParams",
    "bounds_penalty",
    "centroid",
    "contact_offsets",
    "contact_penalty",
    "edge_lengths",
    "grip_strength",
    "object_angle",
    "partition",
    "pose_features",
    "resultant",
    "u_limits",
]
