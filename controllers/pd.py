"""The "traditional" PD position control on slider references (seed 000, Table 3 baseline)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasplab.controllers.interface import Law
from grasplab.core.jit import kernel
from grasplab.core.params import param, register_params
from grasplab.core.register import assumed, paper
from grasplab.core.signals import (
    N_DOA,
    N_SENSED,
    O_COMPLIANCE,
    O_DRIVE_ACTIVE,
    O_ELASTIC,
    O_FORCE_REF,
    O_GRAVITY,
    O_MAX,
    O_POS,
    O_REF,
    O_SENSED_ACTIVE,
    O_SLIP_POS,
    O_STICTION,
    O_TIP_TO_DRIVE,
    O_VEL,
    SENSED_DOA,
    THUMB_AA,
    Command,
    Observation,
)

ENCODER_COUNTS = 255  # the IH2 reports each slider as 0 (open) .. 255 (closed)


@dataclass(frozen=True)
class SliderPdParams:
    """The inner loop every law drives through (pd_drive_forces): the slider position PD of
    seed 000 eq. 10 and the thumb A/A hinge PD. Each law's params inherit these four."""

    kp_n_per_m: float = param(
        2.1e5,
        lo=0.0,
        hi=1e6,
        unit="N/m",
        doc="k_p, slider position gain (seed 000: 210,000)",
        label="position gain k_p",
        source=paper(
            "seed 000, 'Experimental setup': k_p = 210,000, read as N/m; every law's drives"
        ),
    )
    kd_ns_per_m: float = param(
        1000.0,
        lo=0.0,
        hi=1e4,
        unit="N s/m",
        doc="k_d, slider velocity gain (seed 000: 1000)",
        label="velocity gain k_d",
        source=paper(
            "seed 000, 'Experimental setup': k_d = 1000, read as N s/m; every law's drives"
        ),
    )
    aa_kp_nm_per_rad: float = param(
        4.0,
        lo=0.0,
        hi=50.0,
        unit="N m/rad",
        doc="thumb A/A gain",
        label="thumb A/A position gain",
        source=assumed(
            "no paper closes the thumb's rotation in a loop of its own: stiff enough "
            "to hold its angle against the grasp's forces"
        ),
    )
    aa_kd_nms_per_rad: float = param(
        0.08,
        lo=0.0,
        hi=5.0,
        unit="N m s/rad",
        doc="thumb A/A damping",
        label="thumb A/A damping",
        source=assumed("k_d / k_p = 20 ms on the thumb's rotation: no ringing, no paper value"),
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
        0.001,
        lo=-0.005,
        hi=0.01,
        unit="m",
        doc="fixed squeeze past the planned touch point: half the placement tolerance (sim."
        "variability), so that the fingers reach an object that sits off the plan",
        label="closure offset past touch",
        source=assumed(
            "half the +-2 mm placement tolerance; seed 000's predetermined positions "
            "are 'planned thanks to a priori knowledge of the object' without numbers"
        ),
    )
    grip_squeeze: float = param(
        1.0,
        lo=0.0,
        hi=3.0,
        unit="",
        doc="share of what the grasp's force references cost in slider travel (the tendon's "
        "stretch and where the drive stops short, from the hand's model) added to the planned "
        "positions (seed 000: positions 'planned thanks to a priori knowledge of the "
        "object'); 0: the touch positions and the offset alone",
        label="grip squeeze share",
        source=assumed(
            "all of the references' slider cost, so the PD's positions grasp with "
            "about the force the parallel law asks for (Table 3: both succeed)"
        ),
    )


register_params("slider_pd", SliderPdParams)
register_params("pd", PdParams, laws=("pd",), skip=SliderPdParams)


def pd_drive_forces(
    obs: Observation,
    target: list[float],
    kp: float,
    kd: float,
    aa_kp: float,
    aa_kd: float,
) -> list[float]:
    """pd_forces for a target given as a list; the drive forces as a list."""
    out = np.zeros(N_DOA)
    pd_forces(obs.floats, np.array(target, dtype=float), kp, kd, aa_kp, aa_kd, out)
    return out.tolist()


@kernel
def pd_forces(
    obs_f: np.ndarray,
    target: np.ndarray,
    kp: float,
    kd: float,
    aa_kp: float,
    aa_kd: float,
    out: np.ndarray,
) -> None:
    """Slider force T_g + T_e - k_d dx_s + k_p (target - x_s) (the position part of seed 000
    eq. 10) plus the drive's static-friction compensation; the thumb A/A hinge gets its own
    PD torque. obs_f: the observation's floats (controllers.interface.OBS_FLOATS).

    The compensation ramps up to (T_s - k_p c) as the error grows to one encoder count c, so
    that an error of one count breaks the drive free whatever k_p is: the position loop
    resolves what its encoder resolves, as the IH2's own firmware does. Without it the
    non-backdrivable drive (60 N of stiction) sits still inside +-T_s / k_p, three counts at
    seed 000's k_p, and a force loop's integrator winds up in that dead band until the drive
    jumps (stick-slip). The thumb A/A hinge (0.4 N m, a 0.1 rad band at its 4 N m/rad) gets
    the same over one count of its range."""
    x, v = obs_f[O_POS:], obs_f[O_VEL:]
    gravity, elastic = obs_f[O_GRAVITY:], obs_f[O_ELASTIC:]
    top, stiction = obs_f[O_MAX:], obs_f[O_STICTION:]
    for i in range(N_DOA):
        out[i] = gravity[i] + elastic[i] - kd * v[i] + kp * (target[i] - x[i])
    out[THUMB_AA] = aa_kp * (target[THUMB_AA] - x[THUMB_AA]) - aa_kd * v[THUMB_AA]
    for i in range(N_DOA):
        count = top[i] / ENCODER_COUNTS
        comp = stiction[i] - (aa_kp if i == THUMB_AA else kp) * count
        if comp > 0.0 and count > 0.0:
            r = (target[i] - x[i]) / count
            out[i] += comp * (1.0 if r > 1.0 else -1.0 if r < -1.0 else r)


def grasp_positions(obs: Observation, offset_m: float, squeeze: float, kp: float) -> list[float]:
    """grasp_targets as a list."""
    out = np.zeros(N_DOA)
    grasp_targets(obs.floats, obs.flags, offset_m, squeeze, kp, out)
    return out.tolist()


@kernel
def grasp_targets(
    obs_f: np.ndarray,
    obs_b: np.ndarray,
    offset_m: float,
    squeeze: float,
    kp: float,
    out: np.ndarray,
) -> None:
    """Predetermined slider positions that grasp the object (seed 000: "planned thanks to a
    priori knowledge of the object size and position"), from the hand's model: each active
    sensed drive's planned touch position x_ds, plus the share squeeze of what reaching the
    reference force costs in slider travel, plus a fixed offset:

    - the series spring's stretch under the tendon's tension at that force, (T_e + T_g +
      J^T f_d) times the compliance (the touch positions assume a slack-free tendon);
    - where the drive stops short of its target: pd_forces' stiction compensation breaks it
      free down to one encoder count, and the grip's own tension J^T f_d (which the
      feedforward does not carry) holds it back by tension / k_p more. (The whole stiction
      band, T_s / k_p, was added here before: with the compensation that counted most of it
      twice.)

    Thumb A/A, ring and little and drives at rest keep x_ds plus the offset."""
    ref, on = obs_f[O_REF:], obs_b[O_DRIVE_ACTIVE:]
    for d in range(N_DOA):
        out[d] = ref[d]
        if on[d] and ref[d] > 0.0 and d != THUMB_AA:
            out[d] = ref[d] + offset_m
    if squeeze == 0.0:
        return
    load, spring = obs_f[O_GRAVITY:], obs_f[O_ELASTIC:]
    f_d, tip_to_drive = obs_f[O_FORCE_REF:], obs_f[O_TIP_TO_DRIVE:]
    compliance, top = obs_f[O_COMPLIANCE:], obs_f[O_MAX:]
    for k in range(N_SENSED):
        d = SENSED_DOA[k]
        if not (obs_b[O_SENSED_ACTIVE + k] and ref[d] > 0.0):
            continue
        tension = max(spring[d] + load[d] + f_d[k] * tip_to_drive[k], 0.0)
        grip = max(f_d[k] * tip_to_drive[k], 0.0)
        short = top[d] / ENCODER_COUNTS + (grip / kp if kp > 0.0 else 0.0)
        out[d] += squeeze * (tension * compliance[d] + short)


class PdController(Law):
    """Closes each drive to its planned position plus an a-priori squeeze (a fixed offset and
    the travel the grasp's forces cost through the hand's compliance); no force feedback.
    Slip prevention's e_s adds to the position references (seed 000 eq. 10's e_s)."""

    name = "pd"
    params_type = PdParams
    slip_input = "position"
    params: PdParams

    def step(self, obs: Observation, dt: float) -> Command:
        p = self.params
        target = self._cmd.drive_target
        offset, squeeze = p.closure_offset_m, p.grip_squeeze
        grasp_targets(obs.floats, obs.flags, offset, squeeze, p.kp_n_per_m, target)
        target += obs.floats[O_SLIP_POS : O_SLIP_POS + N_DOA]
        pd_forces(
            obs.floats,
            target,
            p.kp_n_per_m,
            p.kd_ns_per_m,
            p.aa_kp_nm_per_rad,
            p.aa_kd_nms_per_rad,
            self._cmd.drive_force,
        )
        return self._cmd
