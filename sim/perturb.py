"""Perturbations: the probe push of seed 000 (and the arm that carries the probe), the wrist
shake of seed 001, a force impulse."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from grasplab.core.params import ParamError, choice, integer, param, replace_params, vector
from grasplab.core.register import Uses, assumed, declare

DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "down": (0.0, 0.0, -1.0),
    "up": (0.0, 0.0, 1.0),
    "forward": (1.0, 0.0, 0.0),
    "back": (-1.0, 0.0, 0.0),
    "left": (0.0, 1.0, 0.0),
    "right": (0.0, -1.0, 0.0),
}

# The push of seed 000 ("the object was pushed by 1 cm at 2 or 4 cm/s"), declared once: the
# live lab's push requests (PushRequest), a trial's pushes (app.batch.trialspec.TrialSpec) and
# the probe itself (ProbePush) take their defaults and ranges from here.
PUSH_DISTANCE_M = 0.01
PUSH_SPEED_MPS = 0.04
PUSH_DIRECTION = declare(
    "trial.direction",
    "down",
    "",
    assumed("seed 000 does not say which way the probe pushed; down, against the grip"),
    uses=Uses(field="direction", when=("push",)),
    scan=("down", "up", "forward"),  # along the grip's friction, against it, across
)
PUSH_INTERVAL_S = declare(
    "trial.push_interval",
    1.5,
    "s",
    assumed("seed 000 gives two pushes, not the time between them; the grip settles in 1 s"),
    uses=Uses(field="push_interval_s", when=("push",)),
)


def push_distance(label: str = "") -> Any:
    doc = "how far the probe moves the object (seed 000: 1 cm)"
    return param(PUSH_DISTANCE_M, lo=0.0, hi=0.05, unit="m", doc=doc, label=label)


def push_speed(label: str = "") -> Any:
    doc = "the probe's speed (seed 000: 2 or 4 cm/s)"
    return param(PUSH_SPEED_MPS, lo=0.001, hi=0.2, unit="m/s", doc=doc, label=label)


def push_direction(label: str = "") -> Any:
    doc = "the push's direction in the world frame"
    return choice(PUSH_DIRECTION, tuple(DIRECTIONS), doc=doc, label=label)


def push_interval(label: str = "") -> Any:
    doc = "the time between the pushes' starts"
    return param(PUSH_INTERVAL_S, lo=0.2, hi=10.0, unit="s", doc=doc, label=label)


@dataclass(frozen=True)
class ProbePush:
    """A thin probe moves the held object a set distance at a set speed (seed 000: 1 cm at
    2 or 4 cm/s, by a KUKA arm). The probe starts gap_m short of the object along direction,
    travels gap + distance at speed, dwells, then withdraws.

    Attributes:
        onset_s: when the probe starts to move, s.
        distance_m: how far it moves the object, m.
        speed_mps: probe speed, m/s.
        direction: push direction in the world frame, a name of DIRECTIONS.
        offset_m: where on the object's face it lands, two offsets across direction, m.
        tilt_rad: deviation of the push direction toward the same two cross axes, rad.
        gap_m: approach gap before contact, m.
        dwell_s: time the probe stays at the end of its stroke, s.
    """

    onset_s: float
    distance_m: float = PUSH_DISTANCE_M
    speed_mps: float = PUSH_SPEED_MPS
    direction: str = PUSH_DIRECTION
    offset_m: tuple[float, float] = (0.0, 0.0)
    tilt_rad: tuple[float, float] = (0.0, 0.0)
    gap_m: float = declare(
        "probe.start_gap",
        0.002,
        "m",
        assumed("seed 000 gives the 1 cm stroke, not where the probe starts; 2 mm short"),
        uses=Uses(when=("push",)),
    )
    dwell_s: float = 0.1

    @property
    def stroke_s(self) -> float:
        return (self.gap_m + self.distance_m) / self.speed_mps

    @property
    def end_s(self) -> float:
        return self.onset_s + self.stroke_s + self.dwell_s

    def travel(self, t: float) -> float:
        """Distance the probe has moved from its start point at time t, m."""
        return min(max(t - self.onset_s, 0.0) * self.speed_mps, self.gap_m + self.distance_m)


@dataclass(frozen=True)
class ProbeArm:
    """The arm that carries the probe: seed 000's KUKA LWR 4+, whose control mode the paper
    does not give. Its tool follows the commanded stroke through a Cartesian spring-damper
    with a force limit (the LWR's Cartesian impedance mode), so against a grasp that resists
    it lags, and at its limit it stalls instead of forcing its way (an imposed displacement
    would slide the object out of any grasp whatever the controller does). MuJoCo position
    actuators on three slides along the push and across it, force-limited on each axis.

    Attributes:
        stiffness_n_per_m: Cartesian stiffness along each axis, N/m.
        force_limit_n: the most force the tool exerts along each axis, N.
        damping_ratio: of the tool mass on its spring (1: critically damped).
        mass_kg: the tool's moving mass (gravity compensated, as the arm's controller does).
    """

    stiffness_n_per_m: float = declare(
        "probe.stiffness",
        5000.0,
        "N/m",
        assumed(
            "seed 000 'moved' the object 1 cm, a position task: the stiff end of the KUKA "
            "LWR's Cartesian impedance range (about 300-5000 N/m translational)"
        ),
        uses=Uses(field="probe_stiffness_n_per_m", when=("push",)),
        scan=(300.0, 1000.0, 2000.0, 5000.0),
    )
    force_limit_n: float = declare(
        "probe.force_limit",
        10.0,
        "N",
        assumed(
            "not given; a collaborative arm's contact-force limit, at the top of the hand's "
            "range of interest (seed 000: up to 10 N)"
        ),
        uses=Uses(field="probe_force_limit_n", when=("push",)),
        scan=(2.0, 5.0, 10.0),
    )
    damping_ratio: float = declare(
        "probe.damping_ratio",
        1.0,
        "",
        assumed("an impedance controller tuned without overshoot: critically damped"),
        uses=Uses(when=("push",)),
    )
    mass_kg: float = declare(
        "probe.mass",
        0.1,
        "kg",
        assumed("the probe and the LWR's flange; the arm's own inertia its controller shapes"),
        uses=Uses(when=("push",)),
    )

    @property
    def damping_ns_per_m(self) -> float:
        """Damping that gives damping_ratio for mass_kg on stiffness_n_per_m, N s/m."""
        return 2.0 * self.damping_ratio * math.sqrt(self.stiffness_n_per_m * self.mass_kg)


@dataclass(frozen=True)
class WristShake:
    """Seed 001 section III-C: a sine position reference on a wrist joint (period 0.5 s,
    amplitude 5 deg, 1 s)."""

    onset_s: float
    period_s: float = 0.5
    amplitude_deg: float = 5.0
    duration_s: float = 1.0

    @property
    def end_s(self) -> float:
        return self.onset_s + self.duration_s

    def angle_rad(self, t: float) -> float:
        if not self.onset_s <= t < self.end_s:
            return 0.0
        phase = 2.0 * math.pi * (t - self.onset_s) / self.period_s
        return math.radians(self.amplitude_deg) * math.sin(phase)


@dataclass(frozen=True)
class Impulse:
    """A constant external force on the object's centre of mass for a short time."""

    onset_s: float
    force_n: tuple[float, float, float] = (0.0, 0.0, -2.0)
    duration_s: float = 0.02

    @property
    def end_s(self) -> float:
        return self.onset_s + self.duration_s


Perturbation = ProbePush | WristShake | Impulse


PERTURBATION_KINDS = ("push", "shake", "impulse")


def _delay() -> Any:
    return param(
        0.0, lo=0.0, hi=10.0, unit="s", doc="start this long after the request", label="delay"
    )


@dataclass(frozen=True)
class PushRequest:
    """A request for probe pushes (seed 000): onsets counted from now."""

    delay_s: float = _delay()
    distance_m: float = push_distance("distance")
    speed_mps: float = push_speed("speed")
    direction: str = push_direction("direction")
    count: int = integer(
        1, lo=1, hi=10, unit="pushes", doc="how many pushes (seed 000: two)", label="count"
    )
    interval_s: float = push_interval("interval")


@dataclass(frozen=True)
class ShakeRequest:
    """A request for a wrist shake (seed 001 sec. III-C: 0.5 s period, 5 deg, 1 s)."""

    delay_s: float = _delay()
    period_s: float = param(
        0.5, lo=0.05, hi=5.0, unit="s", doc="period of the sine on the wrist", label="period"
    )
    amplitude_deg: float = param(
        5.0, lo=0.0, hi=30.0, unit="deg", doc="amplitude of the sine", label="amplitude"
    )
    duration_s: float = param(
        1.0, lo=0.05, hi=10.0, unit="s", doc="how long the shake lasts", label="duration"
    )


@dataclass(frozen=True)
class ImpulseRequest:
    """A request for a constant force on the object's centre of mass for a short time."""

    delay_s: float = _delay()
    force_n: tuple[float, ...] = vector(
        (0.0, 0.0, -2.0), lo=-50.0, hi=50.0, unit="N", doc="force, world frame", label="force"
    )
    duration_s: float = param(
        0.02, lo=0.001, hi=1.0, unit="s", doc="how long it pushes", label="duration"
    )


REQUESTS: dict[str, type] = {"push": PushRequest, "shake": ShakeRequest, "impulse": ImpulseRequest}


def make_perturbations(kind: str, spec: dict[str, Any]) -> list[Perturbation]:
    """The perturbations of one request, onsets counted from now; raises ParamError naming a
    bad field (fields of another kind are unknown). A push may repeat (count, interval_s),
    as in seed 000's two-push trials."""
    if kind not in REQUESTS:
        raise ParamError(f"kind: unknown {kind!r}; allowed: {', '.join(PERTURBATION_KINDS)}")
    r = replace_params(REQUESTS[kind](), spec)
    if isinstance(r, PushRequest):
        return [
            ProbePush(r.delay_s + i * r.interval_s, r.distance_m, r.speed_mps, r.direction)
            for i in range(r.count)
        ]
    if isinstance(r, ShakeRequest):
        return [WristShake(r.delay_s, r.period_s, r.amplitude_deg, r.duration_s)]
    assert isinstance(r, ImpulseRequest)
    fx, fy, fz = r.force_n
    return [Impulse(r.delay_s, (fx, fy, fz), r.duration_s)]
