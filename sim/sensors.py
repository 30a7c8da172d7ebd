"""The FSR fingertip sensors of seed 000: force to voltage (eq. 11, Table 1) and back."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class FsrCalibration:
    """Seed 000 eq. 11: V_out = c / (R_w + 10^(a log10 F + b)) - d, constants from Table 1.

    R_w is not printed in the paper; 1.5 kOhm reproduces Table 1's sensitivities S_m as the
    mean slope over the calibration range 0.2-8 N (0.30, 0.32, 0.27 V/N against 0.31, 0.35,
    0.27).
    """

    a: float
    b: float
    c: float
    d: float
    r_w_ohm: float = 1500.0

    def voltage(self, force_n: float) -> float:
        """Eq. 11. Zero force gives the unloaded voltage c / R_w - d."""
        if force_n <= 0.0:
            return self.c / self.r_w_ohm - self.d
        return self.c / (self.r_w_ohm + 10.0 ** (self.a * math.log10(force_n) + self.b)) - self.d

    def force(self, voltage_v: float) -> float:
        """Eq. 11 solved for F: the controller's calibration from voltage back to force."""
        denom = self.c / (voltage_v + self.d) - self.r_w_ohm if voltage_v + self.d > 0 else 0.0
        if denom <= 0.0:
            return 0.0
        return 10.0 ** ((math.log10(denom) - self.b) / self.a)


# Table 1 of seed 000, in the order thumb, index, middle.
TABLE1 = (
    FsrCalibration(a=1.028, b=2.766, c=4955.0, d=-0.652),
    FsrCalibration(a=0.77, b=2.474, c=8526.0, d=1.491),
    FsrCalibration(a=1.191, b=2.628, c=4233.0, d=-1.423),
)


@dataclass(frozen=True)
class FsrParams:
    """The Interlink 400 FSR as mounted on the IH2 (seed 000, Tactile sensing).

    Attributes:
        noise_v: white voltage noise of the bridge amplifier, V (1 sigma).
        threshold_n: discrimination threshold; readings below it are zero, N.
        range_n: measurement range; the reading saturates there, N.
        lag_s: time constant of the fingertip-sensor-cap response, s. The FSR itself answers
            in under a millisecond, but it sits under a prosthetic silicone cap (seed 000
            Fig. 4b; the paper calibrated "the whole structure made of fingertip-sensor-cap"):
            a viscoelastic layer through which the load reaches the sensor as a first-order
            response. 20 ms is the low end of what soft silicone (Shore A 20-40) shows under
            compression; it is the "delay in the tactile response" with which seed 001
            explains its threshold baseline's overshoot.
        offset_v: voltage offset of each bridge (thumb, index, middle), V: the cap's preload
            and the bridge's balance differ from the calibration's, and the controller's
            calibration does not know it.
        drift_v_per_s: drift of each offset while the trial runs, V/s (FSR creep and
            temperature).
    """

    noise_v: float = 0.003
    threshold_n: float = 0.2
    range_n: float = 20.0
    lag_s: float = 0.02
    offset_v: tuple[float, float, float] = (0.0, 0.0, 0.0)
    drift_v_per_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    calibration: tuple[FsrCalibration, ...] = TABLE1

    def read(self, finger: int, true_force_n: float, noise: float, time_s: float = 0.0) -> float:
        """One sample: the force on the sensor (after the cap's lag, see World.sense) through
        eq. 11, offset, drift and voltage noise, and the calibration back to force, with
        threshold and saturation."""
        cal = self.calibration[finger]
        v = cal.voltage(min(true_force_n, self.range_n)) + self.noise_v * noise
        v += self.offset_v[finger] + self.drift_v_per_s[finger] * time_s
        f = cal.force(v)
        if f < self.threshold_n:
            return 0.0
        return min(f, self.range_n)
