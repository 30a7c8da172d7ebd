"""Ground truth for evaluation only, read from sensordata (sim.tick's layout): never handed to a
controller."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from grasplab.core.signals import N_SENSED
from grasplab.sim.hand import FINGER_NAMES
from grasplab.sim.tally import TRUE_SLIP_HOLD_S, TRUE_SLIP_SPEED_MPS
from grasplab.sim.tick import FLOOR, FOUND, OBJ_POS, PALM, TIP_STRIDE, TIPS


@dataclass(frozen=True)
class Truth:
    """Ground truth for evaluation only: never handed to a controller.

    Per sensed fingertip (thumb, index, middle): normal and tangential contact force and
    the object's slip speed relative to the pad. Per finger: in contact with the object.
    """

    normal_n: tuple[float, ...]
    tangential_n: tuple[float, ...]
    slip_speed_mps: tuple[float, ...]
    tip_contact: tuple[bool, ...]
    finger_contact: tuple[bool, ...]
    palm_contact: bool
    floor_contact: bool
    object_pos_palm_m: tuple[float, float, float]

    def sensordata(self) -> np.ndarray:
        """This truth in sensordata's layout (sim.tick), as the metrics read it: for a truth
        made by hand (the tick reads the world's own sensordata)."""
        sd = np.zeros(OBJ_POS.stop)
        for k in range(N_SENSED):
            o = TIPS + k * TIP_STRIDE
            sd[o] = float(self.tip_contact[k])
            sd[o + 1 : o + 3] = self.normal_n[k], self.tangential_n[k]
            sd[o + 5] = self.slip_speed_mps[k]
        sd[FOUND : FOUND + len(self.finger_contact)] = self.finger_contact
        sd[PALM], sd[FLOOR] = self.palm_contact, self.floor_contact
        sd[OBJ_POS] = self.object_pos_palm_m
        return sd


def read_truth(sd: np.ndarray) -> Truth:
    """The truth in a world's sensordata."""
    v = sd.tolist()
    normal, tangential, slip, tip = [], [], [], []
    for k in range(N_SENSED):
        o = TIPS + k * TIP_STRIDE
        found = v[o] > 0.0
        normal.append(v[o + 1] if v[o + 1] > 0.0 else 0.0)
        tangential.append(math.hypot(v[o + 2], v[o + 3]))
        slip.append(math.hypot(v[o + 5], v[o + 6]) if found else 0.0)
        tip.append(found)
    return Truth(
        normal_n=tuple(normal),
        tangential_n=tuple(tangential),
        slip_speed_mps=tuple(slip),
        tip_contact=tuple(tip),
        finger_contact=tuple(x > 0.0 for x in v[FOUND : FOUND + len(FINGER_NAMES)]),
        palm_contact=v[PALM] > 0.0,
        floor_contact=v[FLOOR] > 0.0,
        object_pos_palm_m=(v[OBJ_POS.start], v[OBJ_POS.start + 1], v[OBJ_POS.start + 2]),
    )


def pads_sliding(truth: Truth, sensed: Sequence[bool]) -> bool:
    """A sensed pad of the grasp slides on the object faster than TRUE_SLIP_SPEED_MPS (the
    rule sim.tally's true onset applies at each tick)."""
    speeds = truth.slip_speed_mps
    return any(s and v > TRUE_SLIP_SPEED_MPS for s, v in zip(sensed, speeds, strict=True))


def true_slips(
    times_s: Sequence[float], sliding: Sequence[bool], hold_s: float = TRUE_SLIP_HOLD_S
) -> list[tuple[float, float]]:
    """Each true slip, its first and last tick: every run of sliding ticks (pads_sliding)
    that lasts hold_s. sim.tally keeps only the first onset, which is most often the pads
    settling as the scene lets go of the object; a detector's latency is judged against the
    onset of the slip it answers (the first after a perturbation's start, say)."""
    slips: list[tuple[float, float]] = []
    since: float | None = None
    last = 0.0
    for t, s in zip([*times_s, math.inf], [*sliding, False], strict=True):
        if s:
            since = t if since is None else since
            last = t
        elif since is not None:
            if last - since >= hold_s:
                slips.append((since, last))
            since = None
    return slips
