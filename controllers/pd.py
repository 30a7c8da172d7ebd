"""The "traditional" PD position control on slider references (seed 000, Table 3 baseline)."""

from __future__ import annotations

from dataclasses import dataclass

from controllers.interface import THUMB_AA, Command, Observation
from controllers.spec import param


@dataclass(frozen=True)
class SliderPdParams:
    """The inner loop every law drives through (pd_drive_forces): the slider position PD of
    seed 000 eq. 10 and the thumb A/A hinge PD. Each law's params inherit these four."""

    kp_n_per_m: float = param(
        2.1e5, lo=0.0, hi=1e6, unit="N/m", doc="k_p, slider position gain (seed 000: 210,000)"
    )
    kd_ns_per_m: float = param(
        1000.0, lo=0.0, hi=1e4, unit="N s/m", doc="k_d, slider velocity gain (seed 000: 1000)"
    )
    aa_kp_nm_per_rad: float = param(4.0, lo=0.0, hi=50.0, unit="N m/rad", doc="thumb A/A gain")
    aa_kd_nms_per_rad: float = param(
        0.08, lo=0.0, hi=5.0, unit="N m s/rad", doc="thumb A/A damping"
    )

    def drive_forces(self, obs: Observation, target: list[float]) -> list[float]:
        """pd_drive_forces with these gains."""
        return pd_drive_forces(
            obs,
            target,
            self.kp_n_per_m,
            self.kd_ns_per_m,
            self.aa_kp_nm_per_rad,
            self.aa_kd_nms_per_rad,
        )


@dataclass(frozen=True)
class PdParams(SliderPdParams):
    closure_offset_m: float = param(
        0.001, lo=-0.005, hi=0.01, unit="m", doc="a-priori squeeze past the planned touch point"
    )


def pd_drive_forces(
    obs: Observation,
    target: list[float],
    kp: float,
    kd: float,
    aa_kp: float,
    aa_kd: float,
) -> list[float]:
    """Slider force T_g + T_e - k_d dx_s + k_p (target - x_s) (the position part of seed 000
    eq. 10); the thumb A/A hinge gets its own PD torque."""
    x = obs.drive_pos.tolist()
    v = obs.drive_vel.tolist()
    out = [
        g + e - kd * vi + kp * (t - xi)
        for g, e, vi, t, xi in zip(
            obs.gravity_drive.tolist(), obs.elastic_drive.tolist(), v, target, x, strict=True
        )
    ]
    out[THUMB_AA] = aa_kp * (target[THUMB_AA] - x[THUMB_AA]) - aa_kd * v[THUMB_AA]
    return out


class PdController:
    """Closes each drive to its planned position plus a fixed squeeze; no force feedback."""

    name = "pd"
    params_type = PdParams

    def __init__(self, params: PdParams | None = None) -> None:
        self.params = params or PdParams()
        self.slip_enabled = False
        self._cmd = Command()

    def reset(self) -> None:
        self._cmd = Command()

    def state(self) -> dict[str, object]:
        return {}

    def step(self, obs: Observation, dt: float) -> Command:
        p = self.params
        t = [
            r + p.closure_offset_m if on and r > 0.0 else r
            for r, on in zip(obs.drive_ref.tolist(), obs.drive_active.tolist(), strict=True)
        ]
        t[THUMB_AA] = float(obs.drive_ref[THUMB_AA])
        self._cmd.drive_force[:] = p.drive_forces(obs, t)
        self._cmd.drive_target[:] = t
        return self._cmd
