"""A scene's configuration and its grasp plan: what to build (the hand, one object held by a
weld until the grasp forms, the probe and a table) and where the object sits in the palm;
sim.mjcf writes its MJCF."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from grasplab.sim.hand import FINGER_NAMES, HandParams
from grasplab.sim.objects import GRASPS, OBJECTS, ObjectSpec, Wall
from grasplab.sim.perturb import ProbeArm
from grasplab.sim.sensors import FORCE_SENSORS

HAND_POS_M = (0.0, 0.0, 0.30)
# The hand on its side: palm frame y is world up, the palm faces world +y.
HAND_QUAT = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)
OBJ_CONTYPE, OBJ_CONAFFINITY = 2, 1 | 4 | 8
FLOOR_CONTYPE, PROBE_CONTYPE = 4, 8  # the support shares the floor's bits
STARTS = ("weld", "support", "free", "fixed")
FREE_AWAY_M = (0.25, 0.25, 0.0)  # "free": where the object waits, from its planned place
SUPPORT_HALF_M = (0.03, 0.03, 0.01)  # the support's box, half sizes, m
SUPPORT_FRICTION = 0.5
# Fingers in contact with the object for each grasp (seed 000 Figure 8; power: all).
GRASP_FINGERS = {
    "bi": ("thumb", "index"),
    "tri": ("thumb", "index", "middle"),
    "power": FINGER_NAMES,
}


class SceneError(ValueError):
    """A scene that cannot be built: unknown names, or a grasp the hand cannot reach."""


# How a soft object gives (SceneConfig.soft_model).
SOFT_MODELS = ("contact", "skin")


@dataclass(frozen=True)
class SceneConfig:
    """What to build. Friction and placement offsets let seeded trials vary like real ones.

    Attributes:
        object_name: a key of sim.objects.OBJECTS.
        grasp: bi, tri or power.
        hand: hand parameters.
        impratio: friction cone impedance ratio (DESIGN.md: creep scales with 1/impratio).
        friction_scale: multiplies the object's friction coefficient.
        offset_m: shift of the object's planned position, m (trial-to-trial placement).
        yaw_deg: turn of the object about the vertical, deg (trial-to-trial placement).
        tilt_deg: tilt of the object about the world x axis, deg (placement).
        mass_scale: multiplies the object's mass (its tolerance).
        start: "weld": the scene holds the object where it is placed until the grasp has
            formed; "support": it rests on a support there, free to be pushed by the closing
            fingers, and the support drops away when the grasp has formed, so a grasp can
            fail to form (seed 002's position-accuracy grid); "free": it stays on its support
            FREE_AWAY_M from its planned place, out of reach, so the hand moves in free space
            (seed 003 Fig. 5).
        noslip_iterations: 0 by default; 2-3 for the optional no-creep mode.
        probe: the arm that carries the probe (its Cartesian stiffness and force limit).
        wall: the object's wall in place of the catalogue's, for a scan (objects without
            one ignore it).
        force_sensor: what the laws' fingertip forces are read from (sim.sensors.
            FORCE_SENSORS): the FSRs, a force sensor at each sensed finger's base ("base-ft",
            seed 003's HIT hand), or the sum of each sensed finger's contact forces over all
            its links ("links", seed 002's KTHand); only their scenes carry their sensors.
        soft_model: how a soft object (one with a Skin) gives: "contact", compliant contacts
            on its rigid shape (the patch does not spread), or "skin", a bed of sprung tiles
            where each sensed pad meets it (the patch grows with the force); rigid objects
            ignore it.
    """

    object_name: str = "cup"
    grasp: str = "tri"
    hand: HandParams = field(default_factory=HandParams)
    impratio: float = 100.0
    friction_scale: float = 1.0
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0
    tilt_deg: float = 0.0
    mass_scale: float = 1.0
    start: str = "weld"
    noslip_iterations: int = 0
    probe: ProbeArm = field(default_factory=ProbeArm)
    wall: Wall | None = None
    force_sensor: str = "fsr"
    soft_model: str = "contact"

    def __post_init__(self) -> None:
        if self.soft_model not in SOFT_MODELS:
            raise SceneError(
                f"soft_model: unknown {self.soft_model!r}; allowed: {', '.join(SOFT_MODELS)}"
            )
        if self.start not in STARTS:
            raise SceneError(f"start: unknown {self.start!r}; allowed: {', '.join(STARTS)}")
        if self.object_name not in OBJECTS:
            raise SceneError(
                f"object: unknown name {self.object_name!r}; allowed: {', '.join(OBJECTS)}"
            )
        if self.force_sensor not in FORCE_SENSORS:
            raise SceneError(
                f"force_sensor: unknown {self.force_sensor!r}; allowed: {', '.join(FORCE_SENSORS)}"
            )
        if self.grasp not in GRASPS:
            raise SceneError(f"grasp: unknown name {self.grasp!r}; allowed: {', '.join(GRASPS)}")

    @property
    def obj(self) -> ObjectSpec:
        o = OBJECTS[self.object_name]
        if self.wall is None or o.wall is None:
            return o
        return dataclasses.replace(o, wall=self.wall)


@dataclass(frozen=True)
class GraspPlan:
    """Where the object sits in the palm frame and how the thumb is turned for the grasp."""

    object_pos_palm_m: tuple[float, float, float]
    thumb_aa_rad: float
    fingers: tuple[str, ...]
    finger_curl_rad: float = 0.0
    """Index and middle MCP angle where the pads touch (PIP = c * MCP), rad."""
    thumb_curl_rad: float = 0.0
    """Thumb MCP angle where its pad touches (IP = c * MCP), rad."""
    ring_curl_rad: float = 0.0
    """Ring and little MCP angle where they touch (power grasp only), rad."""
    finger_pip_rad: float | None = None
    """Index and middle PIP angle of the wrapped finger (power grasp: the proximal phalanx
    stopped on the object, the tendon curls the distal one on until its pad touches); None:
    on the free path, c * MCP."""
    thumb_pip_rad: float | None = None
    ring_pip_rad: float | None = None
    contact_u: tuple[float, float] = (0.7, 0.7)
    """Where thumb and finger pads touch: fraction along the distal pad, beyond 1 round
    the tip's cap (see sim.planner._pad_points)."""
    opposition_deg: float = 180.0
    """Angle between the thumb's and the index's pad normals (180: antipodal), deg."""


def slider_refs_m(plan: GraspPlan, hand: HandParams) -> tuple[float, float, float, float]:
    """Slider positions of index, middle, thumb and ring/little at the plan's touch pose:
    seed 000 eq. 9 behind the tendon's slack, x_s = slack + r1 q1 + r2 q2 (q2 = c q1 unless
    the plan wraps the finger); 0 for a finger the grasp leaves open."""
    finger = hand.slider_m("index", plan.finger_curl_rad, plan.finger_pip_rad)
    return (
        finger if "index" in plan.fingers else 0.0,
        finger if "middle" in plan.fingers else 0.0,
        hand.slider_m("thumb", plan.thumb_curl_rad, plan.thumb_pip_rad),
        hand.slider_m("ring", plan.ring_curl_rad, plan.ring_pip_rad)
        if "ring" in plan.fingers
        else 0.0,
    )
