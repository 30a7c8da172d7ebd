"""Parallel force/position control with slip prevention, seed 000 eqs. 7-10 in slider form."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasplab.controllers.interface import (
    Law,
    add_tip_loads,
    dead_zone,
    force_correction,
    gain_slots,
    integral_deadband,
    pack_gains,
)
from grasplab.controllers.pd import SliderPdParams, grasp_positions, grasp_targets, pd_forces
from grasplab.core.jit import kernel
from grasplab.core.params import choice, param, register_params
from grasplab.core.register import Source, assumed, paper
from grasplab.core.signals import (
    N_DOA,
    N_SENSED,
    O_FORCE,
    O_FORCE_REF,
    O_SENSED_ACTIVE,
    O_SLIP_POS,
    SENSED_DOA,
    Command,
    Observation,
)


def lab(why: str) -> Source:
    """A default of the lab's own parallel law (preset lab-parallel); the seed000 preset
    sets the paper's."""
    return assumed(f"this project's parallel law (lab-parallel; seed000 sets the paper's): {why}")


@dataclass(frozen=True)
class ParallelParams(SliderPdParams):
    kfp_m_per_n: float = param(
        4e-4,
        lo=0.0,
        hi=0.02,
        unit="m/N",
        doc="k_fp, outer PI force loop proportional gain (seed 000: 50,000, read as 5e-4 m/N; "
        "see the seed000 preset)",
        label="force proportional gain k_fp",
        source=lab("k_fp K = 1.2 at the hand's 3 N/mm"),
        log_floor=1e-6,  # a log slider from 1e-6 (the presets: 3.5e-4-5e-4); 0 typed
    )
    kfi_m_per_ns: float = param(
        0.02,
        lo=0.0,
        hi=0.2,
        unit="m/(N s)",
        doc="k_fi, outer PI force loop integral gain (seed 000: 1,000, read as 1e-8 m/N summed "
        "per 2 kHz sample, 0.02 m/(N s): k_fi / k_fp = 40 1/s; see the seed000 preset)",
        label="force integral gain k_fi",
        source=lab("k_fi / k_fp = 50 1/s, an integral that regulates within a trial"),
        log_floor=1e-6,  # a log slider from 1e-6 over five decades; 0 typed
    )
    xfs_max_m: float = param(
        0.008,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="limit of the force loop's correction x_fs",
        label="limit of force correction x_fs",
        source=assumed(
            "seed 000 bounds nothing: a third of the slider's travel, about 24 N of "
            "fingertip force at 3 N/mm"
        ),
    )
    closure_offset_m: float = param(
        0.0,
        lo=-0.005,
        hi=0.01,
        unit="m",
        doc="x_ds past the planned touch point by this much (and grip_squeeze): references "
        "that grasp the object, as the pd law's predetermined positions (seed 000 Table 3: "
        "the learned and the predetermined cup positions agree to 0.5 mm); 0: the touch "
        "positions, and the force loop closes the rest",
        label="closure offset of x_ds",
        source=lab("x_ds at the touch positions; the force loop closes the rest"),
    )
    grip_squeeze: float = param(
        0.0,
        lo=0.0,
        hi=3.0,
        unit="",
        doc="x_ds past the touch point by this share of what the force references cost in "
        "slider travel (the tendon's stretch and where the drive stops short, as the pd law's)",
        label="grip squeeze share of x_ds",
        source=lab("no squeeze in x_ds; the force loop closes it"),
    )
    integral_common: float = param(
        0.0,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="share of the force integral fed by the grasp's mean force error instead of the "
        "finger's own (seed 000: 0, per finger; 1 only tightens or loosens the whole grip, "
        "which stops opposing integrals from pushing the object to one side when sensor "
        "offsets disagree by more than the dead band)",
        label="integral share of mean error",
        source=paper("seed 000 eq. 8: one force loop per finger on its own error"),
    )
    integral_deadband_n: float = integral_deadband(
        note=" (seed 000: none)", source=lab("0.05 N, a sixth of an encoder count's force")
    )
    integral_on_slip: str = choice(
        "hold",
        ("hold", "run"),
        doc="the force integral once slip prevention has tightened the grip (e_s > 0): run "
        "on (seed 000: the loop keeps regulating, Fig. 10) or hold, so that a fast integral "
        "does not take back the tightening (this project's extension)",
        label="force integral once e_s > 0",
        source=lab("hold, so that a fast integral keeps slip prevention's tightening"),
    )


register_params("parallel", ParallelParams, laws=("parallel",), skip=SliderPdParams)


class ParallelController(Law):
    """Seed 000 eq. 10, per flexion slider:

        F = T_g + T_e - k_d dx_s + k_p (x_fs + x_ds - x_s + e_s) + (J^T f_a) on the slider

    with x_fs from the PI force loop (eq. 8 in slider form):
        x_fs = k_fp (f_d - f) + k_fi int (f_d - f) dt
    and e_s the integral of the binary slip signal, from controllers.slip.SlipLayer
    (obs.slip_pos_m: it is on the index drive alone in seed 000). The paper writes "- e_s"
    with its own sign convention; here the slider axis is positive in flexion and a slip
    must tighten the grip (Figs. 10c, 11c), so e_s enters with the closing sign. The slider
    force replaces eq. 10's "[...] r": our actuator is the slider itself.
    """

    name = "parallel"
    params_type = ParallelParams
    slip_input = "position"
    hands_over = True
    params: ParallelParams

    def reset(self) -> None:
        # The force loops: int (f_d - f) dt per sensed tip (N s), then x_fs per tip (m).
        self._loop = np.zeros(2 * N_SENSED)
        self._packed_for: ParallelParams | None = None
        self._cmd = Command()

    @property
    def force_integral(self) -> list[float]:
        """int (f_d - f) dt per sensed tip, N s."""
        return self._loop[:N_SENSED].tolist()

    @property
    def x_fs(self) -> list[float]:
        """x_fs of eq. 8 per sensed tip, m."""
        return self._loop[N_SENSED:].tolist()

    def handover(self, obs: Observation, last: Command) -> None:
        """Take over a live grasp from another law without a jump: seed the force integral
        so that x_fs reproduces the previous law's slider targets (eq. 8 with zero error)."""
        kfp, kfi = self.params.kfp_m_per_n, self.params.kfi_m_per_ns
        lim = self.params.xfs_max_m
        for k, doa in enumerate(SENSED_DOA):
            if not obs.sensed_active[k] or kfi <= 0.0:
                continue
            p = self.params
            x_ds = grasp_positions(obs, p.closure_offset_m, p.grip_squeeze, p.kp_n_per_m)
            x = last.drive_target[doa] - x_ds[doa] - obs.slip_pos_m[doa]
            x = max(-lim, min(lim, float(x)))
            err = float(obs.force_ref_n[k] - obs.force_n[k])
            self._loop[k] = (x - kfp * err) / kfi  # the force integral
            self._loop[N_SENSED + k] = x  # x_fs

    def state(self) -> dict[str, object]:
        """The law's internal state, for the live readouts."""
        return {"x_fs_m": self.x_fs, "force_integral_ns": self.force_integral}

    def step(self, obs: Observation, dt: float) -> Command:
        p = self.params
        if p is not self._packed_for:
            self._packed = pack_gains(p)
            self._packed_for = p
        cmd = self._cmd
        parallel_step(
            obs.floats, obs.flags, self._packed, self._loop, dt, cmd.drive_force, cmd.drive_target
        )
        return cmd


# parallel_step's gains: one slot per ParallelParams field, in declaration order (gain_slots,
# pack_gains); the kernel reads them through these names, which numba compiles in.
_SLOT = gain_slots(ParallelParams)
_KP, _KD = _SLOT["kp_n_per_m"], _SLOT["kd_ns_per_m"]
_AA_KP, _AA_KD = _SLOT["aa_kp_nm_per_rad"], _SLOT["aa_kd_nms_per_rad"]
_KFP, _KFI, _XFS_MAX = _SLOT["kfp_m_per_n"], _SLOT["kfi_m_per_ns"], _SLOT["xfs_max_m"]
_OFFSET, _SQUEEZE = _SLOT["closure_offset_m"], _SLOT["grip_squeeze"]
_COMMON, _DEADBAND = _SLOT["integral_common"], _SLOT["integral_deadband_n"]
_ON_SLIP = _SLOT["integral_on_slip"]
_RUN_ON_SLIP = float(pack_gains(ParallelParams(integral_on_slip="run"))[_ON_SLIP])  # as packed


@kernel
def parallel_step(
    obs_f: np.ndarray,
    obs_b: np.ndarray,
    p: np.ndarray,
    loop: np.ndarray,
    dt: float,
    force_out: np.ndarray,
    target: np.ndarray,
) -> None:
    """One tick of eq. 10 with eq. 8's x_fs (ParallelController). loop: the force integrals
    int (f_d - f) dt (N s), then x_fs (m), per sensed tip; p: the gains, packed by pack_gains
    and read by their slots (_SLOT)."""
    kp, kd, aa_kp, aa_kd = p[_KP], p[_KD], p[_AA_KP], p[_AA_KD]
    kfp, kfi, lim = p[_KFP], p[_KFI], p[_XFS_MAX]
    offset, squeeze, w, deadband = p[_OFFSET], p[_SQUEEZE], p[_COMMON], p[_DEADBAND]
    run_on_slip = p[_ON_SLIP] == _RUN_ON_SLIP
    integral, x_fs = loop[:N_SENSED], loop[N_SENSED:]
    active, force, refs = obs_b[O_SENSED_ACTIVE:], obs_f[O_FORCE:], obs_f[O_FORCE_REF:]
    # x_ds + e_s: the planned positions and slip prevention's additional position error.
    grasp_targets(obs_f, obs_b, offset, squeeze, kp, target)
    slipping = False
    for i in range(N_DOA):
        e_s = obs_f[O_SLIP_POS + i]
        target[i] += e_s
        slipping = slipping or e_s != 0.0
    errs, n = 0.0, 0
    for k in range(N_SENSED):
        if active[k]:
            errs += refs[k] - force[k]
            n += 1
    common = errs / n if n else 0.0
    integrate = run_on_slip or not slipping
    for k in range(N_SENSED):
        if not active[k]:
            x_fs[k] = 0.0
            continue
        err = refs[k] - force[k]
        # What the integral sees: the finger's own error (seed 000) blended with the grasp's
        # mean error. Per-finger integrals also integrate the opposing fingers' disagreement,
        # which moves the grasp as a whole (the object drifts toward one side at constant
        # grip force); the mean error only tightens or loosens the grip.
        e_int = dead_zone((1.0 - w) * err + w * common, deadband)
        # Eq. 8 with conditional integration: the integral stops while x_fs is saturated
        # (and, with integral_on_slip "hold", once a slip has been answered).
        integral[k], x_fs[k] = force_correction(
            integral[k], kfp * err, e_int if integrate else 0.0, kfi, lim, dt
        )
        target[SENSED_DOA[k]] += x_fs[k]
    pd_forces(obs_f, target, kp, kd, aa_kp, aa_kd, force_out)
    add_tip_loads(force_out, obs_f, obs_b)
