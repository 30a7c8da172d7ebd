"""Seed 000's contact counters (eqs. 5-6): per finger, the time its tip touched the object
less the time it did not or touched wrongly."""

from __future__ import annotations

import numpy as np

from grasplab.core.jit import kernel
from grasplab.sim.hand import FINGER_NAMES


class ContactCounters:
    """Seed 000's contact counters (eqs. 5-6), one per fingertip of the grasp.

    Each tick a counter goes up by dt while its fingertip touches the object and down by dt
    while it does not ("increasing the counter if the correct possible contact point is in
    contact with the object and decrease the counter in the opposite case"). Wrong contacts
    cost too, against the counter of the finger that makes them: a finger outside the grasp
    that touches, a finger of the grasp that touches with a phalanx but not its tip; and the
    palm, outside a power grasp, against the thumb's. J_max = n_max tc_max (eq. 5) with n_max
    the grasp's fingertips and tc_max the time counted; J = the counters' sum (eq. 6); the
    cost J_d = J_max - J (eq. 2), in finger-seconds: 0 when every fingertip of the grasp
    touched all along and nothing else did.

    Args:
        grasp_fingers: the fingers whose tips should touch (sim.hand.FINGER_NAMES).
    """

    def __init__(self, grasp_fingers: tuple[str, ...]) -> None:
        self.expected = np.array([f in grasp_fingers for f in FINGER_NAMES])
        self.palm_allowed = len(grasp_fingers) == len(FINGER_NAMES)  # a power grasp
        self.state = np.zeros(len(FINGER_NAMES) + 1)  # tc_finger per finger (s), time counted

    @property
    def counters(self) -> np.ndarray:
        return self.state[: len(FINGER_NAMES)]

    @property
    def elapsed_s(self) -> float:
        return float(self.state[-1])

    def update(
        self,
        tip_contact: tuple[bool, ...] | list[bool],
        finger_contact: tuple[bool, ...] | list[bool],
        palm_contact: bool,
        dt: float,
    ) -> None:
        """tip_contact: thumb, index, middle fingertips; finger_contact: any part of each of
        FINGER_NAMES."""
        tips = np.array(tip_contact, dtype=float)
        fingers = np.array(finger_contact, dtype=float)
        palm = float(palm_contact)
        count_contacts(self.state, self.expected, self.palm_allowed, tips, fingers, palm, dt)

    @property
    def j(self) -> float:
        return sum(self.counters.tolist())

    @property
    def j_max(self) -> float:
        return int(self.expected.sum()) * self.elapsed_s

    @property
    def cost(self) -> float:
        return self.j_max - self.j


@kernel
def count_contacts(
    state: np.ndarray,
    expected: np.ndarray,
    palm_allowed: bool,
    tip_found: np.ndarray,
    finger_found: np.ndarray,
    palm_found: float,
    dt: float,
) -> None:
    """One tick of the counters (ContactCounters; eqs. 5-6): state holds the counters and,
    last, the time counted; a contact is a found count above zero."""
    n = expected.shape[0]
    state[n] += dt
    for i in range(n):
        touch = finger_found[i] > 0.0
        tip = tip_found[i] > 0.0 if i < tip_found.shape[0] else touch
        if expected[i]:
            state[i] += dt if tip else -dt
            if touch and not tip:
                state[i] -= dt  # the finger of the grasp touches, but not with its tip
        elif touch:
            state[i] -= dt
    if palm_found > 0.0 and not palm_allowed:
        state[0] -= dt
