"""The "traditional" PD position control on slider references (seed 000, Table 3 baseline)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.interface import N_DOA, THUMB_AA, Command, Observation
from controllers.spec import param


@dataclass(frozen=True)
class PdParams:
    kp_n_per_m: float = param(
        2.1e5, lo=0.0, hi=1e6, unit="N/m", doc="k_p, slider position gain (seed 000: 210,000)"
    )
    kd_ns_per_m: float = param(
        1000.0, lo=0.0, hi=1e4, unit="N s/m", doc="k_d, slider velocity gain (seed 000: 1000)"
    )
    closure_offset_m: float = param(
        0.001, lo=-0.005, hi=0.01, unit="m", doc="a-priori squeeze past the planned touch point"
    )
    aa_kp_nm_per_rad: float = param(4.0, lo=0.0, hi=50.0, unit="N m/rad", doc="thumb A/A gain")
    aa_kd_nms_per_rad: float = param(
        0.08, lo=0.0, hi=5.0, unit="N m s/rad", doc="thumb A/A damping"
    )


def pd_drive_forces(
    obs: Observation,
    target: np.ndarray,
    kp: float,
    kd: float,
    aa_kp: float,
    aa_kd: float,
    out: np.ndarray,
) -> None:
    """Slider force T_g + T_e - k_d dx_s + k_p (target - x_s) (the position part of seed 000
    eq. 10); the thumb A/A hinge gets its own PD torque."""
    out[:] = obs.gravity_drive + obs.elastic_drive - kd * obs.drive_vel
    out += kp * (target - obs.drive_pos)
    out[THUMB_AA] = aa_kp * (target[THUMB_AA] - obs.drive_pos[THUMB_AA])
    out[THUMB_AA] -= aa_kd * obs.drive_vel[THUMB_AA]


class PdController:
    """Closes each drive to its planned position plus a fixed squeeze; no force feedback."""

    name = "pd"
    params_type = PdParams

    def __init__(self, params: PdParams | None = None) -> None:
        self.params = params or PdParams()
        self.slip_enabled = False
        self._cmd = Command()
        self._target = np.zeros(N_DOA)

    def reset(self) -> None:
        self._cmd = Command()

    def step(self, obs: Observation, dt: float) -> Command:
        p = self.params
        t = self._target
        t[:] = obs.drive_ref
        t += p.closure_offset_m * (obs.drive_active & (obs.drive_ref > 0))
        t[THUMB_AA] = obs.drive_ref[THUMB_AA]
        pd_drive_forces(
            obs,
            t,
            p.kp_n_per_m,
            p.kd_ns_per_m,
            p.aa_kp_nm_per_rad,
            p.aa_kd_nms_per_rad,
            self._cmd.drive_force,
        )
        self._cmd.drive_target[:] = t
        return self._cmd
