"""The "traditional" PD position control on slider references (seed 000, Table 3 baseline)."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.controllers.interface import SENSED_DOA, THUMB_AA, Command, Law, Observation
from grasplab.controllers.spec import param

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
    )
    kd_ns_per_m: float = param(
        1000.0,
        lo=0.0,
        hi=1e4,
        unit="N s/m",
        doc="k_d, slider velocity gain (seed 000: 1000)",
        label="velocity gain k_d",
    )
    aa_kp_nm_per_rad: float = param(
        4.0, lo=0.0, hi=50.0, unit="N m/rad", doc="thumb A/A gain", label="thumb A/A position gain"
    )
    aa_kd_nms_per_rad: float = param(
        0.08, lo=0.0, hi=5.0, unit="N m s/rad", doc="thumb A/A damping", label="thumb A/A damping"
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
    )
    grip_squeeze: float = param(
        1.0,
        lo=0.0,
        hi=3.0,
        unit="",
        doc="share of what the grasp's force references cost in slider travel (the tendon's "
        "stretch and the drive's stiction band, from the hand's model) added to the planned "
        "positions (seed 000: positions 'planned thanks to a priori knowledge of the "
        "object'); 0: the touch positions and the offset alone",
        label="grip squeeze share",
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
    eq. 10) plus the drive's static-friction compensation; the thumb A/A hinge gets its own
    PD torque.

    The compensation ramps up to (T_s - k_p c) as the error grows to one encoder count c, so
    that an error of one count breaks the drive free whatever k_p is: the position loop
    resolves what its encoder resolves, as the IH2's own firmware does. Without it the
    non-backdrivable drive (60 N of stiction) sits still inside +-T_s / k_p, three counts at
    seed 000's k_p, and a force loop's integrator winds up in that dead band until the drive
    jumps (stick-slip). The thumb A/A hinge (0.4 N m, a 0.1 rad band at its 4 N m/rad) gets
    the same over one count of its range."""
    x = obs.drive_pos.tolist()
    v = obs.drive_vel.tolist()
    top = obs.drive_max.tolist()
    stiction = obs.drive_stiction.tolist()
    out = [
        g + e - kd * vi + kp * (t - xi)
        for g, e, vi, t, xi in zip(
            obs.gravity_drive.tolist(), obs.elastic_drive.tolist(), v, target, x, strict=True
        )
    ]
    out[THUMB_AA] = aa_kp * (target[THUMB_AA] - x[THUMB_AA]) - aa_kd * v[THUMB_AA]
    for i, (t, xi, hi, ts) in enumerate(zip(target, x, top, stiction, strict=True)):
        count = hi / ENCODER_COUNTS
        comp = ts - (aa_kp if i == THUMB_AA else kp) * count
        if comp > 0.0 and count > 0.0:
            r = (t - xi) / count
            out[i] += comp * (1.0 if r > 1.0 else -1.0 if r < -1.0 else r)
    return out


def grasp_positions(obs: Observation, offset_m: float, squeeze: float, kp: float) -> list[float]:
    """Predetermined slider positions that grasp the object (seed 000: "planned thanks to a
    priori knowledge of the object size and position"), from the hand's model: each active
    sensed drive's planned touch position x_ds, plus the share squeeze of what the grasp
    costs on its way to the reference force, plus a fixed offset:

    - the series spring's stretch under the tendon's tension at that force, (T_e + T_g +
      J^T f_d) times the compliance (the touch positions assume a slack-free tendon);
    - the stiction band of a position loop of stiffness kp: the drive stops up to
      stiction / kp short of its target.

    Thumb A/A, ring and little and drives at rest keep x_ds plus the offset."""
    ref = obs.drive_ref.tolist()
    out = list(ref)
    on = obs.drive_active.tolist()
    for d, r in enumerate(ref):
        if on[d] and r > 0.0 and d != THUMB_AA:
            out[d] = r + offset_m
    if squeeze == 0.0:
        return out
    load = obs.gravity_drive.tolist()
    spring = obs.elastic_drive.tolist()
    for k, d in enumerate(SENSED_DOA):
        if not (obs.sensed_active[k] and ref[d] > 0.0):
            continue
        tension = max(spring[d] + load[d] + float(obs.force_ref_n[k] * obs.tip_to_drive[k]), 0.0)
        stretch = tension * float(obs.drive_compliance_m_per_n[d])
        band = float(obs.drive_stiction[d]) / kp if kp > 0.0 else 0.0
        out[d] += squeeze * (stretch + band)
    return out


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
        t = grasp_positions(obs, p.closure_offset_m, p.grip_squeeze, p.kp_n_per_m)
        t = [x + s for x, s in zip(t, obs.slip_pos_m.tolist(), strict=True)]
        self._cmd.drive_force[:] = p.drive_forces(obs, t)
        self._cmd.drive_target[:] = t
        return self._cmd
