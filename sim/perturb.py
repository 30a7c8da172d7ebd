"""Perturbations: the probe push of seed 000, the wrist shake of seed 001, a force impulse."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from grasplab.controllers.spec import ParamError, check_range

DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "down": (0.0, 0.0, -1.0),
    "up": (0.0, 0.0, 1.0),
    "forward": (1.0, 0.0, 0.0),
    "back": (-1.0, 0.0, 0.0),
    "left": (0.0, 1.0, 0.0),
    "right": (0.0, -1.0, 0.0),
}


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
    distance_m: float = 0.01
    speed_mps: float = 0.04
    direction: str = "down"
    offset_m: tuple[float, float] = (0.0, 0.0)
    tilt_rad: tuple[float, float] = (0.0, 0.0)
    gap_m: float = 0.002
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


def make_perturbations(kind: str, spec: dict[str, Any]) -> list[Perturbation]:
    """The perturbations of one request, onsets counted from now; raises ParamError naming a
    bad field. A push may repeat (count, interval_s), as in seed 000's two-push trials."""

    def num(name: str, default: float, lo: float, hi: float, unit: str) -> float:
        return check_range(name, spec.get(name, default), lo, hi, unit)

    delay = num("delay_s", 0.0, 0.0, 10.0, "s")
    if kind == "push":
        direction = spec.get("direction", "down")
        if direction not in DIRECTIONS:
            raise ParamError(f"direction: unknown {direction!r}; allowed: {', '.join(DIRECTIONS)}")
        count = spec.get("count", 1)
        check_range("count", count, 1, 10, "pushes", integer=True)
        interval = num("interval_s", 1.5, 0.2, 10.0, "s")
        distance = num("distance_m", 0.01, 0.0, 0.05, "m")
        speed = num("speed_mps", 0.04, 0.001, 0.2, "m/s")
        return [
            ProbePush(delay + i * interval, distance, speed, str(direction)) for i in range(count)
        ]
    if kind == "shake":
        return [
            WristShake(
                delay,
                num("period_s", 0.5, 0.05, 5.0, "s"),
                num("amplitude_deg", 5.0, 0.0, 30.0, "deg"),
                num("duration_s", 1.0, 0.05, 10.0, "s"),
            )
        ]
    if kind == "impulse":
        force = spec.get("force_n", [0.0, 0.0, -2.0])
        if not isinstance(force, list | tuple) or len(force) != 3:
            raise ParamError(f"force_n: {force!r} is not three numbers; allowed [-50, 50] N each")
        fx, fy, fz = (check_range("force_n", f, -50.0, 50.0, "N") for f in force)
        return [Impulse(delay, (fx, fy, fz), num("duration_s", 0.02, 0.001, 1.0, "s"))]
    raise ParamError(f"kind: unknown {kind!r}; allowed: {', '.join(PERTURBATION_KINDS)}")
