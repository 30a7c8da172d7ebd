"""Ground truth for evaluation only, read from sensordata (sim.tick's layout): never handed to a
controller."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasplab.core.signals import N_SENSED
from grasplab.sim.hand import FINGER_NAMES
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
