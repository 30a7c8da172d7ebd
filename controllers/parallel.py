"""Parallel force/position control with slip prevention, seed 000 eqs. 7-10 in slider form."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.controllers.interface import (
    N_SENSED,
    SENSED_DOA,
    Command,
    Law,
    Observation,
    add_tip_loads,
    force_correction,
)
from grasplab.controllers.pd import SliderPdParams, grasp_positions
from grasplab.controllers.spec import choice, dead_zone, integral_deadband, param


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
    )
    kfi_m_per_ns: float = param(
        0.02,
        lo=0.0,
        hi=0.2,
        unit="m/(N s)",
        doc="k_fi, outer PI force loop integral gain (seed 000: 1,000, read as 1e-5 m/(N s): "
        "k_fi / k_fp = 0.02 1/s)",
        label="force integral gain k_fi",
    )
    xfs_max_m: float = param(
        0.008,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="limit of the force loop's correction x_fs",
        label="limit of force correction x_fs",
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
    )
    grip_squeeze: float = param(
        0.0,
        lo=0.0,
        hi=3.0,
        unit="",
        doc="x_ds past the touch point by this share of what the force references cost in "
        "slider travel (the tendon's stretch and the stiction band, as the pd law's)",
        label="grip squeeze share of x_ds",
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
    )
    integral_deadband_n: float = integral_deadband(note=" (seed 000: none)")
    integral_on_slip: str = choice(
        "hold",
        ("hold", "run"),
        doc="the force integral once slip prevention has tightened the grip (e_s > 0): run "
        "on (seed 000: the loop keeps regulating, Fig. 10) or hold, so that a fast integral "
        "does not take back the tightening (this project's extension)",
        label="force integral once e_s > 0",
    )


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
        self.force_integral = [0.0] * N_SENSED  # int (f_d - f) dt, N s
        self.x_fs = [0.0] * N_SENSED  # x_fs, m
        self._cmd = Command()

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
            self.force_integral[k] = (x - kfp * err) / kfi
            self.x_fs[k] = x

    def state(self) -> dict[str, object]:
        """The law's internal state, for the live readouts."""
        return {"x_fs_m": list(self.x_fs), "force_integral_ns": list(self.force_integral)}

    def step(self, obs: Observation, dt: float) -> Command:
        # Scalar Python on lists: at 2 kHz, numpy's per-call cost on 3- and 5-element arrays
        # was most of the step (grasplab bench).
        p = self.params
        active = obs.sensed_active.tolist()
        force = obs.force_n.tolist()
        slip_pos = obs.slip_pos_m.tolist()
        x_ds = grasp_positions(obs, p.closure_offset_m, p.grip_squeeze, p.kp_n_per_m)
        target = [r + s for r, s in zip(x_ds, slip_pos, strict=True)]
        kfp, kfi, lim = p.kfp_m_per_n, p.kfi_m_per_ns, p.xfs_max_m
        integral, x_fs = self.force_integral, self.x_fs
        refs = obs.force_ref_n.tolist()
        errs = [r - f for r, f, a in zip(refs, force, active, strict=True) if a]
        common = sum(errs) / len(errs) if errs else 0.0
        w = p.integral_common
        integrate = p.integral_on_slip == "run" or not any(slip_pos)
        for k, ref in enumerate(refs):
            if not active[k]:
                x_fs[k] = 0.0
                continue
            err = ref - force[k]
            # What the integral sees: the finger's own error (seed 000) blended with the
            # grasp's mean error. Per-finger integrals also integrate the opposing fingers'
            # disagreement, which moves the grasp as a whole (the object drifts toward one
            # side at constant grip force); the mean error only tightens or loosens the grip.
            e_int = (1.0 - w) * err + w * common
            e_int = dead_zone(e_int, p.integral_deadband_n)
            # Eq. 8 with conditional integration: the integral stops while x_fs is saturated
            # (and, with integral_on_slip "hold", once a slip has been answered).
            integral[k], x_fs[k] = force_correction(
                integral[k], kfp * err, e_int if integrate else 0.0, kfi, lim, dt
            )
            target[SENSED_DOA[k]] += x_fs[k]
        f = p.drive_forces(obs, target)
        add_tip_loads(f, obs, force, active)
        self._cmd.drive_force[:] = f
        self._cmd.drive_target[:] = target
        return self._cmd
