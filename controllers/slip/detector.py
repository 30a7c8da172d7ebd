"""The slip detector: a binary slip signal per sensed fingertip from its force reading.

Seed 000: "after preprocessing and rectification, a threshold mechanism has been adopted to
extract a binary slip signal". Here the preprocessing is a first-order high-pass (removes the
steady grip force) followed by a first-order low-pass (removes sensor noise); the rectified
band is compared with a threshold, and a detection is held for a minimum time so that one slip
event gives one clean pulse.
"""

from __future__ import annotations

import math

import numpy as np

from grasplab.controllers.slip.params import SlipParams
from grasplab.core.jit import kernel
from grasplab.core.signals import N_SENSED


class SlipDetector:
    """Binary slip signal per sensed fingertip from its force reading (detect_slip)."""

    def __init__(self, params: SlipParams, dt: float) -> None:
        self.dt = dt
        self.set_params(params)
        self.reset()

    def reset(self) -> None:
        self._state = np.zeros(_DETECTOR_STATE)
        self.slip = np.zeros(N_SENSED, dtype=bool)

    def rearm(self) -> None:
        """Start the arming time again: the grasp is changing hands (the scene lets go of
        the object), and the load shifting onto the fingers is not a slip."""
        self._state[_ARMED] = 0.0
        self._state[_CONTACT_S] = 0.0

    @property
    def armed(self) -> bool:
        return bool(self._state[_ARMED])

    @property
    def band(self) -> list[float]:
        """The rectified band of each fingertip, N (what the threshold is compared with)."""
        return self._state[_BAND : _BAND + N_SENSED].tolist()

    def set_params(self, params: SlipParams) -> None:
        self.params = p = params
        # First-order high-pass y[k] = a (y[k-1] + x[k] - x[k-1]), a = RC / (RC + dt); a
        # first-order low-pass after it, b = dt / (RC_lp + dt).
        rc = 1.0 / (2.0 * math.pi * p.highpass_hz)
        a = rc / (rc + self.dt)
        b = self.dt / (1.0 / (2.0 * math.pi * p.lowpass_hz) + self.dt)
        self._p = np.array(
            [a, b, p.threshold_n, p.hold_s, p.arm_s, p.contact_n, p.rise_weight, self.dt]
        )

    def update(self, force_n: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Advance one sample; returns the binary slip signal (True while slipping). The
        tick runs it with e_s in one call instead (slip_prevention)."""
        detect_slip(self._state, self._p, force_n, active, self.slip)
        return self.slip


# The detector's state, one float array: last readings, high-pass, low-pass, hold timers,
# rectified band (three each), then primed, time in contact, armed.
_X_PREV, _HP, _LP, _HOLD, _BAND = 0, 3, 6, 9, 12
_PRIMED, _CONTACT_S, _ARMED = 15, 16, 17
_DETECTOR_STATE = 18


@kernel
def detect_slip(
    state: np.ndarray, p: np.ndarray, force: np.ndarray, active: np.ndarray, slip: np.ndarray
) -> None:
    """One sample of the detector: high-pass, low-pass, rectify, threshold, hold.

    p: the high-pass and low-pass factors a and b, threshold, hold_s, arm_s, contact_n,
    rise_weight, dt (SlipDetector.set_params)."""
    a, b, threshold, hold_s, arm_s = p[0], p[1], p[2], p[3], p[4]
    contact_n, rise_weight, dt = p[5], p[6], p[7]
    prev, hp, lp = state[_X_PREV:_HP], state[_HP:_LP], state[_LP:_HOLD]
    hold, band = state[_HOLD:_BAND], state[_BAND:_PRIMED]
    if state[_PRIMED] == 0.0:
        prev[:] = force
        state[_PRIMED] = 1.0
    # Armed once the grasp has formed (the contact transient is not a slip), and it stays
    # armed: a slip that unloads a fingertip is exactly what it must report.
    if state[_ARMED] == 0.0:
        touching, any_active = True, False
        for k in range(3):
            if active[k]:
                any_active = True
                touching = touching and force[k] > contact_n
        touching = touching and any_active
        state[_CONTACT_S] = state[_CONTACT_S] + dt if touching else 0.0
        state[_ARMED] = 1.0 if state[_CONTACT_S] >= arm_s else 0.0
    armed = state[_ARMED] > 0.0
    for k in range(3):
        hp[k] = a * (hp[k] + force[k] - prev[k])
        lp[k] += b * (hp[k] - lp[k])
        # Rectification. A slip shows as a fall of the normal force (the literature seed
        # 000 builds on); a rise is mostly the grip tightening, often by this very
        # detector's answer, which full-wave rectification would take for a new slip.
        y = lp[k]
        band[k] = -y if y < 0.0 else rise_weight * y
        if band[k] > threshold and active[k] and armed:
            hold[k] = hold_s
        hold[k] -= dt
        slip[k] = hold[k] > 0.0
        prev[k] = force[k]
