"""The hand's own sensors read from sensordata each tick: the slider encoders and the FSRs under
the caps (sim.tick.sense_hand), or where a scene carries them a force sensor at each sensed
finger's base or each finger's tactile sum (sim.sensors.FORCE_SENSORS), with their noise."""

from __future__ import annotations

import mujoco
import numpy as np

from grasplab.core.signals import N_SENSED, Observation
from grasplab.sim.hand import SENSED, HandParams
from grasplab.sim.sensors import LINK_CONTACTS, LINKS_FILTER_S, BaseFtParams, FsrParams
from grasplab.sim.surfaces import SKIN_CONTACTS
from grasplab.sim.tick import SENSE_STATE, WEIGHT, sense_hand

_NOISE_BLOCK = 4096  # sensor noise drawn this many ticks at a time


class HandSensors:
    """One world's sensor models and their state (the last readings, the filters, the noise).

    Args:
        model, data: the world's.
        hand: the hand's parameters (the caps' stiffness).
        force_sensor: what the fingertip forces are read from (sim.sensors.FORCE_SENSORS).
        skin: the scene carries a skin (its pads' contacts are the tiles').
        drive_lo, drive_span: where each drive's encoder reads 0, and the span it reads
            over (World.drive_range).
        fsr, ft: the FSRs' and the base force sensors' models.
        seed: seeds the noise (reset).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        hand: HandParams,
        force_sensor: str,
        skin: bool,
        drive_lo: np.ndarray,
        drive_span: np.ndarray,
        fsr: FsrParams,
        ft: BaseFtParams,
        seed: int,
    ) -> None:
        m = model
        self.data, self.hand, self.ft = data, hand, ft
        self.dt = float(m.opt.timestep)
        self._drive_lo, self._drive_span = drive_lo, drive_span
        self._cap_joints = np.array(
            [[m.joint(f"{f}_cap_{j}").id for j in ("n", "t1", "t2")] for f in SENSED]
        )
        self.set_fsr(fsr)
        self._base_ft = force_sensor == "base-ft"
        if self._base_ft:  # the finger-base force sensors (sim.sensors.FORCE_SENSORS)
            self._ft_adr = [int(m.sensor(f"{f}_base_force").adr[0]) for f in SENSED]
            self._ft_site = [m.site(f"{f}_base").id for f in SENSED]
            # The tare: what each base carries of its finger's own weight at rest.
            bodies = [m.site_bodyid[i] for i in self._ft_site]
            self._ft_weight = [-m.body_subtreemass[b] * m.opt.gravity for b in bodies]
        self._links = force_sensor == "links"
        if self._links:  # the per-link tactile sums (sim.sensors.FORCE_SENSORS)
            self._link_adr = [int(m.sensor(f"{f}_links").adr[0]) for f in SENSED]
        self._link_n = SKIN_CONTACTS if skin else LINK_CONTACTS
        self._sd = data.sensordata  # a view: valid for the life of data
        self.reset(seed)

    def set_fsr(self, fsr: FsrParams) -> None:
        """Sense through these FSRs from the next tick on (their calibrations, offsets,
        noise and how they read the caps)."""
        self.fsr = fsr
        self._fsr_cal = fsr.table()
        lag = self.dt / (fsr.lag_s + self.dt)  # the cap's first-order lag, per tick
        head = [fsr.noise_v, fsr.threshold_n, fsr.range_n, lag]
        hand = self.hand
        k_n, k_t = hand.cap_normal_n_per_m, hand.cap_normal_n_per_m * hand.cap_shear_ratio
        along_contact = 1.0 if fsr.reads == "contact" else 0.0
        cap = [k_n, k_t, fsr.active_radius_m, fsr.load_spread_radius_m, along_contact]
        self._fsr_row = np.array(head + list(fsr.offset_v) + list(fsr.drift_v_per_s) + cap)

    def reset(self, seed: int) -> None:
        """Back to the start: the noise drawn again from seed, the filters empty."""
        self._rng = np.random.default_rng(seed)
        self._noise = self._rng.standard_normal((_NOISE_BLOCK, N_SENSED))
        self._noise_i = 0
        # Last encoder readings, filtered velocities, force through each cap's lag, each
        # FSR's contact weight (a centred contact's until one is made).
        self._sense_state = np.zeros(SENSE_STATE)
        self._sense_state[WEIGHT:SENSE_STATE] = 1.0
        self._ft_state = np.zeros(N_SENSED)  # each base reading through its low-pass

    def read(self, obs: Observation, time_s: float) -> None:
        """Fill obs with encoder readings and fingertip forces: one compiled call over
        sensordata (sim.tick.sense_hand), then the base or link sensors' forces."""
        if self._noise_i >= len(self._noise):
            self._noise = self._rng.standard_normal((_NOISE_BLOCK, N_SENSED))
            self._noise_i = 0
        sense_hand(
            self._sd,
            self._sense_state,
            self._drive_lo,
            self._drive_span,
            self._fsr_cal,
            self._fsr_row,
            self._noise,
            self._noise_i,
            time_s,
            self.dt,
            self.data.xaxis,
            self._cap_joints,
            obs.drive_pos,
            obs.drive_vel,
            obs.force_n,
        )
        if self._base_ft:
            self._base_forces(obs.force_n, self._noise[self._noise_i])
        elif self._links:
            self._link_forces(obs.force_n)
        self._noise_i += 1

    def _base_forces(self, out: np.ndarray, noise: np.ndarray) -> None:
        """Seed 003's grasping force of each sensed finger from the force sensor at its base:
        the force the palm exerts on the finger, in world axes, less the finger's weight
        (the tare), its magnitude through the low-pass, plus noise, zero under the threshold."""
        alpha = self.ft.alpha(self.dt)
        for k in range(N_SENSED):
            load = self.base_force_truth(k)
            mag = float(np.sqrt(load @ load))
            self._ft_state[k] += alpha * (mag - self._ft_state[k])
            v = self._ft_state[k] + self.ft.noise_n * noise[k]
            out[k] = v if v >= self.ft.threshold_n else 0.0

    def _link_forces(self, out: np.ndarray) -> None:
        """Seed 002's tactile sum of each sensed finger: the normal forces of its contacts
        with the object over all its links, through the 0.1 s low-pass (the state shared
        with the base sensors': one reading model at a time)."""
        alpha = self.dt / (LINKS_FILTER_S + self.dt)
        for k in range(N_SENSED):
            total = self.link_force_truth(k)
            self._ft_state[k] += alpha * (total - self._ft_state[k])
            out[k] = self._ft_state[k]

    def link_force_truth(self, finger: int) -> float:
        """The sum of the normal forces of a sensed finger's contacts with the object, every
        link's, before the filter, N."""
        a, sd = self._link_adr[finger], self._sd
        return float(sum(sd[a + 3 * i] for i in range(self._link_n)))

    def base_force_truth(self, finger: int) -> np.ndarray:
        """The load at a sensed finger's base before the reading's filter and noise: the
        palm's force on the finger, in world axes, less its weight, N."""
        a = self._ft_adr[finger]
        rot = self.data.site_xmat[self._ft_site[finger]].reshape(3, 3)
        return rot @ self._sd[a : a + 3] - self._ft_weight[finger]
