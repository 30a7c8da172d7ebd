"""The desired fingertip forces: the object's precarious default, a grip strength's share
per finger, and their profile over time (seed 003 Figs. 6-7)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from grasplab.core.register import Uses, assumed, declare
from grasplab.sim.objects import OBJECTS

GRAVITY = 9.81
# Table 6's and Table I's grip: seed 000 chose its references "appositely ... quite low"
# (S000:L317) without giving them; seed 001 gives none for Table I.
DEFAULT_SAFETY = declare(
    "trial.safety_factor",
    1.6,
    "x m g / mu",
    assumed("'appositely chosen quite low' (seed 000), no value: 1.6 times the least grip"),
    uses=Uses(field="safety_factor", unless=("force_ref_n",)),
    scan=(1.2, 1.6, 2.4),  # from just above the least grip friction allows to half as much again
)


FORCE_PROFILES = ("constant", "step", "sine")


@dataclass(frozen=True)
class ForceProfile:
    """The desired fingertip forces over time as a multiple of the trial's references (seed
    003 Figs. 6 and 7): constant; a step to `scale` times them at `at_s`; or, from `at_s`
    on, a sine of relative amplitude `amplitude` and period `period_s` about them. Times
    are for a release at RELEASE_S and shift with the actual one, as protocol times do."""

    kind: str = "constant"
    at_s: float = 3.0
    scale: float = 2.0
    amplitude: float = 0.5
    period_s: float = 2.0

    def factor(self, t: float) -> float:
        if self.kind == "constant" or t < self.at_s:
            return 1.0
        if self.kind == "step":
            return self.scale
        return 1.0 + self.amplitude * math.sin(2.0 * math.pi * (t - self.at_s) / self.period_s)


def default_force_refs(object_name: str, grasp: str, safety: float) -> tuple[float, float, float]:
    """Low, "precarious" references (seed 000 Fig. 10): total normal force = safety * m g / mu,
    half on the thumb, the other half shared by the opposing sensed fingers, and never under
    the FSR's 0.3 N working floor."""
    o = OBJECTS[object_name]
    total = safety * o.mass_kg * GRAVITY / o.friction
    return grip_refs(0.5 * total, grasp)


def grip_refs(thumb_n: float, grasp: str) -> tuple[float, float, float]:
    """Fingertip references for a grip strength given as the thumb's force: the opposing
    sensed fingers share the same force (seed 001 eq. 8 with g = f_th), never under 0.3 N."""
    others = 1 if grasp == "bi" else 2
    thumb = max(thumb_n, 0.3)
    finger = max(thumb_n / others, 0.3)
    return (thumb, finger, finger if grasp != "bi" else 0.0)
