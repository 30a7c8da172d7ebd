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

from grasplab.core.jit import kernel
from grasplab.core.params import choice, param, register_params
from grasplab.core.register import assumed, paper
from grasplab.core.signals import (
    N_DOA,
    N_SENSED,
    O_FORCE,
    O_SENSED_ACTIVE,
    O_SLIP,
    O_SLIP_FORCE,
    O_SLIP_POS,
    SENSED_DOA,
    Observation,
)

# Seed 000: "after preprocessing and rectification, a threshold mechanism has been adopted to
# extract a binary slip signal", with no corners, threshold or hold.
DETECTOR = assumed(
    "seed 000 gives no numbers for its slip filter and threshold: set to pass the probe's slip "
    "transients and not the grip's loading"
)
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
        source=DETECTOR,
    )
    lowpass_hz: float = param(
        60.0,
        lo=1.0,
        hi=900.0,
        unit="Hz",
        doc="low-pass corner: faster content is noise",
        label="low-pass corner",
        source=DETECTOR,
    )
    threshold_n: float = param(
        0.04,
        lo=0.001,
        hi=5.0,
        unit="N",
        doc="rectified band level that counts as slip",
        label="slip threshold",
        source=DETECTOR,
    )
    hold_s: float = param(
        0.03,
        lo=0.0,
        hi=1.0,
        unit="s",
        doc="minimum length of a slip pulse",
        label="slip pulse hold",
        source=DETECTOR,
    )
    arm_s: float = param(
        0.3,
        lo=0.0,
        hi=5.0,
        unit="s",
        doc="all grasp fingertips in contact this long to arm",
        label="contact time to arm",
        source=assumed(
            "0.3 s of contact before a change of force counts as slip: the grasp's loading is not "
            "one"
        ),
    )
    contact_n: float = param(
        0.2,
        lo=0.0,
        hi=5.0,
        unit="N",
        doc="force that counts as contact",
        label="contact force",
        source=paper("seed 000, 'Tactile sensing': the FSR's discrimination threshold of 0.2 N"),
    )
    rise_weight: float = param(
        0.0,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="weight of force rises against drops in the rectified band (1: full-wave)",
        label="weight of force rises",
        source=assumed(
            "half-wave: a slip shows as a drop of the normal force (seed 000's Introduction)"
        ),
    )
    # The slip integral e_s (seed 000 eq. 10) and where it goes.
    watch: str = choice(
        "grasp",
        ("index", "grasp"),
        doc="fingertips whose slip signal drives e_s: the index FSR (seed 000: 'the index "
        "finger, on which the slippage prevention algorithm is computed') or any sensed tip "
        "of the grasp (this project's extension)",
        label="tips that drive e_s",
        source=assumed(
            "this project's extension, any sensed tip; the seed000 preset sets the paper's index"
        ),
    )
    drives: str = choice(
        "grasp",
        ("index", "grasp"),
        doc="drives that e_s tightens: the index slider (seed 000: the 'middle finger does not "
        "modify its action') or every sensed drive of the grasp (this project's extension)",
        label="drives that e_s tightens",
        source=assumed(
            "this project's extension, every sensed drive; the seed000 preset sets the paper's "
            "index"
        ),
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
        source=assumed(
            "seed 000 eq. 10 gives no rate for e_s: 5 cm/s, under half the slider's top speed"
        ),
    )
    max_m: float = param(
        0.003,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="limit of e_s: two pulses' worth, about 9 N of extra fingertip force at the hand's "
        "3 N/mm (3.6 N behind seed 000's proportional force loop)",
        label="limit of e_s",
        source=assumed("seed 000 gives no bound on e_s: two pulses' worth, about 9 N at 3 N/mm"),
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
        source=assumed("what e_s buys through seed 000's position loop: 3 N/mm over 1 + k_fp K"),
    )


register_params("slip", SlipParams, when=("slip",))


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
        self._state = np.zeros(1)
        self.params = params
        self.reset()

    @property
    def params(self) -> SlipParams:
        return self._params

    @params.setter
    def params(self, p: SlipParams) -> None:
        self._params = p
        by_index = (float(p.watch == "index"), float(p.drives == "index"))
        self._p = np.array([p.rate_mps, p.max_m, p.force_gain_n_per_m, *by_index])

    @property
    def e_s(self) -> float:
        """e_s: slip integral, seed 000 eq. 10, m."""
        return float(self._state[0])

    @e_s.setter
    def e_s(self, value: float) -> None:
        self._state[0] = value

    def reset(self) -> None:
        self.e_s = 0.0

    def update(self, obs: Observation, enabled: bool, slip_input: str, dt: float) -> float:
        """Advance e_s one tick and write it into obs.slip_pos_m or obs.slip_force_n."""
        to_force = slip_input == "force"
        return slip_integral(self._state, self._p, obs.floats, obs.flags, enabled, to_force, dt)


@kernel
def slip_integral(
    state: np.ndarray,
    p: np.ndarray,
    obs_f: np.ndarray,
    obs_b: np.ndarray,
    enabled: bool,
    to_force: bool,
    dt: float,
) -> float:
    """One tick of SlipLayer: e_s (state[0]) and its shares into the observation's slip_pos_m
    or slip_force_n. p: rate_mps, max_m, force_gain_n_per_m, watch the index alone (0/1),
    tighten the index alone (0/1).

    The shares: seed 000 tightens the index alone. Tightening the whole grasp keeps it in
    balance: the thumb takes e_s and each of the n fingers opposing it e_s / n (seed 001 eq.
    8's split of a grip strength), so the raise squeezes the object instead of pushing it
    toward the thumb."""
    rate, max_m, gain, watch_index, drives_index = p[0], p[1], p[2], p[3] > 0.0, p[4] > 0.0
    active, slip = obs_b[O_SENSED_ACTIVE:], obs_b[O_SLIP:]
    e_s = state[0]
    if not enabled:
        e_s = 0.0
    else:
        hit = False
        for k in range(N_SENSED):
            if (k == INDEX_TIP or not watch_index) and slip[k] and active[k]:
                hit = True
        if hit:
            e_s = min(e_s + rate * dt, max_m)
    state[0] = e_s
    pos = obs_f[O_SLIP_POS : O_SLIP_POS + N_DOA]
    force = obs_f[O_SLIP_FORCE : O_SLIP_FORCE + N_SENSED]
    pos[:] = 0.0
    force[:] = 0.0
    if e_s > 0.0:
        fingers = 0
        for k in range(1, N_SENSED):
            fingers += 1 if active[k] else 0
        for k in range(N_SENSED):
            if not active[k] or (drives_index and k != INDEX_TIP):
                continue
            w = 1.0 if drives_index or k == 0 or not active[0] else 1.0 / fingers
            if to_force:
                force[k] = w * gain * e_s
            else:
                pos[SENSED_DOA[k]] = w * e_s
    return e_s


def slip_prevention(
    detector: SlipDetector,
    layer: SlipLayer,
    obs: Observation,
    detect: bool,
    enabled: bool,
    slip_input: str,
) -> float:
    """One tick of slip prevention in one compiled call: the detector on the observation's
    forces into obs.slip (if detect: the scene has let go of the object), then the layer's
    e_s into the law's input. Returns e_s."""
    return _slip_tick(
        detector._state,
        detector._p,
        layer._state,
        layer._p,
        obs.floats,
        obs.flags,
        detect,
        enabled,
        slip_input == "force",
    )


@kernel
def _slip_tick(
    det_state: np.ndarray,
    det_p: np.ndarray,
    layer_state: np.ndarray,
    layer_p: np.ndarray,
    obs_f: np.ndarray,
    obs_b: np.ndarray,
    detect: bool,
    enabled: bool,
    to_force: bool,
) -> float:
    if detect:
        force = obs_f[O_FORCE : O_FORCE + N_SENSED]
        active = obs_b[O_SENSED_ACTIVE : O_SENSED_ACTIVE + N_SENSED]
        detect_slip(det_state, det_p, force, active, obs_b[O_SLIP : O_SLIP + N_SENSED])
    dt = det_p[7]
    return slip_integral(layer_state, layer_p, obs_f, obs_b, enabled, to_force, dt)
