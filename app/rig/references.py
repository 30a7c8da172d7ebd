"""Where a grasp's slider references x_ds come from: the planner's touch positions, another
object's, seed 000's CPG (References); seed 003's fold line, and a step on one drive."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from grasplab.controllers.cpg import CpgParams
from grasplab.core.register import Uses, assumed, declare, paper
from grasplab.core.signals import THUMB_AA
from grasplab.sim.hand import HandParams
from grasplab.sim.scene import GraspPlan, slider_refs_m

# Ring and little carry no sensor: in a power grasp their slider goes this far past touch.
RING_SQUEEZE_M = 0.001


@dataclass(frozen=True)
class References:
    """Where a grasp's slider references x_ds come from.

    Attributes:
        cpg: seed 000's CPG parameters: x_ds(t) from its oscillators (controllers.cpg).
        fixed_x_ds: fixed drive references (the planned positions of another object), in
            the drives' order; ramped in like the planner's.
        source: a name for reports ("planner", "cpg:cup-tri", "cup's positions").
        thumb_aa_offset_rad: added to the thumb A/A reference of the planner's or the fixed
            positions, within its range (seed 001's random start grasps); the CPG's own.
    With neither, the planner's touch positions for this object.
    """

    cpg: CpgParams | None = None
    fixed_x_ds: tuple[float, ...] | None = None
    source: str = "planner"
    thumb_aa_offset_rad: float = 0.0


REFERENCE_PROFILES = ("ramp", "fold")
# Seed 003 Fig. 5's fold line, as (time s, share of the planned positions): the fingers close
# and open along straight segments, turning at each point.
FOLD_LINE = declare(
    "seed003.fold_line",
    ((0.0, 0.0), (1.0, 1.0), (2.0, 0.4), (3.0, 1.0), (4.0, 0.4), (5.0, 0.7)),
    "(s, share)",
    assumed("seed 003 Fig. 5 draws a fold line without numbers; corners 1 s apart"),
    uses=Uses(when=("fold",)),
)
# Where the fold line starts (share 0): "the original angle is fixed at 58 deg" (seed 003 sec.
# 4.2), each flexion drive's slider at that MCP angle on its free closure path (seed 000 eq. 9,
# clipped to the slider's travel: the thumb's 58 deg lies past it); the thumb's rotation from 0.
FOLD_START_DEG = declare(
    "seed003.fold_start",
    58.0,
    "deg",
    paper("seed 003 sec. 4.2: 'the original angle is fixed at 58 deg'"),
    uses=Uses(when=("fold",)),
)


@dataclass(frozen=True)
class DriveStep:
    """A step of `step_m` added at `at_s` to the reference of drive `drive` (an index of
    DRIVES): seed 001 sec. II-B identifies its force plant from steps on the index finger's
    input while its fingertip presses an object (app.batch.identify). With the planner's or
    fixed references only (a CPG or the fold line recompute theirs each tick). Times are for
    a release at RELEASE_S and shift with the actual one, as protocol times do."""

    step_m: float = 0.0
    at_s: float = 3.0
    drive: int = 0  # DRIVES[0], the index


def fold_start_m(hand: HandParams, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The drives' references at the fold line's share 0: every flexion drive at MCP
    FOLD_START_DEG on its free path, within its range; the thumb's rotation at 0."""
    q = math.radians(FOLD_START_DEG)
    # DRIVES' order; the thumb's flexion by its own pulleys, ring and little by the index's
    fingers = ("index", "middle", "thumb", "thumb", "ring")
    out = np.array([hand.slider_m(f, q) for f in fingers])
    out[THUMB_AA] = 0.0
    return np.clip(out, lo, hi)


def fold_line(t: float) -> float:
    """The fold line's share at t (its last value after the last point)."""
    for (t0, a), (t1, b) in itertools.pairwise(FOLD_LINE):
        if t < t1:
            return a + (b - a) * (t - t0) / (t1 - t0)
    return FOLD_LINE[-1][1]


def planned_x_ds(plan: GraspPlan, hand: HandParams) -> tuple[float, ...]:
    """The planner's drive references for a plan: the touch positions (seed 000 eq. 9), the
    ring and little a little past theirs in a power grasp, the plan's thumb rotation."""
    index, middle, thumb, ring = slider_refs_m(plan, hand)
    travel = hand.slider_travel_m
    ring_ref = ring + RING_SQUEEZE_M if "ring" in plan.fingers else 0.0
    refs = [min(x, travel) for x in (index, middle, thumb, 0.0, ring_ref)]
    refs[THUMB_AA] = plan.thumb_aa_rad
    return tuple(refs)


def references_from(object_name: str, grasp: str, hand: HandParams) -> References:
    """Another object's planned slider positions, used as fixed references (seed 000 Table
    3: the PD control with the plastic cup's predetermined positions on other objects)."""
    from grasplab.sim.plans import plan_grasp

    plan = plan_grasp(object_name, grasp, hand)
    return References(fixed_x_ds=planned_x_ds(plan, hand), source=f"{object_name}'s positions")
