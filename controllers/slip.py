"""Slip detection on the FSR force signal: preprocessing, rectification, threshold.

Seed 000: "after preprocessing and rectification, a threshold mechanism has been adopted to
extract a binary slip signal". Here the preprocessing is a first-order high-pass (removes the
steady grip force) followed by a first-order low-pass (removes sensor noise); the rectified
band is compared with a threshold, and a detection is held for a minimum time so that one slip
event gives one clean pulse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.interface import N_SENSED
from controllers.spec import param


@dataclass(frozen=True)
class SlipParams:
    highpass_hz: float = param(
        5.0, lo=0.1, hi=200.0, unit="Hz", doc="high-pass corner: slower force changes are grip"
    )
    lowpass_hz: float = param(
        60.0, lo=1.0, hi=900.0, unit="Hz", doc="low-pass corner: faster content is noise"
    )
    threshold_n: float = param(
        0.04, lo=0.001, hi=5.0, unit="N", doc="rectified band level that counts as slip"
    )
    hold_s: float = param(0.03, lo=0.0, hi=1.0, unit="s", doc="minimum length of a slip pulse")
    arm_s: float = param(
        0.3, lo=0.0, hi=5.0, unit="s", doc="all grasp fingertips in contact this long to arm"
    )
    contact_n: float = param(0.2, lo=0.0, hi=5.0, unit="N", doc="force that counts as contact")
    rise_weight: float = param(
        0.0,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="weight of force rises against drops in the rectified band (1: full-wave)",
    )


class SlipDetector:
    """Binary slip signal per sensed fingertip from its force reading."""

    def __init__(self, params: SlipParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        self.reset()

    def reset(self) -> None:
        # Plain lists, not arrays: three channels at 2 kHz, where numpy's per-call cost
        # was most of the update (grasplab bench).
        self._x_prev = [0.0] * N_SENSED
        self._hp = [0.0] * N_SENSED
        self._lp = [0.0] * N_SENSED
        self._hold = [0.0] * N_SENSED
        self.band = [0.0] * N_SENSED
        self.slip = np.zeros(N_SENSED, dtype=bool)
        self._primed = False
        self._contact_s = 0.0
        self.armed = False

    def rearm(self) -> None:
        """Start the arming time again: the grasp is changing hands (the scene lets go of
        the object), and the load shifting onto the fingers is not a slip."""
        self.armed = False
        self._contact_s = 0.0

    def set_params(self, params: SlipParams) -> None:
        self.params = params

    def update(self, force_n: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Advance one sample; returns the binary slip signal (True while slipping)."""
        p, dt = self.params, self.dt
        f = force_n.tolist()
        act = active.tolist()
        if not self._primed:
            self._x_prev = list(f)
            self._primed = True
        # First-order high-pass y[k] = a (y[k-1] + x[k] - x[k-1]), a = RC / (RC + dt).
        rc = 1.0 / (2.0 * math.pi * p.highpass_hz)
        a = rc / (rc + dt)
        # First-order low-pass after it: b = dt / (RC_lp + dt).
        b = dt / (1.0 / (2.0 * math.pi * p.lowpass_hz) + dt)
        # Armed once the grasp has formed (the contact transient is not a slip), and it stays
        # armed: a slip that unloads a fingertip is exactly what it must report.
        if not self.armed:
            touching = all(x > p.contact_n or not on for x, on in zip(f, act, strict=True))
            touching = touching and any(act)
            self._contact_s = self._contact_s + dt if touching else 0.0
            self.armed = self._contact_s >= p.arm_s
        hp, lp, hold, band, prev = self._hp, self._lp, self._hold, self.band, self._x_prev
        out = []
        for k in range(N_SENSED):
            hp[k] = a * (hp[k] + f[k] - prev[k])
            lp[k] += b * (hp[k] - lp[k])
            # Rectification. A slip shows as a fall of the normal force (the literature seed
            # 000 builds on); a rise is mostly the grip tightening, often by this very
            # detector's answer, which full-wave rectification would take for a new slip.
            y = lp[k]
            band[k] = -y if y < 0.0 else p.rise_weight * y
            if band[k] > p.threshold_n and act[k] and self.armed:
                hold[k] = p.hold_s
            hold[k] -= dt
            out.append(hold[k] > 0.0)
        self._x_prev = f
        self.slip[:] = out
        return self.slip
