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
        self._x_prev = np.zeros(N_SENSED)
        self._hp = np.zeros(N_SENSED)
        self._lp = np.zeros(N_SENSED)
        self._hold = np.zeros(N_SENSED)
        self.band = np.zeros(N_SENSED)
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
        if not self._primed:
            self._x_prev[:] = force_n
            self._primed = True
        # First-order high-pass y[k] = a (y[k-1] + x[k] - x[k-1]), a = RC / (RC + dt).
        rc = 1.0 / (2.0 * math.pi * p.highpass_hz)
        a = rc / (rc + dt)
        self._hp[:] = a * (self._hp + force_n - self._x_prev)
        self._x_prev[:] = force_n
        # First-order low-pass, then rectification.
        b = dt / (1.0 / (2.0 * math.pi * p.lowpass_hz) + dt)
        self._lp += b * (self._hp - self._lp)
        # Rectification. A slip shows as a fall of the normal force (the literature seed 000
        # builds on); a rise is mostly the grip tightening, often by this very detector's
        # answer, which full-wave rectification would take for a new slip and feed back.
        lp = self._lp
        self.band[:] = np.maximum(-lp, 0.0) + p.rise_weight * np.maximum(lp, 0.0)
        # Armed once the grasp has formed (the contact transient is not a slip), and it stays
        # armed: a slip that unloads a fingertip is exactly what it must report.
        if not self.armed:
            touching = bool(((force_n > p.contact_n) | ~active).all()) and bool(active.any())
            self._contact_s = self._contact_s + dt if touching else 0.0
            self.armed = self._contact_s >= p.arm_s
        armed = self.armed
        over = (self.band > p.threshold_n) & active & armed
        self._hold[over] = p.hold_s
        self._hold -= dt
        np.greater(self._hold, 0.0, out=self.slip)
        return self.slip
