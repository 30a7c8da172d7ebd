"""Slip prevention for any law: detection on the FSR force signal, and the slip integral e_s.

Seed 000: "after preprocessing and rectification, a threshold mechanism has been adopted to
extract a binary slip signal". Here the preprocessing is a first-order high-pass (removes the
steady grip force) followed by a first-order low-pass (removes sensor noise); the rectified
band is compared with a threshold, and a detection is held for a minimum time so that one slip
event gives one clean pulse.

The binary signal is integrated into e_s (seed 000 eq. 10: "the slippage signal (the integral
signal) which acts as an additional error of the position inner control loop"), and SlipLayer
hands e_s to the running law where that law takes it (see SlipLayer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasplab.controllers.interface import N_SENSED, SENSED_DOA, Observation
from grasplab.controllers.spec import choice, param

INDEX_TIP = 1  # the index among the sensed fingertips (thumb, index, middle)
# How a law takes e_s: as a slider position error (seed 000 eq. 10) or as a raise of its
# force references (the laws that regulate force; see SlipLayer).
SLIP_INPUTS = ("position", "force")


@dataclass(frozen=True)
class SlipParams:
    highpass_hz: float = param(
        5.0,
        lo=0.1,
        hi=200.0,
        unit="Hz",
        doc="high-pass corner: slower force changes are grip",
        label="high-pass corner",
    )
    lowpass_hz: float = param(
        60.0,
        lo=1.0,
        hi=900.0,
        unit="Hz",
        doc="low-pass corner: faster content is noise",
        label="low-pass corner",
    )
    threshold_n: float = param(
        0.04,
        lo=0.001,
        hi=5.0,
        unit="N",
        doc="rectified band level that counts as slip",
        label="slip threshold",
    )
    hold_s: float = param(
        0.03,
        lo=0.0,
        hi=1.0,
        unit="s",
        doc="minimum length of a slip pulse",
        label="slip pulse hold",
    )
    arm_s: float = param(
        0.3,
        lo=0.0,
        hi=5.0,
        unit="s",
        doc="all grasp fingertips in contact this long to arm",
        label="contact time to arm",
    )
    contact_n: float = param(
        0.2, lo=0.0, hi=5.0, unit="N", doc="force that counts as contact", label="contact force"
    )
    rise_weight: float = param(
        0.0,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="weight of force rises against drops in the rectified band (1: full-wave)",
        label="weight of force rises",
    )
    # The slip integral e_s (seed 000 eq. 10) and where it goes.
    watch: str = choice(
        "grasp",
        ("index", "grasp"),
        doc="fingertips whose slip signal drives e_s: the index FSR (seed 000: 'the index "
        "finger, on which the slippage prevention algorithm is computed') or any sensed tip "
        "of the grasp (this project's extension)",
        label="tips that drive e_s",
    )
    drives: str = choice(
        "grasp",
        ("index", "grasp"),
        doc="drives that e_s tightens: the index slider (seed 000: the 'middle finger does not "
        "modify its action') or every sensed drive of the grasp (this project's extension)",
        label="drives that e_s tightens",
    )
    rate_mps: float = param(
        0.05,
        lo=0.0,
        hi=0.5,
        unit="m/s",
        doc="growth of e_s while the slip signal is on (seed 000 gives no value): 5 cm/s, "
        "under half the slider's top speed, so that one 30 ms pulse tightens 1.5 mm before "
        "a probe at 2-4 cm/s has dragged the object off the pads' few millimetres of contact",
        label="growth rate of e_s",
    )
    max_m: float = param(
        0.003,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="limit of e_s: two pulses' worth, about 9 N of extra fingertip force at the hand's "
        "3 N/mm (3.6 N behind seed 000's proportional force loop)",
        label="limit of e_s",
    )
    force_gain_n_per_m: float = param(
        1000.0,
        lo=0.0,
        hi=1e5,
        unit="N/m",
        doc="for laws that regulate force: raise of each tightened fingertip's force "
        "reference per metre of e_s (1000: about what e_s buys through seed 000's position "
        "loop, the hand's 3 N/mm at the fingertip over 1 + k_fp K = 2.5)",
        label="force reference gain of e_s",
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


class SlipLayer:
    """e_s for whichever law runs (seed 000 eq. 10), from the detector's binary signal.

    e_s grows at rate_mps while any watched fingertip reports slip, up to max_m; it never
    falls during a grasp (the paper's integral of the slip signal). With slip prevention
    off it is zero, as the paper's interface set it. A law takes it as its class attribute
    slip_input says:

    - "position": e_s is added to the slider position reference of each tightened drive
      (obs.slip_pos_m), the additional position error of eq. 10's inner loop;
    - "force": each tightened fingertip's force reference is raised by force_gain * e_s
      (obs.slip_force_n): a law that regulates force would otherwise take a position offset
      back out through its force loop.

    With drives "grasp" the thumb takes the full amount and each opposing finger its share
    (see _shares), so that the tightened grasp stays in balance.
    """

    def __init__(self, params: SlipParams) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        self.e_s = 0.0  # e_s: slip integral, seed 000 eq. 10, m

    @staticmethod
    def _shares(drives: str, active: list[bool]) -> list[tuple[int, float]]:
        """(sensed tip, share of e_s) for each tightened tip. Seed 000 tightens the index
        alone. Tightening the whole grasp keeps it in balance: the thumb takes e_s and each
        of the n fingers opposing it e_s / n (seed 001 eq. 8's split of a grip strength), so
        the raise squeezes the object instead of pushing it toward the thumb."""
        if drives == "index":
            return [(INDEX_TIP, 1.0)] if active[INDEX_TIP] else []
        fingers = [k for k in range(1, N_SENSED) if active[k]]
        out = [(0, 1.0)] if active[0] else []
        n = len(fingers)
        return out + [(k, 1.0 / n if active[0] else 1.0) for k in fingers]

    def update(self, obs: Observation, enabled: bool, slip_input: str, dt: float) -> float:
        """Advance e_s one tick and write it into obs.slip_pos_m or obs.slip_force_n."""
        p = self.params
        active = obs.sensed_active.tolist()
        slip = obs.slip.tolist()
        if not enabled:
            self.e_s = 0.0
        else:
            tips = [INDEX_TIP] if p.watch == "index" else range(N_SENSED)
            if any(slip[k] and active[k] for k in tips):
                self.e_s = min(self.e_s + p.rate_mps * dt, p.max_m)
        pos, force = obs.slip_pos_m, obs.slip_force_n
        pos[:] = 0.0
        force[:] = 0.0
        if self.e_s > 0.0:
            for k, w in self._shares(p.drives, active):
                if slip_input == "force":
                    force[k] = w * p.force_gain_n_per_m * self.e_s
                else:
                    pos[SENSED_DOA[k]] = w * self.e_s
        return self.e_s
