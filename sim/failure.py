"""How a trial fails, scored tick by tick from the truth: the object crushed (a pad's force past
its crush force, or a giving wall pressed in past its deflection), dropped (away from the grip
or onto the table), or the grasp unstable (the thumb or the index off it)."""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from grasplab.core.jit import kernel
from grasplab.core.signals import O_SENSED_ACTIVE
from grasplab.sim.tally import FAILURE_X, LOST, PEAK_WALL
from grasplab.sim.tick import FLOOR, TIP_STRIDE, TIPS

DROP_DISTANCE_M = 0.03  # object this far from where the grasp formed counts as dropped
CONTACT_LOSS_S = 0.1  # thumb or index pad off the object this long: the grasp is unstable
# The pads whose loss makes a grasp unstable: the first two sensed, the thumb and the index.
_WATCHED = 2


class Outcome(IntEnum):
    """A trial's outcome so far (TrialMetrics.outcome: its name, in lower case)."""

    HELD = 0
    CRUSHED = 1
    DROPPED = 2
    UNSTABLE = 3


class Failure(IntEnum):
    """The failure scored at a tick (NONE: none), what the outcome becomes (OUTCOMES)."""

    NONE = 0
    CRUSHED = 1
    DROPPED_TABLE = 2
    DROPPED_AWAY = 3
    LOST_THUMB = 4
    LOST_INDEX = 5


OUTCOMES = {
    Failure.CRUSHED: Outcome.CRUSHED,
    Failure.DROPPED_TABLE: Outcome.DROPPED,
    Failure.DROPPED_AWAY: Outcome.DROPPED,
    Failure.LOST_THUMB: Outcome.UNSTABLE,
    Failure.LOST_INDEX: Outcome.UNSTABLE,
}


@kernel
def score_crush(acc: np.ndarray, peak: float, crush: float, dent: float, outcome: int) -> int:
    """Crushed, unless it already is: this tick's strongest pad force past the crush force
    (NaN: the object does not break), or the wall's deepest press past its crush deflection
    (NaN: no wall; sim.tally.track_peaks). Returns the failure, its figure in acc."""
    failure = Failure.NONE
    if not math.isnan(crush) and peak > crush and outcome != Outcome.CRUSHED:
        acc[FAILURE_X], failure, outcome = peak, Failure.CRUSHED, Outcome.CRUSHED
    if not math.isnan(dent) and acc[PEAK_WALL] > dent and outcome != Outcome.CRUSHED:
        acc[FAILURE_X], failure = acc[PEAK_WALL], Failure.CRUSHED
    return failure


@kernel
def score_hold(
    acc: np.ndarray, sd: np.ndarray, obs_b: np.ndarray, slip: float, dt: float, outcome: int
) -> int:
    """While the fingers hold an object neither crushed nor dropped: dropped when it is
    DROP_DISTANCE_M from where they took it (slip) or touches the table; unstable, once,
    when the thumb's or the index's pad of the grasp is off it for CONTACT_LOSS_S. Returns
    the failure, its figure in acc."""
    if slip > DROP_DISTANCE_M or sd[FLOOR] > 0.0:
        acc[FAILURE_X] = slip
        return Failure.DROPPED_TABLE if sd[FLOOR] > 0.0 else Failure.DROPPED_AWAY
    sensed = obs_b[O_SENSED_ACTIVE:]
    failure: int = Failure.NONE
    for k in range(_WATCHED):
        if sd[TIPS + k * TIP_STRIDE] > 0.0 or not sensed[k]:
            acc[LOST + k] = 0.0
            continue
        acc[LOST + k] += dt
        if acc[LOST + k] >= CONTACT_LOSS_S and outcome == Outcome.HELD:
            failure, outcome = Failure.LOST_THUMB + k, Outcome.UNSTABLE
    return failure


def describe(
    failure: Failure, x: float, t: float, crush_n: float | None, crush_deflection_m: float | None
) -> tuple[str, float]:
    """A failure scored at t, its figure x (acc's failure_x), in words, and when it happened
    (a contact lost CONTACT_LOSS_S before it is scored)."""
    if failure == Failure.CRUSHED and crush_deflection_m is not None and crush_n is None:
        reason = (
            f"wall pressed in {x * 1000:.1f} mm, past its {crush_deflection_m * 1000:.0f}"
            f" mm crush deflection, at t={t:.3f} s"
        )
        return reason, t
    if failure == Failure.CRUSHED:
        return f"normal force {x:.1f} N over the crush force {crush_n:.0f} N at t={t:.3f} s", t
    if failure in (Failure.DROPPED_TABLE, Failure.DROPPED_AWAY):
        where = (
            "the table" if failure == Failure.DROPPED_TABLE else f"{x * 1000:.0f} mm from the grip"
        )
        return f"object fell to {where} at t={t:.3f} s", t
    name = "thumb" if failure == Failure.LOST_THUMB else "index"
    lost = t - CONTACT_LOSS_S
    return f"lost {name} contact at t={lost:.3f} s", lost
