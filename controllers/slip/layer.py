"""The slip integral e_s for whichever law runs (seed 000 eq. 10), from the detector's binary
signal (SlipLayer)."""

from __future__ import annotations

import numpy as np

from grasplab.controllers.slip.params import SlipParams
from grasplab.core.jit import kernel
from grasplab.core.signals import (
    N_DOA,
    N_SENSED,
    O_SENSED_ACTIVE,
    O_SLIP,
    O_SLIP_FORCE,
    O_SLIP_POS,
    SENSED_DOA,
    Observation,
)

INDEX_TIP = 1  # the index among the sensed fingertips (thumb, index, middle)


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
